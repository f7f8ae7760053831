"""flightworthy: plan a 3-D UAV path over terrain, fly it in JSBSim, check whether a real aircraft can fly it.

The public API (docs/api.md), imported on first use so that ``import flightworthy`` loads no
numerical library:

* ``load_scenario(ref)`` -- a built-in scenario by name, or a scenario TOML file;
* ``plan(scenario, *, seed, planner, budget, refine)`` -- plan a path (IPSO and the baselines);
* ``fly(scenario, path, *, seed, plant, controller, aircraft, wind, turbulence)`` -- fly it
  (JSBSim or the point-mass plant, NMPC or L1);
* ``check(scenario, plan, flight)`` -- the flyability report and its verdict;
* ``run_batch(inputs, out, *, executor, workers, resume)`` -- plan and fly many jobs, with reports.

Example::

    import flightworthy
    scenario = flightworthy.load_scenario("open_plains")
    planned = flightworthy.plan(scenario, seed=1)
    flown = flightworthy.fly(scenario, planned, seed=1)
    print(flightworthy.check(scenario, planned, flown).verdict.verdict)

``python -m flightworthy`` is the command line (``flightworthy --help``).

The package is also the ground floor: modules every package may import and that import nothing
of the project (``tests/test_architecture.py`` checks both): :mod:`flightworthy.settings` (the one
settings engine), :mod:`flightworthy.geodesy` (WGS 84), :mod:`flightworthy.arrays` (read-only
arrays), :mod:`flightworthy.protocols` (the seams: terrain, plant, controller, optimizer) and
:mod:`flightworthy.plugins` (the one loader of ``"package.module:Name"``).
"""

from __future__ import annotations

__all__ = ["check", "fly", "load_scenario", "plan", "run_batch"]


def __getattr__(name: str):
    """The API's functions, imported from :mod:`flightworthy.api` on first use (PEP 562)."""
    if name in __all__:
        from flightworthy import api  # noqa: PLC0415 (the whole project loads only when the API is used)

        value = getattr(api, name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'flightworthy' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
