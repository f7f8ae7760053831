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
from aircraft.types import GRAVITY_MPS2, Command, Envelope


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
            self.integral = _clamp(self.integral + error * self.dt_s, -g.integral_limit, g.integral_limit)
        return g.kp * error + g.ki * self.integral - g.kd * rate


def _clip(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


def _clamp(value: float, low: float, high: float) -> float:
    """``min(max(value, low), high)`` (NaN stays NaN) without two builtin calls."""
    return low if value < low else (high if value > high else value)


def _saturation(value: float, low: float, high: float) -> float:
    return 1.0 if value >= high else (-1.0 if value <= low else 0.0)


class Autopilot:
    """One instance per flight; call :meth:`step` (or :meth:`step_values`) once per simulation step."""

    def __init__(self, gains: AutopilotGains, envelope: Envelope, dt_s: float, trim: Controls):
        self.envelope, self.trim = envelope, trim
        self._roll = _PID(gains.roll, dt_s)
        self._sideslip = _PID(gains.sideslip, dt_s)
        self._flight_path = _PID(gains.flight_path, dt_s)
        self._pitch = _PID(gains.pitch, dt_s)
        self._speed = _PID(gains.speed, dt_s)
        self._last = trim
        self._last_values = (trim.aileron, trim.elevator, trim.rudder, trim.throttle)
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
        c = self.clamp(command)
        aileron, elevator, rudder, throttle = self.step_values(
            c.bank_rad, c.flight_path_rad, c.airspeed_mps, m.roll_rad, m.pitch_rad, m.flight_path_rad,
            m.airspeed_mps, m.alpha_rad, m.beta_rad, m.p_radps, m.q_radps, m.r_radps)
        self._last = Controls(aileron=aileron, elevator=elevator, rudder=rudder, throttle=throttle)
        return self._last

    def step_values(self, bank_cmd_rad: float, flight_path_cmd_rad: float, airspeed_cmd_mps: float,
                    roll_rad: float, pitch_rad: float, flight_path_rad: float, airspeed_mps: float,
                    alpha_rad: float, beta_rad: float, p_radps: float, q_radps: float,
                    r_radps: float) -> tuple[float, float, float, float]:
        """:meth:`step` on plain floats for an already :meth:`clamp`-ed command (the plant's 120 Hz path).

        Returns ``(aileron, elevator, rudder, throttle)``; the same arithmetic as :meth:`step`,
        written out without per-step objects.
        """
        t = self.trim
        last_aileron, last_elevator, last_rudder, last_throttle = self._last_values
        roll, sideslip, flight_path, pitch, speed = self._roll, self._sideslip, self._flight_path, self._pitch, self._speed
        copysign = math.copysign
        # Each block is _PID.output inlined (same operations in the same order): the conditional
        # integration, then kp * error + ki * integral - kd * rate.
        error = bank_cmd_rad - roll_rad
        sign = 1.0 if last_aileron >= 1.0 else (-1.0 if last_aileron <= -1.0 else 0.0)
        g = roll.gains
        if sign == 0.0 or copysign(1.0, error) != sign:
            roll.integral = _clamp(roll.integral + error * roll.dt_s, -g.integral_limit, g.integral_limit)
        aileron = t.aileron + (g.kp * error + g.ki * roll.integral - g.kd * p_radps)

        cos_roll = math.cos(roll_rad)
        turn_rate_radps = GRAVITY_MPS2 * math.tan(roll_rad) / max(airspeed_mps, 1.0) * cos_roll
        error = beta_rad
        sign = -(1.0 if last_rudder >= 1.0 else (-1.0 if last_rudder <= -1.0 else 0.0))
        g = sideslip.gains
        if sign == 0.0 or copysign(1.0, error) != sign:
            sideslip.integral = _clamp(sideslip.integral + error * sideslip.dt_s, -g.integral_limit, g.integral_limit)
        rudder = t.rudder - (g.kp * error + g.ki * sideslip.integral - g.kd * (r_radps - turn_rate_radps))

        if self._alpha_trim_rad is None:
            self._alpha_trim_rad = alpha_rad
        elevator_sign = -(1.0 if last_elevator >= 1.0 else (-1.0 if last_elevator <= -1.0 else 0.0))
        error = flight_path_cmd_rad - flight_path_rad
        g = flight_path.gains
        if elevator_sign == 0.0 or copysign(1.0, error) != elevator_sign:
            flight_path.integral = _clamp(flight_path.integral + error * flight_path.dt_s, -g.integral_limit, g.integral_limit)
        pitch_cmd = flight_path_cmd_rad + self._alpha_trim_rad * cos_roll + (
            g.kp * error + g.ki * flight_path.integral - g.kd * 0.0)

        error = pitch_cmd - pitch_rad
        g = pitch.gains
        if elevator_sign == 0.0 or copysign(1.0, error) != elevator_sign:
            pitch.integral = _clamp(pitch.integral + error * pitch.dt_s, -g.integral_limit, g.integral_limit)
        elevator = t.elevator - (g.kp * error + g.ki * pitch.integral - g.kd * q_radps)

        error = airspeed_cmd_mps - airspeed_mps
        sign = 1.0 if last_throttle >= 1.0 else (-1.0 if last_throttle <= 0.0 else 0.0)
        g = speed.gains
        if sign == 0.0 or copysign(1.0, error) != sign:
            speed.integral = _clamp(speed.integral + error * speed.dt_s, -g.integral_limit, g.integral_limit)
        throttle = t.throttle + (g.kp * error + g.ki * speed.integral - g.kd * 0.0)

        values = (-1.0 if aileron < -1.0 else (1.0 if aileron > 1.0 else aileron),
                  -1.0 if elevator < -1.0 else (1.0 if elevator > 1.0 else elevator),
                  -1.0 if rudder < -1.0 else (1.0 if rudder > 1.0 else rudder),
                  0.0 if throttle < 0.0 else (1.0 if throttle > 1.0 else throttle))
        self._last_values = values
        return values
