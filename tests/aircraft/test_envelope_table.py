"""The envelope over altitude without JSBSim: EnvelopeTable interpolation and clamping (aircraft/types.py), the
shipped tables with their margins (aircraft/airframe.py), the default sweep levels, and the airframe file's
validation of [envelope_table] and [corridor]."""

from __future__ import annotations

import dataclasses
import math
import shutil

import numpy as np
import pytest

import aircraft.airframe as airframe_module
from aircraft.airframe import AIRFRAMES, load_airframe
from aircraft.envelope_sweep import default_altitudes_m
from aircraft.types import GRAVITY_MPS2, Envelope, EnvelopeTable

PLANNING_BANK_RAD = math.radians(25.0)
K = 1.0 / (GRAVITY_MPS2 * math.tan(PLANNING_BANK_RAD))  # R / V^2 at the planning bank


def _table(**overrides) -> EnvelopeTable:
    """Three levels; the flight speed rises above the 25 m/s cruise at the top (min speed 28 m/s)."""
    flight = np.array([25.0, 25.0, 28.0])
    values = dict(
        altitude_m=[0.0, 1000.0, 3000.0], min_speed_mps=[20.0, 22.0, 28.0], max_speed_mps=[40.0, 42.0, 46.0],
        max_climb_rad=[0.20, 0.16, 0.08], max_descent_rad=[0.12, 0.11, 0.10], min_turn_radius_m=K * flight**2,
        flight_speed_mps=flight, cruise_speed_mps=25.0, max_bank_rad=math.radians(30.0), min_clearance_m=30.0,
        service_ceiling_m=3000.0, max_lateral_deviation_m=25.0, max_vertical_deviation_m=15.0,
    )
    return EnvelopeTable(**(values | overrides))


def test_at_interpolates_linearly_between_levels():
    table = _table()
    env = table.at(2000.0)  # half-way between 1000 m and 3000 m
    assert isinstance(env, Envelope)
    assert env.max_climb_rad == pytest.approx(0.12)
    assert env.max_descent_rad == pytest.approx(0.105)
    assert env.min_speed_mps == pytest.approx(25.0) and env.max_speed_mps == pytest.approx(44.0)
    assert env.cruise_speed_mps == pytest.approx(26.5)  # the flight speed there: what controllers command
    # The radius is V(h)^2 / (g tan(planning bank)) at the interpolated speed, not the mean of the radii.
    assert env.min_turn_radius_m == pytest.approx(26.5**2 * K)
    assert env.max_curvature_per_m == pytest.approx(1.0 / (26.5**2 * K))
    assert (env.max_bank_rad, env.min_clearance_m, env.service_ceiling_m) == (math.radians(30.0), 30.0, 3000.0)
    assert (env.max_lateral_deviation_m, env.max_vertical_deviation_m) == (25.0, 15.0)
    assert table.at(1000.0).max_climb_rad == pytest.approx(0.16)  # exact at a level


def test_at_clamps_at_the_ends_of_the_table():
    table = _table()
    assert table.at(-500.0) == table.at(0.0)
    assert table.at(9000.0) == table.at(3000.0)
    assert table.at(9000.0).max_climb_rad == pytest.approx(0.08)


def test_vectorized_lookups_match_at():
    table = _table()
    z = np.array([[-100.0, 0.0, 500.0], [1700.0, 3000.0, 4000.0]])
    for method, field in (("max_curvature_per_m_at", "max_curvature_per_m"), ("max_climb_rad_at", "max_climb_rad"),
                          ("max_descent_rad_at", "max_descent_rad"), ("min_speed_mps_at", "min_speed_mps")):
        values = getattr(table, method)(z)
        assert values.shape == z.shape, method
        expected = [[getattr(table.at(h), field) for h in row] for row in z]
        np.testing.assert_allclose(values, expected, rtol=1e-12, err_msg=method)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_at_gives_the_vectorized_lookups_bit_for_bit(name):
    table = load_airframe(name).envelope_table
    levels = table.altitude_m
    heights = np.concatenate([levels, levels + 0.3, levels - 0.7, np.linspace(-500.0, levels[-1] + 500.0, 101)])
    for h in heights:
        env = table.at(float(h))
        assert (env.cruise_speed_mps, env.min_speed_mps, env.max_speed_mps, env.min_turn_radius_m, env.max_climb_rad,
                env.max_descent_rad) == (float(table.flight_speed_mps_at(h)), float(table.min_speed_mps_at(h)),
                                         float(table.max_speed_mps_at(h)), float(table.min_turn_radius_m_at(h)),
                                         float(table.max_climb_rad_at(h)), float(table.max_descent_rad_at(h))), h
    assert math.isnan(table.at(math.nan).max_climb_rad)


def test_arrays_are_read_only_copies():
    altitude = np.array([0.0, 1000.0, 3000.0])
    table = _table(altitude_m=altitude)
    altitude[1] = 5.0
    assert table.altitude_m[1] == 1000.0
    with pytest.raises(ValueError):
        table.max_climb_rad[0] = 1.0


@pytest.mark.parametrize("overrides", [
    {"altitude_m": [0.0, 2000.0, 1000.0]},  # not ascending
    {"altitude_m": [0.0]} | {k: [1.0] for k in ("min_speed_mps", "max_speed_mps", "max_climb_rad", "max_descent_rad",
                                                 "min_turn_radius_m", "flight_speed_mps")},  # one level
    {"max_climb_rad": [0.2, 0.1]},  # unequal length
    {"min_speed_mps": [20.0, math.nan, 28.0]},
])
def test_a_malformed_table_is_refused(overrides):
    with pytest.raises(ValueError, match="EnvelopeTable"):
        _table(**overrides)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_shipped_table_is_the_measured_one_with_margins(name):
    airframe = load_airframe(name)
    raw, m, table = airframe.measured_table, airframe.margins, airframe.envelope_table
    np.testing.assert_array_equal(table.altitude_m, raw.altitude_m)
    assert len(table.altitude_m) >= 6 and table.altitude_m[0] == 0.0
    assert table.altitude_m[-1] == raw.service_ceiling_m == table.service_ceiling_m
    np.testing.assert_allclose(table.min_speed_mps, m.min_speed_factor * raw.values("stall_speed_mps"))
    np.testing.assert_allclose(table.max_speed_mps, m.max_speed_factor * raw.values("max_speed_mps"))
    np.testing.assert_allclose(table.max_climb_rad, m.climb_factor * raw.values("max_climb_rad"))
    np.testing.assert_allclose(table.max_descent_rad, m.descent_factor * raw.values("max_descent_rad"))
    np.testing.assert_allclose(table.flight_speed_mps, np.maximum(m.cruise_speed_mps, table.min_speed_mps))
    bank = m.bank_limit_rad - m.turn_bank_margin_rad
    np.testing.assert_allclose(table.min_turn_radius_m, table.flight_speed_mps**2 / (GRAVITY_MPS2 * math.tan(bank)))
    assert np.all(table.min_speed_mps < table.flight_speed_mps + 1e-9) and np.all(table.flight_speed_mps < table.max_speed_mps)
    assert np.all(table.max_climb_rad > 0) and np.all(table.max_descent_rad > 0)
    corridor = airframe.corridor
    assert (table.max_lateral_deviation_m, table.max_vertical_deviation_m) == (
        corridor.max_lateral_deviation_m, corridor.max_vertical_deviation_m)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_reference_envelope_agrees_with_the_table_at_its_altitude(name):
    """``Airframe.envelope`` (from [measured]) and ``envelope_table.at`` the reference altitude: one measurement,
    [measured] rounded to fewer digits; both carry the corridor and the ceiling."""
    airframe = load_airframe(name)
    env, at = airframe.envelope, airframe.envelope_table.at(airframe.measured.altitude_m)
    for field in ("cruise_speed_mps", "min_speed_mps", "max_speed_mps", "min_turn_radius_m", "max_climb_rad", "max_descent_rad"):
        assert getattr(at, field) == pytest.approx(getattr(env, field), rel=0.01), field
    assert dataclasses.replace(at, **{f: getattr(env, f) for f in ("min_speed_mps", "max_speed_mps", "max_climb_rad",
                                                                  "max_descent_rad", "min_turn_radius_m")}) == env
    assert math.isfinite(env.max_lateral_deviation_m) and math.isfinite(env.max_vertical_deviation_m)
    assert env.max_vertical_deviation_m < env.min_clearance_m


def test_a_hand_written_envelope_has_no_corridor_and_no_ceiling():
    env = Envelope(25.0, 15.0, 35.0, 0.5, 120.0, 0.1, 0.1, 30.0)
    assert env.max_lateral_deviation_m == env.max_vertical_deviation_m == env.service_ceiling_m == math.inf


@pytest.mark.parametrize("ceiling_m", [4218.75, 8000.0, 2000.0, 3510.0])
def test_default_levels_run_from_sea_level_to_the_ceiling(ceiling_m):
    levels = default_altitudes_m(ceiling_m)
    assert levels[0] == 0.0 and levels[-1] == ceiling_m and len(levels) >= 6
    gaps = np.diff(levels)
    assert np.all(gaps > 0) and np.all(gaps <= 500.0 + 0.25 * 500.0)


# ------------------------------------------------------------------------ the airframe file's [envelope_table]

def _broken_file(tmp_path, monkeypatch, edit) -> list[str]:
    """The lines of the error loading a copy of aerosonde.toml changed by ``edit``."""
    folder = tmp_path / "airframes"
    shutil.copytree(airframe_module.AIRFRAMES_DIR, folder)
    (folder / "broken.toml").write_text(edit((folder / "aerosonde.toml").read_text()))
    monkeypatch.setattr(airframe_module, "AIRFRAMES_DIR", folder)
    with pytest.raises(airframe_module.AirframeFileError) as caught:
        airframe_module.load_airframe("broken")
    return str(caught.value).splitlines()


def _replace_line(text: str, key: str, value: str) -> str:
    """``text`` with the [envelope_table] line of ``key`` set to ``value``."""
    start = text.index("[envelope_table]")
    line_start = text.index(f"\n{key} = ", start) + 1
    line_end = text.index("\n", line_start)
    return text[:line_start] + f"{key} = {value}" + text[line_end:]


def test_unequal_table_lengths_are_one_line_naming_file_and_key(tmp_path, monkeypatch):
    lines = _broken_file(tmp_path, monkeypatch, lambda t: _replace_line(t, "max_climb_deg", "[14.0, 13.0]"))
    assert lines == ["broken.toml: [envelope_table] max_climb_deg: expected 17 values (one per altitude_m), got 2"]


def test_descending_altitudes_are_one_line_naming_file_and_key(tmp_path, monkeypatch):
    def edit(text):
        text = _replace_line(text, "altitude_m", "[0.0, 2000.0, 1000.0]")
        for key in ("stall_speed_mps", "max_speed_mps", "cruise_throttle", "max_climb_deg", "max_descent_deg"):
            text = _replace_line(text, key, "[20.0, 21.0, 22.0]" if "speed" in key else "[0.3, 0.3, 0.3]")
        return text

    lines = _broken_file(tmp_path, monkeypatch, edit)
    assert lines == ["broken.toml: [envelope_table] altitude_m: expected strictly ascending altitudes, got [0.0, 2000.0, 1000.0]"]


def test_missing_table_and_bad_corridor_are_reported_together(tmp_path, monkeypatch):
    def edit(text):
        start, end = text.index("[envelope_table]"), text.index("[envelope]")
        return (text[:start] + text[end:]).replace("max_vertical_deviation_m = 15.0", "max_vertical_deviation_m = -1.0")

    lines = _broken_file(tmp_path, monkeypatch, edit)
    assert lines == [
        "broken.toml: missing required key 'envelope_table'",
        "broken.toml: [corridor] max_vertical_deviation_m: expected a value > 0, got -1",
    ]
