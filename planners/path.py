"""Paths: start, ``k`` inner waypoints and goal joined by a cubic spline sampled at ``n`` points.

The spline runs over a fixed, uniform parameter ``u`` in [0, 1] with the waypoints at
``u_j = j / (k + 1)`` and MATLAB's ``spline`` end condition (not-a-knot), the reading of the IPSO
paper's "cubic spline interpolation" (its experiments ran in MATLAB). With the knots fixed, the
samples are linear in the waypoints, so the spline is a basis matrix ``B`` (n, k+2) and a whole
population of paths is sampled by one matrix product; its first and second derivatives with
respect to ``u`` come from the analytic derivative matrices ``B1`` and ``B2`` (no finite
differences).

Decision vector of a path: the inner waypoints flattened, ``[x1, y1, z1, x2, y2, z2, ...]``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import BSpline, CubicSpline

from flightworthy.arrays import readonly as _readonly
from planners.geometry import arc_length


@dataclass(frozen=True)
class Path:
    """A sampled path: its waypoints, dense samples and their derivatives with respect to ``u``."""

    waypoints_m: np.ndarray  # (k + 2, 3): start, inner waypoints, goal
    samples_m: np.ndarray  # (n, 3)
    d1_m: np.ndarray  # (n, 3) d samples / du
    d2_m: np.ndarray  # (n, 3) d^2 samples / du^2
    length_m: float = field(init=False)

    def __post_init__(self) -> None:
        for name in ("waypoints_m", "samples_m", "d1_m", "d2_m"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        object.__setattr__(self, "length_m", float(arc_length(self.samples_m)))


@dataclass(frozen=True)
class PathSamples:
    """Samples and derivatives of a population of paths: each array is ``(P, n, 3)``."""

    points_m: np.ndarray
    d1_m: np.ndarray
    d2_m: np.ndarray


@dataclass(frozen=True)
class SplineBasis:
    """Fixed not-a-knot cubic-spline basis for ``k`` inner waypoints sampled at ``n`` points."""

    inner_waypoints: int = 4
    samples: int = 100
    B0: np.ndarray = field(init=False, repr=False)
    B1: np.ndarray = field(init=False, repr=False)
    B2: np.ndarray = field(init=False, repr=False)
    # [B0; B1; B2] stacked (3n, k+2): samples and both derivatives in one matrix product.
    _stacked: np.ndarray = field(init=False, repr=False, compare=False)
    _B0_T: np.ndarray = field(init=False, repr=False, compare=False)
    _interior_derivatives_T: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.inner_waypoints < 0:
            raise ValueError("inner_waypoints must be >= 0")
        if self.samples < 3:
            raise ValueError("samples must be >= 3")
        knots = np.linspace(0.0, 1.0, self.inner_waypoints + 2)
        u = np.linspace(0.0, 1.0, self.samples)
        # Interpolating the identity gives, column by column, each waypoint's basis function.
        spline = CubicSpline(knots, np.eye(len(knots)), bc_type="not-a-knot")
        for name, order in (("B0", 0), ("B1", 1), ("B2", 2)):
            object.__setattr__(self, name, _readonly(spline(u, order)))
        stacked = np.concatenate([self.B0, self.B1, self.B2], axis=0)
        object.__setattr__(self, "_stacked", _readonly(stacked))
        # Transposed bases for the coordinate-by-coordinate products: B0^T (k+2, n), and B1^T, B2^T
        # at the interior samples only (2, k+2, n-2), where the fitness needs the derivatives.
        object.__setattr__(self, "_B0_T", _readonly(np.ascontiguousarray(self.B0.T)))
        interior = np.stack([self.B1[1:-1].T, self.B2[1:-1].T])
        object.__setattr__(self, "_interior_derivatives_T", _readonly(interior))

    @property
    def dimension(self) -> int:
        """Length of the decision vector (3 coordinates per inner waypoint)."""
        return 3 * self.inner_waypoints

    def control_points(self, X: np.ndarray, start_m, goal_m) -> np.ndarray:
        """Decision vectors ``(P, 3k)`` -> waypoints ``(P, k+2, 3)`` with start and goal added."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        inner = X.reshape(X.shape[0], self.inner_waypoints, 3)
        ends = np.broadcast_to(np.asarray(start_m, float), (X.shape[0], 1, 3))
        goal = np.broadcast_to(np.asarray(goal_m, float), (X.shape[0], 1, 3))
        return np.concatenate([ends, inner, goal], axis=1)

    def sample(self, X: np.ndarray, start_m, goal_m) -> PathSamples:
        """Sample a population of paths (samples and derivatives in one matrix product)."""
        controls = self.control_points(X, start_m, goal_m)
        n = self.samples
        stacked = np.matmul(self._stacked, controls)  # (P, 3n, 3)
        return PathSamples(points_m=stacked[:, :n], d1_m=stacked[:, n : 2 * n], d2_m=stacked[:, 2 * n :])

    def points_and_interior_derivatives(self, X: np.ndarray, start_m, goal_m) -> tuple[np.ndarray, np.ndarray]:
        """What the population fitness needs, each coordinate a contiguous ``(P, m)`` array.

        Returns the points ``(3 coords, P, n)`` and the first and second derivatives at the interior
        samples ``(2 orders, 3 coords, P, n-2)``; two matrix products ``(3P, k+2) @ (k+2, m)``.
        """
        controls = self._controls_by_coordinate(X, start_m, goal_m)
        P, n = controls.shape[0] // 3, self.samples
        points = (controls @ self._B0_T).reshape(3, P, n)
        derivatives = np.matmul(controls, self._interior_derivatives_T).reshape(2, 3, P, n - 2)
        return points, derivatives

    def _controls_by_coordinate(self, X: np.ndarray, start_m, goal_m) -> np.ndarray:
        """Waypoints of the population as ``(3P, k+2)``: rows ``[coord, path]``, start and goal added."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        P, k = X.shape[0], self.inner_waypoints
        controls = np.empty((3, P, k + 2))
        controls[:, :, 0] = np.asarray(start_m, dtype=float)[:, None]
        controls[:, :, -1] = np.asarray(goal_m, dtype=float)[:, None]
        controls[:, :, 1:-1] = X.reshape(P, k, 3).transpose(2, 0, 1)
        return controls.reshape(3 * P, k + 2)

    def path(self, x: np.ndarray, start_m, goal_m) -> Path:
        """The :class:`Path` of one decision vector."""
        controls = self.control_points(x, start_m, goal_m)[0]
        return Path(
            waypoints_m=controls,
            samples_m=self.B0 @ controls,
            d1_m=self.B1 @ controls,
            d2_m=self.B2 @ controls,
        )


@dataclass(frozen=True)
class BSplineBasis:
    """A clamped, uniform cubic B-spline with ``k`` inner control points sampled at ``n`` points of ``u`` in [0, 1].

    The refinement's path form (:mod:`planners.refine`): its first and last control points are the
    start and the goal (a clamped B-spline passes through both); each sample depends on four
    neighbouring control points only (de Boor, *A Practical Guide to Splines*, 1978, ch. IX), so the
    basis matrices are sparse and a path of many control points (a spiral, a long route) costs the
    NLP about what one of few does. The inner control points are not on the curve. Same interface as
    :class:`SplineBasis` where the refinement uses it (``B0``, ``B1``, ``B2``, ``path``).
    """

    inner_waypoints: int = 8
    samples: int = 100
    B0: np.ndarray = field(init=False, repr=False)
    B1: np.ndarray = field(init=False, repr=False)
    B2: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        if self.inner_waypoints < 2:
            raise ValueError("a cubic B-spline basis needs inner_waypoints >= 2")
        if self.samples < 3:
            raise ValueError("samples must be >= 3")
        knots = np.concatenate([np.zeros(4), np.linspace(0.0, 1.0, self.inner_waypoints)[1:-1], np.ones(4)])
        spline = BSpline(knots, np.eye(self.inner_waypoints + 2), 3)
        u = np.linspace(0.0, 1.0, self.samples)
        for name, order in (("B0", 0), ("B1", 1), ("B2", 2)):
            matrix = spline(u, order)
            matrix[np.abs(matrix) < 1e-14] = 0.0  # outside a control point's four spans: structurally zero
            object.__setattr__(self, name, _readonly(matrix))

    @property
    def dimension(self) -> int:
        return 3 * self.inner_waypoints

    def path(self, x: np.ndarray, start_m, goal_m) -> Path:
        """The :class:`Path` of inner control points ``x`` (flattened ``[x1, y1, z1, ...]``)."""
        inner = np.asarray(x, dtype=float).reshape(self.inner_waypoints, 3)
        controls = np.vstack([np.asarray(start_m, float), inner, np.asarray(goal_m, float)])
        return Path(waypoints_m=controls, samples_m=self.B0 @ controls, d1_m=self.B1 @ controls, d2_m=self.B2 @ controls)


def _samples_on(basis_class, least_points: int, path: Path, atol_m: float) -> bool:
    """Whether ``path``'s samples are ``basis_class``'s curve through (or on) its waypoints at uniform parameter."""
    points, samples = path.waypoints_m, path.samples_m
    if len(points) < least_points or len(samples) < 3:
        return False
    basis = basis_class(len(points) - 2, len(samples))
    return bool(np.allclose(basis.B0 @ points, samples, rtol=0.0, atol=atol_m))


def is_bspline_path(path: Path, atol_m: float = 1e-6) -> bool:
    """Whether ``path``'s samples are its control points' :class:`BSplineBasis` curve at uniform parameter."""
    return _samples_on(BSplineBasis, 4, path, atol_m)


def is_spline_path(path: Path, atol_m: float = 1e-6) -> bool:
    """Whether ``path``'s samples are its waypoints' spline sampled at uniform parameter (the planners' own form)."""
    return _samples_on(SplineBasis, 2, path, atol_m)


def resample(path: Path, spacing_m: float, *, max_samples: int) -> Path:
    """``path`` with no two neighbouring samples more than ``spacing_m`` apart (never fewer samples than it has).

    A spline path (:func:`is_spline_path`, or a refined B-spline path, :func:`is_bspline_path`) is
    sampled from its own spline at uniform parameter, with exact derivatives: ``n`` is set by the spline's largest speed ``|dr/du|``, so the widest gap is at
    most ``spacing_m``. Any other path (a reference planner's) is resampled uniformly in arc length
    through a not-a-knot cubic spline of its samples; one whose gaps are already short enough is kept.
    At most ``max_samples`` samples: a path too long for that is sampled as densely as they allow.
    """
    n = len(path.samples_m)
    kind = SplineBasis if is_spline_path(path) else BSplineBasis if is_bspline_path(path) else None
    if kind is not None:
        probe = kind(len(path.waypoints_m) - 2, max(4 * n, 2000))
        top_speed = float(np.max(np.linalg.norm(probe.B1 @ path.waypoints_m, axis=1)))
        wanted = min(max(int(np.ceil(top_speed / spacing_m)) + 1, n), max_samples)
        if wanted == n:
            return path
        basis = kind(len(path.waypoints_m) - 2, wanted)
        return Path(waypoints_m=path.waypoints_m, samples_m=basis.B0 @ path.waypoints_m,
                    d1_m=basis.B1 @ path.waypoints_m, d2_m=basis.B2 @ path.waypoints_m)
    gaps = np.linalg.norm(np.diff(path.samples_m, axis=0), axis=1)
    if gaps.max(initial=0.0) <= spacing_m:
        return path
    keep = np.concatenate([[True], gaps > 0])  # repeated samples have no chord length of their own
    points = path.samples_m[keep]
    s = np.concatenate([[0.0], np.cumsum(gaps[gaps > 0])])
    wanted = min(max(int(np.ceil(s[-1] / spacing_m)) + 1, n), max_samples)
    spline = CubicSpline(s, points, axis=0, bc_type="not-a-knot")
    at = np.linspace(0.0, s[-1], wanted)
    return Path(waypoints_m=path.waypoints_m, samples_m=spline(at), d1_m=spline(at, 1), d2_m=spline(at, 2))
