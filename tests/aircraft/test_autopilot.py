"""The plants' fast paths give the same flights as the plain per-step ones (real JSBSim, no mocks)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.airframe import load_airframe
from aircraft.autopilot import Autopilot, Controls, Measurements
from aircraft.jsbsim_plant import JSBSimPlant
from aircraft.plant import TerrainUnder
from aircraft.point_mass import InnerLoopLags, PointMassPlant
from aircraft.types import Command, InitialCondition, Termination


class Hill:
    """One Gaussian hill, vectorized like the project's terrains."""

    x_bounds_m = (-5000.0, 5000.0)
    y_bounds_m = (-5000.0, 5000.0)

    def __init__(self, x0_m=1500.0, y0_m=200.0, h_m=400.0, s_m=400.0):
        self.x0_m, self.y0_m, self.h_m, self.s_m = x0_m, y0_m, h_m, s_m

    def height(self, x_m, y_m):
        x, y = np.asarray(x_m, dtype=float), np.asarray(y_m, dtype=float)
        return self.h_m * np.exp(-((x - self.x0_m) ** 2 + (y - self.y0_m) ** 2) / self.s_m**2)


def _state_row(s):
    return [s.t_s, *s.position_m, *s.velocity_mps, s.roll_rad, s.pitch_rad, s.yaw_rad, s.airspeed_mps, s.terrain_m]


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
                rows.append(_state_row(state))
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


def test_terrain_under_is_exact_near_the_ground_and_close_elsewhere():
    hill = Hill()
    under = TerrainUnder(hill, refresh_m=5.0, exact_below_m=25.0)
    rng = np.random.default_rng(3)
    x, y = 900.0, 0.0
    worst = 0.0
    for _ in range(400):
        x, y = x + rng.uniform(0.3, 0.6), y + rng.uniform(-0.2, 0.2)
        exact = float(hill.height(x, y))
        high = under.height(x, y, exact + 300.0)
        worst = max(worst, abs(high - exact))
        assert under.height(x, y, exact + 10.0) == pytest.approx(exact, abs=1e-9)  # near the ground: exact
    assert 0.0 < worst < 0.02  # a plane refreshed every 5 m is within centimetres on a 400 m hill
    always = TerrainUnder(hill, refresh_m=0.0)
    always.height(1000.0, 0.0, 1e4)
    assert always.height(1000.4, 0.1, 1e4) == pytest.approx(float(hill.height(1000.4, 0.1)), abs=1e-9)
    assert math.isnan(always.height(math.nan, 0.0, 100.0))


class _ReferenceAutopilot:
    """The cascaded PID of aircraft.autopilot written plainly (one PID object per loop, min/max clips): the oracle."""

    class PID:
        def __init__(self, gains, dt_s):
            self.g, self.dt_s, self.integral = gains, dt_s, 0.0

        def output(self, error, rate, sign):
            g = self.g
            if sign == 0.0 or math.copysign(1.0, error) != sign:
                self.integral = min(max(self.integral + error * self.dt_s, -g.integral_limit), g.integral_limit)
            return g.kp * error + g.ki * self.integral - g.kd * rate

    def __init__(self, gains, envelope, dt_s, trim):
        self.env, self.trim, self.last, self.alpha_trim = envelope, trim, trim, None
        self.loops = {name: self.PID(getattr(gains, name), dt_s)
                      for name in ("roll", "sideslip", "flight_path", "pitch", "speed")}

    def step(self, command, m):
        sat = lambda v, lo, hi: 1.0 if v >= hi else (-1.0 if v <= lo else 0.0)
        env, t, last, loops = self.env, self.trim, self.last, self.loops
        bank = min(max(command.bank_rad, -env.max_bank_rad), env.max_bank_rad)
        gamma = min(max(command.flight_path_rad, -env.max_descent_rad), env.max_climb_rad)
        aileron = t.aileron + loops["roll"].output(bank - m.roll_rad, m.p_radps, sat(last.aileron, -1.0, 1.0))
        turn = 9.80665 * math.tan(m.roll_rad) / max(m.airspeed_mps, 1.0) * math.cos(m.roll_rad)
        rudder = t.rudder - loops["sideslip"].output(m.beta_rad, m.r_radps - turn, -sat(last.rudder, -1.0, 1.0))
        if self.alpha_trim is None:
            self.alpha_trim = m.alpha_rad
        pitch_cmd = gamma + self.alpha_trim * math.cos(m.roll_rad) + loops["flight_path"].output(
            gamma - m.flight_path_rad, 0.0, -sat(last.elevator, -1.0, 1.0))
        elevator = t.elevator - loops["pitch"].output(pitch_cmd - m.pitch_rad, m.q_radps, -sat(last.elevator, -1.0, 1.0))
        throttle = t.throttle + loops["speed"].output(command.airspeed_mps - m.airspeed_mps, 0.0,
                                                      sat(last.throttle, 0.0, 1.0))
        clip = lambda v, lo, hi: min(max(v, lo), hi)
        self.last = Controls(clip(aileron, -1.0, 1.0), clip(elevator, -1.0, 1.0), clip(rudder, -1.0, 1.0),
                             clip(throttle, 0.0, 1.0))
        return self.last


def test_autopilot_float_path_matches_the_plain_cascade():
    airframe = load_airframe("aerosonde")
    trim = Controls(aileron=0.01, elevator=-0.05, rudder=0.0, throttle=0.6)
    a = _ReferenceAutopilot(airframe.autopilot, airframe.envelope, 1.0 / 120.0, trim)
    b = Autopilot(airframe.autopilot, airframe.envelope, 1.0 / 120.0, trim)
    rng = np.random.default_rng(11)
    for k in range(2000):  # large commands and states drive the saturations and anti-windup too
        command = Command(*rng.uniform([-1.0, -0.3, 15.0], [1.0, 0.3, 35.0]))
        m = Measurements(*rng.uniform([-0.8, -0.3, -0.3, 15.0, -0.1, -0.1, -1.0, -1.0, -1.0],
                                      [0.8, 0.3, 0.3, 35.0, 0.2, 0.1, 1.0, 1.0, 1.0]))
        expected = a.step(command, m)
        if k % 2:  # alternate the dataclass path and the float path of the same autopilot
            got = b.step(command, m)
            got = (got.aileron, got.elevator, got.rudder, got.throttle)
        else:
            c = b.clamp(command)
            got = b.step_values(c.bank_rad, c.flight_path_rad, c.airspeed_mps, m.roll_rad, m.pitch_rad,
                                m.flight_path_rad, m.airspeed_mps, m.alpha_rad, m.beta_rad, m.p_radps, m.q_radps,
                                m.r_radps)
        assert got == (expected.aileron, expected.elevator, expected.rudder, expected.throttle)


def test_point_mass_advance_is_the_same_flight_as_single_steps():
    lags = InnerLoopLags(1.0, 0.8, 6.0)
    start = InitialCondition((0.0, 0.0, 500.0), 0.3, 0.0, 50.0)
    first, second = PointMassPlant(lags, terrain=Hill()), PointMassPlant(lags, terrain=Hill())
    first.reset(start)
    second.reset(start)
    command = Command(0.3, 0.05, 55.0)
    for _ in range(50):
        for _ in range(12):
            a = first.step(command)
        b = second.advance(command, 12)
        assert _state_row(a) == _state_row(b)
