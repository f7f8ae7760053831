"""PX4 ULog flight logs (pipeline/flyability/ulog.py): a real ULog file, written from the format's specification, read into the scenario's frame."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pyulog")

from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from pipeline.flyability.flight_log import read_flight_log
from planners.georef import default_reference
from tests.helpers.ulog_file import write_global_position_ulog


def test_global_position_lands_in_the_scenario_frame(tmp_path):
    geo = load_scenario("dem_front").terrain.geo
    t = np.arange(0.0, 30.0, 0.25)
    x, y, alt = 400.0 + 45.0 * t, 1500.0 + 10.0 * t, 900.0 + 2.0 * t
    lon, lat = geo.enu_to_lonlat(x, y)
    ned = np.column_stack([np.full_like(t, 10.0), np.full_like(t, 45.0), np.full_like(t, -2.0)])
    path = write_global_position_ulog(tmp_path / "flight.ulg", t + 1234.5, lat, lon, alt, ned)
    flown = read_flight_log(path, geo)
    np.testing.assert_allclose(flown.t_s, t, atol=1e-6)  # times from the first sample
    np.testing.assert_allclose(flown.position_m[:, :2], np.column_stack([x, y]), atol=1e-6)
    np.testing.assert_allclose(flown.position_m[:, 2], alt, atol=1e-3)  # float32 in the log
    np.testing.assert_allclose(flown.velocity_mps, np.column_stack([np.full_like(t, 45.0), np.full_like(t, 10.0), np.full_like(t, 2.0)]))
    assert flown.source_file == str(path)


def test_without_geo_reference_the_log_is_read_at_the_default_point(tmp_path):
    t = np.arange(0.0, 5.0, 0.5)
    lon, lat = default_reference().enu_to_lonlat(100.0 + 20.0 * t, 50.0 + 0.0 * t)
    flown = read_flight_log(write_global_position_ulog(tmp_path / "f.ulg", t, lat, lon, 120.0 + 0.0 * t), None)
    np.testing.assert_allclose(flown.position_m[:, 0], 100.0 + 20.0 * t, atol=1e-6)


def test_a_broken_ulog_is_a_config_error_naming_the_file(tmp_path):
    path = tmp_path / "broken.ulg"
    path.write_bytes(b"ULog\x01\x12\x35\x01" + b"\x00" * 3)
    with pytest.raises(ConfigError) as error:
        read_flight_log(path, None)
    assert error.value.file == str(path)


def test_a_ulog_without_global_position_says_so(tmp_path):
    path = write_global_position_ulog(tmp_path / "one.ulg", [0.0], [45.0], [7.0], [100.0])
    with pytest.raises(ConfigError, match="fewer than two valid samples"):
        read_flight_log(path, None)


def test_a_ulog_with_an_impossible_jump_is_refused_like_a_csv_log(tmp_path):
    t = np.arange(0.0, 5.0, 0.05)  # 20 Hz
    x = 100.0 + 20.0 * t
    x[50] += 1000.0  # one sample 1 km away: 20 km/s
    lon, lat = default_reference().enu_to_lonlat(x, 50.0 + 0.0 * t)
    path = write_global_position_ulog(tmp_path / "spike.ulg", t, lat, lon, 120.0 + 0.0 * t)
    with pytest.raises(ConfigError, match=r"row 51: the position jumps 1\d\d\d\.\d m .*not a physical trajectory") as error:
        read_flight_log(path, None)
    assert error.value.file == str(path)
