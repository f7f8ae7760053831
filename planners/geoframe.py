"""A geodetic simulator's frame on a geo-referenced map: latitude/longitude <-> the map's ENU, with
the grid convergence and scale, so that the aircraft, the wind and the exports agree on north.

:class:`GridFrame` offers the scalar methods :class:`aircraft.jsbsim_adapter.GeodeticReference`
offers (JSBSim's plant calls them at every step), for a terrain with a
:class:`planners.georef.GeoReference`:

* positions through the terrain's own conversion (pyproj for a projected CRS, about 1 us per
  scalar call; the local flat earth of a geographic grid is linear), the conversion the exports
  and the ULog reader use, so a flown position is where the exports put it, to rounding;
* horizontal vectors (velocity, wind, heading) through the grid Jacobian
  (:meth:`planners.georef.GeoReference.grid_jacobian`: convergence and scale factor), modelled as
  linear in x and y over the map (its error over the map is :attr:`GridFrame.jacobian_error_max`,
  4e-6 over a 14 km map far from a UTM zone's central meridian) and scaled by ``R / (R + h)`` at altitude ``h`` (a true metre at altitude
  spans less latitude and longitude than one on the ellipsoid).

docs/geo.md, "JSBSim at the true place", has the conventions and the measurements.
"""

from __future__ import annotations

import math

import numpy as np

from planners.georef import WGS84_LONLAT, GeoReference, crs_transformer, metres_per_degree

_FIT_NODES = 5  # the Jacobian is sampled on 5 x 5 points over the map (and a tenth beyond) for its fit


class GridFrame:
    """Latitude/longitude <-> ENU on ``geo``'s map (x and y bounds in metres); ``alt_m`` is 0: z is the
    altitude above the DEM's datum, which JSBSim takes as sea level."""

    alt_m = 0.0

    def __init__(self, geo: GeoReference, x_bounds_m: tuple[float, float], y_bounds_m: tuple[float, float]):
        self.geo = geo
        lon, lat = geo.origin_lonlat()
        self.lat_deg, self.lon_deg = lat, lon
        (x0, x1), (y0, y1) = x_bounds_m, y_bounds_m
        self.centre_m = (0.5 * (x0 + x1), 0.5 * (y0 + y1))
        self._linear = geo.geographic
        if self._linear:
            self._to_crs = None
        else:
            self._to_crs = crs_transformer(WGS84_LONLAT, geo.crs).transform
        # plain floats for the plant's step (attribute and tuple look-ups cost as much as the arithmetic)
        (self._x0, self._y0), (self._ux, self._uy) = map(float, geo.origin_crs), map(float, geo.units_per_m)
        self._fit_jacobian(x0, x1, y0, y1)
        centre_lon, centre_lat = geo.enu_to_lonlat(*self.centre_m)
        east_m, north_m = metres_per_degree(float(centre_lat))
        self._radius_m = math.sqrt(east_m / math.cos(math.radians(float(centre_lat))) * north_m) * 180.0 / math.pi

    def _fit_jacobian(self, x0: float, x1: float, y0: float, y1: float) -> None:
        """Each Jacobian entry as ``a + b (x - xc) + c (y - yc)`` by least squares over the map."""
        margin_x, margin_y = 0.1 * (x1 - x0), 0.1 * (y1 - y0)
        xs, ys = np.meshgrid(np.linspace(x0 - margin_x, x1 + margin_x, _FIT_NODES),
                             np.linspace(y0 - margin_y, y1 + margin_y, _FIT_NODES))
        jacobian = self.geo.grid_jacobian(xs.ravel(), ys.ravel()).reshape(-1, 4)
        xc, yc = self.centre_m
        design = np.column_stack([np.ones(xs.size), xs.ravel() - xc, ys.ravel() - yc])
        coefficients, *_ = np.linalg.lstsq(design, jacobian, rcond=None)
        self.jacobian_error_max = float(np.max(np.abs(design @ coefficients - jacobian)))
        self._coefficients = tuple(float(v) for v in coefficients.T.ravel())  # (a, b, c) of g00, g01, g10, g11

    # ---------------------------------------------------------------------------- positions

    def enu_to_geodetic(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float]:
        """ENU metres -> (latitude deg, longitude deg, altitude m)."""
        lon, lat = self.geo.enu_to_lonlat(x_m, y_m)
        return float(lat), float(lon), z_m + self.alt_m

    def geodetic_to_enu(self, lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
        """(latitude deg, longitude deg, altitude m) -> ENU metres (scalars; the plant's step)."""
        if self._linear:
            return (lon_deg - self._x0) / self._ux, (lat_deg - self._y0) / self._uy, alt_m - self.alt_m
        crs_x, crs_y = self._to_crs(lon_deg, lat_deg)
        return (crs_x - self._x0) / self._ux, (crs_y - self._y0) / self._uy, alt_m - self.alt_m

    # ---------------------------------------------------------------------------- vectors

    def jacobian(self, x_m: float, y_m: float, z_m: float) -> tuple[float, float, float, float]:
        """``(g00, g01, g10, g11)``: a true (east, north) vector at the point reads ``(g00 e + g01 n,
        g10 e + g11 n)`` in ENU metres (per second), altitude ``z_m`` included."""
        dx, dy = x_m - self.centre_m[0], y_m - self.centre_m[1]
        k = self._radius_m / (self._radius_m + z_m)
        a0, b0, c0, a1, b1, c1, a2, b2, c2, a3, b3, c3 = self._coefficients
        return ((a0 + b0 * dx + c0 * dy) * k, (a1 + b1 * dx + c1 * dy) * k, (a2 + b2 * dx + c2 * dy) * k,
                (a3 + b3 * dx + c3 * dy) * k)

    def true_to_grid(self, x_m: float, y_m: float, z_m: float, east: float, north: float) -> tuple[float, float]:
        """A horizontal vector in true east and north at the point -> ENU x and y."""
        g00, g01, g10, g11 = self.jacobian(x_m, y_m, z_m)
        return g00 * east + g01 * north, g10 * east + g11 * north

    def grid_to_true(self, x_m: float, y_m: float, z_m: float, vx: float, vy: float) -> tuple[float, float]:
        """The inverse of :meth:`true_to_grid`."""
        g00, g01, g10, g11 = self.jacobian(x_m, y_m, z_m)
        det = g00 * g11 - g01 * g10
        return (g11 * vx - g01 * vy) / det, (g00 * vy - g10 * vx) / det

    def grid_yaw(self, x_m: float, y_m: float, z_m: float, true_yaw_rad: float) -> float:
        """ENU yaw (from the frame's x axis, counter-clockwise) of a direction whose true yaw (from true
        east, counter-clockwise) is ``true_yaw_rad``."""
        vx, vy = self.true_to_grid(x_m, y_m, z_m, math.cos(true_yaw_rad), math.sin(true_yaw_rad))
        return math.atan2(vy, vx)

    def true_yaw(self, x_m: float, y_m: float, z_m: float, grid_yaw_rad: float) -> float:
        """The inverse of :meth:`grid_yaw`."""
        east, north = self.grid_to_true(x_m, y_m, z_m, math.cos(grid_yaw_rad), math.sin(grid_yaw_rad))
        return math.atan2(north, east)

    def describe(self) -> dict:
        """What the report says of the frame: the conversion, and the convergence and scale at the map's centre."""
        jacobian = self.geo.grid_jacobian(*self.centre_m)
        how = ("a local flat earth (degrees linear in metres)" if self._linear
               else "pyproj, the terrain's CRS <-> WGS 84 latitude/longitude")
        return {"jsbsim_frame": how,
                "grid_convergence_deg": float(np.degrees(np.arctan2(-jacobian[0, 1], jacobian[1, 1]))),
                "grid_scale_factor": float(math.sqrt(abs(np.linalg.det(jacobian)))),
                "jsbsim_frame_jacobian_error_max": self.jacobian_error_max}
