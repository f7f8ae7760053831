"""The built-in planners' names: a table without imports, so that ``--help`` and the registry can list
them without loading numpy or scipy (:mod:`planners.optimizer` builds them; docs/scenario-format.md,
"Planners", lists them for users)."""

from __future__ import annotations

# name -> the plug-in reference of its class: a built-in planner is loaded and built exactly as the
# same class named "package.module:Name" would be (flightworthy.plugins); the modules are imported
# only when a planner is built (they import planners.optimizer).
OPTIMIZERS: dict[str, str] = {
    "ipso": "planners.ipso:IPSO",
    "cpso": "planners.cpso:CPSO",
    "abc": "planners.bee_colony:BeeColony",
    "afsa": "planners.fish_swarm:FishSwarm",
    "cmaes": "planners.cmaes:CMAES",  # a reference beside the paper's four (docs/reference-planners.md)
    "ompl": "planners.ompl_dubins:OMPLPlanner",  # Dubins-airplane informed RRT*: the optional extra flightworthy[ompl]
}
# planners whose library is an optional extra: name -> the extra's top-level module (and pip extra)
PLANNER_EXTRAS = {"ompl": "ompl"}
# planners that search the aircraft's state space, not the spline fitness: outside the optimizers'
# contract suite (they return the fitness of their own path; docs/reference-planners.md)
STATE_SPACE_PLANNERS = frozenset({"ompl"})


def planner_list(separator: str = ", ", last: str = " or ") -> str:
    """The names for help texts, the extras' named: ``"ipso, cpso, ... or ompl (extra flightworthy[ompl])"``."""
    names = [f"{n} (extra flightworthy[{PLANNER_EXTRAS[n]}])" if n in PLANNER_EXTRAS else n for n in OPTIMIZERS]
    return separator.join(names[:-1]) + last + names[-1] if len(names) > 1 else names[0]
