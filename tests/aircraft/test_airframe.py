"""Airframe files (aircraft/airframe.py, aircraft/airframes/): every shipped file loads with a consistent envelope;
an unknown name lists the known ones; a file is read once until it changes."""

from __future__ import annotations

import dataclasses
import math
import os
import shutil

import pytest

import aircraft.airframe as airframe_module
from aircraft.airframe import AIRFRAMES, UnknownAirframeError, load_airframe


@pytest.mark.parametrize("name", AIRFRAMES)
def test_every_airframe_file_loads_with_a_consistent_envelope(name):
    airframe = load_airframe(name)
    env = airframe.envelope
    assert env.min_speed_mps > airframe.measured.stall_speed_mps
    assert env.min_speed_mps < env.cruise_speed_mps < env.max_speed_mps
    assert 0 < env.max_climb_rad < airframe.measured.max_climb_rad
    assert 0 < env.max_descent_rad < airframe.measured.max_descent_rad
    assert env.min_turn_radius_m > env.cruise_speed_mps**2 / (9.80665 * math.tan(env.max_bank_rad))
    assert airframe.limits.max_abs_bank_rad > env.max_bank_rad
    assert airframe.limits.stall_airspeed_mps < airframe.measured.stall_speed_mps


def test_bad_airframe_name_lists_the_known_ones():
    with pytest.raises(UnknownAirframeError) as info:
        load_airframe("c173")
    message = str(info.value)
    assert "c173" in message and "c172p" in message
    assert isinstance(info.value, ValueError)


def test_an_airframe_is_read_once_and_is_immutable():
    airframe = load_airframe("c172p")
    assert load_airframe("c172p") is airframe
    with pytest.raises(dataclasses.FrozenInstanceError):
        airframe.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        airframe.margins.cruise_speed_mps = 1.0
    assert isinstance(airframe.measured_table.levels, tuple)
    assert not airframe.envelope_table.altitude_m.flags.writeable


def test_an_edited_airframe_file_is_read_again(tmp_path, monkeypatch):
    folder = tmp_path / "airframes"
    shutil.copytree(airframe_module.AIRFRAMES_DIR, folder)
    monkeypatch.setattr(airframe_module, "AIRFRAMES_DIR", folder)
    first = load_airframe("aerosonde")
    assert load_airframe("aerosonde") is first and first.source == folder / "aerosonde.toml"
    file = folder / "aerosonde.toml"
    text = file.read_text()
    file.write_text(text.replace(f'description = "{first.description}"', 'description = "edited"'))
    stat = file.stat()
    os.utime(file, ns=(stat.st_atime_ns, stat.st_mtime_ns + 1_000_000))  # a later time even on a coarse clock
    assert load_airframe("aerosonde").description == "edited"


def test_one_flight_and_its_report_read_the_airframe_file_once(monkeypatch):
    import flightworthy

    reads = []
    original = airframe_module._read_file
    monkeypatch.setattr(airframe_module, "_read_file", lambda file: reads.append(file.name) or original(file))
    airframe_module._airframe_of_file.cache_clear()
    scenario = flightworthy.load_scenario("open_plains")
    planned = flightworthy.plan(scenario, seed=2, budget=100, refine="none")
    flown = flightworthy.fly(scenario, planned, seed=2, plant="point-mass")
    flightworthy.check(scenario, planned, flown)
    assert reads == [f"{scenario.aircraft.name}.toml"]
