"""The L1 guidance law (flight/l1.py) on the point-mass plant."""

from __future__ import annotations

import numpy as np
import pytest

from aircraft.point_mass import PointMassPlant
from aircraft.types import InitialCondition, Termination
from flight.closed_loop import fly
from flight.l1 import L1Controller
from flight.paths import straight_line
from flight.reference import reference_from_samples
from tests.helpers.tracking import ENVELOPE, LAGS


def test_l1_tracks_a_straight_line_from_an_offset():
    reference = reference_from_samples(straight_line(2500.0))
    plant = PointMassPlant(LAGS)
    initial = InitialCondition((0.0, 40.0, 520.0), 0.0, 0.0, 50.0)  # 40 m left and 20 m above
    log = fly(plant, L1Controller(ENVELOPE), reference, initial=initial, seed=0, controller_rate_hz=10.0,
              goal_radius_m=20.0, max_time_s=100.0)
    lateral = np.abs(log.columns["lateral_cross_track_m"])
    vertical = np.abs(log.columns["vertical_cross_track_m"])
    assert log.termination is Termination.GOAL_REACHED
    assert lateral[0] == pytest.approx(40.0, abs=0.1)
    assert lateral[-100:].max() < 0.5 and vertical[-100:].max() < 0.5
