"""The public API behind ``flightworthy.plan / fly / check / run_batch / load_scenario`` (docs/api.md).

The face of the project, not part of the ground floor: it calls ``pipeline`` (which calls the
library packages), and no project module imports it. :mod:`flightworthy` imports it on the first
use of one of its names, so ``import flightworthy`` stays light.

Every function takes a scenario as a :class:`pipeline.config.scenario.Scenario` or as what
:func:`load_scenario` takes (a built-in name or a TOML file); errors in the input are
:class:`pipeline.errors.ConfigError` naming the file and the key.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from pipeline.batch.jobs import expand_jobs
from pipeline.batch.runner import BatchResult
from pipeline.batch.runner import run_batch as _run_jobs
from pipeline.config.batch_file import default_suite, is_batch_file, load_batch, scenario_batch
from pipeline.config.scenario import Scenario
from pipeline.config.scenario import load_scenario as _load_scenario
from pipeline.flying import FlightResult, fly_scenario
from pipeline.planning import PlannedPath, PlanOutcome
from pipeline.planning import plan as _plan
from pipeline.reporting import CheckedReport, check_flight, check_plan

ScenarioLike = Scenario | str | Path


def load_scenario(ref: ScenarioLike) -> Scenario:
    """A scenario, validated: a built-in name (``flightworthy scenarios`` lists them) or a TOML file (docs/scenario-format.md)."""
    if isinstance(ref, Scenario):
        return ref
    return _load_scenario(ref)


def plan(scenario: ScenarioLike, *, seed: int = 0, planner: str | None = None, budget: int | str | None = None,
         refine: str | None = None) -> PlanOutcome:
    """Plan a path over the scenario's terrain from ``seed`` (the same inputs give the same path).

    ``planner`` is a registered name (``ipso``, ``cpso``, ``abc``, ``afsa``, ``cmaes``, ``ompl``) or
    ``"package.module:Name"``; default: the scenario's. ``budget``: ``"paper"``, ``"equal"`` or a
    number of fitness evaluations (default: the scenario's); ``refine``: ``"nlp"`` or ``"none"``
    (default: the scenario's). The outcome's ``path_to_fly`` is the path :func:`fly` flies.
    """
    return _plan(load_scenario(scenario), planner=planner, seed=seed, budget=budget, refine=refine)


def _samples_m(path) -> np.ndarray:
    """The samples of a path in any of its forms: a plan outcome, a ``path.json`` read back, an array."""
    if isinstance(path, PlanOutcome):
        return path.path_to_fly.samples_m
    if isinstance(path, PlannedPath):
        return path.samples_m
    return np.asarray(path, dtype=float)


def fly(scenario: ScenarioLike, path: PlanOutcome | PlannedPath | np.ndarray, *, seed: int = 0, plant: str = "jsbsim",
        controller: str | None = None, aircraft: str | None = None, wind: tuple[float, float] | None = None,
        turbulence: str | None = None) -> FlightResult:
    """Fly a path over the scenario's terrain: ``plant`` ``"jsbsim"`` (default) or ``"point-mass"``.

    ``path`` is what :func:`plan` returned, a ``path.json`` read back
    (:func:`pipeline.planning.read_path_json`) or an ``(n, 3)`` array of samples in metres.
    ``controller`` (``nmpc``, ``l1`` or ``"package.module:Name"``), ``aircraft``, ``wind``
    (``(speed_mps, from_rad)``, where it blows from) and ``turbulence`` override the scenario's.
    """
    return fly_scenario(load_scenario(scenario), _samples_m(path), aircraft=aircraft, controller=controller, wind=wind,
                        turbulence=turbulence, seed=seed, plant=plant)


def check(scenario: ScenarioLike, plan: PlanOutcome | PlannedPath | None = None, flight: FlightResult | None = None, *,
          figures: bool = False) -> CheckedReport:
    """The flyability report of a plan, of a flight, or of both (docs/flyability.md), not written.

    The result's ``verdict`` holds ``verdict`` (``FLYABLE``, ``NOT_FLYABLE`` or ``ERROR``) and the
    ``reasons``; ``content`` is the typed :class:`pipeline.flyability.report.Report`, ``report`` its
    ``report.json`` dict (docs/report-schema.md); ``write(folder)`` writes ``report.json`` and ``report.html``. ``figures=True`` draws the report's figures
    (matplotlib).
    """
    scenario = load_scenario(scenario)
    if flight is not None:
        return check_flight(scenario, plan, flight, figures=figures)
    if plan is not None:
        return check_plan(scenario, plan, figures=figures)
    raise ValueError("check needs a plan, a flight or both")


def run_batch(inputs: str | Path | Sequence[str | Path] = (), out: str | Path = "flightworthy-batch", *, executor: str = "serial",
              workers: int = 1, resume: bool = False) -> BatchResult:
    """Plan and fly every job of a batch into ``out`` (docs/batch.md): reports per job and scenario, ``index.html``.

    ``inputs`` is a batch file, or scenario names and files (one job per scenario and planner of
    each); none: the built-in suite. ``executor`` is ``"serial"``, ``"process"`` or ``"dask"``.
    The result's ``summaries`` hold each job's verdict; ``exit_code`` is the command's.
    """
    refs = [inputs] if isinstance(inputs, (str, Path)) else list(inputs)
    if not refs:
        config = default_suite()
    elif len(refs) == 1 and str(refs[0]).endswith(".toml") and Path(refs[0]).is_file() and is_batch_file(refs[0]):
        config = load_batch(refs[0])
    else:
        config = scenario_batch([str(ref) for ref in refs], source="flightworthy.run_batch")
    return _run_jobs(expand_jobs(config), out, executor=executor, workers=workers, resume=resume)
