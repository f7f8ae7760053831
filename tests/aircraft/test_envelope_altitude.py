"""The envelope over altitude against the real JSBSim (aircraft/envelope_sweep.py): the shipped tables against fresh
sweeps, the service ceiling's bisection, free-air trims at sea level, where the table stops, and the mixture switch
the c172p's table relies on along a climb (aircraft/jsbsim_plant.py)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.airframe import AIRFRAMES, load_airframe
from aircraft.envelope_sweep import (
    SERVICE_CEILING_CLIMB_MPS,
    measure_envelope,
    measure_envelope_table,
    service_ceiling,
    trim_throttle,
)
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.types import Command, InitialCondition
from tests.helpers.plants import Flat

pytestmark = pytest.mark.jsbsim

# Stated accuracy of the shipped table: a fresh sweep at a level reproduces it within these (the sweep's own
# tolerances are 0.1 m/s and 0.05 deg; the file rounds to 0.01).
SPEED_TOLERANCE_MPS = 0.3
ANGLE_TOLERANCE_RAD = math.radians(0.3)
THROTTLE_TOLERANCE = 0.01


def _level(airframe, altitude_m):
    """The shipped raw level at ``altitude_m`` (one of the table's altitudes)."""
    for level in airframe.measured_table.levels:
        if level.altitude_m == altitude_m:
            return level
    raise AssertionError(f"{altitude_m} m is not a level of {airframe.name}'s table")


# aerosonde at 3000 m: the climb edge's flat top near 15 deg; c172p at 2500 m: rich below 1750 m, lean here;
# c172p at 4000 m: near the ceiling, power-limited (c172p's 1000 m sweep takes ~20 s: its failed climb trims are slow).
@pytest.mark.slow
@pytest.mark.parametrize(("name", "altitude_m"), [("aerosonde", 1000.0), ("aerosonde", 3000.0), ("c172p", 2500.0), ("c172p", 4000.0)])
def test_shipped_table_matches_a_fresh_sweep(name, altitude_m):
    airframe = load_airframe(name)
    shipped, fresh = _level(airframe, altitude_m), measure_envelope(airframe, altitude_m=altitude_m).measured
    assert fresh.stall_speed_mps == pytest.approx(shipped.stall_speed_mps, abs=SPEED_TOLERANCE_MPS)
    assert fresh.max_speed_mps == pytest.approx(shipped.max_speed_mps, abs=SPEED_TOLERANCE_MPS)
    assert fresh.flight_speed_mps == pytest.approx(shipped.flight_speed_mps, abs=SPEED_TOLERANCE_MPS)
    assert fresh.max_climb_rad == pytest.approx(shipped.max_climb_rad, abs=ANGLE_TOLERANCE_RAD)
    assert fresh.max_descent_rad == pytest.approx(shipped.max_descent_rad, abs=ANGLE_TOLERANCE_RAD)
    assert fresh.cruise_throttle == pytest.approx(shipped.cruise_throttle, abs=THROTTLE_TOLERANCE)


def test_ceiling_bisection_brackets_the_100_ft_per_min_crossing():
    """c172p: a 0.508 m/s climb at cruise trims one tolerance below the ceiling found and fails one above it;
    the shipped ceiling is that one, and the table's top level still climbs at least 0.508 m/s."""
    airframe = load_airframe("c172p")
    search = service_ceiling(airframe)
    cruise, h = airframe.margins.cruise_speed_mps, search.service_ceiling_m
    assert not search.capped and search.climb_rate_mps == pytest.approx(0.508)
    assert search.flight_path_rad == pytest.approx(math.asin(0.508 / cruise))
    assert math.isfinite(trim_throttle(airframe, cruise, search.flight_path_rad, h - search.tolerance_m))
    assert math.isfinite(trim_throttle(airframe, cruise, search.flight_path_rad, h))
    assert not math.isfinite(trim_throttle(airframe, cruise, search.flight_path_rad, h + search.tolerance_m))
    failed_above = [t.altitude_m for t in search.trials if not t.trimmed and t.altitude_m > h]
    assert min(failed_above) - h <= search.tolerance_m
    assert h == pytest.approx(airframe.measured_table.service_ceiling_m, abs=0.1)  # the file rounds to 0.1 m
    top = airframe.measured_table.levels[-1]
    assert top.flight_speed_mps * math.sin(top.max_climb_rad) >= SERVICE_CEILING_CLIMB_MPS


def test_ceiling_search_reports_its_cap():
    airframe = load_airframe("aerosonde")
    search = service_ceiling(airframe, cap_m=2000.0)
    assert search.capped and search.service_ceiling_m == 2000.0 and all(t.trimmed for t in search.trials)


@pytest.mark.parametrize("name", AIRFRAMES)
def test_trims_at_sea_level_succeed_in_free_air(name):
    """Trims are of free flight: at 0 m the terrain sits below, not under the wheels."""
    airframe = load_airframe(name)
    cruise = airframe.margins.cruise_speed_mps
    assert 0.0 < trim_throttle(airframe, cruise, 0.0, 0.0) < 1.0
    assert math.isfinite(trim_throttle(airframe, cruise, math.radians(3.0), 0.0))
    assert _level(airframe, 0.0).stall_speed_mps < airframe.measured.stall_speed_mps  # denser air: a lower true stall speed


@pytest.mark.slow
def test_table_stops_where_level_flight_at_cruise_no_longer_trims():
    """aerosonde at 9 km: its 25 m/s cruise is below the stall speed there. Levels are sorted; progress gets a line each."""
    airframe = load_airframe("aerosonde")
    lines = []
    sweep = measure_envelope_table(airframe, [2000.0, 9000.0, 0.0, 10_000.0], speed_tolerance_mps=0.5,
                                   angle_tolerance_rad=math.radians(0.5), ceiling_cap_m=1000.0, progress=lines.append)
    assert [m.altitude_m for m in sweep.measured] == [0.0, 2000.0]
    assert sweep.untrimmed_altitudes_m == (9000.0, 10_000.0)
    assert sweep.service_ceiling_m == 1000.0 and sweep.ceiling.capped
    assert len(lines) == 4 and "9000 m" in lines[-1]  # the ceiling, two levels, the stop
    np.testing.assert_array_equal(sweep.measured_table.altitude_m, [0.0, 2000.0])
    assert len(sweep.trials) == len(sweep.ceiling.trials) + sum(len(level.trials) for level in sweep.levels)


def test_c172p_mixture_follows_the_altitude_along_a_flight():
    """Rich below 1750 m, lean above, switched as the aircraft crosses (the rule the table was trimmed with)."""
    airframe = load_airframe("c172p")
    plant = JSBSimPlant(airframe, Flat())
    plant.reset(InitialCondition(np.array([0.0, 0.0, 1730.0]), 0.0, 0.0, 50.0), seed=0)
    assert plant.mixture == 1.0
    climb, descent = Command(0.0, math.radians(4.0), 50.0), Command(0.0, math.radians(-4.0), 50.0)
    assert plant.advance(climb, 120 * 10).position_m[2] > 1760.0 and plant.mixture == airframe.lean_mixture
    assert plant.advance(descent, 120 * 20).position_m[2] < 1740.0 and plant.mixture == 1.0
    plant.reset(InitialCondition(np.array([0.0, 0.0, 2500.0]), 0.0, 0.0, 50.0), seed=0)
    assert plant.mixture == airframe.lean_mixture
