"""CasADi expressions the path refinement (:mod:`planners.refine`) constrains: terrain height and altitude limits.

* :func:`terrain_height` -- a CasADi function ``h(x_m, y_m)`` of a terrain: the Gaussian peaks of
  :class:`planners.terrain.GaussianPeaksTerrain` written out analytically (the same formula as its
  ``height``), or, for a :class:`planners.terrain.GridTerrain`, a cubic B-spline through the grid
  (``casadi.interpolant(..., "bspline")``: smooth, with exact first and second derivatives, where
  the grid's own bilinear surface has kinks at every cell edge).
* :func:`smooth_interp` -- ``np.interp`` of a table (the altitude limits of
  :class:`planners.altitude_limits.AltitudeLimits`) as a smooth CasADi expression: the piecewise
  linear interpolant is ``v_0 + sum_i slope_i clamp(z - z_i, 0, z_{i+1} - z_i)``, and each clamp is
  written with soft ramps ``(t + sqrt(t^2 + e^2)) / 2``, equal to the exact clamp away from the
  table's altitudes and within ``e / 2`` of it there.

Only numpy and casadi: ``planners`` imports no other project package.
"""

from __future__ import annotations

import hashlib

import casadi as ca
import numpy as np

from flightworthy.protocols import Terrain

# Width of the soft corner of each ramp (m): small beside the hundreds of metres between the
# envelope table's altitudes, large enough that IPOPT's Newton steps see a smooth curve.
RAMP_WIDTH_M = 10.0


_HEIGHT_FUNCTIONS: dict[bytes, ca.Function] = {}  # by terrain content: a DEM's B-spline takes ~1.7 s to fit
_HEIGHT_FUNCTIONS_KEPT = 4


def terrain_height(terrain: Terrain) -> ca.Function:
    """``h(x_m, y_m) -> z_m`` of ``terrain`` as a CasADi function of two scalars (SX for peaks).

    Built once per terrain (by its content) and kept: every solver of the refinement on that terrain
    (other sample counts, waypoint counts, the feasibility phase) shares it."""
    digest = hashlib.sha256(type(terrain).__name__.encode())
    for name in ("peaks", "x_m", "y_m", "z_m"):
        array = getattr(terrain, name, None)
        digest.update(b"-" if array is None else np.ascontiguousarray(array, dtype=float).tobytes())
    key = digest.digest()
    function = _HEIGHT_FUNCTIONS.pop(key, None)
    if function is None:
        peaks = getattr(terrain, "peaks", None)
        function = _peaks_height(np.asarray(peaks, dtype=float)) if peaks is not None else _grid_height(terrain)
    _HEIGHT_FUNCTIONS[key] = function
    while len(_HEIGHT_FUNCTIONS) > _HEIGHT_FUNCTIONS_KEPT:
        _HEIGHT_FUNCTIONS.pop(next(iter(_HEIGHT_FUNCTIONS)))
    return function


def _peaks_height(peaks: np.ndarray) -> ca.Function:
    x, y = ca.SX.sym("x_m"), ca.SX.sym("y_m")
    z = ca.SX(0.0)
    for xc, yc, h, sx, sy in peaks:
        z += h * ca.exp(-(((x - xc) / sx) ** 2) - ((y - yc) / sy) ** 2)
    return ca.Function("terrain_height", [x, y], [z])


def _grid_height(terrain: Terrain) -> ca.Function:
    x_axis, y_axis = np.asarray(terrain.x_m, dtype=float), np.asarray(terrain.y_m, dtype=float)
    # values run over the first grid axis fastest: the (n_y, n_x) array in C order
    spline = ca.interpolant("terrain_grid", "bspline", [x_axis, y_axis], np.asarray(terrain.z_m, dtype=float).ravel())
    x, y = ca.MX.sym("x_m"), ca.MX.sym("y_m")
    # outside the grid the B-spline extrapolates; the terrain's edge height is what the checker reads
    xc = ca.fmin(ca.fmax(x, x_axis[0]), x_axis[-1])
    yc = ca.fmin(ca.fmax(y, y_axis[0]), y_axis[-1])
    return ca.Function("terrain_height", [x, y], [spline(ca.vertcat(xc, yc))])


def _soft_ramp(t, width: float):
    return 0.5 * (t + ca.sqrt(t * t + width * width))


def smooth_interp(z, table_z: np.ndarray, table_values: np.ndarray, z_range_m: tuple[float, float] | None = None,
                  width: float = RAMP_WIDTH_M):
    """``np.interp(z, table_z, table_values)`` (clamped outside the table) as a smooth CasADi expression.

    ``z_range_m``: the altitudes ``z`` can take (the airspace); the table's pieces wholly below it
    are constants there and those wholly above it are zero, so only the pieces it overlaps become
    expressions (an envelope table of 17 altitudes over a 400 m airspace: two or three).
    """
    table_z, table_values = np.asarray(table_z, dtype=float), np.asarray(table_values, dtype=float)
    low, high = z_range_m if z_range_m is not None else (-np.inf, np.inf)
    reach = 4.0 * width  # beyond it a soft ramp differs from the exact one by < width / 16
    value = float(table_values[0])
    for i in range(len(table_z) - 1):
        slope = (table_values[i + 1] - table_values[i]) / (table_z[i + 1] - table_z[i])
        if slope == 0.0 or table_z[i] > high + reach:
            continue
        if table_z[i + 1] < low - reach:
            value = value + slope * (table_z[i + 1] - table_z[i])  # the whole piece lies below the airspace
            continue
        clamp = _soft_ramp(z - table_z[i], width) - _soft_ramp(z - table_z[i + 1], width)
        value = value + slope * clamp
    return value
