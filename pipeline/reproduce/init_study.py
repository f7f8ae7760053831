"""The initialization study: the IPSO paper's Table 1 claim (§2.1) measured.

The paper claims its terrain-aware permuted Halton initialization improves on a logistic chaotic
map by +37.6 % in "3D uniformity", +107 % in "XY plane uniformity" and +33.3 % in "spatial
coverage", without defining the metrics. This module measures, over many independent replicates of
one swarm initialization (M particles of the paper scenario's decision vector, k inner waypoints of
(x, y, z) each), for these generators:

* ``uniform`` -- i.i.d. uniform in the decision bounds (``rng.uniform``);
* ``logistic`` -- the logistic chaotic map ``z <- mu z (1 - z)`` with ``mu = 4`` (fully chaotic),
  one orbit per coordinate: the seed vector ``z_0`` is drawn from ``rng`` uniformly in (0, 1)
  (probability zero of hitting the map's fixed points and their pre-images), particle ``i`` is
  the i-th iterate ``z_i`` (i = 1..M), no burn-in. Its invariant density is the arcsine law
  ``1 / (pi sqrt(z (1 - z)))``, which piles points at the edges of the box;
* ``scipy-halton`` -- ``scipy.stats.qmc.Halton(d, scramble=True, seed=rng)`` (Owen-type scrambling);
* ``permuted-halton`` -- the paper's randomly permuted Halton (one digit permutation per base),
  from :mod:`planners.halton`, without terrain awareness;
* ``permuted-halton-terrain`` -- the same with the terrain-aware lift
  ``Z_safe = max(Z_raw, Z_terrain + alpha * max terrain)``, the paper's proposal.

Metrics (points first scaled to the unit cube by the decision bounds):

* ``cd_full`` -- centered L2 discrepancy (Hickernell 1998, ``scipy.stats.qmc.discrepancy(method=
  "CD")``) of the M points in the full 3k-dimensional decision space;
* ``cd_3d`` -- the same for each waypoint's (x, y, z) point set, averaged over the k waypoints;
* ``cd_xy`` -- the same for each waypoint's (x, y), averaged over the k waypoints;
* ``coverage_3d`` / ``coverage_xy`` -- the fraction of cells of a regular grid (``cells_3d`` per
  axis in 3-D, ``cells_xy`` per axis in the plane; defaults 4^3 = 64 and 8^2 = 64 cells, about one
  cell per particle for M = 50) that hold at least one waypoint, averaged over the k waypoints.

"Improvement" against the logistic map, as the paper reports it, is the relative *reduction* of a
discrepancy, ``100 (D_logistic - D) / D_logistic``, and the relative *increase* of a coverage,
``100 (C - C_logistic) / C_logistic``, both on the means over the replicates; positive is better.
The terrain-aware lift moves points upwards (it is not uniform in z any more), which raises the
3-D discrepancy; the study reports it as measured.

References: Halton (1960) doi:10.1007/BF01386213; Hickernell (1998) doi:10.1090/S0025-5718-98-00894-1;
Owen (2017) arXiv:1706.02808 for scrambled Halton.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.stats import qmc

from pipeline.seeds import derive_seed
from planners import halton
from planners.optimizer import Bounds

LOGISTIC_MU = 4.0
METHODS = ("uniform", "logistic", "scipy-halton", "permuted-halton", "permuted-halton-terrain")
BASELINE = "logistic"
METRICS = ("cd_full", "cd_3d", "cd_xy", "coverage_3d", "coverage_xy")
LOWER_IS_BETTER = {"cd_full": True, "cd_3d": True, "cd_xy": True, "coverage_3d": False, "coverage_xy": False}


# ----------------------------------------------------------------------------- metrics


def scale_to_unit(points: np.ndarray, lower: Sequence[float], upper: Sequence[float]) -> np.ndarray:
    """Points ``(M, D)`` in the box ``[lower, upper]`` mapped to ``[0, 1]^D`` (clipped at the faces)."""
    lo = np.asarray(lower, dtype=float)
    hi = np.asarray(upper, dtype=float)
    if np.any(hi <= lo):
        raise ValueError("every upper bound must exceed its lower bound")
    return np.clip((np.asarray(points, dtype=float) - lo) / (hi - lo), 0.0, 1.0)


def centered_discrepancy(unit_points: np.ndarray) -> float:
    """Centered L2 discrepancy of points in the unit cube (lower is more uniform)."""
    return float(qmc.discrepancy(np.asarray(unit_points, dtype=float), method="CD"))


def occupied_fraction(unit_points: np.ndarray, cells_per_axis: int) -> float:
    """Fraction of the ``cells_per_axis ** d`` cells of the unit cube holding at least one point.

    A point on an upper face belongs to the last cell.
    """
    pts = np.atleast_2d(np.asarray(unit_points, dtype=float))
    if cells_per_axis < 1:
        raise ValueError("cells_per_axis must be >= 1")
    index = np.minimum(np.floor(pts * cells_per_axis).astype(np.int64), cells_per_axis - 1)
    flat = np.ravel_multi_index(index.T, (cells_per_axis,) * pts.shape[1])
    return float(np.unique(flat).size / cells_per_axis ** pts.shape[1])


@dataclass(frozen=True)
class InitMetrics:
    """The study's metrics of one initialized swarm (see the module docstring)."""

    cd_full: float
    cd_3d: float
    cd_xy: float
    coverage_3d: float
    coverage_xy: float


def measure(unit_points: np.ndarray, *, cells_3d: int = 4, cells_xy: int = 8) -> InitMetrics:
    """Metrics of a swarm ``(M, 3k)`` already scaled to the unit cube."""
    pts = np.asarray(unit_points, dtype=float)
    waypoints = pts.reshape(pts.shape[0], -1, 3).transpose(1, 0, 2)  # (k, M, 3)
    return InitMetrics(
        cd_full=centered_discrepancy(pts),
        cd_3d=float(np.mean([centered_discrepancy(w) for w in waypoints])),
        cd_xy=float(np.mean([centered_discrepancy(w[:, :2]) for w in waypoints])),
        coverage_3d=float(np.mean([occupied_fraction(w, cells_3d) for w in waypoints])),
        coverage_xy=float(np.mean([occupied_fraction(w[:, :2], cells_xy) for w in waypoints])),
    )


# ----------------------------------------------------------------------------- generators


def uniform_unit(count: int, dimension: int, rng: np.random.Generator) -> np.ndarray:
    """I.i.d. uniform points in the unit cube."""
    return rng.uniform(0.0, 1.0, size=(count, dimension))


def logistic_unit(count: int, dimension: int, rng: np.random.Generator, mu: float = LOGISTIC_MU) -> np.ndarray:
    """Logistic-map points: row i is the i-th iterate (1-based) of ``z <- mu z (1 - z)`` from ``z_0 ~ U(0, 1)``."""
    z = rng.uniform(0.0, 1.0, size=dimension)
    rows = np.empty((count, dimension))
    for i in range(count):
        z = mu * z * (1.0 - z)
        rows[i] = z
    return rows


def scipy_halton_unit(count: int, dimension: int, rng: np.random.Generator) -> np.ndarray:
    """scipy's scrambled Halton points (the generator is seeded from ``rng``)."""
    return qmc.Halton(d=dimension, scramble=True, seed=rng).random(count)


@dataclass(frozen=True)
class InitProblem:
    """What a generator needs: the decision bounds, the terrain, the swarm size and the safety
    coefficient ``alpha`` of the terrain-aware lift (IPSO's default unless told)."""

    bounds: Bounds
    terrain: object
    particles: int = 50
    alpha: float = 0.1

    @property
    def dimension(self) -> int:
        return self.bounds.dimension


def _from_unit(unit: np.ndarray, problem: InitProblem) -> np.ndarray:
    return problem.bounds.from_unit_cube(unit)


def generate(method: str, problem: InitProblem, rng: np.random.Generator) -> np.ndarray:
    """An initial swarm ``(M, D)`` in decision units by ``method`` (one of :data:`METHODS`)."""
    m, d = problem.particles, problem.dimension
    if method == "uniform":
        return _from_unit(uniform_unit(m, d, rng), problem)
    if method == "logistic":
        return _from_unit(logistic_unit(m, d, rng), problem)
    if method == "scipy-halton":
        return _from_unit(scipy_halton_unit(m, d, rng), problem)
    if method in ("permuted-halton", "permuted-halton-terrain"):
        return _paper_halton(problem, rng, terrain_aware=method.endswith("terrain"))
    raise ValueError(f"unknown initialization method {method!r}; expected one of {METHODS}")


def _paper_halton(problem: InitProblem, rng: np.random.Generator, *, terrain_aware: bool) -> np.ndarray:
    if not terrain_aware:
        return _from_unit(halton.permuted_halton(problem.particles, problem.dimension, rng), problem)
    return halton.terrain_aware_halton(problem.particles, problem.bounds, problem.terrain, rng, alpha=problem.alpha)


# ----------------------------------------------------------------------------- the study


@dataclass(frozen=True)
class MethodResult:
    """Mean and sample standard deviation (ddof = 1) of each metric over the replicates."""

    method: str
    replicates: int
    mean: dict[str, float]
    std: dict[str, float]
    improvement_pct: dict[str, float]  # vs the logistic map, positive = better (module docstring)


@dataclass(frozen=True)
class InitStudyResult:
    """The study's table, one row per method, plus its settings."""

    rows: tuple[MethodResult, ...]
    replicates: int
    particles: int
    dimension: int
    root_seed: int
    cells_3d: int
    cells_xy: int


def improvement_pct(metric: str, value: float, baseline: float) -> float:
    """Percentage improvement of ``value`` over ``baseline`` (reduction of a discrepancy, gain of coverage)."""
    if LOWER_IS_BETTER[metric]:
        return 100.0 * (baseline - value) / baseline
    return 100.0 * (value - baseline) / baseline


def run_init_study(
    problem: InitProblem,
    *,
    replicates: int,
    root_seed: int,
    methods: Sequence[str] = METHODS,
    cells_3d: int = 4,
    cells_xy: int = 8,
    progress: Callable[[int, int], None] | None = None,
) -> InitStudyResult:
    """Measure every method over ``replicates`` swarms.

    Replicate ``r`` of every method uses the seed ``derive_seed(root_seed, "init-study", r)``
    (common random numbers): the two permuted-Halton methods then draw the same permutations and
    differ only by the terrain-aware lift.
    """
    if BASELINE not in methods:
        raise ValueError(f"the study needs the {BASELINE!r} baseline among the methods")
    lo, hi = problem.bounds.lower, problem.bounds.upper
    values: dict[str, np.ndarray] = {}
    total, done = len(methods) * replicates, 0
    for method in methods:
        table = np.empty((replicates, len(METRICS)))
        for r in range(replicates):
            rng = np.random.default_rng(derive_seed(root_seed, "init-study", r))
            unit = scale_to_unit(generate(method, problem, rng), lo, hi)
            metrics = measure(unit, cells_3d=cells_3d, cells_xy=cells_xy)
            table[r] = [getattr(metrics, name) for name in METRICS]
            done += 1
            if progress is not None:
                progress(done, total)
        values[method] = table
    base = values[BASELINE].mean(axis=0)
    rows = []
    for method in methods:
        mean = values[method].mean(axis=0)
        std = values[method].std(axis=0, ddof=1) if replicates > 1 else np.zeros(len(METRICS))
        rows.append(
            MethodResult(
                method=method,
                replicates=replicates,
                mean=dict(zip(METRICS, map(float, mean))),
                std=dict(zip(METRICS, map(float, std))),
                improvement_pct={k: improvement_pct(k, float(v), float(b)) for k, v, b in zip(METRICS, mean, base)},
            )
        )
    return InitStudyResult(tuple(rows), replicates, problem.particles, problem.dimension, root_seed, cells_3d, cells_xy)
