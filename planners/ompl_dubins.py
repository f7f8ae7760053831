"""The ``ompl`` reference planner: informed RRT*, RRT* or BIT* in OMPL's Dubins-airplane state space (docs/reference-planners.md).

References: M. Owen, R. W. Beard and T. W. McLain, "Implementing Dubins airplane paths on fixed-wing
UAVs", ICUAS 2015, doi:10.1109/ICUAS.2015.7152289 (the state space, ``ompl.base.OwenStateSpace``:
x, y, z and yaw; the shortest path between two states with a minimum turn radius and a maximum
flight-path angle, with helical turns where the climb needs more length than the plane path);
S. Karaman and E. Frazzoli, "Sampling-based algorithms for optimal motion planning", IJRR
30(7):846-894, 2011, doi:10.1177/0278364911406761 (RRT*); J. D. Gammell, S. S. Srinivasa and
T. D. Barfoot, "Informed RRT*", IROS 2014, doi:10.1109/IROS.2014.6942976, and "Batch Informed
Trees (BIT*)", ICRA 2015, doi:10.1109/ICRA.2015.7139620; I. A. Sucan, M. Moll and L. E. Kavraki,
"The Open Motion Planning Library", IEEE RAM 19(4):72-82, 2012, doi:10.1109/MRA.2012.2205651
(OMPL, the ``ompl`` wheel: the optional extra ``flightworthy[ompl]``).

It plans in the aircraft's state space, not over the spline fitness, so only part of the optimizer
contract applies: ``minimize(fitness, bounds, *, rng, budget, callback)`` reads the terrain, start,
goal and limits from the aircraft fitness (:class:`planners.fitness_aircraft.AircraftFitness`);
the search is bounded by ``time_s`` per tree, ``improve_s`` once a path is found, and ``retries``
(and ``iterations`` when set), not by ``budget``; the one fitness evaluation is the returned path's
own (``evaluations = 1 <= budget``).

Feasible by construction, within these bounds (all at the fitness's planning margin ``m``):

* turns: OMPL's turn radius ``R_h = 1 / (HORIZONTAL_SHARE m kappa_max)``, ``kappa_max`` the
  largest curvature limit over the altitudes the path may use (from the lowest of the ends and the
  terrain up to HEADROOM_CLEARANCES planned clearances above the highest, or the ceiling);
* climb and descent: ``m`` times the smallest climb and descent limits over those altitudes. OMPL's
  space takes one symmetric flight-path limit (the wheel binds only that constructor): the limit of
  the goal's direction (the climb limit when the goal is above the start), so that its helices climb
  (or descend) as steeply as allowed; an edge steeper than the other direction's limit is refused
  by the motion validator (an Owen edge keeps one flight-path angle, so the test is exact);
* Owen's paths change the flight-path angle abruptly where two tree edges meet; the altitude
  profile is therefore smoothed by a moving average of width ``W`` over the horizontal arc length,
  which keeps every slope within its limit and bounds the vertical curvature by
  ``(tan(climb) + tan(descent)) / W = VERTICAL_SHARE m kappa_max`` (the two shares make ``0.86 m
  kappa_max`` together) and the altitude change by ``(tan(climb) + tan(descent)) W / 4``, within
  ``W / 2`` of a junction only (an edge keeps its slope, and the average of a straight profile is
  itself; the start and goal are no junction: the profile continues along its end slopes);
* terrain, map and ceiling: every checked state is inside the state space's bounds (the map inset
  by the fitness's inset and by the most an arc bulges between two checks; the ceiling minus the
  smoothing's change) and above the terrain by the planned clearance, plus what the terrain and
  the path can do between two checks ``resolution_m`` apart (``(s + tan(descent)) resolution_m / 2``,
  ``s`` the terrain's steepest slope near the state, :class:`SlopeMap`), plus the smoothing's change
  near a junction (:func:`required_clearance`); the start and goal themselves (given, and possibly
  closer to the ground) need the planned clearance alone;
* motions are checked every ``resolution_m`` of their length (:class:`TerrainMotionValidator`, one
  vectorized terrain query per pass), and every :data:`CHECK_STEP_M` around a state that the coarse
  step's allowance leaves short (near the ground the allowance, not the path, is what is short).

The path returned is checked once more (:func:`path_problems`: the fitness's own terms and the
clearance every :data:`CHECK_STEP_M` of the path); a path that fails it counts as a tree without a
path (none has, by construction). When no tree finds a path the result has ``status =
"no_solution"``, ``best_path = None`` and a message saying what was tried: a planner that finds no
path never hands over a stand-in (:class:`pipeline.errors.NoPathFound` in planning).

Randomness: OMPL's generator is seeded from the job's Generator (``ompl.util.RNG.setSeed``), again for
each retry (a new tree when one found no path); with
``iterations`` the run is repeatable, with a time limit only it depends on the machine's speed.
OMPL's log is switched off. Imports ``ompl`` at module import: :func:`planners.optimizer.make_optimizer`
turns its absence into a one-line message naming the extra.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from flightworthy.settings import Problem, SettingsError
from planners.optimizer import MAX_EVALUATIONS, Bounds, OptimizeResult, Progress, require, settings_from_mapping
from planners.path import Path, PathSamples, SplineBasis

HORIZONTAL_SHARE = 0.8  # of the planned curvature limit, for turns (OMPL's radius; 0.7 finds no climbing turn on front_spiral)
VERTICAL_SHARE = 0.32  # for the smoothed pull-ups and push-overs; together sqrt(0.8^2 + 0.32^2) = 0.86: room for the
# overshoot of the cubic spline a reader of path.json fits through the samples where the curvature steps
SLOPE_GRID_CELLS = 400  # the terrain's steepest slope is estimated on this many cells per side (at most 20 m)
SLOPE_SAFETY = 1.25  # the estimate times this (a grid misses the steepest point between its nodes)
SAMPLES_PER_RADIUS = 40  # output samples per turn radius of arc
RANGE_FRACTION = 1.0  # RRT*'s longest edge, a fraction of the space's extent (0.2, OMPL's default, finds fewer paths)
HEADROOM_CLEARANCES = 3.0  # the space's top: this many planned clearances above the highest terrain or end (10: the
# c172p's climb limit at that top finds no climbing turn on front_spiral; docs/reference-planners.md)
CHECK_STEP_M = 1.0  # the fine checks: around a state the coarse step leaves short, and the returned path's final check
SLOPE_TOLERANCE = 1e-9  # an Owen edge at exactly the flight-path limit is within it

MAX_TIME_S = 3600.0  # an hour per tree: a planner call is a step of a batch job, not a job of its own

# the search algorithms (``planner`` option): name -> words for the messages
PLANNER_NAMES = {"rrtstar": "RRT*", "informed_rrtstar": "informed RRT*", "bitstar": "BIT*"}


@dataclass(frozen=True)
class OMPLSettings:
    """``planner``: the search (:data:`PLANNER_NAMES`); ``time_s``: its time limit per tree;
    ``improve_s``: once a path is found, the search stops after at most this much more time (a
    path found early is not held back until ``time_s``); ``iterations > 0`` also stops it after that
    many iterations (repeatable); ``simplify_s``: time for OMPL's path shortcutting;
    ``resolution_m``: motion checking step (0 = a quarter of the planned clearance, at most a tenth
    of the turn radius); ``headings``: start and goal headings offered to the search, evenly spaced,
    the first along start -> goal; ``retries``: new trees from new seeds when one found no path."""

    planner: str = "informed_rrtstar"
    time_s: float = 10.0
    improve_s: float = 3.0
    iterations: int = 0
    simplify_s: float = 0.5
    resolution_m: float = 0.0
    goal_bias: float = 0.05
    headings: int = 8
    retries: int = 2

    def __post_init__(self) -> None:
        require(self.planner in PLANNER_NAMES, f"planner must be one of {', '.join(PLANNER_NAMES)}")
        require(0 < self.time_s <= MAX_TIME_S, f"time_s must be in (0, {MAX_TIME_S:g}]")
        require(0 <= self.improve_s <= MAX_TIME_S, f"improve_s must be in [0, {MAX_TIME_S:g}]")
        require(0 <= self.iterations <= MAX_EVALUATIONS, f"iterations must be in [0, {MAX_EVALUATIONS}] (0: time limit only)")
        require(0 <= self.simplify_s <= MAX_TIME_S, f"simplify_s must be in [0, {MAX_TIME_S:g}]")
        require(self.resolution_m >= 0, "resolution_m must be >= 0 (0: automatic)")
        require(0 <= self.goal_bias <= 1, "goal_bias must be in [0, 1]")
        require(1 <= self.headings <= 360, "headings must be in [1, 360]")
        require(0 <= self.retries <= 100, "retries must be in [0, 100]")


@dataclass(frozen=True)
class FlightBox:
    """The conservative limits and clearances one plan uses (module docstring)."""

    turn_radius_m: float
    climb_rad: float  # steepest climb of an edge
    descent_rad: float  # steepest descent of an edge
    steer_rad: float  # OMPL's symmetric flight-path limit: the goal direction's
    smoothing_width_m: float
    smoothing_change_m: float
    resolution_m: float
    planned_clearance_m: float  # the fitness's
    base_clearance_m: float  # what a checked state needs over flat ground away from the smoothing
    slopes: SlopeMap  # plus (local slope) x resolution_m / 2, plus smoothing_change_m near a junction
    z_min_m: float
    z_max_m: float


@dataclass(frozen=True)
class Search:
    """One tree: the solution's states ``(m, 4)`` (x, y, z, yaw), None when it found no path, when
    its first path was found (seconds after the search began, and iterations: None, never), its
    wall time and its iterations."""

    states: np.ndarray | None
    first_path_s: float | None
    wall_s: float
    iterations: int
    first_path_iterations: int | None = None


@dataclass(frozen=True)
class PlanRecord:
    """What one plan did: its box, its trees, the path (None: no path), why no search was made
    ('' when it searched) and what the final check found in paths it refused."""

    box: FlightBox
    searches: tuple[Search, ...]
    path: SampledPath | None
    refused: str = ""
    rejected: tuple[str, ...] = ()

    @property
    def search_s(self) -> float:
        """The trees' time together."""
        return sum(search.wall_s for search in self.searches)

    @property
    def first_path_s(self) -> float | None:
        """Search time until the path returned was first found (the trees before it in full)."""
        if self.path is None:
            return None
        return sum(search.wall_s for search in self.searches[:-1]) + self.searches[-1].first_path_s


def _box_text(box: FlightBox) -> str:
    return (f"turn radius {box.turn_radius_m:.0f} m, climbs {math.degrees(box.climb_rad):.2f} deg, "
            f"descents {math.degrees(box.descent_rad):.2f} deg")


class OMPLPlanner:
    """Informed RRT*, RRT* or BIT* in OMPL's Dubins-airplane space. See the module docstring."""

    name = "ompl"

    def __init__(self, settings: OMPLSettings = OMPLSettings()):
        self.settings = settings

    @classmethod
    def from_options(cls, options: Mapping[str, Any] | None = None) -> OMPLPlanner:
        return cls(settings_from_mapping(OMPLSettings, options, owner="ompl"))

    def minimize(self, fitness, bounds: Bounds, *, rng: np.random.Generator, budget: int | None = None, callback=None) -> OptimizeResult:
        if not hasattr(fitness, "terms_of_samples"):  # a settings problem, raised before any planning
            raise SettingsError([Problem("limits", "mode", "planner 'ompl' plans with an aircraft's limits: it needs [limits] mode = 'aircraft'")])
        if budget is not None and budget < 1:
            raise ValueError(f"budget must be a positive number of evaluations, got {budget}")
        start_s = time.perf_counter()
        return self.result_of(self.plan(fitness, rng), fitness, bounds, start_s=start_s, callback=callback)

    def result_of(self, record: PlanRecord, fitness, bounds: Bounds, *, start_s: float, callback=None) -> OptimizeResult:
        """The :class:`OptimizeResult` of a plan (``start_s``: ``time.perf_counter()`` when it began)."""
        if record.path is None:
            return self._no_path(bounds, start_s, record, callback)
        path = record.path
        terms = fitness.terms_of_samples(_samples(path)).row(0)
        best_x = fitted_waypoints(path.samples_m, fitness.basis, fitness.start_m, fitness.goal_m, bounds)
        status = "completed"
        message = (f"{self._label()} found a path after {record.first_path_s:.2f} s (tree {len(record.searches)}); "
                   f"{_box_text(record.box)}")
        if callback is not None and callback(Progress(1, 1, terms["total"])) is True:
            status = "stopped"
        return OptimizeResult(
            optimizer=self.name,
            best_x=best_x,
            best_fitness=terms["total"],
            best_terms=terms,
            best_path=Path(waypoints_m=fitted_controls(best_x, fitness), samples_m=path.samples_m, d1_m=path.d1_m, d2_m=path.d2_m),
            history_evaluations=np.array([1]),
            history_best=np.array([terms["total"]]),
            evaluations=1,
            iterations=len(record.searches),
            wall_time_s=time.perf_counter() - start_s,
            status=status,
            message=message,
        )

    def plan(self, fitness, rng: np.random.Generator) -> PlanRecord:
        """The searches of one plan and the path they found, if any (:class:`PlanRecord`)."""
        box = flight_box(fitness, self.settings)
        refused = end_problems(fitness, box)
        if refused:
            return PlanRecord(box, (), None, refused)
        searches: list[Search] = []
        rejected: list[str] = []  # what the final check found in a tree's path (not expected by construction)
        path = None
        while path is None and len(searches) <= self.settings.retries:  # a fresh tree when one found nothing
            searches.append(self._solve(fitness, box, int(rng.integers(1, 2**31 - 1))))
            if searches[-1].states is not None:
                path = sample_path(searches[-1].states, box, fitness)
                problems = path_problems(path, fitness)
                if problems:
                    rejected.append("; ".join(problems))
                    path = None
        return PlanRecord(box, tuple(searches), path, "", tuple(rejected))

    def _no_path(self, bounds: Bounds, start_s: float, record: PlanRecord, callback) -> OptimizeResult:
        """The result without a path: ``status = "no_solution"``, ``best_path = None``, no evaluation."""
        status = "no_solution"
        if callback is not None and callback(Progress(1, 0, math.inf)) is True:
            status = "stopped"
        return OptimizeResult(
            optimizer=self.name, best_x=np.full(bounds.dimension, np.nan), best_fitness=math.inf,
            best_terms={"total": math.inf}, best_path=None, history_evaluations=np.array([], dtype=np.int64),
            history_best=np.array([]), evaluations=0, iterations=len(record.searches),
            wall_time_s=time.perf_counter() - start_s, status=status, message=self._no_path_message(record),
        )

    def _label(self) -> str:
        return PLANNER_NAMES[self.settings.planner]

    def _limit_text(self) -> str:
        s = self.settings
        return f"{s.time_s:g} s" + (f" or {s.iterations} iterations" if s.iterations else "")

    def _no_path_message(self, record: PlanRecord) -> str:
        if record.refused:
            return f"no path found: {record.refused} (no search was made)"
        s = self.settings
        searches = record.searches
        headings = "the heading along start -> goal" if s.headings == 1 else f"{s.headings} headings"
        trees = f"1 tree of {self._limit_text()}" if len(searches) == 1 else f"{len(searches)} trees of {self._limit_text()} each"
        failed = f"; {len(record.rejected)} path(s) failed the final check: {record.rejected[0]}" if record.rejected else ""
        return (f"no path found: {self._label()} in OMPL's Dubins-airplane space ({_box_text(record.box)}) found none "
                f"from start to goal in {trees} ({record.search_s:.1f} s; {headings} at start and goal{failed}): "
                f"a longer time_s or more retries may find one (docs/reference-planners.md, 'No path found')")

    def _solve(self, fitness, box: FlightBox, seed: int) -> Search:
        """One search then shortcutting (:class:`Search`)."""
        s = self.settings
        ou.setLogLevel(ou.LogLevel.LOG_NONE)
        ou.RNG.setSeed(seed)
        setup, space = _setup(fitness, box, s.headings)
        information = setup.getSpaceInformation()
        planner, objective = _make_planner(s, information, space)
        if objective is not None:
            setup.setOptimizationObjective(objective)
        setup.setPlanner(planner)
        stop = _Stop(planner, s.time_s, s.improve_s, s.iterations)
        setup.solve(ob.PlannerTerminationCondition(stop))
        wall_s = time.perf_counter() - stop.start_s
        if not setup.haveExactSolutionPath():
            return Search(None, None, wall_s, stop.count, stop.first_path_count)
        first_s = stop.first_path_s if stop.first_path_s is not None else wall_s
        if s.simplify_s > 0:
            setup.simplifySolution(_termination(s.simplify_s, s.iterations))
        path = setup.getSolutionPath()
        states = np.array([_row(path.getState(i)) for i in range(path.getStateCount())])
        states[0, :3], states[-1, :3] = fitness.start_m, fitness.goal_m  # within 1e-6 of the extent already
        return Search(_densify(space, path, states), first_s, time.perf_counter() - stop.start_s, stop.count,
                      stop.first_path_count)


def _setup(fitness, box: FlightBox, headings: int):
    """OMPL's problem: the Owen space in the box, the validity checkers, ``headings`` start and goal
    states (evenly spaced, the first along start -> goal: the flight starts along the path and ends
    anywhere on the goal, so neither heading is given). Returns the ``SimpleSetup`` and the space."""
    space = ob.OwenStateSpace(box.turn_radius_m, box.steer_rad)
    low, high = space_bounds(fitness, box)
    limits = ob.RealVectorBounds(3)
    for axis in range(3):
        limits.setLow(axis, float(low[axis]))
        limits.setHigh(axis, float(high[axis]))
    space.setBounds(limits)
    setup = og.SimpleSetup(space)
    margin = clearance_test(fitness, box)
    ends_m = np.array([fitness.start_m, fitness.goal_m], dtype=float)

    def valid_state(state) -> bool:  # a tree vertex is a junction, but for the start and goal themselves;
        point = np.array([[state[0], state[1], state[2]]])  # its motions check its surroundings
        at_end = _is_end(point[0], ends_m)
        return bool(margin(point, not at_end, at_end, CHECK_STEP_M)[0] >= 0.0)

    setup.setStateValidityChecker(valid_state)
    information = setup.getSpaceInformation()
    information.setMotionValidator(TerrainMotionValidator(
        information, space, margin, box.resolution_m, (low, high), (math.tan(box.climb_rad), math.tan(box.descent_rad)),
        box.smoothing_width_m / 2.0, ends_m))
    bearing = math.atan2(fitness.goal_m[1] - fitness.start_m[1], fitness.goal_m[0] - fitness.start_m[0])
    yaws = bearing + 2 * math.pi * np.arange(headings) / headings
    goals = ob.GoalStates(information)
    for yaw in yaws:
        setup.addStartState(_state(space, fitness.start_m, float(yaw)))
        goals.addState(_state(space, fitness.goal_m, float(yaw)))
    goals.setThreshold(1e-6 * space.getMaximumExtent())
    setup.setGoal(goals)
    return setup, space


def _make_planner(settings: OMPLSettings, information, space):
    """The OMPL planner of ``settings.planner`` and the objective it needs (None: OMPL's path length).

    OMPL's direct informed sampler (``PathLengthDirectInfSampler``) does not support the Owen space
    (RuntimeError in OMPL 2.0.1), so informed RRT* is RRT* with rejection sampling of the informed
    set (the path-length heuristics are Owen distances, admissible), and BIT* gets a path-length
    objective without a heuristic (``StateCostIntegralObjective`` with its unit state cost: the
    integral is the length), whose informed sampler is OMPL's rejection sampler, so its batches are
    uniform samples.
    """
    name = settings.planner
    if name == "bitstar":
        return og.BITstar(information), ob.StateCostIntegralObjective(information, False)
    planner = og.RRTstar(information)
    planner.setRange(RANGE_FRACTION * space.getMaximumExtent())  # long, direct connections: Dubins steering is exact
    planner.setGoalBias(settings.goal_bias)
    if name == "informed_rrtstar":
        planner.setSampleRejection(True)
        planner.setNewStateRejection(True)
        planner.setTreePruning(True)
    return planner, None


class _Stop:
    """The search's termination: ``time_s`` after it began or ``improve_s`` after its first path;
    with ``iterations`` set, after that many queries (one per iteration) or ``time_s``. Records when
    the first path came."""

    def __init__(self, planner, time_s: float, improve_s: float, iterations: int):
        self.planner, self.time_s, self.improve_s, self.iterations = planner, time_s, improve_s, iterations
        self.start_s = time.perf_counter()
        self.first_path_s: float | None = None
        self.first_path_count: int | None = None
        self.count = 0

    def __call__(self) -> bool:
        self.count += 1
        elapsed_s = time.perf_counter() - self.start_s
        if self.first_path_s is None and math.isfinite(self.planner.bestCost().value()):
            self.first_path_s, self.first_path_count = elapsed_s, self.count
        if self.iterations:  # a repeatable run: the count (time_s a safety net), no improve_s
            return self.count > self.iterations or elapsed_s >= self.time_s
        if elapsed_s >= self.time_s:
            return True
        return self.first_path_s is not None and elapsed_s - self.first_path_s >= self.improve_s


def _termination(time_s: float, iterations: int):
    """Stop after ``time_s``, or after ``iterations`` queries of the condition (one per RRT* iteration;
    the simplifier asks it once per attempt): the count makes a run repeatable."""
    timed = ob.timedPlannerTerminationCondition(time_s)
    if not iterations:
        return timed
    count = [0]

    def enough() -> bool:
        count[0] += 1
        return count[0] > iterations

    return ob.plannerOrTerminationCondition(timed, ob.PlannerTerminationCondition(enough))


def _state(space, position_m, yaw_rad: float):
    state = space.allocState()  # owned by the Python object (freed with it)
    state[0], state[1], state[2] = (float(v) for v in position_m)
    state.setYaw(wrap_yaw(yaw_rad))
    return state


def wrap_yaw(yaw_rad: float) -> float:
    """``yaw_rad`` in ``[-pi, pi)``: OMPL's SO(2) bounds (a start heading of exactly pi, due west, is
    out of them and makes the start state invalid)."""
    wrapped = (yaw_rad + math.pi) % (2.0 * math.pi) - math.pi
    return wrapped if wrapped < math.pi else -math.pi


def _row(state) -> list[float]:
    return [state[0], state[1], state[2], state.getYaw()]


def _densify(space, path, states: np.ndarray) -> np.ndarray:
    """Every solution edge sampled about every metre of its length (the edges are Owen paths)."""
    out = space.allocState()
    rows = [states[0]]
    for i in range(path.getStateCount() - 1):
        a, b = path.getState(i), path.getState(i + 1)
        count = max(int(math.ceil(space.distance(a, b))), 1)
        for t in np.arange(1, count + 1) / count:
            space.interpolate(a, b, float(t), out)
            rows.append(_row(out))
    dense = np.array(rows)
    dense[-1, :3] = states[-1, :3]
    return dense


# --- the conservative box ---------------------------------------------------------------------


def flight_box(fitness, settings: OMPLSettings) -> FlightBox:
    """Turn radius, flight-path limits, smoothing and clearances of a plan (module docstring)."""
    heights, axes_m = _terrain_grid(fitness.terrain)
    low_m = min(fitness.start_m[2], fitness.goal_m[2], float(heights.min()))
    # no higher than needed: above the ends and the highest terrain by HEADROOM_CLEARANCES planned
    # clearances (a smaller space to search, and the better limits of lower air); never above the ceiling
    needed_m = max(fitness.start_m[2], fitness.goal_m[2], float(heights.max())) + HEADROOM_CLEARANCES * fitness.planned_clearance_m
    high_m = min(fitness.ceiling_m, needed_m)
    kappa, climb, descent = _worst_limits(fitness, low_m, high_m)
    m = fitness.planning_margin
    turn_radius_m = 1.0 / (HORIZONTAL_SHARE * m * kappa)
    climb, descent = m * climb, m * descent
    rise_m = fitness.goal_m[2] - fitness.start_m[2]
    steer = climb if rise_m > 0 else descent if rise_m < 0 else min(climb, descent)
    climb, descent = min(climb, steer), min(descent, steer)  # what an edge can do: the space's limit and the validator's
    slope_jump = math.tan(climb) + math.tan(descent)  # largest change of dz/ds between two Owen edges
    width_m = slope_jump / (VERTICAL_SHARE * m * kappa)
    change_m = slope_jump * width_m / 4.0
    resolution_m = settings.resolution_m or max(min(fitness.planned_clearance_m / 4.0, turn_radius_m / 10.0), 0.5)
    slopes = SlopeMap.of(heights, axes_m, resolution_m / 2.0)
    # between two checked states the path may descend, and the terrain rise, over half a step
    base_m = fitness.planned_clearance_m + math.tan(descent) * resolution_m / 2.0
    return FlightBox(
        turn_radius_m=turn_radius_m, climb_rad=climb, descent_rad=descent, steer_rad=steer,
        smoothing_width_m=width_m, smoothing_change_m=change_m, resolution_m=resolution_m,
        planned_clearance_m=fitness.planned_clearance_m, base_clearance_m=base_m, slopes=slopes,
        z_min_m=float(heights.min()) + fitness.planned_clearance_m, z_max_m=high_m - change_m,
    )


@dataclass(frozen=True)
class SlopeMap:
    """The terrain's steepest slope near each node of a grid (times :data:`SLOPE_SAFETY`): the
    largest gradient within ``reach_m`` (plus one grid step) of the node, for the clearance a checked
    state needs so that the path keeps its clearance up to ``reach_m`` from it."""

    x0_m: float
    y0_m: float
    step_m: tuple[float, float]  # (x, y)
    slope: np.ndarray  # (ny, nx)

    @classmethod
    def of(cls, heights: np.ndarray, axes_m: tuple[np.ndarray, np.ndarray], reach_m: float) -> SlopeMap:
        from scipy.ndimage import maximum_filter  # noqa: PLC0415 (scipy only where a box is built)

        x, y = axes_m
        dx_m, dy_m = float(x[1] - x[0]), float(y[1] - y[0])
        gy, gx = np.gradient(heights, dy_m, dx_m)
        reach = (2 * int(math.ceil(reach_m / dy_m)) + 3, 2 * int(math.ceil(reach_m / dx_m)) + 3)
        local = maximum_filter(np.hypot(gx, gy), size=reach, mode="nearest")
        return cls(float(x[0]), float(y[0]), (dx_m, dy_m), SLOPE_SAFETY * local)

    @property
    def steepest(self) -> float:
        return float(self.slope.max())

    def at(self, x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
        """The local slope at the grid node nearest to each point (clamped to the grid)."""
        ny, nx = self.slope.shape  # ufuncs, not np.clip: its wrappers cost more than the look-up
        i = np.minimum(np.maximum(np.rint((np.asarray(y_m) - self.y0_m) / self.step_m[1]), 0), ny - 1).astype(np.intp)
        j = np.minimum(np.maximum(np.rint((np.asarray(x_m) - self.x0_m) / self.step_m[0]), 0), nx - 1).astype(np.intp)
        return self.slope[i, j]


def space_bounds(fitness, box: FlightBox) -> tuple[np.ndarray, np.ndarray]:
    """The state space's box ``(low, high)`` in x, y, z: the map inset, the lowest clearance, the top."""
    (x0, x1), (y0, y1) = fitness.terrain.x_bounds_m, fitness.terrain.y_bounds_m
    # and by the most an arc of the turn radius bulges out between two checked states
    inset = fitness.map_inset_m + box.resolution_m**2 / (8.0 * box.turn_radius_m)
    return np.array([x0 + inset, y0 + inset, box.z_min_m]), np.array([x1 - inset, y1 - inset, box.z_max_m])


def end_problems(fitness, box: FlightBox) -> str:
    """Why the start or the goal cannot be a state of the search ('' when both can)."""
    low, high = space_bounds(fitness, box)
    margin = clearance_test(fitness, box)
    for name, point in (("start", fitness.start_m), ("goal", fitness.goal_m)):
        point = np.asarray(point, dtype=float)
        where = f"the {name} ({point[0]:.0f}, {point[1]:.0f}, {point[2]:.0f} m)"
        if np.any(point[:2] < low[:2]) or np.any(point[:2] > high[:2]):
            return f"{where} is outside the map inset by {fitness.map_inset_m:.1f} m"
        if point[2] > high[2]:
            return f"{where} is above the planner's top, {high[2]:.0f} m (the ceiling minus the smoothing's {box.smoothing_change_m:.1f} m)"
        if margin(point[None], False, True, CHECK_STEP_M)[0] < 0.0:
            ground_m = float(np.asarray(fitness.terrain.height(point[:1], point[1:2]))[0])
            return f"{where} is {point[2] - ground_m:.1f} m above ground, less than the planned clearance {box.planned_clearance_m:.1f} m"
    return ""


def _terrain_grid(terrain) -> tuple[np.ndarray, tuple[np.ndarray, np.ndarray]]:
    """Heights ``(ny, nx)`` on a grid of at most :data:`SLOPE_GRID_CELLS` cells per side, at most 20 m, and its axes."""
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    step = min(max(x1 - x0, y1 - y0) / SLOPE_GRID_CELLS, 20.0)
    x = np.linspace(x0, x1, int(math.ceil((x1 - x0) / step)) + 1)
    y = np.linspace(y0, y1, int(math.ceil((y1 - y0) / step)) + 1)
    X, Y = np.meshgrid(x, y)
    return np.asarray(terrain.height(X, Y), dtype=float), (x, y)


def _worst_limits(fitness, low_m: float, high_m: float) -> tuple[float, float, float]:
    """Largest curvature and smallest climb and descent limits over altitudes ``[low_m, high_m]``."""
    table = fitness.altitude_limits
    if table is None:
        return fitness.max_curvature_per_m, fitness.max_climb_rad, fitness.max_descent_rad
    inside = table.altitude_m[(table.altitude_m > low_m) & (table.altitude_m < high_m)]
    z = np.concatenate([[low_m, high_m], inside])
    return (float(np.max(table.at("max_curvature_per_m", z))), float(np.min(table.at("max_climb_rad", z))),
            float(np.min(table.at("max_descent_rad", z))))


def clearance_test(fitness, box: FlightBox) -> Callable[..., np.ndarray]:
    """``margin(points (N, 3), near_junction, at_end, step_m) -> (N,)``: metres above the clearance
    each point needs, :func:`required_clearance` for checked points ``step_m`` apart, or, ``at_end``
    (the start and goal themselves, which are given), the planned clearance (the map and the ceiling
    are the state space's bounds, which OMPL's sampler and the motion validator keep)."""
    height, planned_m = fitness.terrain.height, box.planned_clearance_m

    def margin(points: np.ndarray, near_junction, at_end, step_m: float) -> np.ndarray:
        needed_m = np.where(at_end, planned_m, required_clearance(box, points[:, 0], points[:, 1], near_junction, step_m))
        return points[:, 2] - np.asarray(height(points[:, 0], points[:, 1])) - needed_m

    return margin


def required_clearance(box: FlightBox, x_m: np.ndarray, y_m: np.ndarray, near_junction, step_m: float) -> np.ndarray:
    """The clearance a point needs at ``(x, y)`` when the checked points are ``step_m`` apart: the
    planned clearance, what the path and the terrain can do over half a step (the path descending,
    the terrain rising at its local slope) and, ``near_junction`` (within half the smoothing width of
    a tree vertex other than the start and goal: elsewhere an Owen edge keeps its slope and the
    moving average leaves it unchanged), the smoothing's change (module docstring)."""
    between_m = (box.slopes.at(x_m, y_m) + math.tan(box.descent_rad)) * step_m / 2.0
    return box.planned_clearance_m + between_m + np.where(near_junction, box.smoothing_change_m, 0.0)


def _is_end(point_m: np.ndarray, ends_m: np.ndarray) -> bool:
    """Whether ``point_m`` is (within a millimetre) one of ``ends_m`` (the start and the goal)."""
    return bool(np.any(np.max(np.abs(ends_m - point_m), axis=1) < 1e-3))


class TerrainMotionValidator(ob.MotionValidator):
    """A motion (an Owen path between two states) is valid when the Owen path exists, its
    flight-path angle's tangent is within ``max_slopes`` (climb, descent), and its states every
    ``resolution_m`` of its length are inside the space's bounds and above the terrain by what
    ``clearance_margin`` asks (:func:`clearance_test`; told which states are within
    ``junction_reach_m``, horizontally along the motion, of an end that is not one of
    ``fixed_ends_m``, the start and goal: no junction there). A state short of that but clear for
    checks :data:`CHECK_STEP_M` apart has the half steps on either side checked that finely (near the
    ground, as at a start close to it, the coarse step's allowance for the terrain between two
    checks is what is short). One vectorized terrain query per pass; every eighth state first
    (most rejected motions end there)."""

    COARSE = 8

    def __init__(self, information, space, clearance_margin, resolution_m: float, box_m: tuple[np.ndarray, np.ndarray],
                 max_slopes: tuple[float, float] = (math.inf, math.inf), junction_reach_m: float = 0.0,
                 fixed_ends_m: np.ndarray | None = None):
        super().__init__(information)
        self._space, self._margin, self._resolution_m = space, clearance_margin, resolution_m
        self._max_rise, self._max_fall = (slope + SLOPE_TOLERANCE for slope in max_slopes)  # tan(climb), tan(descent)
        self._reach_m = junction_reach_m
        self._fixed = np.empty((0, 3)) if fixed_ends_m is None else np.asarray(fixed_ends_m, dtype=float)
        self._low, self._high = box_m
        self._state = space.allocState()
        self._ends = ()
        self._length_m = 0.0
        self._junctions = (0.0, 0.0, 0.0)  # horizontal length, reach from the first end, from the second
        self._fixed_ends = [False, False]  # whether the first and the second end are the start or goal

    def checkMotion(self, a, b, *last_valid) -> bool:
        owen = self._space.getPath(a, b)
        if owen is None:
            # no Owen path joins them (distance() then says "the extent" and interpolate() falls back to
            # a line that may climb steeper than the limit: measured 8.1 deg against 5.1 on dem_front)
            return False
        rise_m = owen.deltaZ_
        horizontal_m = math.sqrt(max(owen.length() ** 2 - rise_m**2, 0.0))
        if rise_m > self._max_rise * horizontal_m or -rise_m > self._max_fall * horizontal_m:
            return False  # steeper than the other direction's limit (the space's is the goal direction's)
        self._ends, self._length_m = (a, b), owen.length()
        fixed = [_is_end(np.array([s[0], s[1], s[2]]), self._fixed) for s in (a, b)]
        self._junctions = (horizontal_m, *(0.0 if end else self._reach_m for end in fixed))
        self._fixed_ends = fixed
        count = max(int(math.ceil(self._length_m / self._resolution_m)), 1)
        fractions = np.arange(count + 1) / count
        coarse = fractions[:: self.COARSE]
        return self._ok(coarse) and self._ok(np.setdiff1d(fractions, coarse))

    def _points(self, fractions: np.ndarray) -> np.ndarray:
        points = np.empty((fractions.size, 3))
        space, state, a_b = self._space, self._state, self._ends
        for i, t in enumerate(fractions):
            space.interpolate(a_b[0], a_b[1], float(t), state)
            points[i] = state[0], state[1], state[2]
        return points

    def _margins(self, fractions: np.ndarray, points: np.ndarray, step_m: float) -> np.ndarray:
        horizontal_m, reach_a, reach_b = self._junctions  # an Owen edge's horizontal length grows linearly with t
        near_junction = (fractions * horizontal_m < reach_a) | ((1.0 - fractions) * horizontal_m < reach_b)
        at_end = ((fractions == 0.0) & self._fixed_ends[0]) | ((fractions == 1.0) & self._fixed_ends[1])
        return self._margin(points, near_junction, at_end, step_m)

    def _ok(self, fractions: np.ndarray) -> bool:
        if fractions.size == 0:
            return True
        points = self._points(fractions)
        if not np.all((points >= self._low) & (points <= self._high)):
            return False
        short = self._margins(fractions, points, self._resolution_m) < 0.0
        if not short.any():
            return True
        if np.any(self._margins(fractions[short], points[short], CHECK_STEP_M) < 0.0):
            return False  # short even for a fine check at the state itself
        # the half steps either side of each short state, every CHECK_STEP_M
        half = math.ceil(0.5 * self._resolution_m / CHECK_STEP_M)
        offsets = np.arange(-half, half + 1) * (CHECK_STEP_M / max(self._length_m, CHECK_STEP_M))
        fine = np.unique(np.clip(fractions[short][:, None] + offsets[None], 0.0, 1.0))
        points = self._points(fine)
        if not np.all((points >= self._low) & (points <= self._high)):
            return False
        return bool(np.all(self._margins(fine, points, CHECK_STEP_M) >= 0.0))


# --- the output path --------------------------------------------------------------------------


@dataclass(frozen=True)
class SampledPath:
    """Samples and their derivatives with respect to the horizontal arc length (any parametrization
    serves the curvature and the flight-path angle)."""

    samples_m: np.ndarray
    d1_m: np.ndarray
    d2_m: np.ndarray


def sample_path(states: np.ndarray, box: FlightBox, fitness) -> SampledPath:
    """The dense solution as samples every tenth of a turn radius, the altitude profile smoothed
    over ``box.smoothing_width_m`` (module docstring), with exact derivatives of the smoothed profile."""
    sigma = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(states[:, 0]), np.diff(states[:, 1])))])
    keep = np.concatenate([[True], np.diff(sigma) > 1e-9])
    states, sigma = states[keep], sigma[keep]
    yaw = np.unwrap(states[:, 3])
    count = max(int(math.ceil(sigma[-1] / (box.turn_radius_m / SAMPLES_PER_RADIUS))) + 1, fitness.basis.samples)
    s = np.linspace(0.0, sigma[-1], count)
    x, y = np.interp(s, sigma, states[:, 0]), np.interp(s, sigma, states[:, 1])
    heading = np.interp(s, sigma, yaw)
    turn = np.interp(s, 0.5 * (sigma[1:] + sigma[:-1]), np.diff(yaw) / np.diff(sigma))  # d yaw / d sigma
    z, dz, ddz = smoothed_profile(sigma, states[:, 2], s, box.smoothing_width_m)
    samples = np.column_stack([x, y, z])
    samples[0], samples[-1] = fitness.start_m, fitness.goal_m
    d1 = np.column_stack([np.cos(heading), np.sin(heading), dz])
    d2 = np.column_stack([-np.sin(heading) * turn, np.cos(heading) * turn, ddz])
    return SampledPath(samples, d1, d2)


def smoothed_profile(sigma: np.ndarray, z: np.ndarray, s: np.ndarray, width_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Moving average of the piecewise-linear ``z(sigma)`` over ``width_m`` at ``s``, and its first and
    second derivatives; beyond the ends ``z`` continues along its end slopes, so the ends keep their
    altitudes and a straight climb is unchanged."""
    half = 0.5 * width_m
    slope0 = (z[1] - z[0]) / (sigma[1] - sigma[0])
    slope1 = (z[-1] - z[-2]) / (sigma[-1] - sigma[-2])
    sig = np.concatenate([[sigma[0] - half - 1.0], sigma, [sigma[-1] + half + 1.0]])
    zz = np.concatenate([[z[0] - slope0 * (half + 1.0)], z, [z[-1] + slope1 * (half + 1.0)]])
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (zz[1:] + zz[:-1]) * np.diff(sig))])  # exact for linear pieces
    slopes = np.diff(zz) / np.diff(sig)

    def slope_at(q: np.ndarray) -> np.ndarray:
        return slopes[np.clip(np.searchsorted(sig, q, side="right") - 1, 0, len(slopes) - 1)]

    def integral_at(q: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(sig, q, side="right") - 1, 0, len(slopes) - 1)
        t = q - sig[i]
        return integral[i] + zz[i] * t + 0.5 * slopes[i] * t * t

    lo, hi = s - half, s + half
    z_avg = (integral_at(hi) - integral_at(lo)) / width_m
    dz = (np.interp(hi, sig, zz) - np.interp(lo, sig, zz)) / width_m
    ddz = (slope_at(hi) - slope_at(lo)) / width_m
    return z_avg, dz, ddz


def _samples(path: SampledPath) -> PathSamples:
    return PathSamples(path.samples_m[None], path.d1_m[None], path.d2_m[None])


def path_problems(path: SampledPath, fitness) -> list[str]:
    """What the returned path breaks ([] when nothing): the fitness's curvature, climb and collision
    terms at its samples, and its clearance at points at most ``CHECK_STEP_M`` apart along it."""
    terms = fitness.terms_of_samples(_samples(path)).row(0)
    problems = [f"{name} term {terms[name]:.3g}" for name in ("curvature", "climb", "collision") if terms[name] > 0.0]
    samples = path.samples_m
    lengths = np.linalg.norm(np.diff(samples, axis=0), axis=1)
    pieces = np.maximum(np.ceil(lengths / CHECK_STEP_M).astype(int), 1)
    fractions = np.concatenate([np.arange(k) / k for k in pieces])
    first = np.repeat(np.arange(len(lengths)), pieces)
    points = samples[first] + fractions[:, None] * (samples[first + 1] - samples[first])
    points = points[1:]  # not the start (given; the fitness does not judge the ends either)
    above_m = points[:, 2] - np.asarray(fitness.terrain.height(points[:, 0], points[:, 1]))
    lowest = int(np.argmin(above_m))
    if above_m[lowest] < fitness.planned_clearance_m - 1e-6:
        x, y, _ = points[lowest]
        problems.append(f"{above_m[lowest]:.1f} m above ground at ({x:.0f}, {y:.0f}) m, "
                        f"{fitness.planned_clearance_m:.1f} m planned")
    return problems


def fitted_waypoints(samples_m: np.ndarray, basis: SplineBasis, start_m, goal_m, bounds: Bounds) -> np.ndarray:
    """The inner waypoints whose spline (``basis``) best fits the path in least squares (the samples
    resampled at the basis's uniform parameter over arc length), clipped to the box: the spline
    planners' decision vector, for comparisons."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(samples_m, axis=0), axis=1))])
    u = np.linspace(0.0, s[-1], basis.samples)
    target = np.column_stack([np.interp(u, s, samples_m[:, i]) for i in range(3)])
    ends = np.outer(basis.B0[:, 0], start_m) + np.outer(basis.B0[:, -1], goal_m)
    inner, *_ = np.linalg.lstsq(basis.B0[:, 1:-1], target - ends, rcond=None)
    return bounds.clip(inner.reshape(-1))


def fitted_controls(x: np.ndarray, fitness) -> np.ndarray:
    """Start, the fitted inner waypoints and goal (the path's ``waypoints_m``)."""
    return fitness.basis.control_points(x, fitness.start_m, fitness.goal_m)[0]
