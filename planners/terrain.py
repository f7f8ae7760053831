"""Terrain models in local ENU metres (x east, y north, z up above the terrain datum).

Two kinds share one small interface (:class:`flightworthy.protocols.Terrain`: ``height``, ``max_height_m``,
``x_bounds_m``, ``y_bounds_m``):

* :class:`GaussianPeaksTerrain` -- the superposition of Gaussian peaks of the IPSO paper, §1.1:
  ``z(x, y) = sum_i h_i exp(-((x - x_i)/xs_i)^2 - ((y - y_i)/ys_i)^2)``.
* :class:`GridTerrain` -- a real elevation grid with bilinear interpolation (loaded from an ESRI
  ASCII grid or an ``.npz`` by :mod:`planners.dem`, from any GDAL raster by :mod:`planners.raster`),
  optionally geo-referenced (:mod:`planners.georef`).

Outside the map, heights are those of the nearest edge (grids) or of the formula (peaks); the
planner's bounds keep waypoints inside the map, but spline samples may overshoot slightly.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np

from flightworthy.arrays import readonly as _readonly
from planners.georef import GeoReference


@dataclass(frozen=True)
class GaussianPeaksTerrain:
    """Superposition of Gaussian peaks over a rectangular map ``[0, size_x] x [0, size_y]``.

    ``peaks`` has one row per peak: ``(x_m, y_m, h_m, sx_m, sy_m)`` (centre, height and the two
    attenuation coefficients of the paper's formula).
    """

    size_m: tuple[float, float]
    peaks: np.ndarray
    max_height_m: float = field(init=False)
    # The exponent's coefficients per peak (peaks, 5), derived from ``peaks`` once.
    _coefficients: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        peaks = _readonly(np.reshape(self.peaks, (-1, 5)))
        if np.any(peaks[:, 3:5] <= 0):
            raise ValueError("peak slopes sx_m and sy_m must be positive")
        object.__setattr__(self, "peaks", peaks)
        xc, yc, _, sx, sy = peaks.T
        ax, ay = 1.0 / sx**2, 1.0 / sy**2
        coefficients = np.stack([-ax, 2 * xc * ax, -ay, 2 * yc * ay, -(xc**2) * ax - (yc**2) * ay], axis=1)
        object.__setattr__(self, "_coefficients", _readonly(coefficients))
        object.__setattr__(self, "size_m", (float(self.size_m[0]), float(self.size_m[1])))
        object.__setattr__(self, "max_height_m", self._grid_max())

    @property
    def x_bounds_m(self) -> tuple[float, float]:
        return (0.0, self.size_m[0])

    @property
    def y_bounds_m(self) -> tuple[float, float]:
        return (0.0, self.size_m[1])

    def height(self, x_m, y_m) -> np.ndarray:
        """Terrain height at ``(x_m, y_m)``; inputs broadcast, output has their shape."""
        x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
        if x.shape != y.shape:
            x, y = np.broadcast_arrays(x, y)
        shape = x.shape
        # The exponent -((x - xc)/sx)^2 - ((y - yc)/sy)^2 expanded in powers of x and y is one
        # matrix product (peaks, 5) @ (5, N): the population fitness calls this on (P, n) points,
        # where elementwise temporaries of shape (P, n, peaks) cost more than the exp itself.
        # Features are written row by row into one (5, N) array (contiguous rows, no np.stack).
        features = np.empty((5, x.size))
        features[1].reshape(shape)[...] = x
        features[3].reshape(shape)[...] = y
        np.multiply(features[1], features[1], out=features[0])
        np.multiply(features[3], features[3], out=features[2])
        features[4] = 1.0
        exponent = self._coefficients @ features
        if exponent.max(initial=-np.inf) > 0.0:  # a read-only scan is cheaper than clamping everywhere
            np.minimum(exponent, 0.0, out=exponent)  # rounding must never lift a peak above h
        np.exp(exponent, out=exponent)
        return (self.peaks[:, 2] @ exponent).reshape(shape)

    def any_below(self, x_m, y_m, z_m) -> np.ndarray:
        """Whether any point of each row is strictly below the terrain: ``(..., n) -> (...)``.

        The same booleans as ``np.any(z_m < self.height(x_m, y_m), axis=-1)``, which is what the
        path fitness's collision test needs, at a fraction of its cost: per-cell lower and upper
        bounds of the height (with a margin far above the rounding of :meth:`height`) settle most
        points with two table look-ups; :meth:`height` itself is evaluated only at the points that
        no bound settles and only in rows without a certain hit. (Its matrix products round the
        last bit differently for different batch sizes, so a point within ~1e-14 relative of the
        surface may be judged as a different batch would judge it; no coarser difference.)
        """
        x, y, z = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float), np.asarray(z_m, dtype=float)
        if not x.shape == y.shape == z.shape:
            x, y, z = np.broadcast_arrays(x, y, z)
        shape = x.shape
        if x.size == 0:  # no points: no row has one below the terrain
            return np.zeros(shape[:-1], dtype=bool)
        rows = math.prod(shape[:-1])  # not np.prod: its wrapper costs more than the whole look-up of a small batch
        x, y, z = x.reshape(rows, -1), y.reshape(rows, -1), z.reshape(rows, -1)
        lower, upper = self._cell_bounds.lookup(x, y)
        hit = (z < lower).any(axis=-1)
        # In a row without a certain hit every point has z >= lower (a NaN z is below no upper
        # bound), so the unsettled points of those rows are just the ones below the upper bound.
        unsure = z < upper
        unsure[hit] = False  # rows already hit need no exact height
        index = unsure.reshape(-1).nonzero()[0]
        if index.size:
            below = z.reshape(-1)[index] < self.height(x.reshape(-1)[index], y.reshape(-1)[index])
            hit[index[below] // x.shape[1]] = True
        return hit.reshape(shape[:-1])

    @functools.cached_property
    def _cell_bounds(self) -> _CellHeightBounds:
        """Per-cell height bounds for :meth:`any_below`, built on first use (not pickled: rebuilt cheaply)."""
        return _CellHeightBounds.of(self)

    def __getstate__(self):
        state = dict(self.__dict__)
        state.pop("_cell_bounds", None)  # a cache of up to a few MB: rebuilt where it is used
        return state

    def _grid_max(self) -> float:
        # The maximum of a sum of peaks is not at a centre when peaks overlap: sample a fine grid
        # and include the centres, then refine locally.
        if len(self.peaks) == 0:
            return 0.0
        gx = np.linspace(0.0, self.size_m[0], 201)
        gy = np.linspace(0.0, self.size_m[1], 201)
        xx, yy = np.meshgrid(gx, gy)
        candidates_x = np.concatenate([xx.ravel(), self.peaks[:, 0]])
        candidates_y = np.concatenate([yy.ravel(), self.peaks[:, 1]])
        z = self.height(candidates_x, candidates_y)
        best = int(np.argmax(z))
        return float(max(z[best], self._refine_max(candidates_x[best], candidates_y[best])))

    def _refine_max(self, x0: float, y0: float) -> float:
        from scipy.optimize import minimize  # noqa: PLC0415 (scipy.optimize only for a DEM-free refinement)

        result = minimize(lambda p: -float(self.height(p[0], p[1])), x0=[x0, y0], method="Nelder-Mead")
        x, y = np.clip(result.x, [0.0, 0.0], self.size_m)
        return float(self.height(x, y))


@dataclass(frozen=True)
class _CellHeightBounds:
    """Lower and upper bounds of a :class:`GaussianPeaksTerrain`'s height on a grid of cells.

    The grid covers the map and half its size again on every side; a ring of cells around it
    (and any NaN or infinite coordinate) has the bounds ``-inf, +inf``, i.e. "not settled". In a
    cell ``[x0, x1] x [y0, y1]`` each peak's factor ``exp(-((x - xc)/sx)^2 - ((y - yc)/sy)^2)``
    is the product of an x and a y factor, each largest at the point of the cell nearest to the
    centre and smallest at the farthest one, so the bounds are two small matrix products.
    """

    origin_m: tuple[float, float]
    inverse_cell_m: tuple[float, float]
    cells: int  # per axis, ring included
    lower_m: np.ndarray  # (cells * cells,) row-major over (y cell, x cell)
    upper_m: np.ndarray

    # Inner cells per axis: ~1 paper unit on the paper's map; two 0.3 MB tables stay in the L2
    # cache (384 cells settle a few more points but the look-ups miss the cache: slower overall).
    CELLS_PER_AXIS = 192
    MARGIN = 0.5  # grid extent beyond the map on each side, in map sizes (spline overshoot)

    @classmethod
    def of(cls, terrain: GaussianPeaksTerrain) -> _CellHeightBounds:
        inner = cls.CELLS_PER_AXIS
        size_x, size_y = terrain.size_m
        origin = (-cls.MARGIN * size_x, -cls.MARGIN * size_y)
        cell = ((1 + 2 * cls.MARGIN) * size_x / inner, (1 + 2 * cls.MARGIN) * size_y / inner)
        xc, yc, h, sx, sy = terrain.peaks.T
        near_x, far_x = _cell_factors(origin[0], cell[0], inner, xc, sx)
        near_y, far_y = _cell_factors(origin[1], cell[1], inner, yc, sy)
        rising, falling = np.maximum(h, 0.0), np.minimum(h, 0.0)
        upper = (near_y * rising) @ near_x.T + (far_y * falling) @ far_x.T
        lower = (far_y * rising) @ far_x.T + (near_y * falling) @ near_x.T
        # height() rounds its exponent (expanded in powers of x and y) relative to its largest
        # term, ~ ((|x| + |xc|) / s)^2; 1e-10 of that dwarfs the rounding (~1e-15 of it)
        reach = 2.0 * (1 + cls.MARGIN) * max(size_x, size_y) + np.abs(terrain.peaks[:, :2]).max(initial=0.0)
        scale = 1.0 + (reach / np.minimum(sx, sy).min(initial=np.inf)) ** 2 if h.size else 1.0
        margin_m = 1e-10 * scale * float(np.abs(h).sum())
        cells = inner + 2
        lower_m = np.full((cells, cells), -np.inf)
        upper_m = np.full((cells, cells), np.inf)
        lower_m[1:-1, 1:-1] = lower - margin_m
        upper_m[1:-1, 1:-1] = upper + margin_m
        return cls(origin, (1.0 / cell[0], 1.0 / cell[1]), cells, _readonly(lower_m.reshape(-1)), _readonly(upper_m.reshape(-1)))

    def lookup(self, x: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The lower and upper bounds of the cell of each point (``x``, ``y`` of one shape)."""
        index = self._axis_index(y, 1)
        index *= self.cells
        index += self._axis_index(x, 0)
        return self.lower_m[index], self.upper_m[index]

    def _axis_index(self, values: np.ndarray, axis: int) -> np.ndarray:
        # cell 1 starts at the origin; everything before it (NaN included, by fmax) falls in ring
        # cell 0, everything past the last inner cell in ring cell cells - 1. (The rounding of
        # the position is far inside the cells' padding.)
        position = values * self.inverse_cell_m[axis]
        position += 1.0 - self.origin_m[axis] * self.inverse_cell_m[axis]
        np.fmax(position, 0.0, out=position)
        np.fmin(position, self.cells - 1, out=position)
        return position.astype(np.intp)


def _cell_factors(origin_m: float, cell_m: float, inner: int, centre_m: np.ndarray, slope_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest and smallest ``exp(-((u - c)/s)^2)`` over each inner cell, ``(inner, peaks)`` each.

    Cells are widened by a millionth of their size on each side, so that a point whose cell index
    rounds to a neighbour is still covered.
    """
    pad_m = 1e-6 * cell_m
    start = origin_m + cell_m * np.arange(inner)[:, None] - pad_m
    end = origin_m + cell_m * np.arange(1, inner + 1)[:, None] + pad_m
    nearest = np.maximum(np.maximum(start - centre_m, centre_m - end), 0.0)
    farthest = np.maximum(np.abs(start - centre_m), np.abs(end - centre_m))
    return np.exp(-((nearest / slope_m) ** 2)), np.exp(-((farthest / slope_m) ** 2))


def random_peaks(
    count: int,
    height_range_m: tuple[float, float],
    slope_range_m: tuple[float, float],
    size_m: tuple[float, float],
    rng: np.random.Generator,
) -> np.ndarray:
    """Peaks drawn uniformly: centres over the map, heights and slopes in the given ranges.

    Returns the ``(count, 5)`` array that :class:`GaussianPeaksTerrain` takes.
    """
    centres = rng.uniform([0.0, 0.0], size_m, size=(count, 2))
    heights = rng.uniform(*height_range_m, size=(count, 1))
    slopes = rng.uniform(*slope_range_m, size=(count, 2))
    return np.hstack([centres, heights, slopes])


@dataclass(frozen=True)
class GridTerrain:
    """Elevation grid on increasing axes ``x_m`` (n_x,) and ``y_m`` (n_y,), heights ``z_m`` (n_y, n_x).

    Heights are interpolated bilinearly; queries outside the grid take the nearest edge value.
    ``geo`` is where the grid is on Earth (:class:`planners.georef.GeoReference`: CRS, transform,
    origin), ``None`` for a grid in local metres only.
    """

    x_m: np.ndarray
    y_m: np.ndarray
    z_m: np.ndarray
    max_height_m: float = field(init=False)
    geo: GeoReference | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        x, y, z = _readonly(self.x_m), _readonly(self.y_m), _readonly(self.z_m)
        if x.ndim != 1 or y.ndim != 1 or len(x) < 2 or len(y) < 2:
            raise ValueError("grid axes must be 1-D with at least two nodes each")
        if z.shape != (len(y), len(x)):
            raise ValueError(f"z_m has shape {z.shape}, expected (len(y_m), len(x_m)) = {(len(y), len(x))}")
        if np.any(np.diff(x) <= 0) or np.any(np.diff(y) <= 0):
            raise ValueError("grid axes must be strictly increasing")
        if not np.all(np.isfinite(z)):
            raise ValueError("grid heights must be finite (fill NODATA before building the grid)")
        object.__setattr__(self, "x_m", x)
        object.__setattr__(self, "y_m", y)
        object.__setattr__(self, "z_m", z)
        object.__setattr__(self, "max_height_m", float(z.max()))

    @property
    def x_bounds_m(self) -> tuple[float, float]:
        return (float(self.x_m[0]), float(self.x_m[-1]))

    @property
    def y_bounds_m(self) -> tuple[float, float]:
        return (float(self.y_m[0]), float(self.y_m[-1]))

    def height(self, x_m, y_m) -> np.ndarray:
        """Bilinear height at ``(x_m, y_m)``; inputs broadcast, output has their shape."""
        x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
        if x.shape != y.shape:
            x, y = np.broadcast_arrays(x, y)
        ix, fx = _cell(self.x_m, x)
        iy, fy = _cell(self.y_m, y)
        z = self.z_m
        z00 = z[iy, ix]
        z01 = z[iy, ix + 1]
        z10 = z[iy + 1, ix]
        z11 = z[iy + 1, ix + 1]
        return (1 - fy) * ((1 - fx) * z00 + fx * z01) + fy * ((1 - fx) * z10 + fx * z11)


def _cell(axis: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Index of the cell holding each query (clamped to the grid) and the fraction across it."""
    # ufuncs, not np.clip: its wrappers cost more than the look-up on the few points a plant asks for
    q = np.minimum(np.maximum(q, axis[0]), axis[-1])
    i = np.minimum(np.maximum(axis.searchsorted(q, side="right") - 1, 0), len(axis) - 2)
    frac = (q - axis[i]) / (axis[i + 1] - axis[i])
    return i, frac
