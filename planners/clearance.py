"""Terrain clearance along a polyline, between its samples as well as at them.

A path is judged by its samples (docs/algorithms.md, "The path"); between two samples it runs along
the straight segment joining them. :func:`segment_min_clearance_m` gives, for every segment, the
lowest height of the segment above the terrain:

* on a :class:`planners.terrain.GridTerrain` exactly: the segment is cut where it crosses a grid
  line; inside one cell the bilinear surface restricted to the segment is a quadratic in the
  segment's parameter, and so is the clearance (the segment's height is linear), whose minimum is
  at an end of the piece or at its vertex, from three evaluations of the surface itself;
* on a :class:`planners.terrain.GaussianPeaksTerrain` as a certified lower bound within
  :data:`PEAKS_TOLERANCE_M` of the true minimum: along a segment of horizontal length ``L`` the
  terrain's second derivative is bounded by ``sum_i |h_i| (2 / s_i^2) B(q_i)`` (``s_i`` the peak's
  smaller attenuation, ``q_i`` the least value of its exponent on the segment, ``B(q) = max(e^-q,
  2 max(q, 1) e^-max(q, 1))``, from ``d^2/ds^2 e^-q = e^-q ((dq/ds)^2 - d^2q/ds^2)`` and Cauchy-Schwarz),
  so the clearance is at least the chord through the two end clearances minus ``K t (1 - t)`` with
  ``K = M L^2 / 2``; segments whose bound is looser than the tolerance are halved until it is not;
* on any other object with ``height(x, y)``: the segments sampled every :data:`FALLBACK_STEP_M`.

:func:`polyline_clearance_m` folds the segments into a per-sample series (each sample the least of
its own clearance and its two segments' minima), the form the flyability checker judges.
"""

from __future__ import annotations

import numpy as np

from planners.terrain import GaussianPeaksTerrain, GridTerrain

PEAKS_TOLERANCE_M = 0.05  # a bound on peaks is at most this far below the true minimum
FALLBACK_STEP_M = 1.0
_MAX_HALVINGS = 40


def polyline_clearance_m(points_m: np.ndarray, terrain) -> np.ndarray:
    """Per sample ``(..., n)``: the sample's own clearance, lowered to a segment's minimum where the
    segment dips below both of its samples (terrain between them that neither shows).

    A segment whose lowest point is one of its ends changes nothing, so where the samples are dense
    enough to show the terrain the series is the samples' own clearance; a dip between two samples
    is given to both (the interval of a violation then spans the segment)."""
    points = np.asarray(points_m, dtype=float)
    own = points[..., 2] - terrain.height(points[..., 0], points[..., 1])
    if points.shape[-2] < 2:
        return own
    segments = segment_min_clearance_m(points, terrain)
    ends = np.minimum(own[..., :-1], own[..., 1:])
    dips = np.where(segments < ends - _resolution_m(terrain), segments, np.inf)
    out = own.copy()
    np.minimum(out[..., :-1], dips, out=out[..., :-1])
    np.minimum(out[..., 1:], dips, out=out[..., 1:])
    return out


def _resolution_m(terrain) -> float:
    """How far below the true minimum :func:`segment_min_clearance_m` may lie for this terrain."""
    if isinstance(terrain, GridTerrain):
        return 1e-9
    if isinstance(terrain, GaussianPeaksTerrain):
        return PEAKS_TOLERANCE_M
    return 0.0


def segment_min_clearance_m(points_m: np.ndarray, terrain) -> np.ndarray:
    """The lowest clearance of each segment between consecutive samples: ``(..., n, 3) -> (..., n-1)``."""
    points = np.asarray(points_m, dtype=float)
    a, b = points[..., :-1, :].reshape(-1, 3), points[..., 1:, :].reshape(-1, 3)
    if isinstance(terrain, GridTerrain):
        lowest = _grid_segments(a, b, terrain)
    elif isinstance(terrain, GaussianPeaksTerrain):
        lowest = _peaks_segments(a, b, terrain)
    else:
        lowest = _sampled_segments(a, b, terrain)
    return lowest.reshape(points.shape[:-2] + (points.shape[-2] - 1,))


# ------------------------------------------------------------------------------------------ grids


def _crossings(axis: np.ndarray, start: np.ndarray, end: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(segment, parameter t) of every crossing of the grid lines ``axis`` strictly inside each segment."""
    low, high = np.minimum(start, end), np.maximum(start, end)
    first = np.searchsorted(axis, low, side="right")
    last = np.searchsorted(axis, high, side="left")
    counts = np.maximum(last - first, 0)
    segment = np.repeat(np.arange(len(start)), counts)
    offsets = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    lines = axis[first[segment] + offsets]
    return segment, (lines - start[segment]) / (end[segment] - start[segment])


def _grid_segments(a: np.ndarray, b: np.ndarray, terrain: GridTerrain) -> np.ndarray:
    m = len(a)
    if m == 0:
        return np.empty(0)
    seg_x, t_x = _crossings(terrain.x_m, a[:, 0], b[:, 0])
    seg_y, t_y = _crossings(terrain.y_m, a[:, 1], b[:, 1])
    ends = np.arange(m)
    segment = np.concatenate([ends, ends, seg_x, seg_y])
    t = np.concatenate([np.zeros(m), np.ones(m), t_x, t_y])
    order = np.lexsort((t, segment))
    segment, t = segment[order], t[order]
    clear = _clearance_at(a, b, segment, t, terrain)
    same = segment[1:] == segment[:-1]  # consecutive breakpoints of one segment bound one piece
    lo, hi = np.flatnonzero(same), np.flatnonzero(same) + 1
    t_mid = 0.5 * (t[lo] + t[hi])
    mid = _clearance_at(a, b, segment[lo], t_mid, terrain)
    piece = _quadratic_min(clear[lo], mid, clear[hi])
    lowest = np.full(m, np.inf)
    np.minimum.at(lowest, segment, clear)
    np.minimum.at(lowest, segment[lo], piece)
    return lowest


def _clearance_at(a: np.ndarray, b: np.ndarray, segment: np.ndarray, t: np.ndarray, terrain) -> np.ndarray:
    p = a[segment] + t[:, None] * (b[segment] - a[segment])
    return p[:, 2] - terrain.height(p[:, 0], p[:, 1])


def _quadratic_min(c0: np.ndarray, c_mid: np.ndarray, c1: np.ndarray) -> np.ndarray:
    """The least value on [0, 1] of the quadratic through (0, c0), (1/2, c_mid), (1, c1)."""
    curvature = 2.0 * (c0 - 2.0 * c_mid + c1)  # the coefficient of tau^2
    slope = -3.0 * c0 + 4.0 * c_mid - c1
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = -slope / (2.0 * curvature)
        vertex = c0 + slope * tau + curvature * tau * tau
    inside = (curvature > 0) & (tau > 0) & (tau < 1)
    return np.minimum(np.minimum(c0, c1), np.where(inside, vertex, np.inf))


# ------------------------------------------------------------------------------------------ peaks


def _peaks_segments(a: np.ndarray, b: np.ndarray, terrain: GaussianPeaksTerrain) -> np.ndarray:
    """A lower bound of each segment's least clearance, within PEAKS_TOLERANCE_M of it.

    Pieces whose bound is within the tolerance of their ends' clearance are settled; the others are
    halved. A loose piece whose bound already lies above its segment's settled result cannot lower
    it and is dropped, so the work concentrates near the terrain."""
    m = len(a)
    lowest = np.full(m, np.inf)
    if m == 0:
        return lowest
    segment, p, q = np.arange(m), a, b
    c_p = a[:, 2] - terrain.height(a[:, 0], a[:, 1])
    c_q = b[:, 2] - terrain.height(b[:, 0], b[:, 1])
    for halving in range(_MAX_HALVINGS + 1):
        bound = _chord_bound(p, q, c_p, c_q, terrain)
        settled = (np.minimum(c_p, c_q) - bound <= PEAKS_TOLERANCE_M) | (halving == _MAX_HALVINGS)
        np.minimum.at(lowest, segment[settled], bound[settled])
        loose = ~settled & (bound < lowest[segment])
        if not loose.any():
            break
        segment, p, q, c_p, c_q = segment[loose], p[loose], q[loose], c_p[loose], c_q[loose]
        mid = 0.5 * (p + q)
        c_mid = mid[:, 2] - terrain.height(mid[:, 0], mid[:, 1])
        segment = np.concatenate([segment, segment])
        p, q = np.concatenate([p, mid]), np.concatenate([mid, q])
        c_p, c_q = np.concatenate([c_p, c_mid]), np.concatenate([c_mid, c_q])
    return lowest


def _chord_bound(p: np.ndarray, q: np.ndarray, c_p: np.ndarray, c_q: np.ndarray, terrain: GaussianPeaksTerrain) -> np.ndarray:
    """A lower bound of the clearance on each piece ``p -> q`` (module docstring)."""
    d = q[:, :2] - p[:, :2]
    length2 = np.einsum("ij,ij->i", d, d)
    k = 0.5 * _curvature_bound(p[:, :2], d, terrain) * length2
    # min over t of c_p + (c_q - c_p) t - k t (1 - t): a convex quadratic in t
    linear = c_q - c_p - k
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(-linear / (2.0 * k), 0.0, 1.0)
    t = np.where(k > 0, t, 0.0)
    return np.minimum(np.minimum(c_p, c_q), c_p + linear * t + k * t * t)


def _curvature_bound(origin: np.ndarray, direction: np.ndarray, terrain: GaussianPeaksTerrain) -> np.ndarray:
    """A bound of the terrain's second derivative along each piece ``origin + t direction``, t in [0, 1]."""
    peaks = terrain.peaks
    if len(peaks) == 0:
        return np.zeros(len(origin))
    xc, yc, h, sx, sy = peaks.T
    u = (origin[:, 0:1] - xc) / sx  # (pieces, peaks): the exponent q(t) = |u + t w|^2
    v = (origin[:, 1:2] - yc) / sy
    wu = direction[:, 0:1] / sx
    wv = direction[:, 1:2] / sy
    ww = wu * wu + wv * wv
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.clip(-(u * wu + v * wv) / ww, 0.0, 1.0)
    t = np.where(ww > 0, t, 0.0)
    q = (u + t * wu) ** 2 + (v + t * wv) ** 2
    q1 = np.maximum(q, 1.0)
    factor = np.maximum(np.exp(-q), 2.0 * q1 * np.exp(-q1))
    return (factor * (np.abs(h) * 2.0 / np.minimum(sx, sy) ** 2)).sum(axis=1)


# --------------------------------------------------------------------------------------- fallback


def _sampled_segments(a: np.ndarray, b: np.ndarray, terrain) -> np.ndarray:
    m = len(a)
    lowest = np.full(m, np.inf)
    if m == 0:
        return lowest
    length = np.hypot(*(b[:, :2] - a[:, :2]).T)
    steps = np.maximum(1, np.ceil(length / FALLBACK_STEP_M).astype(int))
    segment = np.repeat(np.arange(m), steps + 1)
    t = (np.arange(len(segment)) - np.repeat(np.cumsum(steps + 1) - (steps + 1), steps + 1)) / np.repeat(steps, steps + 1)
    np.minimum.at(lowest, segment, _clearance_at(a, b, segment, t, terrain))
    return lowest
