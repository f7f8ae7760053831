"""Planning a scenario: decision bounds, fitness, optimizer run, and the ``path.json`` file (docs/report-schema.md).

* :func:`decision_bounds` -- every inner waypoint inside the map, ``z`` in ``[0, ceiling_m]``;
  ``unit`` = (larger horizontal map extent) / 100, the size of one unit of the paper's 100-unit map,
  which scales the optimizers' length constants (velocity clamp, Laplace step, AFSA visual/step).
* :func:`build_problem` -- fitness (paper or aircraft mode, :func:`pipeline.flyability.limits.make_fitness`),
  bounds, limits and spline basis of a scenario.
* :func:`plan` -- one optimizer run with ``rng = np.random.default_rng(seed)``; the same scenario,
  planner, seed and budget always give the same path; then, when asked (``[planner] refine``,
  :func:`refine_method`), the NLP refinement of that path (:mod:`planners.refine`).
* :func:`path_json` / :func:`write_path_json` / :func:`read_path_json` -- the ``path.json`` contract.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from flightworthy.arrays import readonly
from pipeline import interrupt
from pipeline.config.air import scenario_wind_mps
from pipeline.config.bounds import MAX_COORDINATE_M
from pipeline.config.scenario import Scenario, options_error
from pipeline.errors import ConfigError, NoPathFound
from pipeline.flyability.limits import Limits, flight_margins, make_fitness, planning_airspeed_mps, scenario_limits
from pipeline.inputs import read_json_file
from pipeline.io import write_json_atomic
from pipeline.registry import REFINEMENTS
from planners.optimizer import Bounds, OptimizeResult, Progress, SettingsError, make_optimizer, same_planner
from planners.path import Path as SampledPath
from planners.path import SplineBasis, resample
from planners.resolution import (
    FITNESS_STRETCH,
    MAX_FITNESS_SAMPLES,
    MAX_PATH_SAMPLES,
    aircraft_spacing_m,
    samples_for,
    terrain_spacing_m,
)

if TYPE_CHECKING:  # the refinement's type only: CasADi is imported when a path is refined
    from planners.refine import RefineResult

# 2: the path to fly at the top level, the planner's own path under "raw", the "refinement" record
PATH_SCHEMA_VERSION = 2
READABLE_PATH_SCHEMAS = (1, 2)
PAPER_MAP_UNITS = 100.0
FITNESS_TERMS = ("total", "length", "curvature", "climb", "collision")


def scenario_basis(scenario: Scenario) -> SplineBasis:
    """The spline basis the planners' fitness samples: the scenario's ``[planner] waypoints`` and
    ``samples``; in aircraft mode at least enough samples to put one every half terrain detail over 1.5
    times the straight distance (:func:`fitness_samples`), so no ridge fits between two of them."""
    return SplineBasis(scenario.planner.waypoints, fitness_samples(scenario))


def fitness_samples(scenario: Scenario) -> int:
    """The fitness's sample count: ``[planner] samples``, raised in aircraft mode by the terrain's detail
    (:func:`planners.resolution.terrain_spacing_m`, capped at MAX_FITNESS_SAMPLES); paper mode keeps the paper's."""
    samples = int(scenario.planner.samples)
    if scenario.limits.mode != "aircraft":
        return samples
    spacing = terrain_spacing_m(scenario.terrain)
    distance = math.dist(scenario.start_m, scenario.goal_m)
    return samples_for(FITNESS_STRETCH * distance, spacing, minimum=samples, maximum=MAX_FITNESS_SAMPLES)


def decision_bounds(scenario: Scenario, basis: SplineBasis | None = None) -> Bounds:
    """Box of the decision vector ``[x1, y1, z1, ...]``: the map in x and y, ``[0, ceiling_m]`` in z."""
    basis = basis or scenario_basis(scenario)
    (x0, x1), (y0, y1) = scenario.terrain.x_bounds_m, scenario.terrain.y_bounds_m
    k = basis.inner_waypoints
    lower = np.tile([x0, y0, 0.0], k)
    upper = np.tile([x1, y1, float(scenario.ceiling_m)], k)
    return Bounds(lower, upper, unit=max(x1 - x0, y1 - y0) / PAPER_MAP_UNITS)


@dataclass(frozen=True)
class Problem:
    """What an optimizer needs for a scenario. Unpacks as ``fitness, bounds = problem``."""

    fitness: Any
    bounds: Bounds
    limits: Limits
    basis: SplineBasis

    def __iter__(self):
        return iter((self.fitness, self.bounds))


def build_problem(scenario: Scenario, limits: Limits | None = None) -> Problem:
    """Fitness, bounds, limits and basis of ``scenario`` (limits resolved from it unless given)."""
    limits = limits or scenario_limits(scenario)
    basis = scenario_basis(scenario)
    return Problem(make_fitness(scenario, limits, basis), decision_bounds(scenario, basis), limits, basis)


@dataclass(frozen=True)
class PlanOutcome:
    """One planning run: which scenario, planner, seed and budget, the optimizer's result and the limits."""

    scenario: str
    planner: str
    seed: int
    budget: int | None  # None = the paper's iteration counts
    result: OptimizeResult
    limits: Limits
    refinement: RefineResult | None = None  # None when not refined
    refine_method: str = "none"
    # the path to fly and the planner's own, as written to path.json (resampled to written_spacing_m);
    # None: as the planner and the refinement gave them
    written: tuple[SampledPath, SampledPath] | None = None

    def to_dict(self) -> dict[str, Any]:
        """The ``path.json`` payload (:func:`path_json`)."""
        return path_json(self)

    @property
    def path_to_fly(self) -> SampledPath:
        """The refined path when the refinement converged, else the planner's own (as written, when resampled)."""
        if self.written is not None:
            return self.written[0]
        if self.refinement is not None:
            return self.refinement.path
        return self.result.best_path

    @property
    def raw_path(self) -> SampledPath:
        """The planner's own path (as written, when resampled)."""
        return self.result.best_path if self.written is None else self.written[1]


def written_spacing_m(limits: Limits) -> float | None:
    """The widest gap between two samples of a written path: in aircraft mode the spacing at which a
    chord of the tightest turn the limits allow sags 0.25 m (:func:`planners.resolution.aircraft_spacing_m`);
    paper mode keeps the paper's samples (None)."""
    if limits.mode != "aircraft":
        return None
    kappa = limits.max_curvature_per_m if limits.along is None else float(np.max(limits.along.max_curvature_per_m))
    return aircraft_spacing_m(max(kappa, limits.max_curvature_per_m))


def written_paths(outcome: PlanOutcome) -> PlanOutcome:
    """``outcome`` with its path to fly and the planner's own resampled for path.json (:func:`written_spacing_m`)."""
    spacing = written_spacing_m(outcome.limits)
    if spacing is None or outcome.result.best_path is None:
        return outcome
    dense = tuple(resample(path, spacing, max_samples=MAX_PATH_SAMPLES) for path in (outcome.path_to_fly, outcome.result.best_path))
    return dataclasses.replace(outcome, written=dense)


def refine_method(scenario: Scenario, override: str | None = None) -> str:
    """``override``, else the scenario's ``[planner] refine``, else ``"nlp"`` in aircraft mode and
    ``"none"`` in paper mode (the reproduction stays the paper's)."""
    method = override or scenario.planner.refine or ("nlp" if scenario.limits.mode == "aircraft" else "none")
    if method not in REFINEMENTS:
        raise ConfigError(f"refine must be one of {', '.join(REFINEMENTS)}, got {method!r}", key="planner.refine")
    return method


def refine_problem(scenario: Scenario, limits: Limits):
    """The :class:`planners.refine.RefineProblem` of a scenario: its terrain, ends, airspace and limits."""
    from planners.refine import RefineProblem  # noqa: PLC0415 (CasADi only when refining)

    vertical_m, lateral_m = flight_margins(scenario, limits)
    return RefineProblem(
        terrain=scenario.terrain, start_m=scenario.start_m, goal_m=scenario.goal_m,
        max_curvature_per_m=limits.max_curvature_per_m, max_climb_rad=limits.max_climb_rad,
        max_descent_rad=limits.max_descent_rad, min_clearance_m=limits.min_clearance_m,
        ceiling_m=float(scenario.ceiling_m), margin=limits.planning_margin, altitude_limits=limits.along,
        vertical_margin_m=vertical_m, lateral_inset_m=lateral_m,
        wind_mps=scenario_wind_mps(scenario) or (0.0, 0.0, 0.0), airspeed_mps=planning_airspeed_mps(scenario),
    )



def refine_settings(scenario: Scenario):
    """The refinement's settings for a scenario: its ``[planner] samples`` as the fewest constraint samples,
    the measured defaults otherwise."""
    from planners.refine import RefineSettings  # noqa: PLC0415

    return RefineSettings(samples=int(scenario.planner.samples))


def resolve_budget(scenario: Scenario, budget: int | str | None) -> int | None:
    """``None`` -> the scenario's ``[planner] budget``; ``"paper"`` -> None; ``"equal"`` -> its evaluations."""
    if budget is None:
        budget = scenario.planner.budget
    if budget == "paper":
        return None
    if budget == "equal":
        return int(scenario.planner.evaluations)
    if isinstance(budget, (int, np.integer)) and not isinstance(budget, bool) and budget >= 1:
        return int(budget)
    raise ConfigError(f"budget must be 'paper', 'equal' or a positive number of evaluations, got {budget!r}", key="planner.budget")


def plan(
    scenario: Scenario,
    *,
    planner: str | None = None,
    seed: int,
    budget: int | str | None = None,
    callback: Callable[[Progress], Any] | None = None,
    limits: Limits | None = None,
    refine: str | None = None,
    on_refine: Callable[[], Any] | None = None,
) -> PlanOutcome:
    """Plan ``scenario`` with ``planner`` (default: the scenario's) from ``seed``, then refine the path.

    The scenario's ``[planner] options`` apply when ``planner`` is the scenario's own planner, by
    name or by reference (``"planners.ipso:IPSO"`` for ``"ipso"``: they are that planner's
    settings); another planner runs with its defaults. ``refine`` (``"nlp"`` or
    ``"none"``) overrides :func:`refine_method`; a refinement that does not converge keeps the
    planner's path (``outcome.path_to_fly``) and says so in ``outcome.refinement``. ``on_refine`` is
    called when the refinement starts (a batch job's progress phase). A planner that found no path
    (``result.best_path`` None) raises :class:`pipeline.errors.NoPathFound` with its message.
    """
    method = refine_method(scenario, refine)
    name = planner or scenario.planner.name
    options = dict(scenario.planner.options) if same_planner(name, scenario.planner.name) else {}
    try:
        optimizer = make_optimizer(name, options)
    except SettingsError as error:
        raise options_error(error, scenario.source, "planner") from None
    problem = build_problem(scenario, limits)
    evaluations = resolve_budget(scenario, budget)

    def progress(p: Progress):
        interrupt.check()  # a Ctrl-C a library swallowed stops the run here
        return callback(p) if callback is not None else None

    try:  # a planner may refuse the problem itself (ompl needs aircraft-mode limits)
        result = optimizer.minimize(
            problem.fitness, problem.bounds, rng=np.random.default_rng(int(seed)), budget=evaluations, callback=progress
        )
    except SettingsError as error:
        raise options_error(error, scenario.source, "planner") from None
    interrupt.check()
    if result.best_path is None:  # a planner that found no path (ompl: status "no_solution"): nothing to fly
        raise NoPathFound(f"planner {name!r} (seed {int(seed)}): {result.message or result.status}", result=result)
    refinement = None
    if method == "nlp":
        from planners.refine import refine as refine_path  # noqa: PLC0415 (CasADi only when refining)

        if on_refine is not None:
            on_refine()
        refinement = refine_path(result.best_path, refine_problem(scenario, problem.limits), refine_settings(scenario))
        interrupt.check()  # IPOPT turns a Ctrl-C into a failed solve: never a result
    return written_paths(PlanOutcome(scenario.name, name, int(seed), evaluations, result, problem.limits, refinement, method))


# --- path.json ----------------------------------------------------------------------------------


def _finite(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def path_json(outcome: PlanOutcome) -> dict[str, Any]:
    """The ``path.json`` payload (JSON-safe; a non-finite best-so-far before the first success is null)."""
    result = outcome.result
    if result.best_path is None:
        raise ValueError("the optimizer's fitness gave no path")
    raw, path = outcome.raw_path, outcome.path_to_fly
    fitness = {key: float(result.best_terms[key]) for key in FITNESS_TERMS}
    return {
        "schema_version": PATH_SCHEMA_VERSION,
        "scenario": outcome.scenario,
        "planner": outcome.planner,
        "seed": outcome.seed,
        "budget": "paper" if outcome.budget is None else outcome.budget,
        "evaluations": int(result.evaluations),
        "iterations": int(result.iterations),
        "wall_time_s": float(result.wall_time_s),
        "status": result.status,
        "message": result.message,
        "fitness": fitness,
        "limits": outcome.limits.to_dict(),
        "waypoints_m": path.waypoints_m.tolist(),
        "samples_m": path.samples_m.tolist(),
        "raw": {"waypoints_m": raw.waypoints_m.tolist(), "samples_m": raw.samples_m.tolist(), "fitness": fitness},
        "refinement": refinement_record(outcome),
        "history": {
            "evaluations": result.history_evaluations.tolist(),
            "best": [_finite(v) for v in result.history_best],
        },
    }


def refinement_record(outcome: PlanOutcome) -> dict[str, Any]:
    """The ``refinement`` entry of ``path.json`` (docs/report-schema.md); ``method = "none"``: not refined."""
    raw_length_m = float(outcome.raw_path.length_m)
    refined = outcome.refinement
    if refined is None:
        return {"method": "none", "status": "off", "converged": False, "iterations": 0, "wall_time_s": 0.0,
                "message": "not refined", "length_m": raw_length_m, "raw_length_m": raw_length_m, "refined_length_m": None}
    return {
        "method": outcome.refine_method, "status": refined.status, "converged": bool(refined.converged),
        "iterations": int(refined.iterations), "wall_time_s": float(refined.wall_time_s), "message": refined.message,
        "length_m": float(outcome.path_to_fly.length_m), "raw_length_m": raw_length_m,
        "refined_length_m": None if refined.refined_length_m is None else float(refined.refined_length_m),
    }


def write_path_json(directory: str | Path, outcome: PlanOutcome) -> Path:
    """Write ``DIR/path.json`` atomically; returns its path."""
    return write_json_atomic(Path(directory) / "path.json", path_json(outcome))


@dataclass(frozen=True)
class PlannedPath:
    """A ``path.json`` read back: the arrays are read-only ``(k+2, 3)`` and ``(n, 3)``."""

    waypoints_m: np.ndarray
    samples_m: np.ndarray
    fitness: dict[str, float]
    planner: str
    seed: int
    evaluations: int
    scenario: str | None
    limits: dict[str, Any] | None
    history_evaluations: np.ndarray
    history_best: np.ndarray
    # the planner's own path (= the top level in a version-1 file) and the refinement's record
    raw_waypoints_m: np.ndarray | None = None
    raw_samples_m: np.ndarray | None = None
    refinement: dict[str, Any] | None = None
    schema_version: int = PATH_SCHEMA_VERSION

    def __post_init__(self) -> None:
        if self.raw_waypoints_m is None:
            object.__setattr__(self, "raw_waypoints_m", self.waypoints_m)
        if self.raw_samples_m is None:
            object.__setattr__(self, "raw_samples_m", self.samples_m)
        for name in ("waypoints_m", "samples_m", "history_evaluations", "history_best", "raw_waypoints_m", "raw_samples_m"):
            object.__setattr__(self, name, readonly(getattr(self, name)))

    @property
    def raw(self) -> PlannedPath:
        """The planner's own path as a :class:`PlannedPath` (itself when not refined)."""
        if self.refinement is None or not self.refinement.get("converged"):
            return self
        return dataclasses.replace(self, waypoints_m=self.raw_waypoints_m, samples_m=self.raw_samples_m)


def read_path_json(file: str | Path) -> PlannedPath:
    """Read and validate a ``path.json``; :class:`ConfigError` names the file and the bad key."""
    file = Path(file)
    data = read_json_file(file, what="a path.json file")  # regular, UTF-8, bounded nesting and integers
    if not isinstance(data, dict):
        raise ConfigError("expected a JSON object", file=str(file))

    def need(key: str):
        if key not in data:
            raise ConfigError(f"missing key {key!r}", file=str(file), key=key)
        return data[key]

    version = data.get("schema_version", 1)
    if version not in READABLE_PATH_SCHEMAS:
        raise ConfigError(f"schema_version {version!r} is not readable (readable: {', '.join(map(str, READABLE_PATH_SCHEMAS))})",
                          file=str(file), key="schema_version")
    arrays = {key: _points(need(key), file, key) for key in ("waypoints_m", "samples_m")}
    raw = data.get("raw") if version >= 2 else None
    if raw is not None:
        if not isinstance(raw, dict):
            raise ConfigError("'raw' must be a table of waypoints_m, samples_m and fitness", file=str(file), key="raw")
        for key in ("waypoints_m", "samples_m"):
            arrays[f"raw_{key}"] = _points(raw.get(key), file, f"raw.{key}")
    refinement = data.get("refinement") if version >= 2 else None
    if refinement is not None and not isinstance(refinement, dict):
        raise ConfigError("'refinement' must be a table (method, status, converged, ...)", file=str(file), key="refinement")
    fitness = need("fitness")
    terms = FITNESS_TERMS
    if not isinstance(fitness, dict) or any(not isinstance(fitness.get(t), (int, float)) for t in terms):
        raise ConfigError(f"'fitness' must hold numbers {', '.join(terms)}", file=str(file), key="fitness")
    history = data.get("history") or {"evaluations": [], "best": []}
    history_arrays = _history_arrays(history, str(file))
    counts = {}
    for key in ("seed", "evaluations"):
        value = need(key)
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise ConfigError(f"{key!r} must be a non-negative integer, got {value!r:.40}", file=str(file), key=key)
        counts[key] = value
    for key, kinds in (("planner", (str,)), ("scenario", (str, type(None))), ("limits", (dict, type(None)))):
        if not isinstance(data.get(key), kinds):
            raise ConfigError(f"{key!r} must be {' or '.join(k.__name__ for k in kinds)}", file=str(file), key=key)
    return PlannedPath(
        waypoints_m=arrays["waypoints_m"],
        samples_m=arrays["samples_m"],
        fitness={t: float(fitness[t]) for t in terms},
        planner=need("planner"),
        seed=counts["seed"],
        evaluations=counts["evaluations"],
        scenario=data.get("scenario"),
        limits=data.get("limits"),
        history_evaluations=history_arrays[0],
        history_best=history_arrays[1],
        raw_waypoints_m=arrays.get("raw_waypoints_m"),
        raw_samples_m=arrays.get("raw_samples_m"),
        refinement=refinement,
        schema_version=int(version),
    )


def _points(value, file: Path, key: str) -> np.ndarray:
    try:
        array = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError(f"{key!r} must be a list of [x, y, z] points", file=str(file), key=key) from None
    if array.ndim != 2 or array.shape[1] != 3 or len(array) < 2 or not np.all(np.abs(array) <= MAX_COORDINATE_M):
        raise ConfigError(f"{key!r} must be a list of at least two [x, y, z] points within +-{MAX_COORDINATE_M:g} m",
                          file=str(file), key=key)
    return array


def _history_arrays(history, file: str) -> tuple[np.ndarray, np.ndarray]:
    """``history``'s evaluation counts and best values (null: none yet) as arrays; ConfigError if malformed."""
    problem = "'history' must be a table of 'evaluations' and 'best', lists of numbers of equal length"
    if not isinstance(history, dict):
        raise ConfigError(problem, file=file, key="history")
    evaluations, best = history.get("evaluations", []), history.get("best", [])
    if not (isinstance(evaluations, list) and isinstance(best, list) and len(evaluations) == len(best)):
        raise ConfigError(problem, file=file, key="history")
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in evaluations) or not all(
            v is None or (isinstance(v, (int, float)) and not isinstance(v, bool)) for v in best):
        raise ConfigError(problem, file=file, key="history")
    return np.asarray(evaluations, dtype=float), np.asarray([math.nan if v is None else v for v in best], dtype=float)
