"""Airframe data: one TOML file per airframe in ``aircraft/airframes/<name>.toml``.

The file holds everything that differs between airframes -- which JSBSim model to load, the
envelope *measured* from that model by :mod:`aircraft.envelope_sweep` together with the safety
margins that turn it into the shipped :class:`~aircraft.types.Envelope`, the autopilot gains, the
hard limits that end a flight, and the point-mass time constants identified by
:mod:`aircraft.identify`. Code holds no per-airframe numbers.

Format (all keys required unless marked optional; degrees only in keys named ``_deg``)::

    name = "c172p"
    description = "..."
    [jsbsim]
    model = "c172p"                  # JSBSim model name (<model>/<model>.xml)
    model_dir = "jsbsim-bundled"     # or a folder relative to aircraft/airframes/ holding <model>/
    lean_mixture_above_m = 2500.0    # optional trim tip: mixture set to lean_mixture above this altitude
    lean_mixture = 0.8               # optional (electric models: leave both out)
    [measured]                       # raw sweep result (`flightworthy envelope NAME --altitude-m H`)
    altitude_m, stall_speed_mps, max_speed_mps, cruise_throttle (level trim at the cruise speed),
    max_climb_deg, max_descent_deg   # descent as a positive magnitude
    [envelope]                       # choices and margins -> aircraft.types.Envelope
    cruise_speed_mps                 # the design cruise speed flights are planned and swept at
    bank_limit_deg                   # the autopilot never commands more bank than this
    turn_bank_margin_deg             # planner's min turn radius uses bank_limit - this (wind, roll overshoot)
    min_speed_factor                 # min speed = factor * measured stall speed
    max_speed_factor                 # max speed = factor * measured max level speed
    climb_factor, descent_factor     # fractions of the measured max climb / steepest descent
    min_clearance_m
    [limits]                         # beyond these the plant ends the flight
    max_abs_bank_deg, max_abs_pitch_deg, stall_airspeed_mps
    [autopilot.roll] / [autopilot.sideslip] / [autopilot.flight_path] / [autopilot.pitch] / [autopilot.speed]
    kp, ki, kd, integral_limit       # see aircraft.autopilot for what each loop reads and drives
    [time_constants]                 # first-order lags of the autopilot, identified from step responses
    roll_s, flight_path_s, airspeed_s, roll_fit_rms, flight_path_fit_rms, airspeed_fit_rms
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

from aircraft.types import GRAVITY_MPS2, Envelope
from pipeline.config.settings import Field, Reader, SettingsError

AIRFRAMES_DIR = Path(__file__).resolve().parent / "airframes"
BUNDLED = "jsbsim-bundled"


class UnknownAirframeError(ValueError):
    """No airframe file of that name; the message lists the known airframes."""


class AirframeFileError(ValueError):
    """An airframe file is malformed; the message names the file and the key."""


@dataclass(frozen=True)
class PIDGains:
    kp: float
    ki: float
    kd: float
    integral_limit: float


@dataclass(frozen=True)
class AutopilotGains:
    """Gains of the five loops (units: control-norm or rad per rad, per m/s, per rad/s)."""

    roll: PIDGains  # bank error -> aileron; kd acts on the roll rate
    sideslip: PIDGains  # sideslip -> rudder; kd acts on the yaw rate minus the turn rate
    flight_path: PIDGains  # flight-path error -> pitch-attitude command
    pitch: PIDGains  # pitch error -> elevator; kd acts on the pitch rate
    speed: PIDGains  # airspeed error -> throttle


@dataclass(frozen=True)
class HardLimits:
    """Beyond these the flight ends: LOSS_OF_CONTROL (bank, pitch) or STALL (airspeed)."""

    max_abs_bank_rad: float
    max_abs_pitch_rad: float
    stall_airspeed_mps: float


@dataclass(frozen=True)
class TimeConstants:
    """First-order lags of the closed autopilot loops and the RMS error of the fit (fraction of the step)."""

    roll_s: float
    flight_path_s: float
    airspeed_s: float
    roll_fit_rms: float
    flight_path_fit_rms: float
    airspeed_fit_rms: float


@dataclass(frozen=True)
class MeasuredEnvelope:
    """What a JSBSim trim sweep measured (no margins), at one altitude."""

    altitude_m: float
    stall_speed_mps: float
    max_speed_mps: float
    cruise_speed_mps: float  # the airframe's design cruise speed (an input of the sweep)
    cruise_throttle: float  # level-flight trim throttle there
    max_climb_rad: float
    max_descent_rad: float  # magnitude, positive


@dataclass(frozen=True)
class EnvelopeMargins:
    cruise_speed_mps: float
    bank_limit_rad: float
    turn_bank_margin_rad: float
    min_speed_factor: float
    max_speed_factor: float
    climb_factor: float
    descent_factor: float
    min_clearance_m: float


@dataclass(frozen=True)
class Airframe:
    name: str
    description: str
    jsbsim_model: str
    model_dir: Path | None  # None: JSBSim's bundled models
    lean_mixture_above_m: float | None
    lean_mixture: float | None
    measured: MeasuredEnvelope
    margins: EnvelopeMargins
    limits: HardLimits
    autopilot: AutopilotGains
    time_constants: TimeConstants
    source: Path

    @property
    def envelope(self) -> Envelope:
        """The shipped envelope: the measured one with this airframe's margins applied."""
        return apply_margins(self.measured, self.margins)


def apply_margins(measured: MeasuredEnvelope, margins: EnvelopeMargins) -> Envelope:
    planning_bank_rad = margins.bank_limit_rad - margins.turn_bank_margin_rad
    v = margins.cruise_speed_mps
    return Envelope(
        cruise_speed_mps=v,
        min_speed_mps=margins.min_speed_factor * measured.stall_speed_mps,
        max_speed_mps=margins.max_speed_factor * measured.max_speed_mps,
        max_bank_rad=margins.bank_limit_rad,
        min_turn_radius_m=v * v / (GRAVITY_MPS2 * math.tan(planning_bank_rad)),
        max_climb_rad=margins.climb_factor * measured.max_climb_rad,
        max_descent_rad=margins.descent_factor * measured.max_descent_rad,
        min_clearance_m=margins.min_clearance_m,
    )


def airframe_names() -> list[str]:
    return sorted(p.stem for p in AIRFRAMES_DIR.glob("*.toml"))


AIRFRAMES: list[str] = airframe_names()


def _numbers(*keys: str) -> dict[str, Field]:
    return {key: Field("number") for key in keys}


def _optional(*keys: str) -> dict[str, Field]:
    return {key: Field("number", default=None) for key in keys}


_TEXT = Field("string", check=lambda v: None if v else "expected a non-empty string")
_PID = {"spec": _numbers("kp", "ki", "kd", "integral_limit")}
AIRFRAME_SPEC: dict[str, Field] = {
    "name": _TEXT,
    "description": _TEXT,
    "jsbsim": Field("table", spec={"model": _TEXT, "model_dir": _TEXT, **_optional("lean_mixture_above_m", "lean_mixture")}),
    "measured": Field("table", spec=_numbers("altitude_m", "stall_speed_mps", "max_speed_mps", "cruise_throttle",
                                             "max_climb_deg", "max_descent_deg")),
    "envelope": Field("table", spec=_numbers("cruise_speed_mps", "bank_limit_deg", "turn_bank_margin_deg", "min_speed_factor",
                                             "max_speed_factor", "climb_factor", "descent_factor", "min_clearance_m")),
    "limits": Field("table", spec=_numbers("max_abs_bank_deg", "max_abs_pitch_deg", "stall_airspeed_mps")),
    "autopilot": Field("table", spec={k: Field("table", **_PID) for k in ("roll", "sideslip", "flight_path", "pitch", "speed")}),
    "time_constants": Field("table", spec=_numbers("roll_s", "flight_path_s", "airspeed_s", "roll_fit_rms",
                                                   "flight_path_fit_rms", "airspeed_fit_rms")),
}


def _read_file(file: Path) -> dict:
    """The airframe file validated against :data:`AIRFRAME_SPEC`; every problem at once."""
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError) as error:
        raise AirframeFileError(f"{file.name}: not valid TOML: {error}") from None
    reader = Reader()
    values = reader.table(data, AIRFRAME_SPEC, "")
    try:
        reader.raise_if_any()
    except SettingsError as error:
        raise AirframeFileError("\n".join(f"{file.name}: {p.text}" for p in error.problems)) from None
    return values


def _pid(table: dict) -> PIDGains:
    return PIDGains(*(table[k] for k in ("kp", "ki", "kd", "integral_limit")))


def load_airframe(name: str) -> Airframe:
    """Read ``aircraft/airframes/<name>.toml``; :class:`UnknownAirframeError` lists the known names."""
    file = AIRFRAMES_DIR / f"{name}.toml"
    if not isinstance(name, str) or "/" in name or not file.is_file():
        known = ", ".join(airframe_names()) or "(none)"
        raise UnknownAirframeError(f"unknown airframe {name!r}; known airframes: {known}")
    root = _read_file(file)
    js, me, en, li, ap, tc = (root[k] for k in ("jsbsim", "measured", "envelope", "limits", "autopilot", "time_constants"))
    model_dir = js["model_dir"]
    rad = math.radians
    return Airframe(
        name=root["name"],
        description=root["description"],
        jsbsim_model=js["model"],
        model_dir=None if model_dir == BUNDLED else (AIRFRAMES_DIR / model_dir).resolve(),
        lean_mixture_above_m=js["lean_mixture_above_m"],
        lean_mixture=js["lean_mixture"],
        measured=MeasuredEnvelope(
            altitude_m=me["altitude_m"],
            stall_speed_mps=me["stall_speed_mps"],
            max_speed_mps=me["max_speed_mps"],
            cruise_speed_mps=en["cruise_speed_mps"],
            cruise_throttle=me["cruise_throttle"],
            max_climb_rad=rad(me["max_climb_deg"]),
            max_descent_rad=rad(me["max_descent_deg"]),
        ),
        margins=EnvelopeMargins(
            cruise_speed_mps=en["cruise_speed_mps"],
            bank_limit_rad=rad(en["bank_limit_deg"]),
            turn_bank_margin_rad=rad(en["turn_bank_margin_deg"]),
            min_speed_factor=en["min_speed_factor"],
            max_speed_factor=en["max_speed_factor"],
            climb_factor=en["climb_factor"],
            descent_factor=en["descent_factor"],
            min_clearance_m=en["min_clearance_m"],
        ),
        limits=HardLimits(
            max_abs_bank_rad=rad(li["max_abs_bank_deg"]),
            max_abs_pitch_rad=rad(li["max_abs_pitch_deg"]),
            stall_airspeed_mps=li["stall_airspeed_mps"],
        ),
        autopilot=AutopilotGains(*(_pid(ap[k]) for k in ("roll", "sideslip", "flight_path", "pitch", "speed"))),
        time_constants=TimeConstants(
            *(tc[k] for k in ("roll_s", "flight_path_s", "airspeed_s", "roll_fit_rms", "flight_path_fit_rms", "airspeed_fit_rms"))
        ),
        source=file,
    )
