"""Command bounds that respect the aircraft's energy where it flies: climb, descent and airspeed at altitude.

A path-following controller that commands the climb a plan asks for, whatever the altitude, lets a
light aircraft near its ceiling trade airspeed for height until the inner loops give up and it
dives or stalls. So every step bounds the commands by the envelope at the aircraft's altitude
(:meth:`aircraft.types.EnvelopeTable.at`, or the one-altitude envelope when there is no table):

* flight-path angle in ``[-max_descent(h), max_climb(h)]``: never more climb than it can sustain;
* while the plan climbs, never below level: it climbs at the best sustainable angle and re-joins
  the plan instead of diving away from it;
* airspeed first: more than ``SLOW_MARGIN_MPS`` below the minimum speed at that altitude it climbs
  no more (the energy goes into speed), and the airspeed command never goes below that minimum speed;
* and while the plan climbs, the airspeed command stays within ``CLIMB_SPEED_MARGIN_MPS`` of the flight
  speed: the engine's excess power goes into the climb. The controllers' models give a faster aircraft
  a steeper climb for the same flight-path angle, which the real one, its power spent, cannot fly (an
  NMPC behind a climbing plan in a tailwind commanded 38 m/s to the aerosonde's 25 and fell 16 m
  below it; docs/flyability.md, "The flight in the air mass").
"""

from __future__ import annotations

from dataclasses import dataclass

from aircraft.types import AircraftState, Envelope, EnvelopeTable

CLIMBING_PLAN_RAD = 0.01  # a plan steeper than this (0.6 deg) climbs; shallower is level flight
# how far below its minimum speed an aircraft must be before it stops climbing: the flight speed is
# that minimum where the minimum exceeds cruise, and a flight at it jitters around it
SLOW_MARGIN_MPS = 1.0
CLIMB_SPEED_MARGIN_MPS = 2.0  # while the plan climbs, the airspeed command stays this close to the flight speed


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
    return CommandBounds(*command_bound_values(envelope, float(state.position_m[2]), state.airspeed_mps,
                                               plan_flight_path_rad, envelope_table))


def command_bound_values(envelope: Envelope, altitude_m: float, airspeed_mps: float, plan_flight_path_rad: float,
                         envelope_table=None) -> tuple[float, float, float, float, float]:
    """:func:`command_bounds`' numbers as a tuple in :class:`CommandBounds`' order (a controller's step
    needs no dataclass: building one costs about 2 µs, a third of this function)."""
    if isinstance(envelope_table, EnvelopeTable):  # the four columns needed, on plain floats
        min_speed, max_speed, max_climb, max_descent = envelope_table.bounds_at(altitude_m)
    else:  # any object with at(altitude) -> Envelope, or the one-altitude envelope
        here = envelope_table.at(altitude_m) if envelope_table is not None else envelope
        min_speed, max_speed = here.min_speed_mps, here.max_speed_mps
        max_climb, max_descent = here.max_climb_rad, here.max_descent_rad
    lowest, highest = -max_descent, max_climb
    climbing = plan_flight_path_rad > CLIMBING_PLAN_RAD
    if climbing:
        lowest = max(lowest, 0.0)
    if airspeed_mps < min_speed - SLOW_MARGIN_MPS:
        highest = min(highest, 0.0)
    lowest = min(lowest, highest)
    v_max = max(max_speed, min_speed)
    flight_speed = min(max(envelope.cruise_speed_mps, min_speed), v_max)
    if climbing:
        v_max = min(v_max, flight_speed + CLIMB_SPEED_MARGIN_MPS)
    return lowest, highest, min_speed, v_max, flight_speed
