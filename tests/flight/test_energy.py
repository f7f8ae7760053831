"""flight.energy: flight-path and airspeed command bounds from the envelope where the aircraft flies."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from aircraft.airframe import load_airframe
from aircraft.types import AircraftState, Envelope
from flight.energy import command_bounds

ENVELOPE = Envelope(cruise_speed_mps=50.0, min_speed_mps=33.0, max_speed_mps=65.0, max_bank_rad=math.radians(30.0),
                    min_turn_radius_m=300.0, max_climb_rad=math.radians(6.0), max_descent_rad=math.radians(6.0),
                    min_clearance_m=50.0)


class Table:
    """An envelope by altitude: less climb and a higher minimum speed above 2 km."""

    def at(self, altitude_m: float) -> Envelope:
        if altitude_m < 2000.0:
            return ENVELOPE
        return replace(ENVELOPE, max_climb_rad=math.radians(3.0), min_speed_mps=52.0)


def state(z_m: float, airspeed_mps: float = 50.0) -> AircraftState:
    return AircraftState(t_s=0.0, position_m=np.array([0.0, 0.0, z_m]), velocity_mps=np.array([airspeed_mps, 0.0, 0.0]),
                         roll_rad=0.0, pitch_rad=0.0, yaw_rad=0.0, airspeed_mps=airspeed_mps, terrain_m=0.0)


def test_the_envelope_at_the_aircraft_s_altitude_bounds_the_commands():
    low = command_bounds(ENVELOPE, state(500.0), 0.0, Table())
    high = command_bounds(ENVELOPE, state(2500.0, 53.0), 0.0, Table())
    assert math.isclose(low.max_flight_path_rad, math.radians(6.0)) and math.isclose(high.max_flight_path_rad, math.radians(3.0))
    assert low.flight_speed_mps == 50.0 and high.flight_speed_mps == 52.0  # cruise, or the minimum speed up there
    assert high.min_airspeed_mps == 52.0


def test_never_below_level_while_the_plan_climbs_and_airspeed_comes_first():
    climbing = command_bounds(ENVELOPE, state(500.0), math.radians(5.0), Table())
    assert climbing.min_flight_path_rad == 0.0 and climbing.max_flight_path_rad > 0.0
    level = command_bounds(ENVELOPE, state(500.0), 0.0, Table())
    assert math.isclose(level.min_flight_path_rad, -math.radians(6.0))
    at_the_minimum = command_bounds(ENVELOPE, state(2500.0, 51.5), math.radians(5.0), Table())  # jitter around 52
    assert at_the_minimum.max_flight_path_rad == math.radians(3.0)
    slow = command_bounds(ENVELOPE, state(2500.0, 45.0), math.radians(5.0), Table())
    assert slow.max_flight_path_rad == 0.0 and slow.min_flight_path_rad == 0.0  # level: the energy goes into speed
    assert command_bounds(ENVELOPE, state(2500.0), 0.0).max_flight_path_rad == ENVELOPE.max_climb_rad  # no table


class Duck:
    """The same table seen only through ``at()`` (the general path)."""

    def __init__(self, table):
        self.table = table

    def at(self, altitude_m: float) -> Envelope:
        return self.table.at(altitude_m)


def test_an_envelope_table_gives_the_numbers_of_its_at_on_plain_floats():
    for name in ("c172p", "aerosonde"):
        airframe = load_airframe(name)
        table = airframe.envelope_table
        altitudes = np.concatenate([np.linspace(-300.0, table.altitude_m[-1] + 300.0, 401), table.altitude_m])
        for z in altitudes:
            for airspeed in (0.6 * airframe.envelope.min_speed_mps, airframe.envelope.cruise_speed_mps):
                for plan in (0.0, 0.05):
                    fast = command_bounds(airframe.envelope, state(float(z), airspeed), plan, table)
                    assert fast == command_bounds(airframe.envelope, state(float(z), airspeed), plan, Duck(table)), z
