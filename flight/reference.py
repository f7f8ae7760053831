"""The path to fly as a function of arc length, and the aircraft's projection onto it.

A planned path arrives as dense spline samples ``(n, 3)`` whose spacing is not uniform in arc
length. We interpolate them with a cubic spline over the chord length, resample that spline
finely, re-parameterize by the (now accurate) arc length and keep a dense table
``s -> position, unit tangent, curvature, horizontal signed curvature, flight-path angle``; any
arc length is then a cheap linear interpolation into the table (vectorized over many ``s``).

Projection: the nearest table point inside a forward search window from the previous arc
length, refined on its segment. Searching forward only keeps the arc length monotone, so a path
that comes back near itself (a loop, an S) never makes the projection jump back.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicSpline

from flight import nearest
from flightworthy.arrays import frozen, readonly

_ADD_REDUCE = np.add.reduce


@dataclass(frozen=True)
class ReferencePoints:
    """The reference at several arc lengths (each array has the arc lengths' leading shape)."""

    s_m: np.ndarray
    position_m: np.ndarray  # (..., 3)
    tangent: np.ndarray  # (..., 3) unit
    curvature_per_m: np.ndarray  # 3-D curvature, >= 0
    horizontal_curvature_per_m: np.ndarray  # signed, positive turning left (CCW, course increasing)
    flight_path_rad: np.ndarray
    course_rad: np.ndarray


@dataclass(frozen=True)
class Projection:
    """Where the aircraft is relative to the path."""

    s_m: float
    lateral_m: float  # horizontal, positive left of the path
    vertical_m: float  # positive above the path
    distance_m: float  # 3-D distance to the projected point
    point_m: tuple[float, float, float]  # the projected point on the path


@dataclass(frozen=True)
class Reference:
    """Arc-length parameterized path, built by :func:`reference_from_samples`."""

    s_m: np.ndarray  # (m,) table arc lengths, uniform spacing
    position_m: np.ndarray  # (m, 3)
    tangent: np.ndarray  # (m, 3)
    curvature_per_m: np.ndarray  # (m,)
    horizontal_curvature_per_m: np.ndarray  # (m,)
    flight_path_rad: np.ndarray  # (m,)
    course_rad: np.ndarray  # (m,) unwrapped
    length_m: float = field(init=False)

    def __post_init__(self) -> None:
        for name in ("s_m", "position_m", "tangent", "curvature_per_m", "horizontal_curvature_per_m",
                     "flight_path_rad", "course_rad"):
            object.__setattr__(self, name, readonly(getattr(self, name)))
        object.__setattr__(self, "length_m", float(self.s_m[-1]))
        # All columns side by side, so that at() interpolates once instead of once per column.
        stacked = np.column_stack([self.position_m, self.tangent, self.curvature_per_m,
                                   self.horizontal_curvature_per_m, self.course_rad])
        object.__setattr__(self, "_stacked", frozen(stacked))
        # Each table segment as its lower row and its difference to the next: one gather per interpolation.
        segments = np.hstack([stacked[:-1], stacked[1:] - stacked[:-1]])
        object.__setattr__(self, "_segments", frozen(segments))
        object.__setattr__(self, "_spacing_m", float(self.s_m[1] - self.s_m[0]))
        # x, y and z of the table as contiguous rows: the projection's window scan runs on 1-D slices.
        object.__setattr__(self, "_xyz", frozen(np.ascontiguousarray(self.position_m.T)))
        # The table's points as Python floats for the projection's refinement (numpy on 3-vectors costs more).
        object.__setattr__(self, "_table", self.position_m.tolist())
        object.__setattr__(self, "_tangents", self.tangent.tolist())  # tangent_at's rows, as Python floats

    def _compiled(self):
        """``(library, x, y, z, table, segments)``: :mod:`flight.nearest` and the addresses of this table's
        arrays (kept alive by this reference), or None without a compiler."""
        return self._nearest or None

    @functools.cached_property
    def _nearest(self):
        """:meth:`_compiled`'s tuple, found on first use; False without a compiler."""
        lib = nearest.library()
        return False if lib is None else (lib, self._xyz[0].ctypes.data, self._xyz[1].ctypes.data,
                                          self._xyz[2].ctypes.data, self.position_m.ctypes.data,
                                          self._segments.ctypes.data)

    def compiled_tables(self) -> tuple[int, int, int, int, int] | None:
        """The addresses of the table's arrays as :mod:`flight.nearest`'s C code reads them (x, y and z
        rows, positions ``(m, 3)``, segments ``(m - 1, 18)``), or None without a compiler; valid while
        this reference lives."""
        c = self._compiled()
        return None if c is None else c[1:]

    @property
    def spacing_m(self) -> float:
        """The table's arc-length spacing."""
        return self._spacing_m

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_nearest", None)  # a library handle and addresses: found again where it is unpickled
        return state

    @property
    def start_m(self) -> np.ndarray:
        return self.position_m[0]

    @property
    def goal_m(self) -> np.ndarray:
        return self.position_m[-1]

    def at(self, s_m) -> ReferencePoints:
        """The reference at arc lengths ``s_m`` (clamped to ``[0, length]``)."""
        if isinstance(s_m, (float, int)):
            return self._at_scalar(float(s_m))
        s = np.clip(np.asarray(s_m, dtype=float), 0.0, self.length_m)
        row = self.rows_at(s)
        tangent = row[..., 3:6]
        tangent = tangent / np.linalg.norm(tangent, axis=-1, keepdims=True)
        return ReferencePoints(
            s_m=s, position_m=row[..., 0:3], tangent=tangent, curvature_per_m=row[..., 6],
            horizontal_curvature_per_m=row[..., 7],
            flight_path_rad=np.arcsin(np.clip(tangent[..., 2], -1.0, 1.0)), course_rad=row[..., 8],
        )

    def rows_at(self, s_m: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """The table's columns (position, raw tangent, curvature, horizontal curvature, course) at
        arc lengths ``s_m`` already inside ``[0, length]``, linearly interpolated: ``(..., 9)``.

        The cheap core of :meth:`at` for callers that need only some columns (the NMPC's horizon,
        which passes ``out``, a C-contiguous ``(k, 9)`` array for a 1-D ``s_m`` of floats, written in place).
        """
        c = self._compiled()
        if out is not None and c is not None and out.flags.c_contiguous and s_m.flags.c_contiguous \
                and out.dtype == s_m.dtype == np.float64 and out.shape == (len(s_m), 9):  # in C (flight.nearest)
            c[0].fw_rows_at(c[5], len(self._table), self._spacing_m, s_m.ctypes.data, len(s_m),
                            out.ctypes.data)
            return out
        if out is not None:
            out[:] = self.rows_at(s_m)
            return out
        u = s_m / self._spacing_m
        i = np.minimum(u.astype(int), len(self.s_m) - 2)  # u >= 0, so truncation is the floor
        segment = self._segments.take(i, axis=0)  # take: a third of fancy indexing's cost on a few rows
        return segment[..., :9] + segment[..., 9:] * (u - i)[..., None]  # every column in one interpolation

    def tangent_at(self, s_m: float) -> tuple[float, float, float]:
        """The unit tangent at one arc length (clamped), on plain floats: the same numbers as ``at(s_m).tangent``."""
        s = min(max(s_m, 0.0), self.length_m)
        u = s / self._spacing_m
        i = min(int(u), len(self.s_m) - 2)
        f = u - i
        (ax, ay, az), (bx, by, bz) = self._tangents[i], self._tangents[i + 1]
        tx, ty, tz = ax + (bx - ax) * f, ay + (by - ay) * f, az + (bz - az) * f
        norm = math.sqrt(tx * tx + ty * ty + tz * tz)
        return tx / norm, ty / norm, tz / norm

    def _at_scalar(self, s_m: float) -> ReferencePoints:
        # at() for one arc length on plain floats: numpy costs microseconds per call on 0-d arrays,
        # and the controllers ask for one point at every control step.
        s = min(max(s_m, 0.0), self.length_m)
        u = s / self._spacing_m
        i = min(int(u), len(self.s_m) - 2)
        f = u - i
        lower, upper = self._stacked[i:i + 2].tolist()
        row = [a + (b - a) * f for a, b in zip(lower, upper)]
        norm = math.sqrt(row[3] * row[3] + row[4] * row[4] + row[5] * row[5])
        tangent = np.array(row[3:6]) / norm
        return ReferencePoints(
            s_m=np.float64(s), position_m=np.array(row[0:3]), tangent=tangent,
            curvature_per_m=np.float64(row[6]), horizontal_curvature_per_m=np.float64(row[7]),
            flight_path_rad=np.float64(math.asin(min(max(float(tangent[2]), -1.0), 1.0))),
            course_rad=np.float64(row[8]),
        )

    def project(self, position_m, s_prev_m: float = 0.0, window_m: float | None = None) -> Projection:
        """Nearest point of the path at arc length in ``[s_prev, s_prev + window]`` (whole path if None)."""
        xyz, s = self._project(position_m, s_prev_m, window_m)
        return self._offsets(xyz, s, self._spacing_m)

    def project_s(self, position_m, s_prev_m: float = 0.0, window_m: float | None = None) -> float:
        """The arc length of :meth:`project` alone (a controller's step needs no offsets)."""
        return self._project(position_m, s_prev_m, window_m)[1]

    def project_sequence_s(self, positions_m: np.ndarray, s_prev_m: float, window_m: float) -> np.ndarray:
        """The arc lengths of :meth:`project_s` called row after row, each from the one before.

        ``s[i] = project_s(positions_m[i], s[i - 1], window_m)`` with ``s[-1] = s_prev_m``: the same
        numbers, in one call of the compiled search (:mod:`flight.nearest`), else row by row.
        """
        positions = np.ascontiguousarray(positions_m, dtype=float).reshape(-1, 3)
        c = self._compiled()
        if c is not None:  # one projection per row, in C (flight.nearest)
            lib, x, y, z, table, _ = c
            out = np.empty(len(positions))
            lib.fw_project_sequence(x, y, z, table, len(self._table), self._spacing_m, positions.ctypes.data,
                                    len(positions), float(s_prev_m), float(window_m), out.ctypes.data)
            return out
        return self._project_one_by_one(positions, s_prev_m, window_m)

    def _project_one_by_one(self, positions: np.ndarray, s_prev_m: float, window_m: float) -> np.ndarray:
        out, s = np.empty(len(positions)), float(s_prev_m)
        for i, p in enumerate(positions.tolist()):
            s = out[i] = self._project(p, s, window_m)[1]
        return out

    def offsets(self, positions_m: np.ndarray, s_m: np.ndarray) -> dict[str, np.ndarray]:
        """:class:`Projection`'s offsets for many positions at their arc lengths, vectorized.

        Keys ``distance_m``, ``lateral_m``, ``vertical_m`` and ``point_m`` ``(k, 3)``: the arithmetic of
        :meth:`project` on arrays.
        """
        p = np.asarray(positions_m, dtype=float).reshape(-1, 3)
        u = np.minimum(np.maximum(np.asarray(s_m, dtype=float), 0.0), self.length_m) / self._spacing_m
        i = np.minimum(u.astype(int), len(self.s_m) - 2)
        f = (u - i)[:, None]
        segment = self._segments[i]
        point = segment[:, 0:3] + f * segment[:, 9:12]
        tangent_xy = segment[:, 3:5] + f * segment[:, 12:14]
        e = p - point
        norm = np.hypot(tangent_xy[:, 0], tangent_xy[:, 1])
        flat = norm <= 1e-9
        lateral = (tangent_xy[:, 0] * e[:, 1] - tangent_xy[:, 1] * e[:, 0]) / np.where(flat, 1.0, norm)
        lateral = np.where(flat, np.hypot(e[:, 0], e[:, 1]), lateral)
        distance = np.sqrt(e[:, 0] * e[:, 0] + e[:, 1] * e[:, 1] + e[:, 2] * e[:, 2])
        return {"distance_m": distance, "lateral_m": lateral, "vertical_m": e[:, 2], "point_m": point}

    def _project(self, position_m, s_prev_m: float, window_m: float | None) -> tuple[list, float]:
        c = self._compiled()
        if c is not None:  # the same search in C (flight.nearest)
            lib, x, y, z, table, _ = c
            px, py, pz = xyz = [float(v) for v in position_m]
            s = lib.fw_project(x, y, z, table, len(self._table), self._spacing_m, px, py, pz, float(s_prev_m),
                               0.0 if window_m is None else float(window_m), window_m is not None)
            return xyz, s
        column = np.array(position_m, dtype=float).reshape(3, 1)
        xyz = column.ravel().tolist()
        n = len(self.s_m)
        ds = self._spacing_m
        lo = min(max(int(s_prev_m / ds), 0), n - 1)
        hi = n if window_m is None else min(n, lo + int(window_m / ds) + 3)
        d = np.subtract(self._xyz[:, lo:hi], column)
        np.multiply(d, d, out=d)
        # Squared distances: a reduction over the three rows adds them in the order x, y, z; the
        # method and the ufunc's reduce, not the wrappers, which cost more than the scan here.
        j = lo + int(_ADD_REDUCE(d, axis=0).argmin())
        s = self._refine(xyz, j, ds)
        if window_m is not None:
            s = max(s, float(s_prev_m))
        return xyz, s

    def _refine(self, p: list, j: int, ds: float) -> float:
        # Project onto the two segments next to the nearest table point; keep the closer foot.
        # Plain floats: this runs at every control and log step, where numpy on 3-vectors costs more.
        table = self._table
        n = len(table)
        px, py, pz = p
        best_s, best_d = j * ds, math.inf
        for a in (j - 1, j):
            if a < 0 or a + 1 >= n:
                continue
            (ax, ay, az), (bx, by, bz) = table[a], table[a + 1]
            sx, sy, sz = bx - ax, by - ay, bz - az
            rx, ry, rz = px - ax, py - ay, pz - az
            t = min(max((sx * rx + sy * ry + sz * rz) / (sx * sx + sy * sy + sz * sz), 0.0), 1.0)
            fx, fy, fz = rx - t * sx, ry - t * sy, rz - t * sz
            d = fx * fx + fy * fy + fz * fz
            if d < best_d:
                best_s, best_d = (a + t) * ds, d
        return best_s

    def _offsets(self, p: list, s: float, ds: float) -> Projection:
        # Scalar interpolation on plain floats (this runs every control and log step).
        u = min(max(s, 0.0), self.length_m) / ds
        i = min(int(u), len(self.s_m) - 2)
        f = u - i
        ax, ay, az, tax, tay, _, _, _, _, dx, dy, dz, dtx, dty = self._segments[i, :14].tolist()
        point = (ax + f * dx, ay + f * dy, az + f * dz)
        tx, ty = tax + f * dtx, tay + f * dty
        ex, ey, ez = p[0] - point[0], p[1] - point[1], p[2] - point[2]
        norm = math.hypot(tx, ty)
        lateral = (tx * ey - ty * ex) / norm if norm > 1e-9 else math.hypot(ex, ey)
        return Projection(s_m=float(s), lateral_m=float(lateral), vertical_m=float(ez),
                          distance_m=math.sqrt(ex * ex + ey * ey + ez * ez), point_m=point)


MIN_LEG_M = 0.05  # samples closer than this to the last kept one are merged (a spline knot 1 um long kinks)


def distinct_samples(samples_m, min_leg_m: float = MIN_LEG_M) -> np.ndarray:
    """The samples without those closer than ``min_leg_m`` to the previous kept one (ValueError if < 2 remain).

    ``len(samples) - len(distinct_samples(samples))`` samples were merged.
    """
    points = np.asarray(samples_m, dtype=float)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"samples_m must have shape (n, 3), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("samples_m holds non-finite values")
    if len(points) >= 2 and np.all(np.linalg.norm(np.diff(points, axis=0), axis=1) >= min_leg_m):
        return points  # the usual case, without the loop
    keep, last = [0], points[0]
    for i in range(1, len(points)):  # sequential: a run of tiny steps may add up to a real leg
        if float(np.linalg.norm(points[i] - last)) >= min_leg_m:
            keep.append(i)
            last = points[i]
    if len(keep) < 2:
        raise ValueError(f"a reference needs at least two distinct samples ({min_leg_m:g} m apart), "
                         f"got {len(points)} samples within {min_leg_m:g} m of the first")
    return points[keep]


def reference_from_samples(samples_m, *, spacing_m: float = 0.5) -> Reference:
    """Build the arc-length reference from path samples ``(n, 3)`` (at least 2 distinct points).

    Samples closer than :data:`MIN_LEG_M` to the previous one are merged (:func:`distinct_samples`);
    the rest are interpolated by a not-a-knot cubic spline over chord length (2 points give a
    straight line), resampled at about ``spacing_m / 4``, and tabulated every ``spacing_m`` of arc.
    """
    points = distinct_samples(samples_m)
    chord = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points, axis=0), axis=1))])
    spline = CubicSpline(chord, points, bc_type="not-a-knot" if len(points) > 3 else "natural")
    fine_u = np.linspace(0.0, chord[-1], max(int(np.ceil(4 * chord[-1] / spacing_m)) + 1, 9))
    fine = spline(fine_u)
    fine_s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(fine, axis=0), axis=1))])
    n_table = max(int(np.ceil(fine_s[-1] / spacing_m)) + 1, 3)
    s = np.linspace(0.0, fine_s[-1], n_table)
    u = np.interp(s, fine_s, fine_u)
    d1, d2 = spline(u, 1), spline(u, 2)
    speed = np.linalg.norm(d1, axis=1)
    tangent = d1 / speed[:, None]
    curvature = np.linalg.norm(np.cross(d1, d2), axis=1) / speed**3
    horizontal_speed_sq = d1[:, 0] ** 2 + d1[:, 1] ** 2
    horizontal_curvature = (d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.maximum(horizontal_speed_sq, 1e-12) ** 1.5
    return Reference(
        s_m=s, position_m=spline(u), tangent=tangent, curvature_per_m=curvature,
        horizontal_curvature_per_m=horizontal_curvature,
        flight_path_rad=np.arcsin(np.clip(tangent[:, 2], -1.0, 1.0)),
        course_rad=np.unwrap(np.arctan2(tangent[:, 1], tangent[:, 0])),
    )
