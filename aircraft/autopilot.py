"""Inner-loop autopilot: guidance commands (bank, flight-path angle, airspeed) -> control surfaces.

Classic cascaded PID structure of light-aircraft autopilots (Beard & McLain, *Small Unmanned
Aircraft: Theory and Practice*, Princeton UP 2012, ch. 6, doi:10.1515/9781400840601):

* roll:        aileron  = trim + PID(bank_cmd - bank), derivative on the roll rate p;
* sideslip:    rudder   = trim - PID(sideslip), derivative on (r - r_turn): drives the lateral
               acceleration / sideslip to zero so turns are coordinated (R = V^2 / (g tan phi));
* flight path: pitch_cmd = flight_path_cmd + alpha_trim cos(bank) + PI(flight_path_cmd - flight_path)
               (feed-forward of the trim angle of attack, so the PI only trims the remainder; feeding
               the *measured* alpha forward closes a positive loop through the short-period mode and
               overshot a 3 deg step by 25 % on c172p, against 10 % with the trim value);
* pitch:       elevator = trim - PID(pitch_cmd - pitch), derivative on the pitch rate q
               (+elevator pitches the nose down in JSBSim, hence the minus);
* speed:       throttle = trim + PI(airspeed_cmd - airspeed).

Bank and flight-path commands are clamped to the airframe's envelope. Integrators are clamped to
``integral_limit`` and frozen while their output saturates (conditional-integration anti-windup).
All inputs in SI and radians; controls are JSBSim-normalized ([-1, 1], throttle [0, 1]) but this
module never sees JSBSim itself: the adapter supplies :class:`Measurements` and applies
:class:`Controls`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from aircraft.airframe import AutopilotGains, PIDGains
from aircraft.types import Command, Envelope

G_MPS2 = 9.80665


@dataclass(frozen=True)
class Measurements:
    """What the autopilot reads, SI and radians (body rates p, q, r in rad/s)."""

    roll_rad: float
    pitch_rad: float
    flight_path_rad: float
    airspeed_mps: float
    alpha_rad: float
    beta_rad: float
    p_radps: float
    q_radps: float
    r_radps: float


@dataclass(frozen=True)
class Controls:
    """Normalized control positions: aileron, elevator, rudder in [-1, 1]; throttle in [0, 1]."""

    aileron: float
    elevator: float
    rudder: float
    throttle: float


class _PID:
    def __init__(self, gains: PIDGains, dt_s: float):
        self.gains, self.dt_s, self.integral = gains, dt_s, 0.0

    def output(self, error: float, rate: float, *, saturated_sign: float) -> float:
        """PI on ``error`` minus kd * ``rate``; integrate unless it would push further into saturation."""
        g = self.gains
        if saturated_sign == 0.0 or math.copysign(1.0, error) != saturated_sign:
            self.integral = min(max(self.integral + error * self.dt_s, -g.integral_limit), g.integral_limit)
        return g.kp * error + g.ki * self.integral - g.kd * rate


def _clip(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


def _saturation(value: float, low: float, high: float) -> float:
    return 1.0 if value >= high else (-1.0 if value <= low else 0.0)


class Autopilot:
    """One instance per flight; call :meth:`step` once per simulation step."""

    def __init__(self, gains: AutopilotGains, envelope: Envelope, dt_s: float, trim: Controls):
        self.envelope, self.trim = envelope, trim
        self._roll = _PID(gains.roll, dt_s)
        self._sideslip = _PID(gains.sideslip, dt_s)
        self._flight_path = _PID(gains.flight_path, dt_s)
        self._pitch = _PID(gains.pitch, dt_s)
        self._speed = _PID(gains.speed, dt_s)
        self._last = trim
        self._alpha_trim_rad: float | None = None  # angle of attack at trim, the pitch feed-forward

    def clamp(self, command: Command) -> Command:
        """The command limited to the envelope's bank and climb/descent angles."""
        env = self.envelope
        return Command(
            bank_rad=_clip(command.bank_rad, -env.max_bank_rad, env.max_bank_rad),
            flight_path_rad=_clip(command.flight_path_rad, -env.max_descent_rad, env.max_climb_rad),
            airspeed_mps=command.airspeed_mps,
        )

    def step(self, command: Command, m: Measurements) -> Controls:
        c, t, last = self.clamp(command), self.trim, self._last
        aileron = t.aileron + self._roll.output(
            c.bank_rad - m.roll_rad, m.p_radps, saturated_sign=_saturation(last.aileron, -1.0, 1.0)
        )
        turn_rate_radps = G_MPS2 * math.tan(m.roll_rad) / max(m.airspeed_mps, 1.0) * math.cos(m.roll_rad)
        rudder = t.rudder - self._sideslip.output(
            m.beta_rad, m.r_radps - turn_rate_radps, saturated_sign=-_saturation(last.rudder, -1.0, 1.0)
        )
        if self._alpha_trim_rad is None:
            self._alpha_trim_rad = m.alpha_rad
        pitch_cmd = c.flight_path_rad + self._alpha_trim_rad * math.cos(m.roll_rad) + self._flight_path.output(
            c.flight_path_rad - m.flight_path_rad, 0.0, saturated_sign=-_saturation(last.elevator, -1.0, 1.0)
        )
        elevator = t.elevator - self._pitch.output(
            pitch_cmd - m.pitch_rad, m.q_radps, saturated_sign=-_saturation(last.elevator, -1.0, 1.0)
        )
        throttle = t.throttle + self._speed.output(
            c.airspeed_mps - m.airspeed_mps, 0.0, saturated_sign=_saturation(last.throttle, 0.0, 1.0)
        )
        self._last = Controls(
            aileron=_clip(aileron, -1.0, 1.0),
            elevator=_clip(elevator, -1.0, 1.0),
            rudder=_clip(rudder, -1.0, 1.0),
            throttle=_clip(throttle, 0.0, 1.0),
        )
        return self._last
