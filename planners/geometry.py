"""Pure functions on sampled 3-D curves, shared by the planners' fitness and the flyability checker.

Every function takes arrays whose last axis is xyz (ENU metres) and whose second-to-last axis runs
over samples, with any leading batch axes (a population of paths, say). Keeping them here means
"curvature" and "climb angle" are the same quantity in the planner's penalty and in the verdict.
"""

from __future__ import annotations

import numpy as np

from flightworthy.protocols import Terrain


def _norm3(vectors: np.ndarray) -> np.ndarray:
    # sqrt of the sum of squares written out: several times faster than np.linalg.norm(axis=-1)
    # on the small trailing xyz axis, which dominates the population fitness.
    return np.sqrt(np.einsum("...i,...i->...", vectors, vectors))


def segment_lengths(points_m: np.ndarray) -> np.ndarray:
    """Euclidean length of each segment between consecutive samples: ``(..., n, 3) -> (..., n-1)``."""
    return _norm3(np.diff(points_m, axis=-2))


def arc_length(points_m: np.ndarray) -> np.ndarray:
    """Polyline length through the samples: ``(..., n, 3) -> (...)`` (the paper's F_length)."""
    return segment_lengths(points_m).sum(axis=-1)


def cumulative_arc_length(points_m: np.ndarray) -> np.ndarray:
    """Arc length from the first sample to each sample, starting at 0: ``(..., n, 3) -> (..., n)``."""
    lengths = segment_lengths(points_m)
    zeros = np.zeros(lengths.shape[:-1] + (1,))
    return np.concatenate([zeros, np.cumsum(lengths, axis=-1)], axis=-1)


def curvature(velocity: np.ndarray, acceleration: np.ndarray) -> np.ndarray:
    """3-D curvature ``|v x a| / |v|^3`` (1/m) of a curve with derivatives ``v`` and ``a``.

    The derivatives may be taken with respect to any parameter (time, or the spline parameter):
    curvature is a property of the curve. A point with zero speed has infinite curvature (a cusp).
    """
    v, a = np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float)
    return curvature_components(v[..., 0], v[..., 1], v[..., 2], a[..., 0], a[..., 1], a[..., 2])


def curvature_components(vx, vy, vz, ax, ay, az) -> np.ndarray:
    """:func:`curvature` from the derivatives' coordinates given as separate arrays of one shape."""
    cross2, speed2 = _cross_and_speed_squared(vx, vy, vz, ax, ay, az)
    speed = np.sqrt(speed2)
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa = np.sqrt(cross2) / (speed2 * speed)
    return np.where(speed > 0, kappa, np.inf)


def curvature_squared_components(vx, vy, vz, ax, ay, az) -> np.ndarray:
    """The square of :func:`curvature_components`, ``|v x a|^2 / |v|^6`` (inf at zero speed), without square roots."""
    cross2, speed2 = _cross_and_speed_squared(vx, vy, vz, ax, ay, az)
    cube = speed2 * speed2
    cube *= speed2
    with np.errstate(divide="ignore", invalid="ignore"):
        kappa2 = cross2 / cube
    return np.where(cube > 0, kappa2, np.inf)  # also where |v|^6 underflows: a cusp


def _cross_and_speed_squared(vx, vy, vz, ax, ay, az):
    cx = vy * az - vz * ay
    cy = vz * ax - vx * az
    cz = vx * ay - vy * ax
    # |v x a|^2 written out (np.cross is slow), accumulated in place
    cx *= cx
    cy *= cy
    cz *= cz
    cx += cy
    cx += cz
    return cx, vx * vx + vy * vy + vz * vz


def segment_climb_angles(points_m: np.ndarray) -> np.ndarray:
    """Signed climb angle of each segment, ``atan2(dz, horizontal distance)`` in rad: ``(..., n-1)``.

    Positive climbs, negative descends; a vertical segment gives +-pi/2 (0 if it has no extent).
    """
    delta = np.diff(points_m, axis=-2)
    horizontal = np.hypot(delta[..., 0], delta[..., 1])
    return np.arctan2(delta[..., 2], horizontal)


def velocity_climb_angles(velocity: np.ndarray) -> np.ndarray:
    """Signed flight-path angle of velocity vectors, ``atan2(vz, |v_xy|)`` in rad: ``(..., 3) -> (...)``."""
    return np.arctan2(velocity[..., 2], np.hypot(velocity[..., 0], velocity[..., 1]))


def clearance(points_m: np.ndarray, terrain: Terrain) -> np.ndarray:
    """Height of each sample above the terrain under it (m; negative below ground): ``(..., n)``."""
    return points_m[..., 2] - terrain.height(points_m[..., 0], points_m[..., 1])
