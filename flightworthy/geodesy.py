"""WGS-84 and the project's default point on Earth: the geodesy every floor shares.

The ellipsoid's semi-major axis and first eccentricity squared (NIMA TR8350.2, *Department of
Defense World Geodetic System 1984*, 3rd ed., 2000, table 3.1 and 3.3), and its two radii of
curvature at a latitude (Stevens, Lewis & Johnson, *Aircraft Control and Simulation*, 3rd ed.,
Wiley 2016, §1.7, doi:10.1002/9781119174882): the meridian radius (metres per radian north) and
the prime-vertical radius (times ``cos(latitude)``: metres per radian east). The terrains' flat-earth
frames (:mod:`planners.georef`) and JSBSim's local tangent plane (:mod:`aircraft.jsbsim_adapter`)
both use them. Standard library only.
"""

from __future__ import annotations

import math

GRAVITY_MPS2 = 9.80665  # standard gravity (ISO 80000-3), the one value every floor uses
WGS84_A_M = 6378137.0  # semi-major axis
WGS84_E2 = 6.69437999014e-3  # first eccentricity squared
# Where a terrain without geo-reference is placed on Earth, and JSBSim's default point: (longitude, latitude).
DEFAULT_LON_LAT_DEG = (7.0, 45.0)


def radii_of_curvature_m(lat_deg: float) -> tuple[float, float]:
    """The meridian and prime-vertical radii of curvature of WGS 84 at ``lat_deg`` (metres)."""
    w = 1.0 - WGS84_E2 * math.sin(math.radians(lat_deg)) ** 2
    return WGS84_A_M * (1.0 - WGS84_E2) / w**1.5, WGS84_A_M / math.sqrt(w)
