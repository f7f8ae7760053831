"""The autopilot (aircraft/autopilot.py): its float fast path and its dataclass path both give what the cascaded
PID written plainly gives, saturations and anti-windup included."""

from __future__ import annotations

import math

import numpy as np

from aircraft.airframe import load_airframe
from aircraft.autopilot import Autopilot, Controls, Measurements
from aircraft.types import Command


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
        sat = lambda v, lo, hi: 1.0 if v >= hi else (-1.0 if v <= lo else 0.0)  # noqa: E731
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
        clip = lambda v, lo, hi: min(max(v, lo), hi)  # noqa: E731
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
