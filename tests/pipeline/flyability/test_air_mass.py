"""The flight in the air mass (pipeline/flyability/kinds.py, checker.py; docs/flyability.md): the same
air-relative flight gets the same verdict in any wind; the climb read from the energy the aircraft has;
bank, load factor and airspeed against the airframe's own limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.flyability.checker import check
from pipeline.flyability.limits import aircraft_limits
from pipeline.flyability.trajectory import Trajectory
from pipeline.flyability.verdict import FLYABLE, decide
from tests.helpers.trajectories import FlatMap as Flat

G = 9.80665
AIRSPEED = 25.0


@pytest.fixture(scope="module")
def uav_limits():
    return aircraft_limits(load_scenario("uav_hills"))


def _logged(t, air_position, air_velocity, wind, *, roll=None, airspeed=None, z0=300.0):
    """A log of a flight whose path through the air is given, flown in a steady ``wind`` (its columns logged)."""
    position = air_position + np.outer(t, wind) + [0.0, 0.0, z0]
    velocity = air_velocity + wind
    n = len(t)
    return Trajectory(t, position, velocity, roll_rad=roll, airspeed_mps=np.full(n, AIRSPEED) if airspeed is None else airspeed,
                      wind_x_mps=np.full(n, wind[0]), wind_y_mps=np.full(n, wind[1]), wind_z_mps=np.full(n, wind[2]))


def _turning(bank_deg: float, seconds: float = 120.0, airspeed: float = AIRSPEED):
    """A coordinated turn through the air at ``airspeed`` and ``bank_deg``: positions and velocities in the air."""
    radius = airspeed**2 / (G * math.tan(math.radians(bank_deg)))
    t = np.arange(0.0, seconds, 0.05)
    angle = airspeed * t / radius
    p = radius * np.column_stack([np.sin(angle), 1.0 - np.cos(angle), np.zeros_like(t)])
    v = airspeed * np.column_stack([np.cos(angle), np.sin(angle), np.zeros_like(t)])
    return t, p, v


@pytest.mark.parametrize("logged_roll", [True, False])
def test_the_same_air_relative_turn_gets_the_same_verdict_in_winds_from_eight_directions(uav_limits, logged_roll):
    t, p, v = _turning(28.0)  # within the 30 deg bank limit: a 120 m radius in the air, the airframe needs 110 m
    verdicts, worst = set(), []
    for from_deg in range(0, 360, 45):
        wind = 10.0 * np.array([-math.sin(math.radians(from_deg)), -math.cos(math.radians(from_deg)), 0.0])
        log = _logged(t, p, v, wind, roll=np.full(len(t), math.radians(28.0)) if logged_roll else None)
        result = check(log, uav_limits, Flat(), source="flown", tolerance=0.02, wind_mps=wind)
        verdicts.add(decide(flown=result, termination="goal_reached").verdict)
        worst.append(float(result.series["curvature"][50:-50].max()))
        assert not [v.kind for v in result.violations if v.kind in ("curvature", "bank")]
    assert verdicts == {FLYABLE}
    assert max(worst) == pytest.approx(min(worst), rel=0.01)  # one curvature through the air, whatever the wind
    # read over the ground, the same flight turns tighter into the wind: the calm-air reading fails it
    wind = np.array([0.0, -10.0, 0.0])
    ground = check(_logged(t, p, v, wind), uav_limits, Flat(), source="flown", tolerance=0.02, wind_mps=(0.0, 0.0, 0.0))
    assert any(v.kind == "curvature" and v.sustained for v in ground.violations)


def test_a_turn_beyond_the_bank_limit_is_too_tight_in_any_wind(uav_limits):
    t, p, v = _turning(36.0)
    for from_deg in (0, 90, 180, 270):
        wind = 10.0 * np.array([-math.sin(math.radians(from_deg)), -math.cos(math.radians(from_deg)), 0.0])
        result = check(_logged(t, p, v, wind, roll=np.full(len(t), math.radians(36.0))), uav_limits, Flat(),
                       source="flown", tolerance=0.02, wind_mps=wind)
        kinds = {v.kind for v in result.sustained}
        assert {"curvature", "bank"} <= kinds


def test_a_gust_that_carries_the_aircraft_is_not_a_tighter_turn(uav_limits):
    # a 27 deg turn through the air while a gust from the side builds to 4 m/s over 4 s: over the
    # ground (less the mean wind) the track bends with the gust, the aircraft's turn does not
    t, p, v = _turning(27.0, seconds=60.0)
    mean = np.array([-8.0, 0.0, 0.0])
    gust_y = 4.0 * np.clip((t - 20.0) / 4.0, 0.0, 1.0) * (t < 34.0) * np.clip((38.0 - t) / 4.0, 0.0, 1.0)
    wind = np.column_stack([np.full_like(t, mean[0]), gust_y, np.zeros_like(t)])
    drift = np.cumsum(wind, axis=0) * 0.05
    log = Trajectory(t, p + drift + [0.0, 0.0, 300.0], v + wind, roll_rad=np.full(len(t), math.radians(27.0)),
                     airspeed_mps=np.full(len(t), AIRSPEED), wind_x_mps=wind[:, 0], wind_y_mps=wind[:, 1],
                     wind_z_mps=wind[:, 2])
    result = check(log, uav_limits, Flat(), source="flown", tolerance=0.02, wind_mps=mean)
    assert not [x for x in result.violations if x.kind in ("curvature", "bank")]
    # the same log without its roll: the kinematic reading of the ground track less the mean wind
    bare = Trajectory(t, log.position_m, log.velocity_mps, airspeed_mps=log.airspeed_mps)
    kinematic = check(bare, uav_limits, Flat(), source="flown", tolerance=0.02, wind_mps=mean)
    assert float(kinematic.series["curvature"].max()) > 1.02 * float(result.series["curvature"].max())


@pytest.mark.parametrize(("bank_deg", "too_tight"), [(28.0, False), (33.0, True)])
def test_a_slow_turn_is_judged_at_the_bank_limit_at_its_own_airspeed(uav_limits, bank_deg, too_tight):
    # slowed to 21 m/s (climbing behind its plan), 28 deg of bank turns on a 90 m radius: tighter than the
    # 110 m the airframe needs at its 25 m/s flight speed, yet within the bank limit; 33 deg is not
    speed = 21.0
    t, p, v = _turning(bank_deg, airspeed=speed)
    wind = np.array([-8.0, 0.0, 0.0])
    log = _logged(t, p, v, wind, roll=np.full(len(t), math.radians(bank_deg)), airspeed=np.full(len(t), speed))
    result = check(log, uav_limits, Flat(), source="flown", tolerance=0.02, wind_mps=wind)
    assert speed**2 / (G * math.tan(math.radians(bank_deg))) < 1.0 / uav_limits.max_curvature_per_m
    assert any(v.kind == "curvature" and v.sustained for v in result.violations) is too_tight
    assert any(v.kind == "bank" and v.sustained for v in result.violations) is too_tight


def _climbing(climb_deg: float, seconds: float = 60.0):
    t = np.arange(0.0, seconds, 0.05)
    gamma = math.radians(climb_deg)
    v = np.tile([AIRSPEED * math.cos(gamma), 0.0, AIRSPEED * math.sin(gamma)], (len(t), 1))
    return t, np.outer(t, v[0]), v


def test_an_updraft_lifts_the_aircraft_but_is_not_its_climb(uav_limits):
    t, p, v = _climbing(13.0)  # through the air: within the 14.9 deg the aerosonde sustains at 1 km
    rising = np.array([0.0, 0.0, 3.0])  # over the ground it climbs at 19.7 deg
    log = _logged(t, p, v, rising, z0=1000.0)
    result = check(log, uav_limits, Flat(), source="flown", tolerance=0.02, energy_window_s=7.1)
    assert not [x for x in result.violations if x.kind == "climb"]
    assert math.degrees(float(np.median(result.series["climb"]))) == pytest.approx(13.0, abs=0.3)
    steep = check(_logged(t, *_climbing(17.0)[1:], rising * 0.0, z0=1000.0), uav_limits, Flat(), source="flown",
                  tolerance=0.02, energy_window_s=7.1)
    assert any(x.kind == "climb" and x.sustained for x in steep.violations)  # more excess power than the airframe has


@pytest.mark.parametrize(("below_limit_deg", "flagged"), [(0.5, False), (-1.5, True)])
def test_a_fast_descent_is_judged_at_its_own_airspeed(uav_limits, below_limit_deg, flagged):
    # a steady descent at 30 m/s (1.2 x the flight speed): its energy falls 1.2 x as fast as the same
    # angle's at 25 m/s, and the aircraft's steepest steady descent is no shallower there (D/W grows)
    limit_deg = math.degrees(float(uav_limits.at_altitudes("max_descent_rad", np.array([1000.0]))[0]))
    speed, gamma = 30.0, math.radians(-(limit_deg - below_limit_deg))
    t = np.arange(0.0, 60.0, 0.05)
    v = np.tile([speed * math.cos(gamma), 0.0, speed * math.sin(gamma)], (len(t), 1))
    log = Trajectory(t, np.outer(t, v[0]) + [0.0, 0.0, 1000.0], v, airspeed_mps=np.full(len(t), speed))
    result = check(log, uav_limits, Flat(), source="flown", tolerance=0.02, energy_window_s=7.1)
    assert any(x.kind == "descent" and x.sustained for x in result.violations) is flagged


def test_an_exchange_of_speed_for_height_is_no_climb(uav_limits):
    t = np.arange(0.0, 40.0, 0.05)
    # a zoom: airspeed falls from 25 to 20 m/s while the aircraft rises at 9 m/s for 4 s, then flies level
    zoom = (t > 10.0) & (t < 14.0)
    vz = np.where(zoom, 9.0, 0.0)
    airspeed = np.where(t < 10.0, 25.0, np.where(t < 14.0, 25.0 - 1.25 * (t - 10.0), 20.0))
    vx = np.sqrt(np.maximum(airspeed**2 - vz**2, 1.0))
    position = np.column_stack([np.cumsum(vx) * 0.05, np.zeros_like(t), 1000.0 + np.cumsum(vz) * 0.05])
    log = Trajectory(t, position, np.column_stack([vx, np.zeros_like(t), vz]), airspeed_mps=airspeed)
    result = check(log, uav_limits, Flat(), source="flown", tolerance=0.02, energy_window_s=7.1)
    assert not [x for x in result.sustained if x.kind == "climb"]  # 21 deg over 4 s, but paid for with speed
    flight_path = check(log, uav_limits, Flat(), source="flown", tolerance=0.02)  # the flight-path angle reading
    assert any(x.kind == "climb" and x.sustained for x in flight_path.violations)


def test_airspeed_below_the_stall_speed_and_a_pull_beyond_the_wing_are_violations(uav_limits):
    t, p, v = _climbing(0.0, seconds=30.0)
    airspeed = np.where((t > 10) & (t < 14), 15.0, AIRSPEED)  # the aerosonde stalls at 16.7 m/s at 1 km
    slow = check(_logged(t, p, v, np.zeros(3), airspeed=airspeed, z0=1000.0), uav_limits, Flat(), source="flown")
    (low,) = [x for x in slow.sustained if x.kind == "low_airspeed"]
    assert low.worst == pytest.approx(15.0) and low.limit == pytest.approx(16.7, abs=0.05)
    # a 2.5 g pull at 25 m/s: the wing holds (25 / 16.7)^2 = 2.24 g
    radius = AIRSPEED**2 / (1.5 * G)
    angle = AIRSPEED * (t - t[0]) / radius
    p = radius * np.column_stack([np.sin(angle), np.zeros_like(t), 1.0 - np.cos(angle)])
    v = AIRSPEED * np.column_stack([np.cos(angle), np.zeros_like(t), np.sin(angle)])
    a = AIRSPEED**2 / radius * np.column_stack([-np.sin(angle), np.zeros_like(t), np.cos(angle)])
    loop = Trajectory(t[:40], p[:40] + [0.0, 0.0, 1000.0], v[:40], a[:40], airspeed_mps=np.full(40, AIRSPEED))
    pulled = check(loop, uav_limits, Flat(), source="flown", min_duration_s=0.5)
    (load,) = [x for x in pulled.violations if x.kind == "load_factor"]
    assert load.worst == pytest.approx(2.5, abs=0.01) and load.limit == pytest.approx((25.0 / 16.7) ** 2, rel=0.01)
