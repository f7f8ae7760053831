"""The optimizer contract shared by IPSO, CPSO, ABC, AFSA and user optimizers (docs/architecture.md, "Where to change things").

Every optimizer is an object with a ``name`` and one method::

    minimize(fitness, bounds, *, rng, budget=None, callback=None) -> OptimizeResult

* ``fitness`` maps a population ``X`` of shape ``(P, D)`` to ``(P,)`` costs (lower is better). Path
  fitnesses (:class:`planners.fitness.PaperFitness`, ``planners.fitness_aircraft.AircraftFitness``)
  also offer ``terms(X)`` and ``path(x)``, which fill the result's ``best_terms`` and ``best_path``.
* ``bounds`` is a :class:`Bounds` (box of the decision space, plus the size of one of the paper's
  map units in these coordinates, so that the paper's constants scale with the map).
* ``rng`` is the only source of randomness (a :class:`numpy.random.Generator`).
* ``budget=None`` runs the algorithm's own iteration count (the paper's, in its settings);
  ``budget=N`` is the equal-evaluations mode: the run ends when ``N`` fitness evaluations are spent.
  Either way every evaluation -- initialization, scouts, re-initializations -- goes through a
  :class:`BudgetedFitness`, which evaluates at most the remaining rows, so no optimizer can overrun.
* ``callback(progress)`` is called once per iteration with a :class:`Progress`; returning ``True``
  stops the run (status ``"stopped"``).

Optimizers are built from a settings mapping by :func:`make_optimizer`; unknown keys are rejected
with :class:`SettingsError`. :data:`OPTIMIZERS` (from :mod:`planners.names`) maps each built-in name to its class's reference
(``"ipso"`` -> ``"planners.ipso:IPSO"``); ``"package.module:Name"`` names a user optimizer, loaded by
the one plug-in loader (:mod:`flightworthy.plugins`): a class with ``minimize`` as above, built as
``Name.from_options(options)`` when it has that classmethod, else as ``Name(options)``.

The result's best point is the best row the :class:`BudgetedFitness` ever evaluated, not the
optimizer's own bookkeeping, so ``best_fitness`` is always a value that was really computed. The
final ``terms`` / ``path`` of the best point are computed once more for the report and are not
counted in ``evaluations`` (they are reporting, not search).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from flightworthy.arrays import readonly as _readonly
from flightworthy.plugins import PluginError, build_planner, is_plugin, load_plugin
from flightworthy.protocols import Optimizer
from flightworthy.settings import Problem, SettingsError
from flightworthy.settings import settings_from_mapping as _settings_from_mapping
from planners.names import OPTIMIZERS, PLANNER_EXTRAS, STATE_SPACE_PLANNERS  # noqa: F401 (this module's registry names)
from planners.path import Path


def _name_error(message: str) -> SettingsError:
    return SettingsError([Problem("planner", "name", message)])


@dataclass(frozen=True)
class Bounds:
    """Box ``lower <= x <= upper`` of the decision space, and the map unit.

    ``unit`` is the length of one unit of the IPSO paper's 100 x 100 map in these coordinates
    (``decision_bounds`` sets it to the horizontal map extent / 100). Every paper constant with a
    length in it (velocity clamp 10, Laplace step, AFSA visual 50 and step 3) is multiplied by it.
    """

    lower: np.ndarray
    upper: np.ndarray
    unit: float = 1.0

    def __post_init__(self) -> None:
        lower = _readonly(np.ravel(self.lower))
        upper = _readonly(np.ravel(self.upper))
        if lower.shape != upper.shape or lower.size == 0:
            raise ValueError(f"bounds need lower and upper of one non-empty shape, got {lower.shape} and {upper.shape}")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper)) and np.all(upper > lower)):
            raise ValueError("bounds must be finite with upper > lower in every coordinate")
        if not (math.isfinite(self.unit) and self.unit > 0):
            raise ValueError(f"bounds unit must be positive, got {self.unit}")
        object.__setattr__(self, "lower", lower)
        object.__setattr__(self, "upper", upper)
        object.__setattr__(self, "unit", float(self.unit))

    @property
    def dimension(self) -> int:
        return int(self.lower.size)

    @property
    def width(self) -> np.ndarray:
        return self.upper - self.lower

    def clip(self, X: np.ndarray) -> np.ndarray:
        return np.minimum(np.maximum(X, self.lower), self.upper)  # np.clip's values (but a zero's sign), without its wrappers

    def contains(self, X: np.ndarray) -> bool:
        X = np.atleast_2d(X)
        return bool(np.all(X >= self.lower) and np.all(X <= self.upper))

    def uniform(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` points drawn uniformly in the box."""
        return self.lower + rng.random((count, self.dimension)) * self.width

    def from_unit_cube(self, P: np.ndarray) -> np.ndarray:
        """Map points of ``[0, 1)^D`` onto the box."""
        return self.lower + np.asarray(P, dtype=float) * self.width


@dataclass(frozen=True)
class Progress:
    """What the callback sees once per iteration."""

    iteration: int
    evaluations: int
    best_fitness: float


@dataclass(frozen=True)
class OptimizeResult:
    """Outcome of one optimizer run.

    ``history_evaluations[i]`` evaluations had been spent when the best-so-far fitness was
    ``history_best[i]`` (one entry per evaluated batch, non-increasing in ``history_best``).
    ``status`` is ``"completed"`` (iterations done), ``"budget_exhausted"`` or ``"stopped"``; a
    state-space planner (:data:`STATE_SPACE_PLANNERS`) that found no path says ``"no_solution"``,
    with ``best_path = None`` (never a stand-in) and the reason in ``message``.
    """

    optimizer: str
    best_x: np.ndarray
    best_fitness: float
    best_terms: dict[str, float]
    best_path: Path | None
    history_evaluations: np.ndarray
    history_best: np.ndarray
    evaluations: int
    iterations: int
    wall_time_s: float
    status: str
    message: str = ""

    def __post_init__(self) -> None:
        object.__setattr__(self, "best_x", _readonly(self.best_x))
        object.__setattr__(self, "history_evaluations", _readonly(self.history_evaluations, dtype=np.int64))
        object.__setattr__(self, "history_best", _readonly(self.history_best))
        object.__setattr__(self, "best_terms", dict(self.best_terms))


class BudgetedFitness:
    """Wraps a fitness: counts evaluations, caps them at ``budget``, tracks the best row seen.

    Calling it on ``(P, D)`` evaluates at most the remaining budget's worth of rows (the first
    ones); rows left unevaluated get ``+inf``, so an optimizer treats them as worse than anything.
    Non-finite costs (NaN) are turned into ``+inf`` for the same reason.
    """

    def __init__(self, fitness, budget: int | None):
        if budget is not None and int(budget) < 1:
            raise SettingsError([Problem("planner", "budget", f"must be a positive number of evaluations, got {budget}")])
        self.fitness = fitness
        self.budget = None if budget is None else int(budget)
        self.evaluations = 0
        self.best_fitness = math.inf
        self.best_x: np.ndarray | None = None
        self._history_evaluations: list[int] = []
        self._history_best: list[float] = []

    @property
    def remaining(self) -> int | float:
        return math.inf if self.budget is None else self.budget - self.evaluations

    @property
    def exhausted(self) -> bool:
        return self.remaining <= 0

    def __call__(self, X: np.ndarray) -> np.ndarray:
        X = np.atleast_2d(np.asarray(X, dtype=float))
        count = int(min(X.shape[0], self.remaining))
        if count <= 0:
            return np.full(X.shape[0], np.inf)
        values = np.array(self.fitness(X[:count]), dtype=float).reshape(count)  # our own copy
        nan = np.isnan(values)
        if nan.any():
            values[nan] = np.inf
        if count == X.shape[0]:
            costs = values
        else:
            costs = np.full(X.shape[0], np.inf)
            costs[:count] = values
        self.evaluations += count
        best = int(values.argmin())
        if values[best] < self.best_fitness or self.best_x is None:
            self.best_fitness = float(values[best])
            self.best_x = X[best].copy()
        self._history_evaluations.append(self.evaluations)
        self._history_best.append(self.best_fitness)
        return costs

    @property
    def history_evaluations(self) -> list[int]:
        """Evaluations used after each call (the convergence history's x axis)."""
        return self._history_evaluations

    @property
    def history_best(self) -> list[float]:
        """The best fitness after each call."""
        return self._history_best


class RunLoop:
    """Shared bookkeeping of a run: the budgeted fitness, the clock, the callback, the status.

    Optimizers use it as ``loop = RunLoop(name, fitness, budget, callback)``; evaluate with
    ``loop.evaluate(X)``; end each iteration with ``if not loop.next_iteration(): break``
    (``False`` once the budget is spent or the callback asked to stop), and return
    ``loop.result()``.
    """

    def __init__(self, name: str, fitness, budget: int | None, callback: Callable[[Progress], Any] | None):
        self.name = name
        self.fitness = fitness
        self.budgeted = BudgetedFitness(fitness, budget)
        self.callback = callback
        self.iterations = 0
        self.status = "completed"
        self._start_s = time.perf_counter()

    def evaluate(self, X: np.ndarray) -> np.ndarray:
        return self.budgeted(X)

    @property
    def exhausted(self) -> bool:
        return self.budgeted.exhausted

    def next_iteration(self) -> bool:
        """Count one finished iteration; tell whether to go on."""
        self.iterations += 1
        if self.callback is not None:
            stop = self.callback(Progress(self.iterations, self.budgeted.evaluations, self.budgeted.best_fitness))
            if stop is True:
                self.status = "stopped"
                return False
        if self.budgeted.exhausted:
            self.status = "budget_exhausted"
            return False
        return True

    def result(self, message: str = "") -> OptimizeResult:
        wall_time_s = time.perf_counter() - self._start_s
        budgeted = self.budgeted
        if budgeted.best_x is None:
            raise RuntimeError(f"{self.name}: no fitness evaluation was made")
        if self.status == "completed" and budgeted.exhausted:
            self.status = "budget_exhausted"
        best_x = budgeted.best_x
        terms = {"total": budgeted.best_fitness}
        if hasattr(self.fitness, "terms"):
            terms = self.fitness.terms(best_x[None, :]).row(0)
        path = self.fitness.path(best_x) if hasattr(self.fitness, "path") else None
        return OptimizeResult(
            optimizer=self.name,
            best_x=best_x,
            best_fitness=budgeted.best_fitness,
            best_terms=terms,
            best_path=path,
            history_evaluations=np.array(budgeted.history_evaluations, dtype=np.int64),
            history_best=np.array(budgeted.history_best, dtype=float),
            evaluations=budgeted.evaluations,
            iterations=self.iterations,
            wall_time_s=wall_time_s,
            status=self.status,
            message=message,
        )


def clip_in_place(X: np.ndarray, lower, upper) -> np.ndarray:
    """``np.clip(X, lower, upper)`` written into ``X`` (a float array) and returned.

    The same values (NaN stays NaN; only the sign of a zero at a zero bound may differ); two
    ufunc calls instead of np.clip's dispatch through three Python wrappers, which costs more
    than clipping a swarm.
    """
    np.maximum(X, lower, out=X)
    return np.minimum(X, upper, out=X)


def velocity_limit(bounds: Bounds, paper_clamp: float = 10.0) -> float:
    """The paper's velocity clamp ``[-10, 10]`` in map units: ``10 * bounds.unit`` per coordinate."""
    return paper_clamp * bounds.unit


def clip_to_bounds(X: np.ndarray, V: np.ndarray, bounds: Bounds) -> tuple[np.ndarray, np.ndarray]:
    """Boundary rule of the PSOs: clip positions to the box, zero the velocity components that hit it.

    (An absorbing wall: a particle that tried to leave stops there instead of pushing on.)
    """
    clipped = bounds.clip(X)
    V = np.where(clipped != X, 0.0, V)
    return clipped, V


# --- settings -----------------------------------------------------------------------------------


def settings_from_mapping(cls, options: Mapping[str, Any] | None, *, owner: str):
    """Build the frozen settings dataclass ``cls`` from ``options`` with the project's one settings
    engine (:func:`flightworthy.settings.settings_from_mapping`): unknown keys, wrong types
    (a bool is not a number, a float is not an int) and ``__post_init__`` checks are all reported
    at once in one :class:`SettingsError`, under the section ``owner``.
    """
    return _settings_from_mapping(cls, options, section=owner)


def require(condition: bool, message: str) -> None:
    """Validation helper for settings ``__post_init__``: raise ``ValueError(message)`` if false."""
    if not condition:
        raise ValueError(message)


# Bounds of one run (docs/scenario-format.md, "Bounds"). A population is evaluated as one batch of
# (population, samples) points, whose terrain term holds population x samples x peaks numbers:
# 500 x 1000 x 200 x 8 bytes = 800 MB at the scenario's bounds. Population x iterations is the
# run's work: 10^6 evaluations, 200 times the paper's 5000.
MAX_POPULATION = 500
MAX_ITERATIONS = 10_000
MAX_EVALUATIONS = 1_000_000
PAPER_MAP_SPAN = 100.0  # the paper's map is 100 units wide: a length constant in paper units is at most that


def require_run_size(population_key: str, population: int, iterations_key: str, iterations: int, *,
                     minimum_population: int = 2, evaluations_per_member: int = 1) -> None:
    """Population and iteration counts within :data:`MAX_POPULATION`, :data:`MAX_ITERATIONS` and, together
    (``evaluations_per_member`` evaluations per member and iteration), :data:`MAX_EVALUATIONS`."""
    require(minimum_population <= population <= MAX_POPULATION,
            f"{population_key} must be in [{minimum_population}, {MAX_POPULATION}], got {population}")
    require(1 <= iterations <= MAX_ITERATIONS, f"{iterations_key} must be in [1, {MAX_ITERATIONS}], got {iterations}")
    work = population * iterations * evaluations_per_member
    require(work <= MAX_EVALUATIONS, f"{population_key} x {iterations_key}"
            + (f" x {evaluations_per_member}" if evaluations_per_member > 1 else "")
            + f" = {work} evaluations, more than {MAX_EVALUATIONS}")


# --- registry -----------------------------------------------------------------------------------

# the names and their classes' references: planners/names.py (no imports, so --help lists them cheaply)


def same_planner(name: str, other: str) -> bool:
    """Whether two planner names build the same class: equal, or a registered name and its reference."""
    return OPTIMIZERS.get(name, name) == OPTIMIZERS.get(other, other)


def make_optimizer(name: str, options: Mapping[str, Any] | None = None) -> Optimizer:
    """A built-in optimizer by name, or ``"package.module:Name"``, built by :func:`flightworthy.plugins.build_planner`.

    ``"planners.ipso:IPSO"`` builds the same planner as ``"ipso"`` with the same options.
    """
    if name not in OPTIMIZERS and not is_plugin(name):
        raise _name_error(f"unknown planner {name!r} (built-in: {', '.join(OPTIMIZERS)}, or 'package.module:Name')")
    try:
        cls = load_plugin(OPTIMIZERS.get(name, name), kind="planner")
    except PluginError as error:
        extra = PLANNER_EXTRAS.get(name)
        if extra is not None and (error.missing_module or "").split(".")[0] == extra:
            raise _name_error(f"planner {extra!r} needs the optional extra: pip install 'flightworthy[{extra}]'") from None
        raise _name_error(f"cannot load planner {name!r}: {error}") from None
    optimizer = build_planner(cls, options)
    if not hasattr(optimizer, "name"):
        try:
            optimizer.name = name
        except AttributeError:
            pass
    return optimizer
