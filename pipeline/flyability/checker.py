"""The flyability checker: curvature, climb, descent, terrain clearance and the plan-following corridor.

One function, :func:`check`, judges a planned path (time-parameterized at cruise speed) and a
flown trajectory alike, on top of :mod:`planners.geometry` so that "curvature" and "climb angle"
mean what they mean in the planner's fitness:

* curvature ``kappa = |v x a| / |v|^3`` (:func:`planners.geometry.curvature`) against
  ``max_curvature_per_m``;
* flight-path angle ``atan2(vz, |v_xy|)`` (:func:`planners.geometry.velocity_climb_angles`): above
  ``max_climb_rad`` is a ``climb`` violation, below ``-max_descent_rad`` a ``descent`` violation
  (its own kind: the limits differ and "worst" is then the descent magnitude);
* clearance ``z - terrain(x, y)`` below ``min_clearance_m`` is a ``clearance`` violation; if it goes
  below zero the interval is a terrain strike (``terrain_strike_t_s`` is the first sample below
  ground). The trajectory is judged as the polyline through its samples: each sample's clearance is
  the least of its own and of the two segments beside it (:func:`planners.clearance.polyline_clearance_m`,
  exact between samples on a grid, within 5 cm on peaks), so a ridge between two samples is seen
  however far apart they are;
* the corridor around the plan (flown trajectories only): the absolute lateral and vertical
  distance of the flown position from the planned path against ``max_lateral_deviation_m`` and
  ``max_vertical_deviation_m`` (``lateral_deviation`` / ``vertical_deviation``). The distances are
  the log's own ``lateral_cross_track_m`` / ``vertical_cross_track_m`` when it has both (the flight
  measured them against the path it followed), else computed from the planned path when one is
  given (:func:`pipeline.flyability.trajectory.plan_deviation_m`); without either the two kinds
  are skipped and ``CheckResult.skipped`` says why. An infinite corridor (the default) never
  flags.

Which kinds are judged, by which series, limit and direction, comes from the one table
:mod:`pipeline.flyability.kinds`: each kind's row computes its series from the check's
:class:`~pipeline.flyability.kinds.Samples` (so this module has no code of its own for any kind),
and :meth:`~pipeline.flyability.kinds.ViolationKind.limit_of` is the one place a limit is read:
each sample is judged by the limit at its altitude (aircraft limits vary with altitude:
:attr:`pipeline.flyability.limits.Limits.along`), and ``Violation.limit`` is the limit at the
worst sample.

Derivatives. Planned paths carry exact spline derivatives (:func:`pipeline.flyability.trajectory.trajectory_from_path`).
Flown logs are differentiated with a Savitzky-Golay filter (a local least-squares polynomial,
Savitzky & Golay 1964, doi:10.1021/ac60214a047) over a window of fixed *time* span on uniformly
resampled data: when velocity is logged, velocity is smoothed (order 2) and differentiated once;
otherwise position is fitted (order 3) and differentiated twice. Raw double differences of a
20 Hz log with 0.3 m of position noise give accelerations of ~300 m/s^2; a 2 s window brings that
to ~0.3 m/s^2 (from ~0.1 m/s^2 with logged velocity) while following a steady turn with a relative
curvature bias of about ``(omega h)^2 / 10`` (``omega`` turn rate, ``h`` half-window: 0.6 % for a
100 m radius at 25 m/s). The aircraft's inner loops respond in ~1 s (docs/aircraft.md, time constants), so manoeuvres
last longer than the window, and anything shorter than the default 1 s sustained-duration rule
would be reported as transient anyway.

Tolerance. A flown sample counts only when it exceeds an angle or curvature limit by more than
``tolerance`` (:data:`FLOWN_TOLERANCE` = 2 % in reports; planned paths: 0): a controller that
saturates its command at the limit rides along it within tracking precision.

Intervals. Contiguous violating samples form one :class:`Violation` from the time of its first to
the time of its last violating sample; it is ``sustained`` when that span is at least
``min_duration_s`` (default 1 s), else a transient exceedance. ``margin`` is signed so that it is
negative by the amount the limit was exceeded, for every kind.
"""

from __future__ import annotations

import types
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np

from flightworthy.arrays import readonly as _readonly
from flightworthy.protocols import Terrain
from pipeline.flyability.kinds import MAX, SOURCES, Samples, kind_names, kinds
from pipeline.flyability.kinds import kind as kind_of
from pipeline.flyability.limits import Limits
from pipeline.flyability.savgol import savgol_filter
from pipeline.flyability.trajectory import Trajectory
from planners.geometry import cumulative_arc_length

DEFAULT_WINDOW_S = 2.0
DEFAULT_MIN_DURATION_S = 1.0
# A flown trajectory may exceed the curvature / climb / descent limits by this fraction: a
# controller that saturates its command at a limit flies along it, not beyond it (measured: the
# aerosonde held a 5.40 deg descent limit at 5.43 deg). The envelope's own margins lie beyond.
FLOWN_TOLERANCE = 0.02
_DURATION_TOLERANCE_S = 1e-9


@dataclass(frozen=True)
class Violation:
    """One interval of contiguous samples beyond one limit.

    ``worst`` is the largest curvature (1/m), climb angle (rad), descent magnitude (rad), lateral
    or vertical deviation from the plan (m) or the smallest clearance (m) inside the interval;
    ``limit`` is the limit at that sample; ``margin`` is ``limit - worst`` (``worst - limit`` for
    clearance), negative by how much the limit was exceeded. ``i_start`` / ``i_end`` are the
    sample indices of the first and last violating samples (inclusive); ``altitude_range_m`` the
    lowest and highest altitude (z) of those samples (where a plan asked for it, in the diagnosis).
    """

    kind: str
    source: str
    t_start_s: float
    t_end_s: float
    start_position_m: tuple[float, float, float]
    worst: float
    limit: float
    margin: float
    sustained: bool
    i_start: int
    i_end: int
    terrain_strike_t_s: float | None = None
    altitude_range_m: tuple[float, float] = (float("nan"), float("nan"))

    @property
    def duration_s(self) -> float:
        return self.t_end_s - self.t_start_s

    @property
    def unit(self) -> str:
        return kind_of(self.kind).unit

    @property
    def terrain_strike(self) -> bool:
        return self.terrain_strike_t_s is not None

    def to_dict(self) -> dict:
        """The violation as ``report.json`` records it (docs/report-schema.md)."""
        return {
            "kind": self.kind,
            "t_start_s": self.t_start_s,
            "t_end_s": self.t_end_s,
            "duration_s": self.duration_s,
            "worst": self.worst,
            "limit": self.limit,
            "margin": self.margin,
            "unit": self.unit,
            "sustained": self.sustained,
            "position_m": list(self.start_position_m),
            "terrain_strike": self.terrain_strike,
            "terrain_strike_t_s": self.terrain_strike_t_s,
        }


@dataclass(frozen=True)
class CheckResult:
    """The checker's verdict on one trajectory: per-sample series, violations and summary numbers."""

    source: str
    limits: Limits
    min_duration_s: float
    tolerance: float  # fraction of the curvature / climb / descent limits allowed before a sample counts
    derivative_method: str  # "exact", "savgol-velocity" or "savgol-position"
    window_s: float | None  # time span of the smoothing window (None for exact derivatives)
    t_s: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray
    along_track_m: np.ndarray
    terrain_m: np.ndarray
    # kind name -> its judged per-sample values, for every kind that applies and was measured
    series: Mapping[str, np.ndarray] = field(default_factory=dict)
    # kind name -> the limit each sample was judged by (by altitude, or airspeed), beside ``series``
    limit_series: Mapping[str, np.ndarray] = field(default_factory=dict)
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the steady wind the check read the air-relative kinds in
    violations: tuple[Violation, ...] = field(default=())
    deviation_from: str | None = None  # where the corridor distances came from (kinds.LOGGED or kinds.FROM_PLAN)
    skipped: tuple[tuple[str, str], ...] = ()  # (kind, why) of kinds that apply but could not be judged

    def __post_init__(self) -> None:
        for name in ("t_s", "position_m", "velocity_mps", "along_track_m", "terrain_m"):
            object.__setattr__(self, name, _readonly(getattr(self, name)))
        object.__setattr__(self, "series", types.MappingProxyType({k: _readonly(v) for k, v in self.series.items()}))
        object.__setattr__(self, "limit_series", types.MappingProxyType({k: _readonly(v) for k, v in self.limit_series.items()}))
        object.__setattr__(self, "violations", tuple(self.violations))
        object.__setattr__(self, "skipped", tuple(self.skipped))

    # the physical series by their meaning (the figures and the job metrics read them)
    @property
    def curvature_per_m(self) -> np.ndarray:
        return self.series["curvature"]

    @property
    def climb_rad(self) -> np.ndarray:
        """Signed flight-path angle (descents negative)."""
        return self.series["climb"]

    @property
    def clearance_m(self) -> np.ndarray:
        return self.series["clearance"]

    @property
    def lateral_deviation_m(self) -> np.ndarray | None:
        """Absolute distance from the plan, flown checks only; None: not measured."""
        return self.series.get("lateral_deviation")

    @property
    def vertical_deviation_m(self) -> np.ndarray | None:
        return self.series.get("vertical_deviation")

    @property
    def sustained(self) -> tuple[Violation, ...]:
        return tuple(v for v in self.violations if v.sustained)

    @property
    def transient(self) -> tuple[Violation, ...]:
        return tuple(v for v in self.violations if not v.sustained)

    @property
    def first_terrain_strike_t_s(self) -> float | None:
        times = [v.terrain_strike_t_s for v in self.violations if v.terrain_strike_t_s is not None]
        return min(times) if times else None

    def extremes(self) -> dict[str, float | None]:
        """Each kind's extreme (:meth:`~pipeline.flyability.kinds.ViolationKind.extreme`) under the name of
        its limit: lower bounds first (``min_clearance_m``), then the upper ones in table order; None
        for a kind that was not measured or does not apply."""
        ordered = sorted(kinds(), key=lambda k: k.direction == MAX)  # stable: table order within each side
        return {k.limit: k.extreme(self.series.get(k.name)) for k in ordered}

    @property
    def min_clearance_m(self) -> float:
        return kind_of("clearance").extreme(self.clearance_m)

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def length_m(self) -> float:
        return float(self.along_track_m[-1])

    def to_dict(self) -> dict:
        """The check as ``report.json`` records it: its summary and its violations (the report keeps the
        two apart, under ``checks`` and ``violations``)."""
        return {"summary": self.summary(), "violations": [v.to_dict() for v in self.violations]}

    def summary(self) -> dict[str, float | int | str | None]:
        """Plain numbers for the report (JSON-safe except for infinite curvature, see report)."""
        return {
            "samples": int(len(self.t_s)),
            "duration_s": self.duration_s,
            "length_m": self.length_m,
            **self.extremes(),
            "deviation_from": self.deviation_from,
            "skipped_kinds": dict(self.skipped),
            "sustained_violations": len(self.sustained),
            "transient_exceedances": len(self.transient),
            "terrain_strike_t_s": self.first_terrain_strike_t_s,
            "tolerance": self.tolerance,
            "derivative_method": self.derivative_method,
            "window_s": self.window_s,
        }


# ----------------------------------------------------------------------------------------------


def check(
    trajectory: Trajectory,
    limits: Limits,
    terrain: Terrain,
    *,
    source: str = "planned",
    min_duration_s: float = DEFAULT_MIN_DURATION_S,
    window_s: float = DEFAULT_WINDOW_S,
    tolerance: float = 0.0,
    plan_m=None,
    wind_mps=None,
    energy_window_s: float | None = None,
) -> CheckResult:
    """Check ``trajectory`` against ``limits`` over ``terrain`` (any object with ``height(x, y)``).

    ``wind_mps`` (ENU, m/s; default calm): the steady wind the trajectory was flown (or planned) in;
    the curvature, climb and bank are then those of the path through the air (docs/flyability.md,
    "The flight in the air mass"). ``energy_window_s``: a flown check reads its climb and descent
    from the rate of energy height over that window (the airframe's energy time constant), instead
    of the flight-path angle.

    If ``terrain`` is None the trajectory's own ``terrain_m`` column is used. ``plan_m`` (M, 3) are
    the planned path's positions: a flown trajectory without logged cross-track columns is
    measured against them for the corridor kinds (see the module docstring). ``tolerance`` is a
    fraction of the curvature, climb and descent limits that a sample may exceed them by before
    it counts (a flight that rides a saturated command at its limit is not in violation; the
    reports use :data:`FLOWN_TOLERANCE` for flown checks, 0 for planned ones); ``limit`` and
    ``margin`` stay relative to the nominal limit. Clearance and the corridor have no tolerance.
    Returns a :class:`CheckResult` whose violations are ordered by start time, then kind.
    """
    if source not in SOURCES:
        raise ValueError(f"source must be one of {SOURCES}, got {source!r}")
    if len(trajectory) < 2:
        raise ValueError("a trajectory needs at least two samples to be checked")
    if min_duration_s < 0 or window_s <= 0 or tolerance < 0:
        raise ValueError("min_duration_s and tolerance must be >= 0 and window_s > 0")
    over = 1.0 + tolerance
    t = trajectory.t_s
    position = trajectory.position_m
    if trajectory.velocity_mps is not None and trajectory.acceleration_mps2 is not None:
        velocity, acceleration = trajectory.velocity_mps, trajectory.acceleration_mps2
        method, used_window = "exact", None
    else:
        velocity, acceleration, used_window = estimate_derivatives(
            t, position, trajectory.velocity_mps, window_s=window_s
        )
        method = "savgol-velocity" if trajectory.velocity_mps is not None else "savgol-position"
    if terrain is not None:
        ground = np.asarray(terrain.height(position[:, 0], position[:, 1]), dtype=float)
    elif trajectory.terrain_m is not None:
        ground = trajectory.terrain_m
    else:
        raise ValueError("no terrain given and the trajectory has no terrain_m column")
    samples = Samples(trajectory, velocity_mps=velocity, acceleration_mps2=acceleration, terrain_m=ground, terrain=terrain,
                      plan_m=plan_m, wind_mps=wind_mps, source=source, energy_window_s=energy_window_s,
                      energy_speed_mps=limits.at_altitudes("flight_speed_mps", position[:, 2]) if limits.speeds is not None else None)
    series, skipped = {}, []
    for kind in kinds():  # the one table of kinds: each computes its own series
        if not kind.applies_to(source):
            continue
        values = kind.series(samples)
        if values is None:
            skipped.append((kind.name, kind.unmeasured))
        else:
            series[kind.name] = values
    violations, limit_series = [], {}
    for kind in kinds():
        if kind.name not in series:
            continue
        values = series[kind.name]
        # each sample judged by the limit at its altitude (or, for a kind that says so, at its airspeed too)
        limit = kind.limit_from(samples, limits) if kind.limit_from is not None else None
        if limit is None:
            limit = kind.limit_of(limits, position[:, 2])
        limit_series[kind.name] = np.broadcast_to(np.asarray(limit, float), values.shape)
        mask = values > (over if kind.tolerant else 1.0) * limit if kind.direction == MAX else values < limit
        for i0, i1 in runs(mask):
            violations.append(_violation(kind, source, t, position, values, i0, i1, limit, min_duration_s))
    names = kind_names()
    violations.sort(key=lambda v: (v.t_start_s, names.index(v.kind)))
    return CheckResult(
        source=source,
        limits=limits,
        min_duration_s=float(min_duration_s),
        tolerance=float(tolerance),
        derivative_method=method,
        window_s=used_window,
        t_s=t,
        position_m=position,
        velocity_mps=velocity,
        along_track_m=cumulative_arc_length(position),
        terrain_m=ground,
        series=series,
        limit_series=limit_series,
        wind_mps=tuple(float(c) for c in samples.wind_mps),
        violations=tuple(violations),
        deviation_from=samples.deviation_from,
        skipped=tuple(skipped),
    )


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive ``(first, last)`` index pairs of the runs of True in a 1-D boolean mask."""
    padded = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def _violation(kind, source, t, position, values, i0, i1, limit, min_duration_s) -> Violation:
    segment = values[i0 : i1 + 1]
    i_worst = i0 + int(np.argmax(segment) if kind.direction == MAX else np.argmin(segment))
    worst = float(values[i_worst])
    limit = float(np.broadcast_to(limit, np.shape(values))[i_worst])  # the limit at the worst sample
    margin = limit - worst if kind.direction == MAX else worst - limit
    strike = None
    if kind.strike_below is not None:  # below ground: a terrain strike
        below = np.flatnonzero(values[i0 : i1 + 1] < kind.strike_below)
        strike = float(t[i0 + below[0]]) if below.size else None
    duration = float(t[i1] - t[i0])
    return Violation(
        kind=kind.name,
        source=source,
        t_start_s=float(t[i0]),
        t_end_s=float(t[i1]),
        start_position_m=tuple(float(c) for c in position[i0]),
        worst=worst,
        limit=limit,
        margin=float(margin),
        sustained=duration >= min_duration_s - _DURATION_TOLERANCE_S,
        i_start=i0,
        i_end=i1,
        terrain_strike_t_s=strike,
        altitude_range_m=(float(np.min(position[i0 : i1 + 1, 2])), float(np.max(position[i0 : i1 + 1, 2]))),
    )


# ----------------------------------------------------------------------------------------------
# derivative estimation


def estimate_derivatives(
    t_s: np.ndarray,
    position_m: np.ndarray,
    velocity_mps: np.ndarray | None = None,
    *,
    window_s: float = DEFAULT_WINDOW_S,
) -> tuple[np.ndarray, np.ndarray, float]:
    """Smoothed velocity and acceleration ``(N, 3)`` at the sample times, and the window used (s).

    Savitzky-Golay over a window of ``window_s`` seconds on a uniform grid (the log is resampled
    linearly onto its median step when its steps vary; results are interpolated back). With
    ``velocity_mps`` the velocity is fitted by local quadratics (its derivative is the
    acceleration); without it, position by local cubics. Logs shorter than a window use the
    whole log as one window (at least 5 samples), and central differences below that.
    """
    t = np.asarray(t_s, dtype=float)
    dt = float(np.median(np.diff(t)))
    uniform = np.allclose(np.diff(t), dt, rtol=1e-6, atol=1e-9)
    grid = t if uniform else t[0] + dt * np.arange(int(np.floor((t[-1] - t[0]) / dt + 1e-9)) + 1)

    def on_grid(values: np.ndarray) -> np.ndarray:
        return values if uniform else np.column_stack([np.interp(grid, t, values[:, j]) for j in range(3)])

    def back(values: np.ndarray) -> np.ndarray:
        return values if uniform else np.column_stack([np.interp(t, grid, values[:, j]) for j in range(3)])

    n = len(grid)
    window = int(round(window_s / dt)) // 2 * 2 + 1
    window = min(window, n if n % 2 else n - 1)
    order = 2 if velocity_mps is not None else 3
    if window < order + 2:
        source = position_m if velocity_mps is None else velocity_mps
        first = np.gradient(np.asarray(source, float), t, axis=0)
        if velocity_mps is not None:
            return np.asarray(velocity_mps, float), first, 0.0
        return first, np.gradient(first, t, axis=0), 0.0
    if velocity_mps is not None:
        v_grid = on_grid(np.asarray(velocity_mps, float))
        velocity = savgol_filter(v_grid, window, order, deriv=0)
        acceleration = savgol_filter(v_grid, window, order, deriv=1, delta=dt)
    else:
        p_grid = on_grid(np.asarray(position_m, float))
        velocity = savgol_filter(p_grid, window, order, deriv=1, delta=dt)
        acceleration = savgol_filter(p_grid, window, order, deriv=2, delta=dt)
    return back(velocity), back(acceleration), float((window - 1) * dt)
