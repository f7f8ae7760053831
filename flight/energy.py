"""Command bounds that respect the aircraft's energy where it flies: climb, descent and airspeed at altitude.

A path-following controller that commands the climb a plan asks for, whatever the altitude, lets a
light aircraft near its ceiling trade airspeed for height until the inner loops give up and it
dives or stalls. So every step bounds the commands by the envelope at the aircraft's altitude
(:meth:`aircraft.types.EnvelopeTable.at`, or the one-altitude envelope when there is no table):

* flight-path angle in ``[-max_descent(h), max_climb(h)]``: never more climb than it can sustain;
* while the plan climbs, never below level: it climbs at the best sustainable angle and re-joins
  the plan instead of diving away from it;
* airspeed first: more than ``SLOW_MARGIN_MPS`` below the minimum speed at that altitude it climbs
  no more (the energy goes into speed), and the airspeed command never goes below that minimum speed.
"""

from __future__ import annotations

from dataclasses import dataclass

from aircraft.types import AircraftState, Envelope

CLIMBING_PLAN_RAD = 0.01  # a plan steeper than this (0.6 deg) climbs; shallower is level flight
# how far below its minimum speed an aircraft must be before it stops climbing: the flight speed is
# that minimum where the minimum exceeds cruise, and a flight at it jitters around it
SLOW_MARGIN_MPS = 1.0


@dataclass(frozen=True)
class CommandBounds:
    """Bounds of the flight-path angle (rad) and airspeed (m/s) commands for one control step."""

    min_flight_path_rad: float
    max_flight_path_rad: float
    min_airspeed_mps: float
    max_airspeed_mps: float
    flight_speed_mps: float  # the airspeed to fly: cruise, or the minimum speed where that is higher


def command_bounds(envelope: Envelope, state: AircraftState, plan_flight_path_rad: float,
                   envelope_table=None) -> CommandBounds:
    """The bounds at the aircraft's altitude and airspeed (see the module docstring)."""
    here = envelope_table.at(float(state.position_m[2])) if envelope_table is not None else envelope
    lowest, highest = -here.max_descent_rad, here.max_climb_rad
    if plan_flight_path_rad > CLIMBING_PLAN_RAD:
        lowest = max(lowest, 0.0)
    if state.airspeed_mps < here.min_speed_mps - SLOW_MARGIN_MPS:
        highest = min(highest, 0.0)
    lowest = min(lowest, highest)
    v_max = max(here.max_speed_mps, here.min_speed_mps)
    flight_speed = min(max(envelope.cruise_speed_mps, here.min_speed_mps), v_max)
    return CommandBounds(lowest, highest, here.min_speed_mps, v_max, flight_speed)
