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
    lean_mixture_above_m = 1750.0    # optional: mixture lean_mixture above this altitude (trims and flights), rich below
    lean_mixture = 0.8               # optional (electric models: leave both out)
    [measured]                       # raw sweep result at the reference altitude (`flightworthy envelope NAME --altitude-m H`)
    altitude_m, stall_speed_mps, max_speed_mps, cruise_throttle (level trim at the cruise speed),
    max_climb_deg, max_descent_deg   # descent as a positive magnitude
    [envelope_table]                 # raw sweep over altitude (`flightworthy envelope NAME`), arrays of one length
    altitude_m (strictly ascending, >= 2 levels), stall_speed_mps, max_speed_mps, cruise_throttle,
    max_climb_deg, max_descent_deg   # climb and descent at the flight speed max(cruise, min_speed_factor x stall)
    service_ceiling_m                # highest altitude with a 100 ft/min climb at cruise (bisection)
    [corridor]                       # how far a flight may stray from its plan
    max_lateral_deviation_m, max_vertical_deviation_m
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
    [tracking]                       # measured margins for planning (bench/bench_tracking_margins.py), m >= 0
    vertical_error_m, lateral_error_m   # tables keyed by every turbulence level: { none = ., light = ., moderate = ., severe = . }
"""

from __future__ import annotations

import functools
import math
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from aircraft.tracking_margins import TrackingMargins
from aircraft.types import GRAVITY_MPS2, Envelope, EnvelopeTable
from flightworthy.settings import INVALID, Field, Reader, SettingsError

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
    """What a JSBSim trim sweep measured (no margins), at one altitude.

    Climb and descent are measured at ``flight_speed_mps``, the speed flown there (the cruise
    speed unless the stall speed with its margin exceeds it, see :func:`flight_speed_mps`);
    ``None`` means the cruise speed.
    """

    altitude_m: float
    stall_speed_mps: float
    max_speed_mps: float
    cruise_speed_mps: float  # the airframe's design cruise speed (an input of the sweep)
    cruise_throttle: float  # level-flight trim throttle there
    max_climb_rad: float
    max_descent_rad: float  # magnitude, positive
    flight_speed_mps: float | None = None  # the airspeed climb and descent were measured at

    def __post_init__(self) -> None:
        if self.flight_speed_mps is None:
            object.__setattr__(self, "flight_speed_mps", self.cruise_speed_mps)


@dataclass(frozen=True)
class MeasuredTable:
    """The raw sweep over altitude (no margins): one :class:`MeasuredEnvelope` per level, ascending."""

    levels: tuple[MeasuredEnvelope, ...]
    service_ceiling_m: float

    def values(self, name: str) -> np.ndarray:
        """One field of every level, e.g. ``values("max_climb_rad")``."""
        return np.array([getattr(level, name) for level in self.levels], dtype=float)

    @property
    def altitude_m(self) -> np.ndarray:
        return self.values("altitude_m")


@dataclass(frozen=True)
class Corridor:
    """How far a flight may stray from its plan before the check fails it (half-widths)."""

    max_lateral_deviation_m: float
    max_vertical_deviation_m: float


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
    measured: MeasuredEnvelope  # at the reference altitude
    measured_table: MeasuredTable  # over altitude
    corridor: Corridor
    margins: EnvelopeMargins
    limits: HardLimits
    autopilot: AutopilotGains
    time_constants: TimeConstants
    tracking: TrackingMargins  # the measured tracking error the planner keeps as margins
    source: Path

    @property
    def envelope(self) -> Envelope:
        """The shipped envelope at the reference altitude: ``[measured]`` with this airframe's margins applied."""
        return apply_margins(self.measured, self.margins, corridor=self.corridor,
                             service_ceiling_m=self.measured_table.service_ceiling_m)

    @property
    def envelope_table(self) -> EnvelopeTable:
        """The shipped envelope over altitude: ``[envelope_table]`` with the margins applied at every level."""
        return apply_margins_table(self.measured_table, self.margins, self.corridor)


def flight_speed_mps(stall_speed_mps: float, margins: EnvelopeMargins) -> float:
    """The true airspeed flown at an altitude: cruise, or the minimum speed where that exceeds cruise.

    The stall speed in true airspeed grows with altitude (the aerosonde's 1.3 x stall passes its
    25 m/s cruise near 3.8 km), and our controllers command true airspeed.
    """
    return max(margins.cruise_speed_mps, margins.min_speed_factor * stall_speed_mps)


def _turn_radius_m(speed_mps: float, margins: EnvelopeMargins) -> float:
    """Radius of a coordinated turn at the planning bank (the bank limit minus its margin)."""
    planning_bank_rad = margins.bank_limit_rad - margins.turn_bank_margin_rad
    return speed_mps * speed_mps / (GRAVITY_MPS2 * math.tan(planning_bank_rad))


def apply_margins(measured: MeasuredEnvelope, margins: EnvelopeMargins, *, corridor: Corridor | None = None,
                  service_ceiling_m: float = math.inf) -> Envelope:
    """The envelope at one altitude, flown at the cruise speed (the reference-altitude meaning of old).

    Without ``corridor`` the corridor is unbounded (``inf``), as for a hand-written envelope.
    """
    v = margins.cruise_speed_mps
    return Envelope(
        cruise_speed_mps=v,
        min_speed_mps=margins.min_speed_factor * measured.stall_speed_mps,
        max_speed_mps=margins.max_speed_factor * measured.max_speed_mps,
        max_bank_rad=margins.bank_limit_rad,
        min_turn_radius_m=_turn_radius_m(v, margins),
        max_climb_rad=margins.climb_factor * measured.max_climb_rad,
        max_descent_rad=margins.descent_factor * measured.max_descent_rad,
        min_clearance_m=margins.min_clearance_m,
        max_lateral_deviation_m=math.inf if corridor is None else corridor.max_lateral_deviation_m,
        max_vertical_deviation_m=math.inf if corridor is None else corridor.max_vertical_deviation_m,
        service_ceiling_m=service_ceiling_m,
    )


def apply_margins_table(measured: MeasuredTable, margins: EnvelopeMargins, corridor: Corridor | None = None) -> EnvelopeTable:
    """:func:`apply_margins` at every level, each flown at its :func:`flight_speed_mps`."""
    stall = measured.values("stall_speed_mps")
    flight = np.array([flight_speed_mps(v, margins) for v in stall])
    return EnvelopeTable(
        altitude_m=measured.altitude_m,
        min_speed_mps=margins.min_speed_factor * stall,
        max_speed_mps=margins.max_speed_factor * measured.values("max_speed_mps"),
        max_climb_rad=margins.climb_factor * measured.values("max_climb_rad"),
        max_descent_rad=margins.descent_factor * measured.values("max_descent_rad"),
        min_turn_radius_m=np.array([_turn_radius_m(v, margins) for v in flight]),
        flight_speed_mps=flight,
        cruise_speed_mps=margins.cruise_speed_mps,
        max_bank_rad=margins.bank_limit_rad,
        min_clearance_m=margins.min_clearance_m,
        service_ceiling_m=measured.service_ceiling_m,
        max_lateral_deviation_m=math.inf if corridor is None else corridor.max_lateral_deviation_m,
        max_vertical_deviation_m=math.inf if corridor is None else corridor.max_vertical_deviation_m,
    )


def airframe_names() -> list[str]:
    return sorted(p.stem for p in AIRFRAMES_DIR.glob("*.toml"))


AIRFRAMES: list[str] = airframe_names()


def _numbers(*keys: str) -> dict[str, Field]:
    return {key: Field("number") for key in keys}


def _optional(*keys: str) -> dict[str, Field]:
    return {key: Field("number", default=None) for key in keys}


def _ascending(values: tuple[float, ...]) -> str | None:
    if any(b <= a for a, b in zip(values, values[1:])):
        return f"expected strictly ascending altitudes, got {list(values)}"
    return None


_TEXT = Field("string", check=lambda v: None if v else "expected a non-empty string")
_TABLE_ARRAYS = ("stall_speed_mps", "max_speed_mps", "cruise_throttle", "max_climb_deg", "max_descent_deg")
_POSITIVE = {"low": 0.0, "open_low": True}
ENVELOPE_TABLE_SPEC: dict[str, Field] = {
    "altitude_m": Field("vector", length=None, min_length=2, check=_ascending),
    "stall_speed_mps": Field("vector", length=None, min_length=2, **_POSITIVE),
    "max_speed_mps": Field("vector", length=None, min_length=2, **_POSITIVE),
    "cruise_throttle": Field("vector", length=None, min_length=2, low=0.0, high=1.0),
    "max_climb_deg": Field("vector", length=None, min_length=2, **_POSITIVE),
    "max_descent_deg": Field("vector", length=None, min_length=2, **_POSITIVE),
    "service_ceiling_m": Field("number", low=0.0, open_low=True),
}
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
    "envelope_table": Field("table", spec=ENVELOPE_TABLE_SPEC),
    "corridor": Field("table", spec={k: Field("number", low=0.0, open_low=True)
                                     for k in ("max_lateral_deviation_m", "max_vertical_deviation_m")}),
    "tracking": Field("table", spec={k: Field("table", spec={level: Field("number", low=0.0) for level in TrackingMargins.levels})
                                     for k in ("vertical_error_m", "lateral_error_m")}),
}


def _check_table_lengths(reader: Reader, table) -> None:
    """Every array of ``[envelope_table]`` has one value per altitude (the engine checks each array alone)."""
    if not isinstance(table, dict):
        return
    count = len(table["altitude_m"])
    for key in _TABLE_ARRAYS:
        if len(table[key]) != count:
            reader.fail("envelope_table", key, f"expected {count} values (one per altitude_m), got {len(table[key])}")


def _read_file(file: Path) -> dict:
    """The airframe file validated against :data:`AIRFRAME_SPEC`; every problem at once."""
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError, RecursionError) as error:
        raise AirframeFileError(f"{file.name}: not valid TOML: {error}") from None
    reader = Reader()
    values = reader.table(data, AIRFRAME_SPEC, "")
    if values is not None and values["envelope_table"] is not INVALID:
        _check_table_lengths(reader, values["envelope_table"])
    try:
        reader.raise_if_any()
    except SettingsError as error:
        raise AirframeFileError("\n".join(f"{file.name}: {p.text}" for p in error.problems)) from None
    return values


def _pid(table: dict) -> PIDGains:
    return PIDGains(*(table[k] for k in ("kp", "ki", "kd", "integral_limit")))


def _measured_table(table: dict, margins: EnvelopeMargins) -> MeasuredTable:
    """The file's ``[envelope_table]``; each level's flight speed follows from its stall speed and the margins."""
    rad = math.radians
    levels = tuple(
        MeasuredEnvelope(
            altitude_m=h,
            stall_speed_mps=stall,
            max_speed_mps=vmax,
            cruise_speed_mps=margins.cruise_speed_mps,
            cruise_throttle=throttle,
            max_climb_rad=rad(climb),
            max_descent_rad=rad(descent),
            flight_speed_mps=flight_speed_mps(stall, margins),
        )
        for h, stall, vmax, throttle, climb, descent in zip(
            table["altitude_m"], table["stall_speed_mps"], table["max_speed_mps"], table["cruise_throttle"],
            table["max_climb_deg"], table["max_descent_deg"])
    )
    return MeasuredTable(levels=levels, service_ceiling_m=table["service_ceiling_m"])


def load_airframe(name: str) -> Airframe:
    """Read ``aircraft/airframes/<name>.toml``; :class:`UnknownAirframeError` lists the known names.

    Read once: the airframe (frozen, all the way down) is cached by the file's path, modification
    time and size, so the flight, the limits and the report of one job share one read, and an
    edited file is read again.
    """
    file = AIRFRAMES_DIR / f"{name}.toml"
    if not isinstance(name, str) or "/" in name or not file.is_file():
        known = ", ".join(airframe_names()) or "(none)"
        raise UnknownAirframeError(f"unknown airframe {name!r}; known airframes: {known}")
    stat = file.stat()
    return _airframe_of_file(file, stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=32)
def _airframe_of_file(file: Path, mtime_ns: int, size: int) -> Airframe:
    """The airframe of one version of a file (the key's time and size say which version)."""
    root = _read_file(file)
    js, me, en, li, ap, tc = (root[k] for k in ("jsbsim", "measured", "envelope", "limits", "autopilot", "time_constants"))
    model_dir = js["model_dir"]
    rad = math.radians
    margins = EnvelopeMargins(
        cruise_speed_mps=en["cruise_speed_mps"],
        bank_limit_rad=rad(en["bank_limit_deg"]),
        turn_bank_margin_rad=rad(en["turn_bank_margin_deg"]),
        min_speed_factor=en["min_speed_factor"],
        max_speed_factor=en["max_speed_factor"],
        climb_factor=en["climb_factor"],
        descent_factor=en["descent_factor"],
        min_clearance_m=en["min_clearance_m"],
    )
    return Airframe(
        name=root["name"],
        description=root["description"],
        jsbsim_model=js["model"],
        model_dir=None if model_dir == BUNDLED else (file.parent / model_dir).resolve(),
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
            flight_speed_mps=flight_speed_mps(me["stall_speed_mps"], margins),
        ),
        measured_table=_measured_table(root["envelope_table"], margins),
        corridor=Corridor(**root["corridor"]),
        margins=margins,
        limits=HardLimits(
            max_abs_bank_rad=rad(li["max_abs_bank_deg"]),
            max_abs_pitch_rad=rad(li["max_abs_pitch_deg"]),
            stall_airspeed_mps=li["stall_airspeed_mps"],
        ),
        autopilot=AutopilotGains(*(_pid(ap[k]) for k in ("roll", "sideslip", "flight_path", "pitch", "speed"))),
        time_constants=TimeConstants(
            *(tc[k] for k in ("roll_s", "flight_path_s", "airspeed_s", "roll_fit_rms", "flight_path_fit_rms", "airspeed_fit_rms"))
        ),
        tracking=TrackingMargins.from_tables(root["tracking"]["vertical_error_m"], root["tracking"]["lateral_error_m"]),
        source=file,
    )
