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

from aircraft.airframe import AutopilotGains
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


def _clip(value: float, low: float, high: float) -> float:
    return min(max(value, low), high)


class Autopilot:
    """One instance per flight; call :meth:`step` (or :meth:`step_values`) once per simulation step."""

    def __init__(self, gains: AutopilotGains, envelope: Envelope, dt_s: float, trim: Controls):
        self.envelope, self.trim, self.dt_s = envelope, trim, float(dt_s)
        loops = (gains.roll, gains.sideslip, gains.flight_path, gains.pitch, gains.speed)
        # (kp, ki, kd, integral_limit) per loop, unpacked once: the 120 Hz path reads plain floats.
        self._gains = tuple((g.kp, g.ki, g.kd, g.integral_limit) for g in loops)
        self._integrals = [0.0] * len(loops)  # roll, sideslip, flight path, pitch, speed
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
        (roll_kp, roll_ki, roll_kd, roll_limit), (slip_kp, slip_ki, slip_kd, slip_limit), \
            (path_kp, path_ki, path_kd, path_limit), (pitch_kp, pitch_ki, pitch_kd, pitch_limit), \
            (speed_kp, speed_ki, speed_kd, speed_limit) = self._gains
        integrals, dt_s, copysign = self._integrals, self.dt_s, math.copysign
        # Each loop: PI on the error minus kd * rate, its integral clamped to +-limit and frozen while
        # the output saturates in the error's direction (conditional integration), on plain floats.
        error = bank_cmd_rad - roll_rad
        sign = 1.0 if last_aileron >= 1.0 else (-1.0 if last_aileron <= -1.0 else 0.0)
        if sign == 0.0 or copysign(1.0, error) != sign:
            v = integrals[0] + error * dt_s
            integrals[0] = -roll_limit if v < -roll_limit else (roll_limit if v > roll_limit else v)
        aileron = t.aileron + (roll_kp * error + roll_ki * integrals[0] - roll_kd * p_radps)

        cos_roll = math.cos(roll_rad)
        turn_rate_radps = GRAVITY_MPS2 * math.tan(roll_rad) / max(airspeed_mps, 1.0) * cos_roll
        error = beta_rad
        sign = -(1.0 if last_rudder >= 1.0 else (-1.0 if last_rudder <= -1.0 else 0.0))
        if sign == 0.0 or copysign(1.0, error) != sign:
            v = integrals[1] + error * dt_s
            integrals[1] = -slip_limit if v < -slip_limit else (slip_limit if v > slip_limit else v)
        rudder = t.rudder - (slip_kp * error + slip_ki * integrals[1] - slip_kd * (r_radps - turn_rate_radps))

        if self._alpha_trim_rad is None:
            self._alpha_trim_rad = alpha_rad
        elevator_sign = -(1.0 if last_elevator >= 1.0 else (-1.0 if last_elevator <= -1.0 else 0.0))
        error = flight_path_cmd_rad - flight_path_rad
        if elevator_sign == 0.0 or copysign(1.0, error) != elevator_sign:
            v = integrals[2] + error * dt_s
            integrals[2] = -path_limit if v < -path_limit else (path_limit if v > path_limit else v)
        pitch_cmd = flight_path_cmd_rad + self._alpha_trim_rad * cos_roll + (
            path_kp * error + path_ki * integrals[2] - path_kd * 0.0)

        error = pitch_cmd - pitch_rad
        if elevator_sign == 0.0 or copysign(1.0, error) != elevator_sign:
            v = integrals[3] + error * dt_s
            integrals[3] = -pitch_limit if v < -pitch_limit else (pitch_limit if v > pitch_limit else v)
        elevator = t.elevator - (pitch_kp * error + pitch_ki * integrals[3] - pitch_kd * q_radps)

        error = airspeed_cmd_mps - airspeed_mps
        sign = 1.0 if last_throttle >= 1.0 else (-1.0 if last_throttle <= 0.0 else 0.0)
        if sign == 0.0 or copysign(1.0, error) != sign:
            v = integrals[4] + error * dt_s
            integrals[4] = -speed_limit if v < -speed_limit else (speed_limit if v > speed_limit else v)
        throttle = t.throttle + (speed_kp * error + speed_ki * integrals[4] - speed_kd * 0.0)

        values = (-1.0 if aileron < -1.0 else (1.0 if aileron > 1.0 else aileron),
                  -1.0 if elevator < -1.0 else (1.0 if elevator > 1.0 else elevator),
                  -1.0 if rudder < -1.0 else (1.0 if rudder > 1.0 else rudder),
                  0.0 if throttle < 0.0 else (1.0 if throttle > 1.0 else throttle))
        self._last_values = values
        return values
