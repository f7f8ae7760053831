"""PX4 ULog flight logs (pipeline/flyability/ulog.py, log_part.py): real ULog files written from the format's
specification, read into the scenario's frame from the best position topic, values and physics checked as a CSV
log's are, and the airborne part (or the part named) judged."""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("pyulog")

from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from pipeline.flyability.flight_log import read_flight_log
from pipeline.flyability.log_part import read_log_part
from pipeline.flyability.ulog import PX4_EARTH_RADIUS_M, read_ulog_flight
from planners.georef import default_reference
from tests.helpers.ulog_file import write_global_position_ulog, write_ulog

T = ("uint64_t", "timestamp")


def _line(t, x0=100.0, speed=20.0):
    """A level line east at ``speed`` at the default point: (lat, lon, alt)."""
    lon, lat = default_reference().enu_to_lonlat(x0 + speed * t, 50.0 + 0.0 * t)
    return lat, lon, 120.0 + 0.0 * t


def test_global_position_lands_in_the_scenario_frame(tmp_path):
    geo = load_scenario("dem_front").terrain.geo
    t = np.arange(0.0, 30.0, 0.25)
    x, y, alt = 400.0 + 45.0 * t, 1500.0 + 10.0 * t, 900.0 + 2.0 * t
    lon, lat = geo.enu_to_lonlat(x, y)
    ned = np.column_stack([np.full_like(t, 10.0), np.full_like(t, 45.0), np.full_like(t, -2.0)])
    path = write_global_position_ulog(tmp_path / "flight.ulg", t + 1234.5, lat, lon, alt, ned)
    flown = read_flight_log(path, geo)
    np.testing.assert_allclose(flown.t_s, t + 1234.5, atol=1e-6)  # seconds from the log's start (its header: 0)
    np.testing.assert_allclose(flown.position_m[:, :2], np.column_stack([x, y]), atol=1e-6)
    np.testing.assert_allclose(flown.position_m[:, 2], alt, atol=1e-3)  # float32 in the log
    # true north/east through the frame's grid Jacobian (a local flat earth: a few 1e-4 of stretch)
    np.testing.assert_allclose(flown.velocity_mps, np.column_stack([np.full_like(t, 45.0), np.full_like(t, 10.0), np.full_like(t, 2.0)]),
                               rtol=5e-3)
    assert flown.source_file == str(path)


def test_true_velocities_are_turned_into_a_far_grid(tmp_path):
    pytest.importorskip("pyproj")
    from tests.helpers.geo_terrain import flat_map

    geo = flat_map("utm32n").geo
    t = np.arange(0.0, 20.0, 0.2)
    lon, lat = geo.enu_to_lonlat(7000.0 + 0.0 * t, 3000.0 + 30.0 * t)  # grid north at 30 m/s
    convergence = math.radians(float(geo.convergence_deg(7000.0, 3300.0)))
    true_north, true_east = 30.0 * math.cos(convergence), 30.0 * math.sin(convergence)  # grid north is east of true north
    ned = np.column_stack([np.full_like(t, true_north), np.full_like(t, true_east), 0.0 * t])
    flown = read_flight_log(write_global_position_ulog(tmp_path / "n.ulg", t, lat, lon, 900.0 + 0.0 * t, ned), geo)
    np.testing.assert_allclose(flown.velocity_mps[:, 0], 0.0, atol=1e-3)
    np.testing.assert_allclose(flown.velocity_mps[:, 1], 30.0 * 1.00016, rtol=2e-5)  # the grid's scale factor


def test_without_geo_reference_the_log_is_read_at_the_default_point(tmp_path):
    t = np.arange(0.0, 5.0, 0.5)
    flown = read_flight_log(write_global_position_ulog(tmp_path / "f.ulg", t, *_line(t)), None)
    np.testing.assert_allclose(flown.position_m[:, 0], 100.0 + 20.0 * t, atol=1e-6)


def test_a_broken_ulog_is_a_config_error_naming_the_file(tmp_path):
    path = tmp_path / "broken.ulg"
    path.write_bytes(b"ULog\x01\x12\x35\x01" + b"\x00" * 3)
    with pytest.raises(ConfigError) as error:
        read_flight_log(path, None)
    assert error.value.file == str(path)


def test_a_ulog_without_positions_says_which_topics_it_looked_for(tmp_path):
    path = write_global_position_ulog(tmp_path / "one.ulg", [0.0], [45.0], [7.0], [100.0])
    with pytest.raises(ConfigError, match=r"the log has no positions: none of vehicle_global_position, vehicle_local_position, "
                                          r"vehicle_gps_position, sensor_gps has two valid samples \(present: vehicle_global_position"):
        read_flight_log(path, None)


def test_a_ulog_with_an_impossible_jump_is_refused_like_a_csv_log(tmp_path):
    t = np.arange(0.0, 5.0, 0.05)  # 20 Hz
    lat, lon, alt = _line(t)
    lon = lon.copy()
    lon[50] += 1000.0 / 78_846.8  # one sample 1 km east: 20 km/s
    path = write_global_position_ulog(tmp_path / "spike.ulg", t, lat, lon, alt)
    with pytest.raises(ConfigError, match=r"row 51: the position jumps 1\d\d\d\.\d m .*not a physical trajectory") as error:
        read_flight_log(path, None)
    assert error.value.file == str(path)


@pytest.mark.parametrize("field, value, message", [
    ("lat", 1e300, r"vehicle_global_position\.lat, sample 21: 1e\+300 is not a latitude \(expected -90 to 90 deg\)"),
    ("lat", 1000.0, r"vehicle_global_position\.lat, sample 21: 1000\.0 is not a latitude"),
    ("lon", -400.0, r"vehicle_global_position\.lon, sample 21: -400\.0 is not a longitude"),
    ("alt", 1e30, r"column vehicle_global_position\.alt, row 21: 1\.0000000150474662e\+30 is beyond \+-1e\+07"),
    ("vel_n", float("nan"), r"column vehicle_global_position\.vel_n, row 21: nan is not finite"),
])
def test_non_physical_values_are_refused_as_a_csv_logs_are(tmp_path, field, value, message):
    t = np.arange(0.0, 5.0, 0.1)
    lat, lon, alt = (np.array(v, dtype=float) for v in _line(t))
    ned = np.zeros((len(t), 3))
    ned[:, 1] = 20.0
    columns = {"lat": lat, "lon": lon, "alt": alt, "vel_n": ned[:, 0]}
    columns[field][20] = value
    path = write_global_position_ulog(tmp_path / "bad.ulg", t, lat, lon, alt, ned)
    with pytest.raises(ConfigError, match=message) as error:
        read_flight_log(path, None)
    assert error.value.file == str(path)


def test_a_repeated_position_in_the_judged_part_is_refused(tmp_path):
    t = np.arange(0.0, 5.0, 0.1)
    lat, lon, alt = (np.array(v, dtype=float) for v in _line(t))
    lat[31], lon[31] = lat[30], lon[30]
    path = write_global_position_ulog(tmp_path / "stall.ulg", t, lat, lon, alt)
    with pytest.raises(ConfigError, match=r"row 32: the position .* repeats row 31's 0\.1 s later \(a stalled sensor"):
        read_log_part(path)


def _local_position_ulog(path, t, north, east, up, ref=(47.3977, 8.5456, 488.0), *, global_ref=True):
    fields = (T, ("float", "x"), ("float", "y"), ("float", "z"), ("float", "vx"), ("float", "vy"), ("float", "vz"),
              ("double", "ref_lat"), ("double", "ref_lon"), ("float", "ref_alt"), ("bool", "xy_valid"), ("bool", "z_valid"),
              ("bool", "v_xy_valid"), ("bool", "v_z_valid"), ("bool", "xy_global"), ("bool", "z_global"))
    vn, ve, vu = (np.gradient(v, t) for v in (north, east, up))
    rows = [(t[k], north[k], east[k], -up[k], vn[k], ve[k], -vu[k], *ref, True, True, True, True, global_ref, global_ref)
            for k in range(len(t))]
    return write_ulog(path, {"vehicle_local_position": (fields, rows)})


def test_a_local_position_with_its_reference_is_placed_as_px4_places_it(tmp_path):
    pyproj = pytest.importorskip("pyproj")
    t = np.arange(0.0, 60.0, 0.1)
    north, east, up = 25.0 * t, 5.0 * t, 100.0 + 0.0 * t
    flight = read_ulog_flight(_local_position_ulog(tmp_path / "local.ulg", t, north, east, up), None)
    assert flight.topic == "vehicle_local_position"
    # 1.5 km north of the reference on PX4's sphere: its latitude, by the spherical arc
    lon, lat = default_reference().enu_to_lonlat(flight.trajectory.position_m[-1, 0], flight.trajectory.position_m[-1, 1])
    assert float(lat) == pytest.approx(47.3977 + math.degrees(north[-1] / PX4_EARTH_RADIUS_M), abs=1e-7)
    geod = pyproj.Geod(a=PX4_EARTH_RADIUS_M, b=PX4_EARTH_RADIUS_M)
    _, _, distance = geod.inv(8.5456, 47.3977, float(lon), float(lat))
    assert distance == pytest.approx(math.hypot(north[-1], east[-1]), rel=1e-9)  # azimuthal equidistant: true distance
    np.testing.assert_allclose(flight.trajectory.position_m[:, 2], 488.0 + up, atol=1e-3)  # ref_alt - z


def test_a_local_position_1e30_m_from_its_reference_is_refused(tmp_path):
    t = np.arange(0.0, 10.0, 0.1)
    north = 25.0 * t
    north[40] = 1e30  # float32 in the log: a far position maps to a latitude somewhere, but is none
    with pytest.raises(ConfigError, match=r"vehicle_local_position\.x, sample 41: 1\.00000001504\d*e\+30 m is beyond \+-1e\+07 m"):
        read_ulog_flight(_local_position_ulog(tmp_path / "far.ulg", t, north, 0.0 * t, 0.0 * t), None)


def test_a_local_position_without_its_reference_is_no_position(tmp_path):
    t = np.arange(0.0, 10.0, 0.1)
    path = _local_position_ulog(tmp_path / "noref.ulg", t, 25.0 * t, 0.0 * t, 0.0 * t, global_ref=False)
    with pytest.raises(ConfigError, match="vehicle_local_position counts only with its global reference"):
        read_ulog_flight(path, None)


def test_gps_is_the_last_resort_with_a_3d_fix_and_old_integer_units(tmp_path):
    t = np.arange(0.0, 20.0, 0.2)
    lat, lon, alt = _line(t)
    fields = (T, ("int32_t", "lat"), ("int32_t", "lon"), ("int32_t", "alt"), ("uint8_t", "fix_type"))
    fix = np.where(t < 2.0, 2, 3)  # no 3-D fix for the first 2 s
    rows = [(t[k], round(lat[k] * 1e7), round(lon[k] * 1e7), round(alt[k] * 1e3), fix[k]) for k in range(len(t))]
    flight = read_ulog_flight(write_ulog(tmp_path / "gps.ulg", {"vehicle_gps_position": (fields, rows)}), None)
    assert flight.topic == "vehicle_gps_position" and flight.trajectory.t_s[0] == pytest.approx(2.0)
    np.testing.assert_allclose(flight.trajectory.position_m[:, 0], 100.0 + 20.0 * flight.trajectory.t_s, atol=0.01)  # 1e-7 deg


def _hop(t):
    """On the ground 10 s, airborne 10 s (up 40 m, 15 m/s east), on the ground again."""
    air = (t >= 10.0) & (t < 20.0)
    up = np.where(air, 40.0 * np.sin(np.pi * (t - 10.0) / 10.0), 0.0)
    east = 15.0 * np.clip(t - 10.0, 0.0, 10.0)
    lon, lat = default_reference().enu_to_lonlat(100.0 + east, 50.0 + 0.01 * np.sin(t))  # GPS-like wobble on the ground
    return lat, lon, 300.0 + up


def test_the_airborne_part_comes_from_the_land_detector(tmp_path):
    t = np.arange(0.0, 30.0, 0.1)
    land = [(0.5, True), (9.95, False), (20.05, True), (25.0, True)]
    path = write_global_position_ulog(tmp_path / "hop.ulg", t, *_hop(t), land=land)
    flown, part = read_log_part(path)
    assert (part.from_s, part.to_s) == (9.95, 20.05) and part.how == "vehicle_land_detected says airborne (landed = 0)"
    assert part.positions == "vehicle_global_position" and part.samples == len(flown) == 101 and part.of == len(t)
    assert flown.t_s[0] == pytest.approx(10.0) and flown.t_s[-1] == pytest.approx(20.0)


def test_without_a_land_detector_the_airborne_part_comes_from_height_and_speed(tmp_path):
    t = np.arange(0.0, 30.0, 0.1)
    flown, part = read_log_part(write_global_position_ulog(tmp_path / "hop.ulg", t, *_hop(t)))
    assert part.how.startswith("airborne by its motion: more than 10 m above the take-off point (the first sample, 300.0 m) "
                               "or faster than 10 m/s over the ground")
    assert 10.0 <= part.from_s < 10.2 and 19.8 < part.to_s <= 20.0


def test_a_parked_vehicle_is_refused_with_the_reason(tmp_path):
    t = np.arange(0.0, 30.0, 0.1)
    lat, lon, alt = _hop(t)
    parked = (np.full_like(t, lat[0]) + 1e-8 * np.sin(t), np.full_like(t, lon[0]), np.full_like(t, alt[0]))
    with pytest.raises(ConfigError, match=r"a parked vehicle, not a flight: never more than 10 m above the take-off point .*"
                                          r"\(at most 0\.0 m above it, 0\.0 m/s\); nothing to judge"):
        read_log_part(write_global_position_ulog(tmp_path / "parked.ulg", t, *parked))
    landed = write_global_position_ulog(tmp_path / "landed.ulg", t, *_hop(t), land=[(0.5, True), (29.0, True)])
    with pytest.raises(ConfigError, match=r"a parked vehicle, not a flight: vehicle_land_detected says landed throughout"):
        read_log_part(landed)


def test_the_part_named_is_judged_and_a_part_that_does_not_move_is_refused(tmp_path):
    t = np.arange(0.0, 30.0, 0.1)
    path = write_global_position_ulog(tmp_path / "hop.ulg", t, *_hop(t), land=[(0.5, True), (9.95, False), (20.05, True)])
    flown, part = read_log_part(path, from_s=12.0, to_s=15.0)
    assert (part.from_s, part.to_s, part.samples) == (12.0, 15.0, 31) and part.how == "the part named by --from-s/--to-s"
    with pytest.raises(ConfigError, match=r"from 0\.00 to 9\.00 s its positions lie within 0\.\d\d m of each other"):
        read_log_part(path, to_s=9.0)
    with pytest.raises(ConfigError, match=r"--from-s \(20 s\) must be before --to-s \(10 s\)"):
        read_log_part(path, from_s=20.0, to_s=10.0)
    with pytest.raises(ConfigError, match=r"40\.00 to 50\.00 s holds 0 sample\(s\)"):
        read_log_part(path, from_s=40.0, to_s=50.0)
