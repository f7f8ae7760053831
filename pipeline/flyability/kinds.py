"""The one table of violation kinds: what the checker measures, and how every output shows it.

Each :class:`ViolationKind` names the function that computes its per-sample series from the
check's inputs (:class:`Samples`), the :class:`~pipeline.flyability.limits.Limits` field that
bounds it and in which direction, which sources it applies to (the corridor around the plan means
nothing for the plan itself), its units in ``report.json`` and for people, the words of a reason
and of a diagnosis, and its colour and marker in plots. The checker (which has no code of its own
for any kind), the limits' record, the verdict's reasons and diagnosis, the check's summary, the
batch summary's columns, the report's tables and the plots all read this table, so a new kind is
one row here (docs/architecture.md, "Where to change things"); :func:`registered` adds one for a while.
"""

from __future__ import annotations

import contextlib
import functools
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from flightworthy.geodesy import GRAVITY_MPS2
from flightworthy.protocols import Terrain
from pipeline.flyability.trajectory import Trajectory, plan_deviation_m
from planners.clearance import polyline_clearance_m
from planners.geometry import curvature, velocity_climb_angles

MAX = "max"  # a value above the limit violates it
MIN = "min"  # a value below the limit violates it
SOURCES: tuple[str, ...] = ("planned", "flown")


# ---------------------------------------------------------------------------------- number words


def metres(value_m: float) -> str:
    """A length as people say it: whole metres from 10 m on, one decimal below."""
    if math.isinf(value_m):
        return "inf"
    return f"{value_m:.0f}" if abs(value_m) >= 10.0 else f"{value_m:.1f}"


def turn_radius_m(curvature_per_m: float) -> float:
    """The turn radius of a curvature (0 for an infinite curvature, inf for a straight line)."""
    if curvature_per_m == 0.0:
        return math.inf
    return 0.0 if math.isinf(curvature_per_m) else 1.0 / curvature_per_m


# ------------------------------------------------------------------ the worst value and its limit
# One function per kind: ``worst`` and ``limit`` in report units (SI, radians), words in display units.


def _turn_words(worst: float, limit: float) -> str:
    return (f"tightest turn radius {metres(turn_radius_m(worst))} m, the airframe needs "
            f"{metres(turn_radius_m(limit))} m (curvature {worst:.3g} > {limit:.3g} 1/m)")


def _climb_words(worst: float, limit: float) -> str:
    return f"steepest climb {math.degrees(worst):.1f} deg, the airframe sustains {math.degrees(limit):.1f} deg"


def _descent_words(worst: float, limit: float) -> str:
    return f"steepest descent {math.degrees(worst):.1f} deg, the airframe allows {math.degrees(limit):.1f} deg"


def _bank_words(worst: float, limit: float) -> str:
    return f"banks up to {math.degrees(worst):.1f} deg, the airframe's limit is {math.degrees(limit):.1f} deg"


def _load_factor_words(worst: float, limit: float) -> str:
    return f"load factor up to {worst:.2f} g, the wing holds {limit:.2f} g at that airspeed before it stalls"


def _slow_words(worst: float, limit: float) -> str:
    return f"airspeed down to {worst:.1f} m/s, the airframe stalls below {limit:.1f} m/s there"


def _fast_words(worst: float, limit: float) -> str:
    return f"airspeed up to {worst:.1f} m/s, the airframe's maximum level speed there is {limit:.1f} m/s"


def _clearance_words(worst: float, limit: float) -> str:
    return f"{worst:.1f} m above ground, {limit:.1f} m required"


def _lateral_words(worst: float, limit: float) -> str:
    return f"up to {metres(worst)} m off laterally (corridor {metres(limit)} m)"


def _vertical_words(worst: float, limit: float) -> str:
    return f"up to {metres(worst)} m off vertically (corridor {metres(limit)} m)"


STRIKE_HEADING = "terrain strike"


def describe_strike(first_strike_t_s: float, worst_m: float, limit_m: float) -> str:
    """A terrain strike in words: when the flight hit the ground first, how deep it went, what was required."""
    return (f"hits the ground at t = {first_strike_t_s:.2f} s, down to {abs(worst_m):.1f} m below ground "
            f"({limit_m:.1f} m above ground required)")


# ------------------------------------------------------------------------------ the check's inputs

LOGGED = "logged cross-track"  # CheckResult.deviation_from: where the corridor distances came from
FROM_PLAN = "planned path"
NO_PLAN = "no plan known: the log has no lateral/vertical cross-track columns and no planned path was given"


class Samples:
    """What a kind's series is computed from: one trajectory's samples, their velocity and
    acceleration (exact or smoothed, :func:`pipeline.flyability.checker.check`), the terrain height
    under each sample, the terrain itself (None: the trajectory's own terrain column is all there is)
    and the planned path's positions (a flown check's corridor), if known.

    Quantities two kinds share are computed once (the flight-path angle: climb and descent; the
    distances from the plan: lateral and vertical deviation).
    """

    def __init__(self, trajectory: Trajectory, *, velocity_mps: np.ndarray, acceleration_mps2: np.ndarray,
                 terrain_m: np.ndarray, terrain: Terrain | None = None, plan_m=None, wind_mps=None,
                 source: str = "planned", energy_window_s: float | None = None, energy_speed_mps=None):
        self.trajectory = trajectory
        self.t_s = trajectory.t_s
        self.position_m = trajectory.position_m
        self.velocity_mps = velocity_mps
        self.acceleration_mps2 = acceleration_mps2
        self.terrain_m = terrain_m
        self.terrain = terrain
        self.plan_m = plan_m
        self.wind_mps = self._mean_wind(trajectory) if wind_mps is None else np.asarray(wind_mps, dtype=float)
        self.source = source
        self.energy_window_s = energy_window_s
        # the speed each sample's climb limit was measured at (the energy climb is read at it); None: the airspeed
        self.energy_speed_mps = energy_speed_mps

    @staticmethod
    def _mean_wind(trajectory: Trajectory) -> np.ndarray:
        """Without a given wind: the mean of the log's horizontal wind where it has one, else calm."""
        if trajectory.wind_x_mps is None or trajectory.wind_y_mps is None:
            return np.zeros(3)
        return np.array([float(np.mean(trajectory.wind_x_mps)), float(np.mean(trajectory.wind_y_mps)), 0.0])

    @functools.cached_property
    def air_velocity_mps(self) -> np.ndarray:
        """The velocity through the air: the ground velocity less the (steady, mean) wind."""
        return self.velocity_mps - self.wind_mps

    @functools.cached_property
    def airspeed_mps(self) -> np.ndarray:
        """The log's airspeed where it has one, else the air velocity's length."""
        logged = self.trajectory.airspeed_mps
        return np.asarray(logged, float) if logged is not None else np.linalg.norm(self.air_velocity_mps, axis=-1)

    @functools.cached_property
    def flight_path_rad(self) -> np.ndarray:
        """Signed flight-path angle through the air, ``atan2(v_a,z, |v_a,xy|)`` (the ground's in calm air;
        :func:`planners.geometry.velocity_climb_angles`); a flown check given the airframe's energy window
        reads the climb through the air from the rate of energy height instead (:attr:`energy_climb_rad`)."""
        if self.source == "flown" and self.energy_window_s:
            return self.energy_climb_rad
        return velocity_climb_angles(self.air_velocity_mps)

    @functools.cached_property
    def energy_climb_rad(self) -> np.ndarray:
        """The climb through the air as the aircraft's energy sees it: ``asin(P_s / V)`` with the specific
        excess power ``P_s`` (:attr:`specific_excess_power_mps`) and ``V`` the speed the airframe's climb
        limit was measured at (:attr:`energy_speed_mps`): the angle the same excess power climbs at there,
        so that a slower flight's steeper climb for the same power is not read as more than the aircraft
        can do."""
        speed = self.airspeed_mps if self.energy_speed_mps is None else np.asarray(self.energy_speed_mps, float)
        return self._energy_angle_rad(speed)

    @functools.cached_property
    def energy_descent_rad(self) -> np.ndarray:
        """The signed angle a flown descent is judged by: as :attr:`energy_climb_rad`, at the airspeed
        flown where it is faster than the limit's speed. Above the speed of least drag the steepest steady
        descent steepens with speed (the glide angle is D/W), so an aircraft that sheds energy faster
        because it flies faster (an updraft it descends through, a dive it pulls out of) is judged at
        its own speed; slower, at the limit's speed as for the climb."""
        if self.energy_speed_mps is None:
            return self.energy_climb_rad
        return self._energy_angle_rad(np.maximum(self.airspeed_mps, np.asarray(self.energy_speed_mps, float)))

    @functools.cached_property
    def specific_excess_power_mps(self) -> np.ndarray:
        """``P_s = v_a . (a + g e_z) / g``, the rate of the energy height ``E = h + V_a^2 / 2 g`` that thrust
        less drag supplies (total-energy control's quantity; docs/flyability.md, "The flight in the air
        mass"), averaged over :attr:`energy_window_s`. ``v_a`` is the ground velocity less the log's wind,
        gusts included, where it has one: an updraft's lift or a gust's change of airspeed is not the
        aircraft's climb; a short exchange of speed for height leaves ``E`` as it was."""
        logged = self.trajectory
        if logged.wind_x_mps is not None and logged.wind_y_mps is not None and logged.wind_z_mps is not None:
            air = self.velocity_mps - np.column_stack([logged.wind_x_mps, logged.wind_y_mps, logged.wind_z_mps])
        else:
            air = self.air_velocity_mps
        a = self.acceleration_mps2
        excess_mps = (air[:, 0] * a[:, 0] + air[:, 1] * a[:, 1] + air[:, 2] * (a[:, 2] + GRAVITY_MPS2)) / GRAVITY_MPS2
        return window_mean(self.t_s, excess_mps, float(self.energy_window_s))

    def _energy_angle_rad(self, speed_mps: np.ndarray) -> np.ndarray:
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.arcsin(np.clip(self.specific_excess_power_mps / speed_mps, -1.0, 1.0))

    @functools.cached_property
    def specific_force_g(self) -> np.ndarray:
        """The load factor: the acceleration less gravity, in g (1 in straight and level flight)."""
        a = self.acceleration_mps2
        return np.sqrt(a[:, 0] ** 2 + a[:, 1] ** 2 + (a[:, 2] + GRAVITY_MPS2) ** 2) / GRAVITY_MPS2

    @functools.cached_property
    def plan_deviations(self) -> tuple[np.ndarray | None, np.ndarray | None, str | None]:
        """Absolute lateral and vertical distance from the plan, and where they came from: the log's own
        cross-track columns (:data:`LOGGED`), else measured from ``plan_m`` (:data:`FROM_PLAN`), else None."""
        lateral, vertical = self.trajectory.lateral_cross_track_m, self.trajectory.vertical_cross_track_m
        if lateral is not None and vertical is not None:
            return np.abs(lateral), np.abs(vertical), LOGGED
        if self.plan_m is not None:
            return (*plan_deviation_m(self.position_m, self.plan_m), FROM_PLAN)
        return None, None, None

    @property
    def deviation_from(self) -> str | None:
        """Where the corridor distances came from, if a kind asked for them (else None)."""
        return self.__dict__["plan_deviations"][2] if "plan_deviations" in self.__dict__ else None




def window_mean(t_s: np.ndarray, values: np.ndarray, window_s: float) -> np.ndarray:
    """The mean of ``values`` over the samples within ``window_s / 2`` of each sample's time (any spacing of
    ``t_s``; near the ends the window is what the log has)."""
    t = np.asarray(t_s, float)
    lo = np.searchsorted(t, t - 0.5 * window_s, side="left")
    hi = np.searchsorted(t, t + 0.5 * window_s, side="right")
    total = np.concatenate([[0.0], np.cumsum(np.asarray(values, float))])
    return (total[hi] - total[lo]) / np.maximum(hi - lo, 1)


def _curvature_per_m(samples: Samples) -> np.ndarray:
    """The curvature of the path through the air. A flown log with the aircraft's roll and airspeed: the
    coordinated turn it flew, ``g tan|roll| / V_a^2`` (Beard & McLain sec. 9.2), which a gust that carries
    the aircraft over the ground does not change (the ground velocity less the mean wind curves with every
    sustained gust: a UAV banked 27.5 deg of its 30 in light turbulence read as a turn of 88 m against
    103 m). Otherwise ``|v_a x a| / |v_a|^3`` of the ground velocity less the steady wind (which adds
    nothing to the acceleration); in calm air the ground track's, the fitness's curvature."""
    roll, airspeed = samples.trajectory.roll_rad, samples.trajectory.airspeed_mps
    if samples.source == "flown" and roll is not None and airspeed is not None:
        with np.errstate(divide="ignore"):
            kappa = GRAVITY_MPS2 * np.tan(np.minimum(np.abs(np.asarray(roll, float)), 0.5 * math.pi - 1e-9)) \
                / np.asarray(airspeed, float) ** 2
    else:
        kappa = curvature(samples.air_velocity_mps, samples.acceleration_mps2)
    return np.where(np.isfinite(kappa), kappa, np.inf)  # a cusp (zero speed) exceeds any limit


def _bank_rad(samples: Samples) -> np.ndarray:
    """The log's roll where it has one; else the bank of the coordinated turn its air-relative horizontal
    acceleration asks for, ``atan(a_perp / (g + a_z))`` (the wind triangle: docs/flyability.md)."""
    roll = samples.trajectory.roll_rad
    if roll is not None:
        return np.abs(np.asarray(roll, float))
    v, a = samples.air_velocity_mps, samples.acceleration_mps2
    horizontal = np.hypot(v[:, 0], v[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        across = np.abs(v[:, 0] * a[:, 1] - v[:, 1] * a[:, 0]) / horizontal
    return np.arctan2(np.nan_to_num(across), GRAVITY_MPS2 + a[:, 2])


def _load_factor(samples: Samples) -> np.ndarray:
    return samples.specific_force_g


def _stall_load_factor(samples: Samples, limits) -> np.ndarray:
    """What the wing can lift at the flown airspeed before it stalls, ``(V_a / V_stall(h))^2`` g."""
    stall = limits.at_altitudes("min_airspeed_mps", samples.position_m[:, 2])
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(stall > 0, (samples.airspeed_mps / stall) ** 2, np.inf)


def _turn_limit_per_m(samples: Samples, limits) -> np.ndarray | None:
    """A flight judged by the aircraft's own limits turns at its bank limit at the airspeed it flies,
    ``g tan(bank_max) / V_a^2`` (the coordinated turn, Beard & McLain sec. 9.2): slowed in a climb it
    turns tighter at the same bank, faster downhill wider. None (the limit at each altitude) for
    planned paths, which are timed at the flight speed, and for limits without a bank limit."""
    bank_rad = getattr(limits, "max_bank_rad", math.inf)
    if samples.source != "flown" or not math.isfinite(bank_rad):
        return None
    with np.errstate(divide="ignore"):
        return GRAVITY_MPS2 * math.tan(bank_rad) / np.asarray(samples.airspeed_mps, float) ** 2


def _airspeed_mps(samples: Samples) -> np.ndarray:
    return samples.airspeed_mps


def _climb_rad(samples: Samples) -> np.ndarray:
    return samples.flight_path_rad


def _descent_rad(samples: Samples) -> np.ndarray:
    if samples.source == "flown" and samples.energy_window_s:
        return -samples.energy_descent_rad
    return -samples.flight_path_rad  # the descent's magnitude: its limit is positive


def _clearance_m(samples: Samples) -> np.ndarray:
    """The clearance of the polyline through the samples: with a terrain model, each sample's own and
    the dips of the segments beside it (:func:`planners.clearance.polyline_clearance_m`, exact between
    samples on a grid), so a ridge between two samples is seen; with the log's terrain column only, the
    samples' own."""
    if samples.terrain is not None:
        return polyline_clearance_m(samples.position_m, samples.terrain)
    return samples.position_m[:, 2] - samples.terrain_m


def _lateral_deviation_m(samples: Samples) -> np.ndarray | None:
    return samples.plan_deviations[0]


def _vertical_deviation_m(samples: Samples) -> np.ndarray | None:
    return samples.plan_deviations[1]


# ----------------------------------------------------------------------------------------- table


@dataclass(frozen=True)
class ViolationKind:
    """One kind of violation: everything the checker, the limits, the reasons, the report and the plots know of it.

    ``series`` computes the judged per-sample values from the check's :class:`Samples` (None: not
    measurable for this trajectory, then the kind is skipped and ``unmeasured`` says why);
    ``limit`` names the :class:`~pipeline.flyability.limits.Limits` field that bounds it, or, for a
    kind whose limit ``Limits`` does not hold, the name its ``default_limit`` is reported under;
    ``direction`` says which side of the limit violates it and ``tolerant`` kinds accept the flown
    tolerance. ``strike_below``: a sample whose value is below it makes the interval a terrain
    strike (clearance: 0 m). The check's summary reports each kind's extreme under the name of its
    limit (lower bounds first), at least ``summary_floor`` when given.

    ``heading`` names the problem in a reason line ("turns too tight: ..."), ``words`` says the
    worst value against its limit (:meth:`describe_worst`), ``asked`` is what a plan with this
    violation asks of the aircraft (the diagnosis: "the planner asked for ..."); ``sources`` are
    the checks the kind applies to; ``colour`` and ``marker`` draw its violations, and
    ``on_altitude_profile`` kinds are also drawn on the altitude profile.
    """

    name: str
    label: str  # for people: "curvature"
    unit: str  # of ``worst``, ``limit`` and ``margin`` in report.json
    display_unit: str
    display_scale: float  # display value = scale * SI value
    display_format: str  # format spec of a display value
    direction: str  # MAX or MIN
    series: Callable[[Samples], np.ndarray | None]
    limit: str
    tolerant: bool
    colour: str
    marker: str
    heading: str
    words: Callable[[float, float], str]
    asked: str
    sources: tuple[str, ...] = SOURCES
    default_limit: float = math.inf
    strike_below: float | None = None
    summary_floor: float | None = None
    on_altitude_profile: bool = False
    unmeasured: str = "not measured"
    # a limit that depends on more than the altitude (the load factor's and a flown turn's on the airspeed):
    # from the samples; None from it means the limit at each altitude
    limit_from: Callable[[Samples, object], np.ndarray | None] | None = None

    def limit_of(self, limits, altitude_m=None):
        """The limit this kind is judged by: the one place the checker reads a limit.

        With ``altitude_m`` (the samples' altitudes) the limit at each sample, from limits that vary
        with altitude (:meth:`pipeline.flyability.limits.Limits.at_altitudes`); else one number.
        """
        if not hasattr(limits, self.limit):  # a kind whose limit is its own
            return self.default_limit if altitude_m is None else np.full(np.shape(altitude_m), self.default_limit)
        if altitude_m is None:
            return float(getattr(limits, self.limit))
        return limits.at_altitudes(self.limit, altitude_m)

    def extreme(self, values: np.ndarray | None) -> float | None:
        """The summary's number for this kind: the largest value (the smallest for a lower bound)."""
        if values is None:
            return None
        value = float(np.max(values) if self.direction == MAX else np.min(values))
        return value if self.summary_floor is None else max(self.summary_floor, value)

    def applies_to(self, source: str) -> bool:
        return source in self.sources

    def display(self, value: float | None) -> float | None:
        """``value`` in the display unit (degrees for angles)."""
        return None if value is None else self.display_scale * value

    def text(self, value: float | None) -> str:
        """``value`` as people read it, in the display unit, without the unit."""
        if value is None:
            return "–"
        shown = self.display(value)
        return "inf" if math.isinf(shown) else format(shown, self.display_format)

    def describe_worst(self, worst: float, limit: float) -> str:
        """The worst value against its limit, in the words and units people use."""
        return self.words(worst, limit)

    @property
    def row_label(self) -> str:
        """Its line in the report's tables: ``"max curvature (1/m)"``."""
        return f"{self.direction} {self.label} ({self.display_unit})"


_DEG = math.degrees(1.0)
_TABLE: list[ViolationKind] = [
    ViolationKind(
        name="curvature", label="curvature", unit="1/m", display_unit="1/m", display_scale=1.0, display_format=".4g",
        direction=MAX, series=_curvature_per_m, limit="max_curvature_per_m", tolerant=True,
        colour="tab:red", marker="X", heading="turns too tight", words=_turn_words,
        asked="turns tighter than the aircraft can fly", limit_from=_turn_limit_per_m),
    ViolationKind(
        name="climb", label="climb angle", unit="rad", display_unit="deg", display_scale=_DEG, display_format=".2f",
        direction=MAX, series=_climb_rad, limit="max_climb_rad", tolerant=True,
        colour="tab:orange", marker="^", heading="climbs too steep", words=_climb_words,
        asked="climbs the aircraft cannot sustain"),
    ViolationKind(
        name="descent", label="descent angle", unit="rad", display_unit="deg", display_scale=_DEG, display_format=".2f",
        direction=MAX, series=_descent_rad, limit="max_descent_rad", tolerant=True,
        colour="tab:purple", marker="v", heading="descents too steep", words=_descent_words,
        asked="descents steeper than the aircraft can fly", summary_floor=0.0),
    ViolationKind(
        name="clearance", label="terrain clearance", unit="m", display_unit="m", display_scale=1.0, display_format=".1f",
        direction=MIN, series=_clearance_m, limit="min_clearance_m", tolerant=False,
        colour="magenta", marker="s", heading="too close to the terrain", words=_clearance_words,
        asked="less terrain clearance than required", strike_below=0.0, on_altitude_profile=True),
    ViolationKind(
        name="bank", label="bank angle", unit="rad", display_unit="deg", display_scale=_DEG, display_format=".1f",
        direction=MAX, series=_bank_rad, limit="max_bank_rad", tolerant=True, colour="tab:brown", marker="<",
        heading="banks too steep", words=_bank_words, asked="", sources=("flown",)),
    ViolationKind(
        name="load_factor", label="load factor", unit="g", display_unit="g", display_scale=1.0, display_format=".2f",
        direction=MAX, series=_load_factor, limit="max_load_factor", tolerant=True, colour="tab:pink", marker=">",
        heading="pulls too many g", words=_load_factor_words, asked="", sources=("flown",), limit_from=_stall_load_factor),
    ViolationKind(
        name="low_airspeed", label="airspeed", unit="m/s", display_unit="m/s", display_scale=1.0, display_format=".1f",
        direction=MIN, series=_airspeed_mps, limit="min_airspeed_mps", tolerant=False, colour="tab:gray", marker="*",
        heading="flies too slow", words=_slow_words, asked="", sources=("flown",)),
    ViolationKind(
        name="high_airspeed", label="airspeed", unit="m/s", display_unit="m/s", display_scale=1.0, display_format=".1f",
        direction=MAX, series=_airspeed_mps, limit="max_airspeed_mps", tolerant=False, colour="darkgoldenrod", marker="h",
        heading="flies too fast", words=_fast_words, asked="", sources=("flown",)),
    ViolationKind(
        name="lateral_deviation", label="lateral deviation from the plan", unit="m", display_unit="m",
        display_scale=1.0, display_format=".1f", direction=MAX, series=_lateral_deviation_m,
        limit="max_lateral_deviation_m", tolerant=False, colour="tab:cyan", marker="D",
        heading="did not follow the plan", words=_lateral_words, asked="", sources=("flown",), unmeasured=NO_PLAN),
    ViolationKind(
        name="vertical_deviation", label="vertical deviation from the plan", unit="m", display_unit="m",
        display_scale=1.0, display_format=".1f", direction=MAX, series=_vertical_deviation_m,
        limit="max_vertical_deviation_m", tolerant=False, colour="tab:olive", marker="P",
        heading="did not follow the plan", words=_vertical_words, asked="", sources=("flown",), unmeasured=NO_PLAN),
]


def kinds() -> tuple[ViolationKind, ...]:
    """Every kind, in table order (the order of reasons, of summary columns and of ties between intervals)."""
    return tuple(_TABLE)


def kind_names() -> tuple[str, ...]:
    return tuple(k.name for k in _TABLE)


def kind(name: str) -> ViolationKind:
    """The kind called ``name``; raises KeyError for an unknown one."""
    for entry in _TABLE:
        if entry.name == name:
            return entry
    raise KeyError(name)


def violation_columns() -> tuple[str, ...]:
    """The batch summary's columns: sustained violations per source and kind (``"planned_curvature"``, ...,
    ``"flown_lateral_deviation"``), only where the kind applies to the source."""
    return tuple(f"{source}_{k.name}" for source in SOURCES for k in _TABLE if k.applies_to(source))


@contextlib.contextmanager
def registered(new: ViolationKind) -> Iterator[ViolationKind]:
    """The table with ``new`` added at its end while the ``with`` block runs (a test's kind, or a
    check of an extra kind in one process); a kind belongs in ``_TABLE`` for good."""
    if new.name in kind_names():
        raise ValueError(f"a violation kind called {new.name!r} exists")
    _TABLE.append(new)
    try:
        yield new
    finally:
        _TABLE.remove(new)
