"""NLP refinement of a planned path: the shortest nearby spline that respects the airframe's limits.

From any planner's path (its samples), a nonlinear program over the inner waypoints of a
not-a-knot cubic spline (:class:`planners.path.SplineBasis`)::

    minimize    L(w) + mu sum_i |a_i|^2 / n                     (polyline length through the samples)
    subject to  kappa_i^2 <= (m kappa_max(z_i))^2               (every sample)
                -tan(m gamma_d(z_i)) |v_xy,i| <= v_z,i <= tan(m gamma_c(z_i)) |v_xy,i|
                z_i - h(x_i, y_i) >= c + e_v                    (samples between start and goal)
                map_lo + d <= (x_i, y_i) <= map_hi - d,  z_i <= ceiling - e_v
                start and goal fixed

with ``v_i, a_i`` the spline's exact first and second derivatives at sample ``i`` (linear in the
waypoints), ``kappa_i^2 = |v x a|^2 / |v|^6``, the altitude-dependent limits of
:class:`planners.altitude_limits.AltitudeLimits` as smooth CasADi interpolants
(:mod:`planners.refine_terms`), the planning margin ``m``, the terrain ``h`` (Gaussian peaks
analytically, grids as a cubic B-spline), and the margins for the flight that will follow: the
vertical margin ``e_v`` (the airframe's expected vertical tracking error) above the clearance ``c``
and below the ceiling, the lateral inset ``d`` inside the map's edge. Solved by IPOPT (Wächter &
Biegler 2006, doi:10.1007/s10107-004-0559-y) through CasADi (Andersson et al. 2019,
doi:10.1007/s12532-018-0139-4) with exact first and second derivatives.

Resolution. The constraints hold at samples spaced by the terrain's detail
(:func:`planners.resolution.terrain_spacing_m`: half a DEM cell, half the narrowest peak), at least
``settings.samples``; the solution is then judged at the resolution of the path that will be written
(:func:`planners.resolution.aircraft_spacing_m`) with the clearance of every segment between samples
exact (:mod:`planners.clearance`). A solution that passes below its clearance between two of the
NLP's samples is solved again with twice the samples, from itself.

Several starts (:mod:`planners.refine_start`): the planner's path with its loops cut, the straight
line, a climbing or descending spiral where the height to gain or lose needs more path than the
straight distance gives, and the planner's path with its loops kept. A start from which IPOPT finds
no feasible point first goes through a feasibility phase (the same constraints with non-negative
slacks, their sum minimized) and is solved again from the point it reaches. The shortest feasible
solution is kept; when every start fails, the status says why in words (:func:`infeasibility_cause`).

Scaling: coordinates are divided by the start-goal distance ``D`` (the unknowns are O(1)), each
constraint is a ratio of like quantities; the per-sample constraints are one small CasADi function
``.map``-ped over the samples. Design choices and measurements: docs/algorithms.md, "Refinement".
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from scipy.sparse import csc_matrix

from planners.altitude_limits import AltitudeLimits
from planners.clearance import polyline_clearance_m
from planners.geometry import curvature, velocity_climb_angles
from planners.path import BSplineBasis, Path, SplineBasis, resample
from planners.refine_corridor import corridor_start
from planners.refine_start import fit_waypoints, height_change_need, loop_count, remove_loops, spiral_starts
from planners.refine_terms import smooth_interp, terrain_height
from planners.resolution import MAX_PATH_SAMPLES, aircraft_spacing_m, samples_for, terrain_spacing_m
from planners.wind import air_climb_rad, air_curvature_per_m, air_kinematics

CONVERGED = "converged"
KEPT_RAW = "kept_raw"  # the raw path is feasible and no longer than the refined one
NOT_CONVERGED = "not_converged"  # IPOPT stopped without a solution from every start (iteration/time limit, infeasible)
CHECK_FAILED = "check_failed"  # IPOPT's solutions break a limit at full resolution
STATUSES = (CONVERGED, KEPT_RAW, NOT_CONVERGED, CHECK_FAILED)
_SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")
_FEASIBLE_SLACK = 1e-6  # the feasibility phase's slack sum below which its point satisfies every constraint
# the NLP's samples, in terrain spacings (half a DEM cell, half a peak's width): every second DEM cell (a
# bilinear grid between them; every cell made a 35 km route's solve 3.6x the CPU for the same path:
# python -m bench.bench_refine --suite hard --scenarios jacksboro_long), every whole peak width; the
# solution is checked at full resolution after and solved again with twice the samples where it must
NLP_SPACING_GRID = 4.0
NLP_SPACING_PEAKS = 2.0
# limits the NLP holds at its samples only: broken between them, a solve with more samples mends them
_SAMPLED = {"the curvature limit", "the climb limit", "the descent limit", "the terrain clearance"}


@dataclass(frozen=True)
class RefineProblem:
    """The limits and airspace a refined path must respect (SI units; descent a positive magnitude).

    ``altitude_limits`` (optional) overrides the three scalar limits with their values by altitude.
    ``margin`` plans to that fraction of the curvature, climb and descent limits. The margins for the
    flight: ``vertical_margin_m`` above the clearance and below the ceiling, ``lateral_inset_m`` inside
    the map's edge (less where the start or the goal is closer to the edge than that).
    """

    terrain: object
    start_m: tuple[float, float, float]
    goal_m: tuple[float, float, float]
    max_curvature_per_m: float
    max_climb_rad: float
    max_descent_rad: float
    min_clearance_m: float
    ceiling_m: float
    margin: float = 0.9
    altitude_limits: AltitudeLimits | None = None
    vertical_margin_m: float = 0.0
    lateral_inset_m: float = 0.0
    # the steady wind the path will be flown in (ENU, m/s) and the airspeed it will be flown at: the limits
    # hold through the air (planners.wind); in calm air the airspeed does not matter
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)
    airspeed_mps: float = 25.0

    def __post_init__(self) -> None:
        for name in ("start_m", "goal_m", "wind_mps"):
            object.__setattr__(self, name, tuple(float(v) for v in getattr(self, name)))
        if not (math.isfinite(self.airspeed_mps) and math.hypot(*self.wind_mps) < self.airspeed_mps):
            raise ValueError(f"the airspeed ({self.airspeed_mps} m/s) must be finite and faster than the wind {self.wind_mps}")
        if not 0 < self.margin <= 1:
            raise ValueError(f"margin must be in (0, 1], got {self.margin}")
        if not (self.vertical_margin_m >= 0 and self.lateral_inset_m >= 0):
            raise ValueError("vertical_margin_m and lateral_inset_m must be >= 0")

    def limit_at(self, quantity: str, altitude_m) -> np.ndarray:
        """``quantity`` (a field of :class:`AltitudeLimits`'s QUANTITIES) at each altitude."""
        if self.altitude_limits is not None:
            return self.altitude_limits.at(quantity, altitude_m)
        return np.full(np.shape(altitude_m), float(getattr(self, quantity)))

    @property
    def planned_clearance_m(self) -> float:
        """The clearance the NLP plans to: the required one plus the vertical margin."""
        return self.min_clearance_m + self.vertical_margin_m

    @property
    def planned_ceiling_m(self) -> float:
        """The ceiling the NLP plans below: the airspace's less the vertical margin (never below the ends)."""
        return max(self.ceiling_m - self.vertical_margin_m, self.start_m[2], self.goal_m[2])

    @property
    def map_inset_m(self) -> float:
        """How far inside the map's edge the NLP keeps the path: the lateral inset, or the ends' own room."""
        (x0, x1), (y0, y1) = self.terrain.x_bounds_m, self.terrain.y_bounds_m
        room = min(min(p[0] - x0, x1 - p[0], p[1] - y0, y1 - p[1]) for p in (self.start_m, self.goal_m))
        return float(max(0.0, min(self.lateral_inset_m, room)))

    @property
    def tightest_curvature_per_m(self) -> float:
        """The largest curvature the limits allow at any altitude (the tightest turn)."""
        if self.altitude_limits is None:
            return float(self.max_curvature_per_m)
        return float(np.max(self.altitude_limits.max_curvature_per_m))


@dataclass(frozen=True)
class RefineSettings:
    """How the NLP is built and solved (the defaults are the measured ones, docs/algorithms.md)."""

    waypoints: int = 8  # the fewest inner control points of the refined B-spline (more for a longer start)
    max_waypoints: int = 120
    samples: int = 100  # the fewest samples the constraints hold at (the terrain's detail may ask for more)
    max_samples: int = 1600  # the most: a 40 km route at 25 m
    smoothness: float = 1e-4  # weight mu of the mean squared second derivative (scaled units)
    max_iterations: int = 300  # per solve, measured on the hard suite (docs/algorithms.md, "Refinement")
    race_iterations: int = 60  # every start's first solve: the starts that do not converge in it wait their turn
    max_total_iterations: int = 1500  # per refinement, every start and phase together: the effort, machine-independent
    max_cpu_time_s: float = 60.0  # per solve: a safety net only (a time limit makes results depend on the machine)
    tolerance: float = 1e-5
    acceptable_tolerance: float = 1e-3
    detour_ratio: float = 1.2  # a solution longer than this times the shortest conceivable path: try the next start
    feasibility_phase: bool = True

    def __post_init__(self) -> None:
        if (self.waypoints < 2 or self.max_waypoints < self.waypoints or self.samples < 3 or self.max_iterations < 1 or self.max_samples < self.samples
                or self.race_iterations < 1):
            raise ValueError("waypoints >= 2, max_waypoints >= waypoints, samples >= 3, max_samples >= samples, max_iterations >= 1 and race_iterations >= 1 "
                             "are required")


@dataclass(frozen=True)
class Attempt:
    """One start's outcome: its name, whether it gave a feasible path, IPOPT's iterations and words."""

    start: str
    feasible: bool
    length_m: float | None
    iterations: int
    message: str


@dataclass(frozen=True)
class RefineResult:
    """A refinement: the path to fly (refined when ``converged``, else the raw one) and how it went."""

    status: str  # one of STATUSES
    converged: bool  # True: ``path`` is the refined path and keeps every limit at full resolution
    path: Path
    raw_path: Path
    iterations: int
    wall_time_s: float
    message: str
    raw_length_m: float
    refined_length_m: float | None  # the shortest feasible solution's length (None when no start gave one)
    attempts: tuple[Attempt, ...] = field(default=())
    cause: str = ""  # when no start gave a feasible path: why, in words (infeasibility_cause)

    @property
    def length_m(self) -> float:
        """Length of the path to fly."""
        return self.path.length_m


def refine(raw: Path, problem: RefineProblem, settings: RefineSettings = RefineSettings()) -> RefineResult:
    """Refine ``raw`` (any planner's :class:`Path`) under ``problem``'s limits; never raises on a bad solve.

    The starts (module docstring) are tried in turn until one converges to a path no longer than
    ``settings.detour_ratio`` times the shortest conceivable one (the straight distance, or the
    distance a spiral needs to gain the height); the shortest feasible solution is kept.
    """
    t0 = time.perf_counter()
    budget = _Budget(settings.max_total_iterations)
    scale_m = max(straight_distance_m(problem), 1.0)
    corridor = corridor_start(problem)
    shortest_m = shortest_conceivable_m(problem, corridor)
    runs = [_StartRun(name, w, problem, settings, scale_m, budget) for name, w in _starts(raw, problem, settings, corridor, shortest_m)]
    best = None
    # round one: every start in turn for a few iterations, until one is short enough; round two, only
    # when none was feasible: the ones left, nearest to feasible first, with the full budget and the
    # feasibility phase
    for quick in (True, False):
        waiting = [run for run in runs if run.open]
        if not quick:
            if best is not None:
                break
            waiting.sort(key=lambda run: run.violation())
        for run in waiting:
            path = run.advance(quick)
            if path is not None and (best is None or path.length_m < best.length_m):
                best = path
            if best is not None and (best.length_m <= settings.detour_ratio * shortest_m or not quick):
                break
        if best is not None and best.length_m <= settings.detour_ratio * shortest_m:
            break
    attempts = [run.attempt() for run in runs]
    iterations = sum(a.iterations for a in attempts)
    message = "; ".join(f"{a.start}: {a.message}" for a in attempts)

    def result(status: str, path: Path, text: str, cause: str = "") -> RefineResult:
        return RefineResult(status, status == CONVERGED, path, raw, iterations, time.perf_counter() - t0, text,
                            raw.length_m, None if best is None else best.length_m, tuple(attempts), cause)

    if best is None:
        status = CHECK_FAILED if any("breaks" in a.message for a in attempts) else NOT_CONVERGED
        cause = infeasibility_cause(problem, corridor)
        return result(status, raw, f"{message}; the raw path is kept" + (f" ({cause})" if cause else ""), cause)
    if not violated_limits(raw, problem) and raw.length_m <= best.length_m:
        return result(KEPT_RAW, raw, "the raw path keeps every limit and is no longer than the refined one")
    return result(CONVERGED, best, message)


def _starts(raw: Path, problem: RefineProblem, settings: RefineSettings, corridor: np.ndarray | None,
            shortest_m: float) -> list[tuple[str, np.ndarray]]:
    """``(name, inner control points (k, 3))`` of each start (module docstring), nearest to feasible and
    short first (:func:`start_violation` plus half the start's detour over ``shortest_m``): the first
    solve is the one most likely to converge to a short path."""
    points = [("planner's path, loops cut", remove_loops(raw.samples_m))]
    if corridor is not None and _detours(corridor, problem):
        points.append(("corridor round the terrain", corridor))
    else:
        points.append(("straight line", np.array([problem.start_m, problem.goal_m])))
    points.extend(spiral_starts(problem))
    if loop_count(raw.samples_m) >= 1:
        points.append(("planner's path with its loops", raw.samples_m))
    starts = [(name, fit_waypoints(_densified(p), BSplineBasis(control_points(p, problem, settings), FIT_SAMPLES)))
              for name, p in points]
    scored = [(start_violation(w, problem) + DETOUR_WEIGHT * max(0.0, _length_m(w, problem) / shortest_m - 1.0), i)
              for i, (_, w) in enumerate(starts)]
    return [starts[i] for _, i in sorted(scored)]


DETOUR_WEIGHT = 0.5  # in the starts' order: a start twice the shortest conceivable length counts as 0.5 of violation


FIT_SAMPLES = 400  # samples a start is fitted at
CONTROL_SPACING_RADII = 0.8  # a control point every 0.8 planned turn radii of a start's length (8 per circle)


def control_points(points_m: np.ndarray, problem: RefineProblem, settings: RefineSettings) -> int:
    """Inner control points for a start of this length: one every CONTROL_SPACING_RADII planned turn radii,
    within ``settings.waypoints`` and ``settings.max_waypoints``."""
    length = float(np.linalg.norm(np.diff(np.asarray(points_m, float), axis=0), axis=1).sum())
    spacing = CONTROL_SPACING_RADII / (problem.margin * problem.tightest_curvature_per_m)
    return int(min(max(math.ceil(length / spacing), settings.waypoints), settings.max_waypoints))


def _densified(points_m: np.ndarray) -> np.ndarray:
    """A polyline with at least 50 points (a straight line's two ends, say), for the least-squares fit."""
    points_m = np.asarray(points_m, float)
    if len(points_m) >= 50:
        return points_m
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(points_m, axis=0), axis=1))])
    at = np.linspace(0.0, s[-1], 50)
    return np.column_stack([np.interp(at, s, points_m[:, i]) for i in range(3)])


def _length_m(w_m: np.ndarray, problem: RefineProblem) -> float:
    points = np.vstack([problem.start_m, w_m, problem.goal_m])
    return float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())


def start_violation(w_m: np.ndarray, problem: RefineProblem, samples: int = 200) -> float:
    """How far the spline through inner waypoints ``w_m`` is from feasible under the planned limits: the
    mean over ``samples`` samples of each limit's relative excess (curvature, climb, descent, the planned
    clearance's deficit, the distance outside the inset map or above the planned ceiling, the last two
    in planned clearances); 0 for a start that keeps every planned limit at its samples."""
    path = BSplineBasis(len(w_m), samples).path(np.asarray(w_m, float).ravel(), problem.start_m, problem.goal_m)
    z = path.samples_m[:, 2]
    m = problem.margin
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa, gamma = _air_curvature_and_climb(path.d1_m, path.d2_m, problem)
        kappa = np.nan_to_num(kappa, nan=1e6, posinf=1e6)
    excess = [np.maximum(kappa / (m * problem.limit_at("max_curvature_per_m", z)) - 1.0, 0.0),
              np.maximum(gamma / (m * problem.limit_at("max_climb_rad", z)) - 1.0, 0.0),
              np.maximum(-gamma / (m * problem.limit_at("max_descent_rad", z)) - 1.0, 0.0)]
    scale = max(problem.planned_clearance_m, 1.0)
    inner = path.samples_m[1:-1]
    ground = problem.terrain.height(inner[:, 0], inner[:, 1])
    excess.append(np.maximum(problem.planned_clearance_m - (inner[:, 2] - ground), 0.0) / scale)
    (x0, x1), (y0, y1) = problem.terrain.x_bounds_m, problem.terrain.y_bounds_m
    d = problem.map_inset_m
    outside = (np.maximum(x0 + d - inner[:, 0], 0.0) + np.maximum(inner[:, 0] - (x1 - d), 0.0)
               + np.maximum(y0 + d - inner[:, 1], 0.0) + np.maximum(inner[:, 1] - (y1 - d), 0.0)
               + np.maximum(inner[:, 2] - problem.planned_ceiling_m, 0.0))
    excess.append(outside / scale)
    return float(sum(np.mean(e) for e in excess))


def _detours(points_m: np.ndarray, problem: RefineProblem) -> bool:
    """Whether a corridor leaves the straight line (more than 2 % longer in plan view)."""
    horizontal = float(np.hypot(*np.diff(np.asarray(points_m)[:, :2], axis=0).T).sum())
    return horizontal > 1.02 * math.dist(problem.start_m[:2], problem.goal_m[:2])


class _Budget:
    """IPOPT iterations left for one refinement, shared by its starts."""

    def __init__(self, iterations: int) -> None:
        self.left = iterations

    def take(self, wanted: int) -> int:
        """``wanted`` iterations while any are left, else 0 (the last solve may overrun the budget: a cap
        of its own would build another solver)."""
        return wanted if self.left > 0 else 0

    def spend(self, used: int) -> None:
        self.left -= used


class _StartRun:
    """One start's solves (module docstring): a first short one, then, if it did not converge, the rest.

    The NLP's samples follow the start's length at the terrain's detail; a solution that breaks a
    sampled limit between samples is solved again from itself with twice the samples. From a start
    where IPOPT finds no solution the feasibility phase runs once; the feasible point it reaches is
    solved again for its length, and is itself the result when that second solve does not converge
    (feasible, if not the shortest)."""

    def __init__(self, name: str, w0_m: np.ndarray, problem: RefineProblem, settings: RefineSettings, scale_m: float, budget: _Budget):
        self.name, self.problem, self.settings, self.scale_m, self.budget = name, problem, settings, scale_m, budget
        self.w_m = np.asarray(w0_m, float)
        self.k = len(self.w_m)
        factor = NLP_SPACING_GRID if getattr(problem.terrain, "x_m", None) is not None else NLP_SPACING_PEAKS
        spacing = factor * terrain_spacing_m(problem.terrain, problem.min_clearance_m)
        probe = BSplineBasis(self.k, settings.samples).path(self.w_m.ravel(), problem.start_m, problem.goal_m)
        self.n = _rounded(samples_for(1.1 * probe.length_m, spacing, minimum=settings.samples, maximum=settings.max_samples))
        self.iterations, self.notes, self.fallback, self.path = 0, [], None, None
        self.rescued = not settings.feasibility_phase
        self.open, self.started = True, False

    def violation(self) -> float:
        return start_violation(self.w_m, self.problem)

    def attempt(self) -> Attempt:
        if not self.started:
            return Attempt(self.name, False, None, 0, "not needed: an earlier start was short enough")
        path = self.path
        return Attempt(self.name, path is not None, None if path is None else path.length_m, self.iterations, "; ".join(self.notes))

    def _close(self, path: Path | None, note: str) -> Path | None:
        self.notes.append(note)
        self.open, self.path = False, path
        return path

    def advance(self, quick: bool) -> Path | None:
        """Solve on (``quick``: one short solve); the feasible path once found, else None (``open`` says
        whether there is more to try)."""
        self.started = True
        problem, settings = self.problem, self.settings
        while True:
            cap = self.budget.take(min(settings.race_iterations, settings.max_iterations) if quick else settings.max_iterations)
            if cap == 0:
                kept = "; the feasibility phase's point is kept" if self.fallback is not None else ""
                return self._close(self.fallback, f"the refinement's {settings.max_total_iterations} iterations are spent" + kept)
            basis = BSplineBasis(self.k, self.n)
            solved, used, status, w_new = _solve(self.w_m, basis, problem, settings, self.scale_m, elastic=False, max_iterations=cap)
            self.iterations += used
            self.budget.spend(used)
            if not solved:
                self.w_m = w_new if np.all(np.isfinite(w_new)) else self.w_m  # continue from where IPOPT stopped
                iterate = basis.path(self.w_m.ravel(), problem.start_m, problem.goal_m)
                if not violated_limits(iterate, problem, room=ITERATE_ROOM):
                    return self._close(iterate, f"IPOPT: {status} after {self.iterations} iterations at {self.n} samples; "
                                                f"its last iterate keeps the limits with half the planning margins and is kept")
                if quick:
                    self.notes.append(f"IPOPT: {status} after {used} iterations")
                    return None
                if self.fallback is not None:
                    return self._close(self.fallback, f"IPOPT: {status} after {used} iterations; the feasibility phase's point is kept")
                if self.rescued:
                    return self._close(None, f"IPOPT: {status} after {used} iterations")
                self.rescued = True
                cap = self.budget.take(settings.max_iterations)
                if cap == 0:
                    return self._close(None, f"the refinement's {settings.max_total_iterations} iterations are spent")
                feasible, used, slack, w_feas = _solve(self.w_m, basis, problem, settings, self.scale_m, elastic=True, max_iterations=cap)
                self.iterations += used
                self.budget.spend(used)
                self.notes.append(f"IPOPT: {status}; feasibility phase {'reached' if feasible else 'did not reach'} "
                                  f"a feasible point (slack {slack:.2g}) in {used} iterations")
                if not feasible:
                    return self._close(None, "no feasible point from this start")
                point = basis.path(w_feas.ravel(), problem.start_m, problem.goal_m)
                self.fallback = point if not violated_limits(point, problem, room=ITERATE_ROOM) else None
                self.w_m = w_feas
                continue
            path = basis.path(w_new.ravel(), problem.start_m, problem.goal_m)
            broken = violated_limits(path, problem)
            if not broken:
                return self._close(path, f"IPOPT: {status} in {self.iterations} iterations at {self.n} samples")
            if set(broken) <= _SAMPLED and self.n < settings.max_samples:
                self.notes.append(f"{', '.join(broken)} broken between {self.n} samples")
                self.n, self.w_m = _rounded(min(2 * self.n, settings.max_samples)), w_new
                continue
            kept = "; the feasibility phase's point is kept" if self.fallback is not None else ""
            return self._close(self.fallback, f"IPOPT's solution breaks {', '.join(broken)}" + kept)


def _rounded(n: int) -> int:
    """Sample counts rounded up to a multiple of 50, so that paths of similar length share a built solver."""
    return int(50 * math.ceil(n / 50))


def _solve(w0_m: np.ndarray, basis: SplineBasis, problem: RefineProblem, settings: RefineSettings, scale_m: float, *,
           elastic: bool, max_iterations: int):
    """One IPOPT solve from the inner waypoints ``w0_m`` (k, 3).

    Returns ``(solved, iterations, status, waypoints)``; for the feasibility phase (``elastic``)
    ``status`` is the slack sum left and ``solved`` whether it is below :data:`_FEASIBLE_SLACK`."""
    solver, lift = _SOLVERS(problem, basis, settings, elastic, max_iterations)
    bounds = _bounds(problem, basis, scale_m, elastic)
    origin = np.asarray(problem.start_m, dtype=float)
    w0 = ((np.asarray(w0_m, float) - origin) / scale_m).ravel()
    x0 = np.concatenate([w0, np.asarray(lift(w0, bounds["p"])).ravel()])
    solution = solver(x0=x0, **bounds)
    stats = solver.stats()
    iterations = int(stats.get("iter_count", 0))
    x = np.asarray(solution["x"]).ravel()
    w = x[: 3 * basis.inner_waypoints].reshape(-1, 3) * scale_m + origin
    finite = bool(np.all(np.isfinite(w)))
    if elastic:
        slack = float(np.sum(x[3 * basis.inner_waypoints + 9 * basis.samples:]))
        return finite and slack < _FEASIBLE_SLACK, iterations, slack, w
    status = str(stats.get("return_status", "unknown"))
    return finite and status in _SOLVED, iterations, status, w


def shortest_conceivable_m(problem: RefineProblem, corridor: np.ndarray | None = None) -> float:
    """About the shortest a feasible path can be: the straight distance, the distance the height change
    needs at the planned climb or descent limit (:func:`planners.refine_start.height_change_need`), or
    the corridor round the terrain (:func:`planners.refine_corridor.corridor_start`) when given, whichever
    is longest. What a refinement that found a path within ``detour_ratio`` of it need not better."""
    need = height_change_need(problem)
    around = 0.0 if corridor is None else float(np.linalg.norm(np.diff(corridor, axis=0), axis=1).sum())
    return max(straight_distance_m(problem), need.path_m, around)


def infeasibility_cause(problem: RefineProblem, corridor: np.ndarray | None = None) -> str:
    """Why no start gave a feasible path, where the numbers say it (else ''): the terrain closing every way
    at the planned clearance under the planned ceiling (no ``corridor``), or the height change, e.g. "600 m
    to climb in 3.0 km needs 11.3 deg, the airframe sustains 7.3 deg there (planned): a climbing turn of
    1.2 circles is needed"."""
    if corridor is None:
        return (f"the terrain closes every way from start to goal: no passage keeps {problem.planned_clearance_m:.0f} m "
                f"above it below {problem.planned_ceiling_m:.0f} m")
    need = height_change_need(problem)
    if need.turns <= 0:
        return ""
    verb, kind = ("climb", "sustains") if need.climbing else ("descend", "allows")
    return (f"{abs(need.height_m):.0f} m to {verb} in {need.horizontal_m / 1000:.1f} km needs "
            f"{math.degrees(need.angle_needed_rad):.1f} deg, the airframe {kind} {math.degrees(need.angle_limit_rad):.1f} deg "
            f"there (planned): a {'climbing' if need.climbing else 'descending'} turn of {need.turns:.1f} circles is needed")


def warm_start(samples_m: np.ndarray, waypoints: int) -> np.ndarray:
    """``waypoints`` inner points evenly spaced in arc length along ``samples_m`` (an initial guess)."""
    from planners.geometry import cumulative_arc_length  # noqa: PLC0415 (kept beside its one use)

    samples_m = np.asarray(samples_m, dtype=float)
    s = cumulative_arc_length(samples_m)
    if s[-1] <= 0:  # a degenerate path: the straight line between its ends
        s = np.linspace(0.0, 1.0, len(samples_m))
        samples_m = np.linspace(samples_m[0], samples_m[-1], len(samples_m))
    targets = np.linspace(0.0, s[-1], waypoints + 2)[1:-1]
    return np.stack([np.interp(targets, s, samples_m[:, axis]) for axis in range(3)], axis=1)


def straight_path(problem: RefineProblem, basis: SplineBasis) -> Path:
    """The straight line from start to goal as a :class:`Path` of ``basis``."""
    inner = np.linspace(problem.start_m, problem.goal_m, basis.inner_waypoints + 2)[1:-1]
    return basis.path(inner.ravel(), problem.start_m, problem.goal_m)


def full_resolution(path: Path, problem: RefineProblem) -> Path:
    """``path`` sampled as it will be written (:func:`planners.resolution.aircraft_spacing_m` of the tightest turn)."""
    return resample(path, aircraft_spacing_m(problem.tightest_curvature_per_m), max_samples=MAX_PATH_SAMPLES)


def violated_limits(path: Path, problem: RefineProblem, *, room: float = 0.0) -> list[str]:
    """The limits ``path`` breaks, judged by the limits themselves (margin 1), as a checker does, at full resolution.

    The path is first sampled as it will be written (:func:`full_resolution`); curvature and
    flight-path angle from the spline's exact derivatives at every sample; the clearance of every
    sample between start and goal and of the segments beside it (:func:`planners.clearance.polyline_clearance_m`:
    exact between samples); the map and the ceiling. ``room`` in [0, 1] asks for that share of the
    planning margins as well (0: the limits themselves; 1: the planned limits, margin ``m``, the
    vertical margin and the map inset): the test an unfinished iterate must pass to be flown.
    """
    dense = full_resolution(path, problem)
    points, z = dense.samples_m, dense.samples_m[:, 2]
    share = 1.0 - room * (1.0 - problem.margin)
    broken = []
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa, gamma = _air_curvature_and_climb(dense.d1_m, dense.d2_m, problem)
    if np.any(~(kappa <= share * problem.limit_at("max_curvature_per_m", z))):
        broken.append("the curvature limit")
    if np.any(gamma > share * problem.limit_at("max_climb_rad", z)):
        broken.append("the climb limit")
    if np.any(-gamma > share * problem.limit_at("max_descent_rad", z)):
        broken.append("the descent limit")
    floor_m = problem.min_clearance_m + room * problem.vertical_margin_m
    if np.any(polyline_clearance_m(points, problem.terrain)[1:-1] < floor_m):
        broken.append("the terrain clearance")
    (x0, x1), (y0, y1) = problem.terrain.x_bounds_m, problem.terrain.y_bounds_m
    d = room * problem.map_inset_m
    inner = points[1:-1]
    outside = (inner[:, 0] < x0 + d) | (inner[:, 0] > x1 - d) | (inner[:, 1] < y0 + d) | (inner[:, 1] > y1 - d)
    if np.any(outside) or np.any(z > problem.ceiling_m - room * problem.vertical_margin_m):
        broken.append("the airspace (map or ceiling)")
    return broken


def _air_curvature_and_climb(d1: np.ndarray, d2: np.ndarray, problem: RefineProblem) -> tuple[np.ndarray, np.ndarray]:
    """The path's curvature and flight-path angle through the air in the problem's wind (:mod:`planners.wind`;
    in calm air its own curvature and flight-path angle)."""
    if not any(problem.wind_mps):
        return curvature(d1, d2), velocity_climb_angles(d1)
    return (air_curvature_per_m(d1, d2, problem.wind_mps, problem.airspeed_mps),
            air_climb_rad(d1, problem.wind_mps, problem.airspeed_mps))


# an unfinished IPOPT iterate is flown only if it keeps half the planning margins (violated_limits' room)
ITERATE_ROOM = 0.5


# --- the NLP ------------------------------------------------------------------------------------
# The NLP's parameters: start (3), goal (3), the scale D (1), the wind (3) and the airspeed (1), so that
# one solver serves every path refined on the same terrain, limits and basis, in any wind (a batch
# worker's jobs on one scenario).
_ENDS = 11  # start (3), goal (3), scale (1), wind (3), airspeed (1)


# the least parametric speed |dr/du| in scaled units (a straight line's is 1): with the curvature limit
# written as |v x a|^2 <= kappa^2 |v|^6, a sample where the curve stops (v = 0, a cusp) would keep it
MIN_SCALED_SPEED = 0.25


def _sample_constraints(problem: RefineProblem) -> ca.Function:
    """One sample's five constraints ``g <= 0`` (curvature, climb, descent, speed, clearance) from its
    scaled point, velocity and acceleration and the ends."""
    q, v, a, ends = ca.SX.sym("q", 3), ca.SX.sym("v", 3), ca.SX.sym("a", 3), ca.SX.sym("ends", _ENDS)
    start_m, scale_m, wind, airspeed = ends[0:3], ends[6], ends[7:10], ends[10]
    p_m = q * scale_m + start_m
    m = problem.margin
    kappa_max_m = _limit(problem, "max_curvature_per_m", p_m[2]) * m  # 1/m
    speed2 = ca.dot(v, v)
    # the path through the air (planners.wind): its air velocity and ground acceleration, in metres
    v_air, a_ground, _ = air_kinematics(tuple(v[i] * scale_m for i in range(3)), tuple(a[i] * scale_m for i in range(3)),
                                        (wind[0], wind[1], wind[2]), airspeed, sqrt=ca.sqrt)
    cross = ca.cross(ca.vertcat(*v_air), ca.vertcat(*a_ground))
    kappa2_m = ca.dot(cross, cross) / airspeed**6  # the air curvature squared, 1/m^2
    # kappa_a^2 <= kappa_max^2 times |v|^6: in calm air exactly |v x a|^2 / kappa^2 - |v|^6 in scaled units, the
    # polynomial form (no division by |v|: the quotient's gradient grows like |v|^-7 and sent IPOPT's steps from
    # a straight line to 26x the curvature limit); the speed floor below keeps |v| away from zero
    g_curvature = speed2**3 * (kappa2_m / kappa_max_m**2 - 1.0)
    horizontal = ca.sqrt(v_air[0] ** 2 + v_air[1] ** 2 + 1e-12)
    g_climb = (v_air[2] - ca.tan(m * _limit(problem, "max_climb_rad", p_m[2])) * horizontal) / airspeed
    g_descent = (-v_air[2] - ca.tan(m * _limit(problem, "max_descent_rad", p_m[2])) * horizontal) / airspeed
    floor_m = problem.planned_clearance_m
    reference_m = ca.fmax(floor_m, 0.01 * scale_m)
    g_clearance = (floor_m - (p_m[2] - terrain_height(problem.terrain)(p_m[0], p_m[1]))) / reference_m
    g_speed = 1.0 - speed2 / MIN_SCALED_SPEED**2
    return ca.Function("sample_constraints", [q, v, a, ends], [ca.vertcat(g_curvature, g_climb, g_descent, g_speed, g_clearance)])


def _limit(problem: RefineProblem, quantity: str, z_m):
    if problem.altitude_limits is None:
        return float(getattr(problem, quantity))
    table = problem.altitude_limits
    return smooth_interp(z_m, table.altitude_m, getattr(table, quantity), (0.0, problem.ceiling_m))


def _solver_key(problem: RefineProblem, basis: SplineBasis, settings: RefineSettings, elastic: bool = False,
                max_iterations: int | None = None) -> bytes:
    """What the built NLP depends on besides its parameters: terrain, limits, airspace, margins, basis, settings."""
    terrain = problem.terrain
    arrays = [getattr(terrain, name, None) for name in ("peaks", "x_m", "y_m", "z_m")]
    if problem.altitude_limits is not None:
        table = problem.altitude_limits
        arrays += [table.altitude_m, table.max_curvature_per_m, table.max_climb_rad, table.max_descent_rad]
    scalars = (type(terrain).__name__, terrain.x_bounds_m, terrain.y_bounds_m, problem.max_curvature_per_m,
               problem.max_climb_rad, problem.max_descent_rad, problem.min_clearance_m, problem.ceiling_m,
               problem.margin, problem.vertical_margin_m, basis.inner_waypoints, basis.samples, settings, elastic, max_iterations)
    digest = hashlib.sha256(repr(scalars).encode())
    for array in arrays:
        digest.update(b"-" if array is None else np.ascontiguousarray(array, dtype=float).tobytes())
    return digest.digest()


class _SolverCache:
    """The last few built solvers by :func:`_solver_key` (building one costs 40-200 ms, a solve 100-2000 ms)."""

    def __init__(self, size: int = 12) -> None:
        self._size = size
        self._entries: dict[bytes, tuple] = {}

    def __call__(self, problem: RefineProblem, basis: SplineBasis, settings: RefineSettings, elastic: bool = False,
                 max_iterations: int | None = None):
        key = _solver_key(problem, basis, settings, elastic, max_iterations)
        entry = self._entries.pop(key, None)
        if entry is None:
            entry = _build_solver(problem, basis, settings, elastic, max_iterations or settings.max_iterations)
        self._entries[key] = entry  # most recently used last
        while len(self._entries) > self._size:
            self._entries.pop(next(iter(self._entries)))
        return entry


_SOLVERS = _SolverCache()


def _build_solver(problem: RefineProblem, basis: SplineBasis, settings: RefineSettings, elastic: bool, max_iterations: int):
    """IPOPT on the lifted NLP: the unknowns are the waypoints ``w`` and, per sample, its point,
    velocity and acceleration ``s_i = (q_i, v_i, a_i)`` tied to ``w`` by linear equalities
    ``s = B w``. The nonlinear constraints then each touch one sample, so the Hessian of the
    Lagrangian is block diagonal (9 x 9 per sample, plus the length's neighbour coupling) and cheap
    to colour, where with ``s`` substituted every constraint touches every waypoint (dense).

    ``elastic``: the feasibility phase: every nonlinear constraint ``g <= sigma`` with a slack
    ``sigma >= 0`` (unknowns after ``s``), minimizing the slacks' sum plus a thousandth of the length.
    Returns the solver and ``lift(w, ends)``, the samples (and, elastic, the slacks) of waypoints ``w``."""
    k, n = basis.inner_waypoints, basis.samples
    w = ca.MX.sym("w", 3 * k)
    s = ca.MX.sym("s", 9, n)  # rows: q, v, a (scaled)
    ends = ca.MX.sym("ends", _ENDS)  # start_m, goal_m, scale_m, wind_mps, airspeed_mps
    goal = (ends[3:6] - ends[0:3]) / ends[6]
    controls = ca.vertcat(ca.DM.zeros(1, 3), ca.reshape(w, 3, k).T, goal.T)
    # sparse basis matrices: a B-spline sample touches four control points
    linked = ca.vertcat(*(ca.mtimes(ca.DM(csc_matrix(B)), controls).T for B in (basis.B0, basis.B1, basis.B2)))  # (9, n)
    per_sample = _sample_constraints(problem)
    q, v, a = s[0:3, :], s[3:6, :], s[6:9, :]
    g = per_sample.map(n)(q, v, a, ca.repmat(ends, 1, n))  # (5, n)
    steps = q[:, 1:] - q[:, :-1]
    length = ca.sum2(ca.sqrt(ca.sum1(steps * steps) + 1e-12))
    smooth = settings.smoothness * ca.sumsqr(a) / n
    nonlinear = ca.vertcat(ca.vec(g[0:4, :]), ca.vec(g[4, 1:-1]))
    x = ca.vertcat(w, ca.vec(s))
    lifted = ca.vec(linked)
    if elastic:
        sigma = ca.MX.sym("sigma", nonlinear.shape[0])
        x = ca.vertcat(x, sigma)
        objective = ca.sum1(sigma) + 1e-3 * length
        constraints = ca.vertcat(ca.vec(s - linked), nonlinear - sigma)
        lifted_g = per_sample.map(n)(linked[0:3, :], linked[3:6, :], linked[6:9, :], ca.repmat(ends, 1, n))
        lifted = ca.vertcat(lifted, ca.fmax(ca.vertcat(ca.vec(lifted_g[0:4, :]), ca.vec(lifted_g[4, 1:-1])), 0.0))
    else:
        objective = length + smooth
        constraints = ca.vertcat(ca.vec(s - linked), nonlinear)
    options = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.mu_strategy": "adaptive",
        "ipopt.max_iter": max_iterations,
        "ipopt.max_cpu_time": settings.max_cpu_time_s,
        "ipopt.tol": settings.tolerance,
        "ipopt.acceptable_tol": settings.acceptable_tolerance,
        "ipopt.acceptable_iter": 5,
    }
    solver = ca.nlpsol("refine_elastic" if elastic else "refine", "ipopt", {"x": x, "p": ends, "f": objective, "g": constraints}, options)
    return solver, ca.Function("lift", [w, ends], [lifted])


def _bounds(problem: RefineProblem, basis: SplineBasis, scale_m: float, elastic: bool = False) -> dict[str, np.ndarray]:
    """IPOPT's bounds in scaled units: the linked samples' equalities, ``g <= 0`` (``g <= sigma``, ``sigma >= 0``
    in the feasibility phase), the map inset and the planned ceiling."""
    k, n = basis.inner_waypoints, basis.samples
    constraints = 5 * n - 2
    lower = np.concatenate([np.zeros(9 * n), np.full(constraints, -np.inf)])
    upper = np.zeros(9 * n + constraints)
    start = np.asarray(problem.start_m)
    (x0, x1), (y0, y1) = problem.terrain.x_bounds_m, problem.terrain.y_bounds_m
    inset = problem.map_inset_m
    box_low = (np.array([x0 + inset, y0 + inset, -np.inf]) - start) / scale_m
    box_high = (np.array([x1 - inset, y1 - inset, problem.planned_ceiling_m]) - start) / scale_m
    sample_low = np.concatenate([box_low, np.full(6, -np.inf)])
    sample_high = np.concatenate([box_high, np.full(6, np.inf)])
    lbx = np.concatenate([np.tile(np.maximum(box_low, [-np.inf, -np.inf, -start[2] / scale_m]), k), np.tile(sample_low, n)])
    ubx = np.concatenate([np.tile(box_high, k), np.tile(sample_high, n)])
    if elastic:
        lbx, ubx = np.concatenate([lbx, np.zeros(constraints)]), np.concatenate([ubx, np.full(constraints, np.inf)])
    ends = np.concatenate([start, problem.goal_m, [scale_m], problem.wind_mps, [problem.airspeed_mps]])
    return {"lbg": lower, "ubg": upper, "lbx": lbx, "ubx": ubx, "p": ends}


def straight_distance_m(problem: RefineProblem) -> float:
    """The 3-D distance from start to goal (the lower bound of any path's length)."""
    return float(math.dist(problem.start_m, problem.goal_m))
