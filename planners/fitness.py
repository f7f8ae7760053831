"""The IPSO paper's path fitness (§1.2), vectorized over a population of decision vectors.

``F_total = F_length + F_curvature + F_climb + F_collision`` with the paper's constants. The paper
is ambiguous in three places; this module reads it as follows (docs/algorithms.md, "The paper's fitness and our readings of it"):

* **Curvature accumulation.** ``kappa_t`` is evaluated analytically at the interior samples
  ``t = 2 .. n-1`` (1-based; the end samples are excluded as in the paper's sum). ``p`` is a running
  total that starts at 0 and grows at each interior sample by ``1000 (kappa - kappa_max)^3`` when
  ``kappa > kappa_max`` and by ``50 (kappa / kappa_max)^2`` otherwise. ``F_curvature`` is the sum of
  the squares of the running totals, ``sum_{t=2}^{n-1} p(t)^2``: the literal reading of
  ``p(t+1) = p(t) + ...`` followed by ``sum p(t)^2``. This is the default
  (``curvature_reading="running_total_squared"``). It makes any climb over a ridge cost thousands,
  an order of magnitude above the paper's reported best fitness (~160), so two other readings are
  selectable for the reproduction: ``"accumulated"`` (``F_curvature`` = the final running total,
  i.e. the plain sum of the increments) and ``"per_sample_squared"`` (no accumulation, the sum of
  the squared per-sample increments). docs/algorithms.md, "The paper's fitness and our readings of it"
  gives the evidence.
* **Climb.** Per segment between consecutive samples, ``theta = atan(|dz| / h)``; the penalty is
  ``(theta - theta_max)^2`` above the limit, ``1000`` for a vertical segment (``h = 0``, ``dz != 0``),
  and 0 otherwise; ``F_climb`` is the plain sum over the ``n - 1`` segments.
* **Collision.** Tested at every one of the ``n`` samples (start and goal included) against the
  terrain height under it; any sample strictly below the terrain adds
  ``1000 (1 + F_length / 1000)`` once.

Reference: the IPSO paper, "Improved PSO for 3-D UAV path planning" (§1.2, Eqs. 1-8; docs/algorithms.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from flightworthy.protocols import Terrain
from planners.geometry import curvature_components
from planners.path import Path, PathSamples, SplineBasis

PAPER_KAPPA_MAX = 0.5
PAPER_THETA_MAX_RAD = np.pi / 3
VERTICAL_SEGMENT_PENALTY = 1000.0


@dataclass(frozen=True)
class FitnessTerms:
    """The four fitness terms and their total, each ``(P,)`` for a population."""

    length: np.ndarray
    curvature: np.ndarray
    climb: np.ndarray
    collision: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.length + self.curvature + self.climb + self.collision

    def row(self, i: int) -> dict[str, float]:
        """The terms of path ``i`` as plain floats, keyed as in ``path.json``."""
        return {
            "total": float(self.total[i]),
            "length": float(self.length[i]),
            "curvature": float(self.curvature[i]),
            "climb": float(self.climb[i]),
            "collision": float(self.collision[i]),
        }


CURVATURE_READINGS = ("running_total_squared", "accumulated", "per_sample_squared")


def curvature_penalty(kappa: np.ndarray, kappa_max: float, reading: str = "running_total_squared") -> np.ndarray:
    """Paper's graded curvature cost from curvatures at the samples ``(..., n) -> (...)``.

    ``reading`` is one of :data:`CURVATURE_READINGS` (module docstring).
    """
    return _interior_curvature_cost(np.asarray(kappa, dtype=float)[..., 1:-1], kappa_max, reading)


def _interior_curvature_cost(interior: np.ndarray, kappa_max: float, reading: str) -> np.ndarray:
    # Every sample gets the gentle increment first; the (few) samples above the limit are then
    # overwritten with the steep one: no np.where evaluating both branches everywhere.
    ratio = interior / kappa_max
    with np.errstate(invalid="ignore"):
        increments = 50.0 * ratio * ratio
        steep = interior > kappa_max
        if steep.any():
            # products, not ** 3: np.power is ~50x slower on negative bases
            excess = interior[steep] - kappa_max
            increments[steep] = 1000.0 * excess * excess * excess
    return _accumulate(increments, reading)


def _interior_curvature_cost_squared(kappa2: np.ndarray, kappa_max: float, reading: str) -> np.ndarray:
    # The same cost from kappa^2 (kappa_max > 0): the gentle increment 50 (kappa / kappa_max)^2 needs
    # no square root; only the candidates above the limit (with a margin against rounding) take
    # one, and the exact test kappa > kappa_max then picks the steep increment as above.
    increments = kappa2 * (50.0 / (kappa_max * kappa_max))
    flat = increments.reshape(-1)
    candidate = (kappa2 > kappa_max * kappa_max * (1.0 - 1e-9)).reshape(-1).nonzero()[0]
    if candidate.size:
        kappa = np.sqrt(kappa2.reshape(-1)[candidate])
        excess = kappa - kappa_max
        with np.errstate(invalid="ignore"):
            ratio = kappa / kappa_max
            flat[candidate] = np.where(kappa > kappa_max, 1000.0 * excess * excess * excess, 50.0 * ratio * ratio)
    return _accumulate(increments, reading)


def _row_sums(values: np.ndarray) -> np.ndarray:
    """``np.sum(values, axis=-1)``: the same reduction, without np.sum's Python wrapper (called a few times per population)."""
    return np.add.reduce(values, axis=-1)


def _accumulate(increments: np.ndarray, reading: str) -> np.ndarray:
    """The reading's total of the per-sample increments ``(..., m) -> (...)`` (overwrites ``increments``)."""
    if reading == "running_total_squared":
        running = increments.cumsum(axis=-1, out=increments)  # the method: np.cumsum's wrapper costs ~2 us a call
        running *= running
        return _row_sums(running)
    if reading == "accumulated":
        return _row_sums(increments)
    if reading == "per_sample_squared":
        return _row_sums(increments * increments)
    raise ValueError(f"unknown curvature reading {reading!r}; expected one of {CURVATURE_READINGS}")


def climb_penalty(points_m: np.ndarray, theta_max_rad: float) -> np.ndarray:
    """Paper's climb-angle cost summed over the segments ``(..., n, 3) -> (...)``."""
    delta = np.diff(np.asarray(points_m, dtype=float), axis=-2)
    dx, dy, dz = delta[..., 0], delta[..., 1], delta[..., 2]
    return _climb_cost(dx * dx + dy * dy, dz, dz * dz, theta_max_rad)


def _climb_cost(horizontal2: np.ndarray, dz: np.ndarray, dz2: np.ndarray, theta_max_rad: float) -> np.ndarray:
    """Climb cost from each segment's squared horizontal extent, rise and squared rise (same shapes ``(..., n-1)``)."""
    shape = np.shape(horizontal2)
    if not theta_max_rad < np.pi / 2:
        # atan(|dz| / h) <= pi/2 <= theta_max: no segment is over the limit, none counts as vertical
        return np.zeros(shape[:-1])
    # theta > theta_max >= 0 <=> dz^2 > h^2 tan^2(theta_max): the cheap test on the squares picks
    # the (few) candidate segments, with a relative margin so that rounding cannot drop one; the
    # exact test on the angle then decides, so only the candidates pay for h, |dz| and arctan2.
    # (A rise below ~1e-154 m squares to a subnormal or 0: a vertical segment of such a rise, with
    # coordinates that small, is missed.) A negative limit makes every segment a candidate.
    if theta_max_rad < 0:
        candidate = np.arange(int(np.size(horizontal2)))
    else:
        threshold = (np.tan(theta_max_rad) * (1.0 - 1e-9)) ** 2
        candidate = (np.ravel(dz2) > np.ravel(horizontal2) * threshold).nonzero()[0]
    if not candidate.size:
        return np.zeros(shape[:-1])
    h, v = np.sqrt(np.ravel(horizontal2)[candidate]), np.abs(np.ravel(dz)[candidate])
    theta = np.arctan2(v, h)  # == atan(|dz| / h) for h > 0
    over = np.where((theta > theta_max_rad) & (h > 0), (theta - theta_max_rad) ** 2, 0.0)
    vertical = (h == 0) & (v != 0)
    penalty = np.zeros(int(np.size(horizontal2)))
    penalty[candidate] = np.where(vertical, VERTICAL_SEGMENT_PENALTY, over)
    return _row_sums(penalty.reshape(shape))


def collision_penalty(points_m: np.ndarray, terrain: Terrain, length: np.ndarray) -> np.ndarray:
    """Paper's step collision cost ``1000 (1 + F_length / 1000)`` if any sample is underground."""
    ground = terrain.height(points_m[..., 0], points_m[..., 1])
    hit = np.any(points_m[..., 2] < ground, axis=-1)
    return np.where(hit, 1000.0 * (1.0 + length / 1000.0), 0.0)


def _flat_differences(values: np.ndarray) -> np.ndarray:
    """``values[..., j+1] - values[..., j]`` of a contiguous ``(..., n)`` array, as an array of its shape whose last column is 0.

    One contiguous subtraction over the flattened rows; the last column (which would be the next
    row's first value minus this row's last) is set to 0: a segment of no extent, which adds
    exactly nothing to the length, the climb cost and any sum.
    """
    flat = values.reshape(-1)
    out = np.empty(values.shape)
    np.subtract(flat[1:], flat[:-1], out=out.reshape(-1)[:-1])
    out[..., -1] = 0.0
    return out


def _curvature_squared(v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """``geometry.curvature_squared_components(*v, *a)`` for ``v``, ``a`` of shape ``(3, ...)``, bitwise equal.

    The same operations in the same order, in place in four buffers instead of ~20 temporaries,
    and the ``np.where`` for cusps only when some ``|v|^6`` is not positive.
    """
    (vx, vy, vz), (ax, ay, az) = v, a
    term = np.multiply(vz, ay)
    cross2 = np.multiply(vy, az)
    cross2 -= term  # cx
    cy = np.multiply(vz, ax)
    cy -= np.multiply(vx, az, out=term)
    cz = np.multiply(vx, ay)
    cz -= np.multiply(vy, ax, out=term)
    cross2 *= cross2
    cy *= cy
    cz *= cz
    cross2 += cy
    cross2 += cz
    speed2 = np.multiply(vx, vx, out=cy)
    speed2 += np.multiply(vy, vy, out=term)
    speed2 += np.multiply(vz, vz, out=term)
    cube = np.multiply(speed2, speed2, out=cz)
    cube *= speed2
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa2 = np.divide(cross2, cube, out=cross2)
    if cube.size and not cube.min() > 0:  # False also for NaN: then the exact where as in geometry
        kappa2 = np.where(cube > 0, kappa2, np.inf)
    return kappa2


def _any_below_terrain(terrain: Terrain, x: np.ndarray, y: np.ndarray, z: np.ndarray) -> np.ndarray:
    """Per path, whether any sample is strictly below the terrain (the terrain's faster exact test if it has one)."""
    any_below = getattr(terrain, "any_below", None)
    if any_below is not None:
        return any_below(x, y, z)
    return np.any(z < terrain.height(x, y), axis=-1)


@dataclass(frozen=True)
class PaperFitness:
    """The paper's ``F_total`` for paths from ``start_m`` to ``goal_m`` over ``terrain``.

    Call it on a population ``X`` of shape ``(P, 3k)`` to get ``(P,)`` totals; ``terms(X)`` gives
    the four terms. All constants default to the paper's values, in scenario units.
    """

    terrain: object
    start_m: tuple[float, float, float]
    goal_m: tuple[float, float, float]
    basis: SplineBasis = SplineBasis()
    kappa_max: float = PAPER_KAPPA_MAX
    theta_max_rad: float = PAPER_THETA_MAX_RAD
    curvature_reading: str = "running_total_squared"

    def __post_init__(self) -> None:
        if self.curvature_reading not in CURVATURE_READINGS:
            raise ValueError(f"unknown curvature reading {self.curvature_reading!r}; expected one of {CURVATURE_READINGS}")

    @property
    def dimension(self) -> int:
        return self.basis.dimension

    def sample(self, X: np.ndarray) -> PathSamples:
        return self.basis.sample(X, self.start_m, self.goal_m)

    def path(self, x: np.ndarray) -> Path:
        return self.basis.path(x, self.start_m, self.goal_m)

    def terms(self, X: np.ndarray) -> FitnessTerms:
        # Coordinate by coordinate on contiguous (P, n) arrays (elementwise numpy on contiguous
        # memory is about twice as fast as on strided views); the segment deltas serve both the
        # length and the climb term. Same quantities as planners.geometry.arc_length / curvature
        # and the public penalties above.
        points, (v, a) = self.basis.points_and_interior_derivatives(X, self.start_m, self.goal_m)
        deltas = _flat_differences(points)  # all three coordinates in one subtraction
        dz = deltas[2]
        deltas[:2] *= deltas[:2]
        horizontal2 = np.add(deltas[0], deltas[1], out=deltas[0])
        dz2 = dz * dz
        length = _row_sums(np.sqrt(np.add(dz2, horizontal2)))
        if self.kappa_max > 0:
            curvature_cost = _interior_curvature_cost_squared(_curvature_squared(v, a), self.kappa_max, self.curvature_reading)
        else:
            curvature_cost = _interior_curvature_cost(curvature_components(*v, *a), self.kappa_max, self.curvature_reading)
        hit = _any_below_terrain(self.terrain, *points)
        return FitnessTerms(
            length=length,
            curvature=curvature_cost,
            climb=_climb_cost(horizontal2, dz, dz2, self.theta_max_rad),
            collision=np.where(hit, 1000.0 * (1.0 + length / 1000.0), 0.0),
        )

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.terms(X).total
