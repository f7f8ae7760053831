"""The JSBSim plant (aircraft/jsbsim_plant.py) against the real JSBSim: trim, coordinated turn, climb, terrain strike,
seeds, silence, ``advance`` (many steps in one call) flying the same flight as single steps, and the UAV at its
60 Hz default within a metre of the same flight at 120 Hz (docs/performance.md#plant-rate)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aircraft.airframe import AIRFRAMES, load_airframe
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.plant import Wind
from aircraft.types import Command, InitialCondition, Termination, TrimError
from flightworthy.protocols import Plant
from tests.helpers.plants import Flat, Hill, state_row

pytestmark = pytest.mark.jsbsim

G = 9.80665
UAV = "aerosonde"
# The project's UAV file is written by another team member; until it exists its cases are skipped.
NAMES = sorted(set(AIRFRAMES) | {UAV})


class Ridge:
    """A north-south ridge: h * exp(-((x - x0) / s)^2), independent of y."""

    x_bounds_m = (-1000.0, 10_000.0)
    y_bounds_m = (-5000.0, 5000.0)

    def __init__(self, x0_m, h_m, s_m):
        self.x0_m, self.h_m, self.s_m = x0_m, h_m, s_m

    def height(self, x_m, y_m):
        return self.h_m * np.exp(-(((np.asarray(x_m) - self.x0_m) / self.s_m) ** 2))


def _fly(plant, command, duration_s):
    states = []
    for _ in range(int(round(duration_s / plant.dt_s))):
        states.append(plant.step(command))
        if plant.termination is not None:
            break
    return states


def _start(airframe, altitude_m=1000.0, flight_path_rad=0.0):
    return InitialCondition(np.array([0.0, 0.0, altitude_m]), 0.0, flight_path_rad, airframe.margins.cruise_speed_mps)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("altitude_m", [500.0, 2000.0])
def test_trims_at_cruise_and_flies_hands_off(name, altitude_m, airframe_or_skip):
    airframe = airframe_or_skip(name)
    plant = JSBSimPlant(airframe, Flat())
    assert isinstance(plant, Plant)
    cruise = airframe.margins.cruise_speed_mps
    state = plant.reset(_start(airframe, altitude_m), seed=0)
    assert state.airspeed_mps == pytest.approx(cruise, rel=1e-3)
    assert abs(state.flight_path_rad) < math.radians(0.1)
    states = _fly(plant, Command(0.0, 0.0, cruise), 20.0)
    assert plant.termination is None
    last = states[-1]
    assert last.airspeed_mps == pytest.approx(cruise, abs=0.5)
    assert last.position_m[2] == pytest.approx(altitude_m, abs=5.0)
    assert abs(last.roll_rad) < math.radians(1.0)
    assert abs(last.course_rad) < math.radians(2.0)  # started heading east


@pytest.mark.parametrize("name", NAMES)
def test_trim_failure_is_a_clear_error(name, airframe_or_skip):
    airframe = airframe_or_skip(name)
    plant = JSBSimPlant(airframe, Flat())
    too_slow = InitialCondition(np.array([0.0, 0.0, 1000.0]), 0.0, 0.0, 0.3 * airframe.measured.stall_speed_mps)
    with pytest.raises(TrimError, match="could not trim"):
        plant.reset(too_slow, seed=0)


@pytest.mark.parametrize("name", NAMES)
def test_30_degree_coordinated_turn_radius(name, airframe_or_skip):
    airframe = airframe_or_skip(name)
    plant = JSBSimPlant(airframe, Flat())
    cruise = airframe.margins.cruise_speed_mps
    plant.reset(_start(airframe), seed=0)
    bank = math.radians(30.0)
    states = _fly(plant, Command(bank, 0.0, cruise), 40.0)
    assert plant.termination is None
    settled = [s for s in states if s.t_s > 15.0]
    xy = np.array([s.position_m[:2] for s in settled])
    # Algebraic circle fit: x^2 + y^2 = 2 a x + 2 b y + c.
    a, b, c = np.linalg.lstsq(np.c_[2 * xy, np.ones(len(xy))], (xy**2).sum(axis=1), rcond=None)[0]
    radius = math.sqrt(c + a * a + b * b)
    speed = np.mean([s.ground_speed_mps for s in settled])
    assert radius == pytest.approx(speed**2 / (G * math.tan(bank)), rel=0.03)
    assert b < 0  # positive bank turns right: the centre is south of an eastbound start
    assert np.mean(np.diff([s.course_rad for s in settled[:100]])) < 0


@pytest.mark.parametrize("name", NAMES)
def test_5_degree_climb_is_held(name, airframe_or_skip):
    airframe = airframe_or_skip(name)
    plant = JSBSimPlant(airframe, Flat())
    cruise = airframe.margins.cruise_speed_mps
    plant.reset(_start(airframe), seed=0)
    climb = math.radians(5.0)
    states = _fly(plant, Command(0.0, climb, cruise), 30.0)
    assert plant.termination is None
    settled = np.array([s.flight_path_rad for s in states if s.t_s > 10.0])
    assert np.max(np.abs(settled - climb)) < math.radians(0.5)


@pytest.mark.parametrize("name", NAMES)
def test_level_flight_into_a_ridge_ends_in_terrain_strike_at_the_right_place(name, airframe_or_skip):
    airframe = airframe_or_skip(name)
    ridge = Ridge(x0_m=40.0 * airframe.margins.cruise_speed_mps, h_m=900.0, s_m=300.0)
    plant = JSBSimPlant(airframe, ridge)
    cruise = airframe.margins.cruise_speed_mps
    plant.reset(InitialCondition(np.array([0.0, 0.0, 500.0]), 0.0, 0.0, cruise), seed=0)
    states = _fly(plant, Command(0.0, 0.0, cruise), 80.0)
    assert plant.termination is Termination.TERRAIN_STRIKE
    strike = states[-1]
    x, _, z = strike.position_m
    assert z <= strike.terrain_m == pytest.approx(float(ridge.height(x, 0.0)))
    # Where the ridge's flank reaches the strike altitude, on the near side.
    expected_x = ridge.x0_m - ridge.s_m * math.sqrt(math.log(ridge.h_m / z))
    assert x == pytest.approx(expected_x, abs=2.0)
    assert states[-2].position_m[2] > states[-2].terrain_m  # it was still flying one step before


def _turbulent_log(airframe, seed):
    plant = JSBSimPlant(airframe, Flat(), wind=Wind(5.0, math.radians(300.0)), turbulence="moderate")
    plant.reset(_start(airframe), seed=seed)
    states = _fly(plant, Command(0.0, 0.0, airframe.margins.cruise_speed_mps), 10.0)
    return np.array([[s.t_s, *s.position_m, *s.velocity_mps, s.roll_rad, s.pitch_rad, s.yaw_rad, s.airspeed_mps] for s in states])


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_turbulent_flight_different_seed_differs(name, airframe_or_skip):
    airframe = airframe_or_skip(name)
    first, again, other = (_turbulent_log(airframe, seed) for seed in (11, 11, 12))
    assert np.array_equal(first, again)
    assert np.abs(first[:, 7] - other[:, 7]).max() > math.radians(0.5)  # roll differs visibly


def test_turbulence_levels_order_the_roll_disturbance():
    airframe = load_airframe("c172p")
    spread = {}
    for level in ("none", "light", "severe"):
        plant = JSBSimPlant(airframe, Flat(), turbulence=level)
        plant.reset(_start(airframe), seed=3)
        spread[level] = np.std([s.roll_rad for s in _fly(plant, Command(0.0, 0.0, 50.0), 20.0)])
    assert spread["none"] < spread["light"] < spread["severe"]


@pytest.mark.parametrize("from_deg", [90.0, 0.0])
def test_steady_wind_moves_the_air_mass(from_deg):
    """Ground velocity = air velocity + wind: a headwind (from the east) slows the eastbound ground speed."""
    airframe = load_airframe("c172p")
    wind = Wind(10.0, math.radians(from_deg))
    plant = JSBSimPlant(airframe, Flat(), wind=wind)
    plant.reset(_start(airframe), seed=0)
    states = _fly(plant, Command(0.0, 0.0, 50.0), 20.0)[-600:]
    air_velocity = np.array([s.velocity_mps[:2] for s in states]) - np.array(wind.east_north_mps)
    assert np.linalg.norm(air_velocity, axis=1) == pytest.approx([s.airspeed_mps for s in states], abs=0.3)
    assert np.mean([s.airspeed_mps for s in states]) == pytest.approx(50.0, abs=1.0)
    if from_deg == 90.0:
        assert np.mean([s.velocity_mps[0] for s in states]) == pytest.approx(40.0, abs=1.0)


def test_plant_is_silent_and_writes_no_files(tmp_path, monkeypatch, capfd):
    monkeypatch.chdir(tmp_path)
    airframe = load_airframe("c172p")
    plant = JSBSimPlant(airframe, Flat(), turbulence="light")
    plant.reset(_start(airframe), seed=0)
    _fly(plant, Command(0.1, 0.0, 50.0), 2.0)
    with pytest.raises(TrimError):
        plant.reset(InitialCondition(np.array([0.0, 0.0, 1000.0]), 0.0, 0.0, 5.0), seed=0)
    plant.close()
    captured = capfd.readouterr()
    assert captured.out == "" and captured.err == ""
    assert list(tmp_path.iterdir()) == []


def test_bad_turbulence_level_is_rejected():
    with pytest.raises(ValueError, match="turbulence"):
        JSBSimPlant("c172p", Flat(), turbulence="stormy")


def test_jsbsim_advance_is_the_same_flight_as_single_steps():
    airframe = load_airframe("c172p")
    start = InitialCondition(np.array([0.0, 0.0, 700.0]), 0.0, 0.0, airframe.margins.cruise_speed_mps)
    commands = [Command(math.radians(b), math.radians(g), 52.0) for b, g in ((0, 0), (25, 2), (-20, -3), (10, 4))]
    by_step, by_advance = [], []
    for rows, chunked in ((by_step, False), (by_advance, True)):
        plant = JSBSimPlant(airframe, Hill(), turbulence="moderate")
        plant.reset(start, seed=5)
        for command in commands:
            for _ in range(5):  # 5 chunks of 6 steps per command
                if chunked:
                    state = plant.advance(command, 6)
                else:
                    for _ in range(6):
                        state = plant.step(command)
                rows.append(state_row(state))
        plant.close()
    assert np.array_equal(np.array(by_step), np.array(by_advance))


def test_jsbsim_advance_stops_at_the_terrain_strike():
    airframe = load_airframe("c172p")
    hill = Hill(x0_m=1500.0, y0_m=0.0, h_m=900.0, s_m=300.0)
    plant = JSBSimPlant(airframe, hill)
    plant.reset(InitialCondition(np.array([0.0, 0.0, 500.0]), 0.0, 0.0, airframe.margins.cruise_speed_mps), seed=0)
    state = plant.advance(Command(0.0, 0.0, airframe.margins.cruise_speed_mps), 120 * 120)
    assert plant.termination is Termination.TERRAIN_STRIKE
    x, y, z = state.position_m
    assert z <= state.terrain_m == pytest.approx(float(hill.height(x, y)), abs=1e-9)
    assert state.t_s < 120.0  # it stopped at the strike, not after the requested steps


def _manoeuvres(plant, cruise_mps: float, duration_s: float) -> np.ndarray:
    """Bank reversals, a climb and a descent with speed changes; positions every 0.05 s."""
    schedule = ((0.0, 30.0, 0.0, 1.0), (6.0, -30.0, 3.0, 1.0), (12.0, 0.0, -4.0, 1.15), (18.0, 20.0, 2.0, 0.9))
    positions = []
    for row in range(int(round(duration_s * 20.0))):
        _, bank, gamma, speed = [m for m in schedule if m[0] <= row / 20.0][-1]
        command = Command(math.radians(bank), math.radians(gamma), speed * cruise_mps)
        positions.append(plant.advance(command, int(round(1.0 / (20.0 * plant.dt_s)))).position_m)
    return np.array(positions)


def test_the_aerosonde_flies_at_60_hz_within_a_metre_of_its_120_hz_flight():
    airframe = load_airframe(UAV)
    cruise = airframe.envelope.cruise_speed_mps
    flights = []
    for dt_s in (None, 1.0 / 120.0):  # None: the airframe's own rate, 60 Hz
        plant = JSBSimPlant(airframe, Flat()) if dt_s is None else JSBSimPlant(airframe, Flat(), dt_s=dt_s)
        plant.reset(InitialCondition(np.array([0.0, 0.0, 800.0]), 0.0, 0.0, cruise), seed=0)
        flights.append((plant.dt_s, _manoeuvres(plant, cruise, 24.0)))
    (dt_60, at_60), (dt_120, at_120) = flights
    assert dt_60 == pytest.approx(1.0 / 60.0) and dt_120 == pytest.approx(1.0 / 120.0)
    assert np.max(np.linalg.norm(at_60 - at_120, axis=1)) < 1.0


class _SmallMap(Flat):
    x_bounds_m = (-1000.0, 300.0)
    y_bounds_m = (-1000.0, 1000.0)


@pytest.mark.parametrize("case", ["left_map", "stall"])
def test_jsbsim_advance_ends_a_flight_at_the_first_step_past_a_limit(case):
    airframe = load_airframe("c172p")
    cruise = airframe.margins.cruise_speed_mps
    if case == "stall":  # a stall speed just below cruise: a climb on idle throttle crosses it in seconds
        airframe = dataclasses.replace(airframe, limits=dataclasses.replace(airframe.limits,
                                                                            stall_airspeed_mps=0.95 * cruise))
    plant = JSBSimPlant(airframe, _SmallMap() if case == "left_map" else Flat())
    plant.reset(InitialCondition(np.array([0.0, 0.0, 800.0]), 0.0, 0.0, cruise), seed=0)
    command = Command(0.0, 0.0, cruise) if case == "left_map" else Command(0.0, airframe.envelope.max_climb_rad, 5.0)
    before = state = plant.state
    while plant.termination is None and state.t_s < 60.0:
        before, state = state, plant.advance(command, 1)
    if case == "left_map":
        assert plant.termination is Termination.LEFT_MAP
        assert before.position_m[0] <= 300.0 < state.position_m[0]
    else:
        assert plant.termination is Termination.STALL
        assert before.airspeed_mps >= airframe.limits.stall_airspeed_mps > state.airspeed_mps
