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
:mod:`pipeline.flyability.kinds`; :meth:`~pipeline.flyability.kinds.ViolationKind.limit_of` is the
one place a limit is read: each sample is judged by the limit at its altitude (aircraft limits vary
with altitude: :attr:`pipeline.flyability.limits.Limits.along`), and ``Violation.limit`` is the limit
at the worst sample.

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

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from pipeline.flyability.kinds import KIND_NAMES, KINDS, MAX, SOURCES
from pipeline.flyability.kinds import kind as kind_of
from pipeline.flyability.limits import Limits
from pipeline.flyability.savgol import savgol_filter
from pipeline.flyability.trajectory import Trajectory, plan_deviation_m
from planners.arrays import readonly as _readonly
from planners.clearance import polyline_clearance_m
from planners.geometry import cumulative_arc_length, curvature, velocity_climb_angles

DEFAULT_WINDOW_S = 2.0
DEFAULT_MIN_DURATION_S = 1.0
# A flown trajectory may exceed the curvature / climb / descent limits by this fraction: a
# controller that saturates its command at a limit flies along it, not beyond it (measured: the
# aerosonde held a 5.40 deg descent limit at 5.43 deg). The envelope's own margins lie beyond.
FLOWN_TOLERANCE = 0.02
_DURATION_TOLERANCE_S = 1e-9
LOGGED = "logged cross-track"  # CheckResult.deviation_from: where the corridor distances came from
FROM_PLAN = "planned path"
NO_PLAN = "no plan known: the log has no lateral/vertical cross-track columns and no planned path was given"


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
    curvature_per_m: np.ndarray
    climb_rad: np.ndarray
    clearance_m: np.ndarray
    terrain_m: np.ndarray
    violations: tuple[Violation, ...] = field(default=())
    # absolute distance from the plan, flown checks only; None: not measured
    lateral_deviation_m: np.ndarray | None = None
    vertical_deviation_m: np.ndarray | None = None
    deviation_from: str | None = None  # LOGGED or FROM_PLAN
    skipped: tuple[tuple[str, str], ...] = ()  # (kind, why) of kinds that apply but could not be judged

    def __post_init__(self) -> None:
        for name in ("t_s", "position_m", "velocity_mps", "along_track_m", "curvature_per_m",
                     "climb_rad", "clearance_m", "terrain_m", "lateral_deviation_m", "vertical_deviation_m"):
            value = getattr(self, name)
            object.__setattr__(self, name, None if value is None else _readonly(value))
        object.__setattr__(self, "violations", tuple(self.violations))
        object.__setattr__(self, "skipped", tuple(self.skipped))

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

    @property
    def min_clearance_m(self) -> float:
        return float(np.min(self.clearance_m))

    @property
    def max_curvature_per_m(self) -> float:
        return float(np.max(self.curvature_per_m))

    @property
    def max_climb_rad(self) -> float:
        return float(np.max(self.climb_rad))

    @property
    def max_descent_rad(self) -> float:
        return float(max(0.0, -np.min(self.climb_rad)))

    @property
    def max_lateral_deviation_m(self) -> float | None:
        return None if self.lateral_deviation_m is None else float(np.max(self.lateral_deviation_m))

    @property
    def max_vertical_deviation_m(self) -> float | None:
        return None if self.vertical_deviation_m is None else float(np.max(self.vertical_deviation_m))

    @property
    def duration_s(self) -> float:
        return float(self.t_s[-1] - self.t_s[0])

    @property
    def length_m(self) -> float:
        return float(self.along_track_m[-1])

    def summary(self) -> dict[str, float | int | str | None]:
        """Plain numbers for the report (JSON-safe except for infinite curvature, see report)."""
        return {
            "samples": int(len(self.t_s)),
            "duration_s": self.duration_s,
            "length_m": self.length_m,
            "min_clearance_m": self.min_clearance_m,
            "max_curvature_per_m": self.max_curvature_per_m,
            "max_climb_rad": self.max_climb_rad,
            "max_descent_rad": self.max_descent_rad,
            "max_lateral_deviation_m": self.max_lateral_deviation_m,
            "max_vertical_deviation_m": self.max_vertical_deviation_m,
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
    terrain,
    *,
    source: str = "planned",
    min_duration_s: float = DEFAULT_MIN_DURATION_S,
    window_s: float = DEFAULT_WINDOW_S,
    tolerance: float = 0.0,
    plan_m=None,
) -> CheckResult:
    """Check ``trajectory`` against ``limits`` over ``terrain`` (any object with ``height(x, y)``).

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
    kappa = curvature(velocity, acceleration)
    kappa = np.where(np.isfinite(kappa), kappa, np.inf)  # a cusp (zero speed) exceeds any limit
    gamma = velocity_climb_angles(velocity)
    if terrain is not None:
        ground = np.asarray(terrain.height(position[:, 0], position[:, 1]), dtype=float)
        clear = polyline_clearance_m(position, terrain)
    elif trajectory.terrain_m is not None:
        ground = trajectory.terrain_m
        clear = position[:, 2] - ground
    else:
        raise ValueError("no terrain given and the trajectory has no terrain_m column")
    lateral, vertical, deviation_from = _plan_deviations(trajectory, plan_m)
    result = CheckResult(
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
        curvature_per_m=kappa,
        climb_rad=gamma,
        clearance_m=clear,
        terrain_m=ground,
        lateral_deviation_m=lateral,
        vertical_deviation_m=vertical,
        deviation_from=deviation_from,
    )
    violations, skipped = [], []
    for kind in KINDS:  # the one table of kinds: series, limit and direction
        if not kind.applies_to(source):
            continue
        values = kind.values(result)
        if values is None:
            skipped.append((kind.name, NO_PLAN))
            continue
        limit = kind.limit_of(limits, position[:, 2])  # each sample judged by the limit at its altitude
        mask = values > (over if kind.tolerant else 1.0) * limit if kind.direction == MAX else values < limit
        for i0, i1 in runs(mask):
            violations.append(_violation(kind, source, t, position, values, clear, i0, i1, limit, min_duration_s))
    violations.sort(key=lambda v: (v.t_start_s, KIND_NAMES.index(v.kind)))
    return dataclasses.replace(result, violations=tuple(violations), skipped=tuple(skipped))


def _plan_deviations(trajectory: Trajectory, plan_m) -> tuple[np.ndarray | None, np.ndarray | None, str | None]:
    """Absolute lateral and vertical distance from the plan, and where they came from (module docstring)."""
    lateral, vertical = trajectory.lateral_cross_track_m, trajectory.vertical_cross_track_m
    if lateral is not None and vertical is not None:
        return np.abs(lateral), np.abs(vertical), LOGGED
    if plan_m is not None:
        return (*plan_deviation_m(trajectory.position_m, plan_m), FROM_PLAN)
    return None, None, None


def runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Inclusive ``(first, last)`` index pairs of the runs of True in a 1-D boolean mask."""
    padded = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(np.diff(padded.astype(np.int8)))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2])]


def _violation(kind, source, t, position, values, clear, i0, i1, limit, min_duration_s) -> Violation:
    segment = values[i0 : i1 + 1]
    i_worst = i0 + int(np.argmax(segment) if kind.direction == MAX else np.argmin(segment))
    worst = float(values[i_worst])
    limit = float(np.broadcast_to(limit, np.shape(values))[i_worst])  # the limit at the worst sample
    margin = limit - worst if kind.direction == MAX else worst - limit
    strike = None
    if kind.name == "clearance":  # below ground: a terrain strike
        below = np.flatnonzero(clear[i0 : i1 + 1] < 0.0)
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
