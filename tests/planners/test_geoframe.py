"""The map's geodetic frame (planners/geoframe.py, planners/georef.py grid_jacobian): grid convergence and
scale as PROJ's own factors give them, positions exactly the exports' conversion, vectors turned by the
convergence (docs/geo.md, "JSBSim at the true place")."""

from __future__ import annotations

import math

import numpy as np
import pytest

pyproj = pytest.importorskip("pyproj")

from planners.geoframe import GridFrame  # noqa: E402
from planners.georef import flat_earth_reference  # noqa: E402
from tests.helpers.geo_terrain import FAR_GRIDS, flat_map  # noqa: E402

POINTS_M = [(0.0, 0.0), (7000.0, 7000.0), (14_000.0, 3000.0), (2000.0, 14_000.0)]


def test_convergence_and_scale_are_projs_factors_on_a_wgs84_grid():
    terrain = flat_map("utm32n")
    geo = terrain.geo
    proj = pyproj.Proj(geo.crs)
    for x, y in POINTS_M:
        lon, lat = geo.enu_to_lonlat(x, y)
        factors = proj.get_factors(float(lon), float(lat))
        assert float(geo.convergence_deg(x, y)) == pytest.approx(factors.meridian_convergence, abs=1e-6)
        assert math.sqrt(np.linalg.det(geo.grid_jacobian(x, y))) == pytest.approx(factors.parallel_scale, abs=1e-8)
        assert factors.meridian_convergence > 1.9  # far from the zone's central meridian, as meant


def test_on_another_datum_north_is_wgs84_north_through_the_datum_shift():
    """EPSG:2056 is on CH1903+ (Bessel): PROJ's factors refer to its meridians, which the datum shift turns
    by 0.001 deg against WGS 84's; the frame's convergence is WGS 84's, as a 1 km chord along the WGS 84
    meridian shows, and within that turn of PROJ's factors."""
    terrain = flat_map("ch1903plus")
    geo = terrain.geo
    crs = pyproj.CRS(geo.crs)
    to_datum = pyproj.Transformer.from_crs("EPSG:4326", crs.geodetic_crs, always_xy=True)
    to_grid = pyproj.Transformer.from_crs("EPSG:4326", crs, always_xy=True)
    for x, y in POINTS_M:
        lon, lat = (float(v) for v in geo.enu_to_lonlat(x, y))
        (x0, x1), (y0, y1) = to_grid.transform([lon, lon], [lat - 0.0045, lat + 0.0045])  # 1 km along the meridian
        chord_deg = -math.degrees(math.atan2(x1 - x0, y1 - y0))
        assert float(geo.convergence_deg(x, y)) == pytest.approx(chord_deg, abs=1e-5)
        factors = pyproj.Proj(geo.crs).get_factors(*to_datum.transform(lon, lat))
        assert float(geo.convergence_deg(x, y)) == pytest.approx(factors.meridian_convergence, abs=2e-3)
        assert factors.meridian_convergence > 1.9


@pytest.mark.parametrize("name", sorted(FAR_GRIDS))
def test_frame_positions_are_the_exports_conversion(name):
    terrain = flat_map(name)
    frame = GridFrame(terrain.geo, terrain.x_bounds_m, terrain.y_bounds_m)
    for x, y in POINTS_M:
        lat, lon, alt = frame.enu_to_geodetic(x, y, 850.0)
        want_lon, want_lat = terrain.geo.enu_to_lonlat(x, y)
        assert (lat, lon, alt) == (float(want_lat), float(want_lon), 850.0)
        back = frame.geodetic_to_enu(lat, lon, alt)
        assert math.hypot(back[0] - x, back[1] - y) < 2e-3 and back[2] == 850.0  # PROJ's inverse, to its accuracy


def test_a_true_vector_turns_by_the_convergence_and_stretches_by_the_scale():
    terrain = flat_map("utm32n")
    frame = GridFrame(terrain.geo, terrain.x_bounds_m, terrain.y_bounds_m)
    x, y = frame.centre_m
    gamma = math.radians(float(terrain.geo.convergence_deg(x, y)))
    scale = math.sqrt(np.linalg.det(terrain.geo.grid_jacobian(x, y)))
    # true north (east of the central meridian) points left of grid north by the convergence (the linear
    # model of the Jacobian over the map is exact to its fit error, a few 1e-6)
    vx, vy = frame.true_to_grid(x, y, 0.0, 0.0, 10.0)
    assert math.atan2(vx, vy) == pytest.approx(-gamma, abs=1e-6)
    assert math.hypot(vx, vy) == pytest.approx(10.0 * scale, rel=1e-6)
    # at altitude a true metre covers less of the grid (R / (R + h))
    high = math.hypot(*frame.true_to_grid(x, y, 3000.0, 0.0, 10.0))
    assert high / math.hypot(vx, vy) == pytest.approx(6.37e6 / (6.37e6 + 3000.0), rel=2e-5)
    # a grid heading is the true heading less the convergence (an ENU yaw, counter-clockwise, the true
    # yaw plus it); the conversions invert each other
    assert frame.grid_yaw(x, y, 0.0, math.pi / 2) == pytest.approx(math.pi / 2 + gamma, abs=1e-6)
    assert frame.true_yaw(x, y, 0.0, frame.grid_yaw(x, y, 0.0, 0.3)) == pytest.approx(0.3, abs=1e-12)
    assert frame.grid_to_true(x, y, 0.0, *frame.true_to_grid(x, y, 0.0, 3.0, -4.0)) == pytest.approx((3.0, -4.0), abs=1e-12)
    assert frame.jacobian_error_max < 1e-5  # the linear model over the map
    assert float(terrain.geo.true_heading_rad(x, y, math.pi / 2)) == pytest.approx(gamma, abs=1e-9)


def test_a_flat_earth_frame_is_linear_and_north_is_north():
    geo = flat_earth_reference(-84.4, 36.4, 36.6)
    frame = GridFrame(geo, (0.0, 20_000.0), (0.0, 20_000.0))
    lat, lon, _ = frame.enu_to_geodetic(12_345.0, 6789.0, 0.0)
    assert frame.geodetic_to_enu(lat, lon, 0.0)[:2] == pytest.approx((12_345.0, 6789.0), abs=1e-8)
    assert float(geo.convergence_deg(12_345.0, 6789.0)) == pytest.approx(0.0, abs=1e-9)
    description = frame.describe()
    assert description["grid_convergence_deg"] == pytest.approx(0.0, abs=1e-9)
    assert description["jsbsim_frame"].startswith("a local flat earth")
