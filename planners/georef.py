"""Where a terrain's local ENU frame is on Earth: its coordinate reference system and origin.

A :class:`GeoReference` ties the scenario frame (x east, y north in metres from the map's
lower-left node, z altitude above the DEM's vertical datum) to a coordinate reference system
(CRS). The frame is the CRS's own grid shifted to the origin: ``crs = origin + (x, y) * units_per_m``.

* Projected CRS (metres: UTM, a national grid, the local transverse Mercator a geographic raster
  is reprojected to): ``units_per_m = (1, 1)``; CRS <-> latitude/longitude through pyproj (PROJ),
  imported only here and only when such a conversion is asked for (the ``geo`` extra).
* Geographic CRS on a local flat earth (matplotlib's Jacksboro sample): degrees per metre at a
  reference latitude from the WGS-84 radii of curvature (Stevens, Lewis & Johnson, *Aircraft
  Control and Simulation*, 3rd ed., Wiley 2016, §1.7, doi:10.1002/9781119174882), no extra needed.

Both directions are exact inverses of each other (a round trip is exact to rounding, or to
PROJ's own accuracy, well under a millimetre). Heights are not converted: the DEM's vertical datum
(normally mean sea level) is the altitude's datum everywhere. docs/geo.md has the conventions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightworthy.geodesy import DEFAULT_LON_LAT_DEG, WGS84_A_M, WGS84_E2

WGS84_LONLAT = "EPSG:4326"
_JACOBIAN_STEP_DEG = 1e-6  # 0.1 m: central differences exact to ~1e-9 of the derivative at map scale


@dataclass(frozen=True)
class GeoReference:
    """The CRS of a terrain and the CRS coordinates of its ENU origin (the lower-left node).

    ``crs`` is anything pyproj accepts (``"EPSG:32617"``, a WKT or PROJ string); ``geographic``
    says whether its units are degrees (then ``units_per_m`` holds degrees of longitude and
    latitude per metre); ``transform`` is the source raster's affine transform
    ``(a, b, c, d, e, f)`` (GDAL order: ``x = c + a * col + b * row``, ``y = f + d * col + e * row``
    for the cell corner), kept for provenance; ``source_crs`` the source file's CRS when the grid
    was reprojected from it.
    """

    crs: str
    origin_crs: tuple[float, float]
    geographic: bool = False
    units_per_m: tuple[float, float] = (1.0, 1.0)
    transform: tuple[float, ...] | None = None
    source_crs: str | None = None

    def enu_to_crs(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """ENU metres -> coordinates in :attr:`crs` (vectorized)."""
        x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
        return self.origin_crs[0] + x * self.units_per_m[0], self.origin_crs[1] + y * self.units_per_m[1]

    def crs_to_enu(self, x_crs, y_crs) -> tuple[np.ndarray, np.ndarray]:
        """Coordinates in :attr:`crs` -> ENU metres (vectorized)."""
        x, y = np.asarray(x_crs, dtype=float), np.asarray(y_crs, dtype=float)
        return (x - self.origin_crs[0]) / self.units_per_m[0], (y - self.origin_crs[1]) / self.units_per_m[1]

    def enu_to_lonlat(self, x_m, y_m) -> tuple[np.ndarray, np.ndarray]:
        """ENU metres -> WGS-84 (longitude deg, latitude deg); raises ValueError without pyproj."""
        x, y = self.enu_to_crs(x_m, y_m)
        if self.geographic:
            return x, y
        return crs_transformer(self.crs, WGS84_LONLAT).transform(x, y)

    def lonlat_to_enu(self, lon_deg, lat_deg) -> tuple[np.ndarray, np.ndarray]:
        """WGS-84 (longitude deg, latitude deg) -> ENU metres; raises ValueError without pyproj."""
        lon, lat = np.asarray(lon_deg, dtype=float), np.asarray(lat_deg, dtype=float)
        if self.geographic:
            return self.crs_to_enu(lon, lat)
        x, y = crs_transformer(WGS84_LONLAT, self.crs).transform(lon, lat)
        return self.crs_to_enu(x, y)

    def grid_jacobian(self, x_m, y_m) -> np.ndarray:
        """``(..., 2, 2)``: how a horizontal vector given in true east and north (metres, or m/s) at ENU
        ``(x_m, y_m)`` reads in the frame's x and y, at the ellipsoid's surface (vectorized).

        On a projected grid this is the grid convergence and scale factor (a conformal CRS: the scale
        ``k`` times the rotation by the convergence; :meth:`convergence_deg`); on a local flat earth a
        diagonal of the ratio of the reference latitude's metres per degree to the local ones. Central
        differences of the frame's own lat/lon mapping over :data:`_JACOBIAN_STEP_DEG` (rounding and
        truncation below 1e-8 of the result; PROJ's ``proj_factors`` gives the same numbers, checked in
        tests/planners/test_georef.py).
        """
        lon, lat = self.enu_to_lonlat(x_m, y_m)
        h = _JACOBIAN_STEP_DEG
        step_lon = np.stack([lon + h, lon - h, lon, lon])
        step_lat = np.stack([lat, lat, lat + h, lat - h])
        x, y = self.lonlat_to_enu(step_lon, step_lat)
        east_m, north_m = _metres_per_degree(lat)
        jacobian = np.empty(np.shape(lon) + (2, 2))
        jacobian[..., 0, 0] = (x[0] - x[1]) / (2.0 * h * east_m)
        jacobian[..., 1, 0] = (y[0] - y[1]) / (2.0 * h * east_m)
        jacobian[..., 0, 1] = (x[2] - x[3]) / (2.0 * h * north_m)
        jacobian[..., 1, 1] = (y[2] - y[3]) / (2.0 * h * north_m)
        return jacobian

    def convergence_deg(self, x_m, y_m) -> np.ndarray:
        """The grid convergence at ENU ``(x_m, y_m)``: the angle from true north to the frame's north
        (y axis), clockwise positive, the sign of PROJ's ``meridian_convergence`` (positive east of
        a UTM zone's central meridian in the northern hemisphere). A true heading is the grid
        heading plus this angle."""
        jacobian = self.grid_jacobian(x_m, y_m)
        return np.degrees(np.arctan2(-jacobian[..., 0, 1], jacobian[..., 1, 1]))

    def true_heading_rad(self, x_m, y_m, yaw_rad) -> np.ndarray:
        """The true heading (clockwise from true north) of a direction whose ENU yaw (counter-clockwise
        from the frame's x axis) is ``yaw_rad`` at ``(x_m, y_m)`` (vectorized)."""
        inverse = np.linalg.inv(self.grid_jacobian(x_m, y_m))
        c, s = np.cos(yaw_rad), np.sin(yaw_rad)
        east = inverse[..., 0, 0] * c + inverse[..., 0, 1] * s
        north = inverse[..., 1, 0] * c + inverse[..., 1, 1] * s
        return np.arctan2(east, north)

    def origin_lonlat(self) -> tuple[float, float]:
        """(longitude deg, latitude deg) of the ENU origin."""
        lon, lat = self.enu_to_lonlat(0.0, 0.0)
        return float(lon), float(lat)

    def to_dict(self) -> dict:
        """Provenance: the CRS, the origin, the transform, and where the origin is on Earth."""
        lon, lat = self.origin_lonlat()
        return {
            "crs": self.crs, "origin_crs": list(self.origin_crs), "geographic": self.geographic,
            "units_per_m": list(self.units_per_m), "transform": list(self.transform) if self.transform else None,
            "source_crs": self.source_crs, "origin_lat_deg": lat, "origin_lon_deg": lon,
        }

    def shifted(self, dx_m: float, dy_m: float) -> GeoReference:
        """The same CRS with the origin moved to ENU ``(dx_m, dy_m)`` (a crop's new lower-left node)."""
        x0, y0 = self.enu_to_crs(dx_m, dy_m)
        return GeoReference(self.crs, (float(x0), float(y0)), self.geographic, self.units_per_m,
                            self.transform, self.source_crs)


def flat_earth_reference(lon_deg: float, lat_deg: float, reference_lat_deg: float) -> GeoReference:
    """A geographic frame on a local flat earth: degrees per metre at ``reference_lat_deg`` (WGS 84)."""
    east_m, north_m = metres_per_degree(reference_lat_deg)
    return GeoReference(WGS84_LONLAT, (float(lon_deg), float(lat_deg)), True, (1.0 / east_m, 1.0 / north_m))


def default_reference() -> GeoReference:
    """The frame of a terrain without geo-reference: a local flat earth at :data:`DEFAULT_LON_LAT_DEG`."""
    lon, lat = DEFAULT_LON_LAT_DEG
    return flat_earth_reference(lon, lat, lat)


def metres_per_degree(lat_deg: float) -> tuple[float, float]:
    """Metres per degree of longitude (east) and latitude (north) at ``lat_deg`` on WGS 84."""
    east_m, north_m = _metres_per_degree(lat_deg)
    return float(east_m), float(north_m)


def _metres_per_degree(lat_deg):
    """:func:`metres_per_degree` on arrays (the radii of :func:`flightworthy.geodesy.radii_of_curvature_m`)."""
    lat = np.radians(lat_deg)
    s2 = np.sin(lat) ** 2
    meridional = WGS84_A_M * (1 - WGS84_E2) / (1 - WGS84_E2 * s2) ** 1.5
    normal = WGS84_A_M / np.sqrt(1 - WGS84_E2 * s2)
    to_m = math.pi / 180.0
    return normal * np.cos(lat) * to_m, meridional * to_m


def local_transverse_mercator(lon_deg: float, lat_deg: float) -> str:
    """A PROJ string: transverse Mercator on WGS 84 centred at the point, scale 1 (distortion
    below 1e-5 within 40 km of the centre)."""
    return f"+proj=tmerc +lat_0={lat_deg:.9f} +lon_0={lon_deg:.9f} +k=1 +x_0=0 +y_0=0 +datum=WGS84 +units=m +no_defs"


def vertical_unit(crs: str) -> tuple[str, float] | None:
    """The unit of ``crs``'s vertical axis as (PROJ's name, metres per unit), None when it has none
    (a compound CRS's vertical part, or a 3-D CRS's height); ValueError without pyproj or for a CRS
    PROJ cannot read."""
    try:
        from pyproj import CRS  # noqa: PLC0415 (optional: the geo extra)
        from pyproj.exceptions import CRSError  # noqa: PLC0415
    except ImportError:
        raise ValueError("reading a CRS's vertical unit needs pyproj (pip install 'flightworthy[geo]')") from None
    try:
        parsed = CRS.from_user_input(crs)
    except CRSError as error:
        raise ValueError(f"invalid CRS: {error}") from None
    for part in parsed.sub_crs_list or [parsed]:
        for axis in part.axis_info:
            if axis.direction in ("up", "down"):
                return axis.unit_name, float(axis.unit_conversion_factor)
    return None


def crs_transformer(source: str, target: str):
    """pyproj's transformer from ``source`` to ``target`` (x = easting or longitude first), one per
    pair for the process; ValueError without pyproj or for a CRS PROJ cannot build."""
    try:
        from pyproj import Transformer  # noqa: PLC0415 (optional: the geo extra)
        from pyproj.exceptions import CRSError  # noqa: PLC0415
    except ImportError:
        raise ValueError("converting between a projected CRS and latitude/longitude needs pyproj "
                         "(pip install 'flightworthy[geo]')") from None
    try:
        return _cached_transformer(Transformer, source, target)
    except CRSError as error:
        raise ValueError(f"invalid CRS: {error}") from None


_TRANSFORMERS: dict[tuple[str, str], object] = {}


def _cached_transformer(transformer_cls, source: str, target: str):
    key = (source, target)
    if key not in _TRANSFORMERS:
        _TRANSFORMERS[key] = transformer_cls.from_crs(source, target, always_xy=True)
    return _TRANSFORMERS[key]
