"""A point-mass aircraft and the closed loop around it, for the controller and plant tests."""

from __future__ import annotations

import math

from aircraft.point_mass import InnerLoopLags, PointMassPlant
from aircraft.types import Envelope
from flight.closed_loop import fly, initial_condition
from flight.reference import reference_from_samples

ENVELOPE = Envelope(cruise_speed_mps=50.0, min_speed_mps=33.0, max_speed_mps=65.0, max_bank_rad=math.radians(30.0),
                    min_turn_radius_m=545.0, max_climb_rad=math.radians(6.0), max_descent_rad=math.radians(6.0),
                    min_clearance_m=50.0)
LAGS = InnerLoopLags(tau_roll_s=1.1, tau_flight_path_s=0.9, tau_airspeed_s=7.0)


def fly_point_mass(samples, controller, *, wind=(0.0, 0.0, 0.0), max_time_s=400.0, rate_hz=10.0):
    """The flight log of ``controller`` following ``samples`` on the point mass with :data:`LAGS`."""
    reference = reference_from_samples(samples)
    plant = PointMassPlant(LAGS, wind_mps=wind)
    initial = initial_condition(reference, ENVELOPE.cruise_speed_mps, wind)
    return fly(plant, controller, reference, initial=initial,
               seed=0, controller_rate_hz=rate_hz, goal_radius_m=20.0, max_time_s=max_time_s)
