"""The ``ompl`` reference planner: RRT* over OMPL's Dubins-airplane state space (docs/reference-planners.md).

References: M. Owen, R. W. Beard and T. W. McLain, "Implementing Dubins airplane paths on fixed-wing
UAVs", ICUAS 2015, doi:10.1109/ICUAS.2015.7152289 (the state space, ``ompl.base.OwenStateSpace``:
x, y, z and yaw; the shortest path between two states with a minimum turn radius and a maximum
flight-path angle); S. Karaman and E. Frazzoli, "Sampling-based algorithms for optimal motion
planning", IJRR 30(7):846-894, 2011, doi:10.1177/0278364911406761 (RRT*); I. A. Sucan, M. Moll and
L. E. Kavraki, "The Open Motion Planning Library", IEEE RAM 19(4):72-82, 2012,
doi:10.1109/MRA.2012.2205651 (OMPL, the ``ompl`` wheel: the optional extra ``flightworthy[ompl]``).

It plans in the aircraft's state space, not over the spline fitness, so only part of the optimizer
contract applies: ``minimize(fitness, bounds, *, rng, budget, callback)`` reads the terrain, start,
goal and limits from the aircraft fitness (:class:`planners.fitness_aircraft.AircraftFitness`);
the search is bounded by ``time_s`` (and ``iterations`` when set), not by ``budget``; the one
fitness evaluation is the returned path's own (``evaluations = 1 <= budget``).

Feasible by construction, within these bounds (all at the fitness's planning margin ``m``):

* turns: OMPL's turn radius ``R_h = 1 / (HORIZONTAL_SHARE m kappa_max)``, ``kappa_max`` the
  largest curvature limit over the altitudes the path may use;
* climb and descent: OMPL's one symmetric flight-path limit ``m min(climb, descent)`` over those
  altitudes (the wheel's ``VanaOwenStateSpace`` takes only a symmetric limit too, and its distance
  costs 200 times Owen's);
* Owen's paths change the flight-path angle abruptly where two tree edges meet; the altitude
  profile is therefore smoothed by a moving average of width ``W`` over the horizontal arc length,
  which keeps every slope within the limit and bounds the vertical curvature by
  ``2 tan(gamma) / W = VERTICAL_SHARE m kappa_max`` (the two shares make ``m kappa_max`` together)
  and the altitude change by ``2 tan(gamma) W / 4``, which the clearance below includes;
* terrain, map and ceiling: the state validity checker wants every state inside the map inset,
  at most the ceiling minus the smoothing's change, and above the terrain by the planned
  clearance plus the smoothing's change plus what the terrain and the path can do between two
  checked states ``resolution_m`` apart (``(slope_max + tan gamma) resolution_m / 2``, the terrain's
  steepest slope estimated on a grid);
* motions are checked every ``resolution_m`` of their length (:class:`TerrainMotionValidator`, one
  vectorized terrain query per motion).

Randomness: OMPL's generator is seeded from the job's Generator (``ompl.util.RNG.setSeed``), again for
each retry (a new tree when one found no path); with
``iterations`` the run is repeatable, with a time limit only it depends on the machine's speed.
OMPL's log is switched off. Imports ``ompl`` at module import: :func:`planners.optimizer.make_optimizer`
turns its absence into a one-line message naming the extra.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from ompl import base as ob
from ompl import geometric as og
from ompl import util as ou

from flightworthy.protocols import Terrain
from flightworthy.settings import Problem, SettingsError
from planners.optimizer import MAX_EVALUATIONS, Bounds, OptimizeResult, Progress, require, settings_from_mapping
from planners.path import Path, PathSamples, SplineBasis

HORIZONTAL_SHARE = 0.7  # of the planned curvature limit, for turns (OMPL's radius)
VERTICAL_SHARE = 0.5  # for the smoothed pull-ups and push-overs; together sqrt(0.7^2 + 0.5^2) = 0.86: room for the
# overshoot of the cubic spline a reader of path.json fits through the samples where the curvature steps
SLOPE_GRID_CELLS = 400  # the terrain's steepest slope is estimated on this many cells per side (at most 20 m)
SLOPE_SAFETY = 1.25  # the estimate times this (a grid misses the steepest point between its nodes)
SAMPLES_PER_RADIUS = 40  # output samples per turn radius of arc
RANGE_FRACTION = 1.0  # RRT*'s longest edge, a fraction of the space's extent (0.2, OMPL's default, finds fewer paths)
HEADROOM_CLEARANCES = 10.0  # the space's top: this many planned clearances above the highest terrain or end (3: fewer paths on dem_front)


MAX_TIME_S = 3600.0  # an hour per tree: a planner call is a step of a batch job, not a job of its own


@dataclass(frozen=True)
class OMPLSettings:
    """``time_s``: RRT*'s time limit; ``iterations > 0`` also stops it after that many iterations
    (repeatable); ``simplify_s``: time for OMPL's path shortcutting; ``resolution_m``: motion
    checking step (0 = a quarter of the planned clearance, at most a tenth of the turn radius);
    ``headings``: start and goal headings offered to RRT*, evenly spaced, the first along start -> goal
    (8 found fewer paths in 3 s than 1 on dem_front and uav_hills); ``retries``: new trees from new
    seeds when one found no path (on dem_front some seeds find none even in 15 s, others in 3 s)."""

    time_s: float = 3.0
    iterations: int = 0
    simplify_s: float = 0.5
    resolution_m: float = 0.0
    goal_bias: float = 0.05
    headings: int = 1
    retries: int = 2

    def __post_init__(self) -> None:
        require(0 < self.time_s <= MAX_TIME_S, f"time_s must be in (0, {MAX_TIME_S:g}]")
        require(0 <= self.iterations <= MAX_EVALUATIONS, f"iterations must be in [0, {MAX_EVALUATIONS}] (0: time limit only)")
        require(0 <= self.simplify_s <= MAX_TIME_S, f"simplify_s must be in [0, {MAX_TIME_S:g}]")
        require(self.resolution_m >= 0, "resolution_m must be >= 0 (0: automatic)")
        require(0 <= self.goal_bias <= 1, "goal_bias must be in [0, 1]")
        require(1 <= self.headings <= 360, "headings must be in [1, 360]")
        require(0 <= self.retries <= 100, "retries must be in [0, 100]")


@dataclass(frozen=True)
class FlightBox:
    """The conservative limits and clearances one plan uses (module docstring)."""

    turn_radius_m: float
    max_path_angle_rad: float
    smoothing_width_m: float
    smoothing_change_m: float
    resolution_m: float
    required_clearance_m: float
    z_min_m: float
    z_max_m: float


class OMPLPlanner:
    """RRT* in OMPL's Dubins-airplane space. See the module docstring."""

    name = "ompl"

    def __init__(self, settings: OMPLSettings = OMPLSettings()):
        self.settings = settings

    @classmethod
    def from_options(cls, options: Mapping[str, Any] | None = None) -> OMPLPlanner:
        return cls(settings_from_mapping(OMPLSettings, options, owner="ompl"))

    def minimize(self, fitness, bounds: Bounds, *, rng: np.random.Generator, budget: int | None = None, callback=None) -> OptimizeResult:
        if not hasattr(fitness, "terms_of_samples"):  # a settings problem, raised before any planning
            raise SettingsError([Problem("limits", "mode", "planner 'ompl' plans with an aircraft's limits: it needs [limits] mode = 'aircraft'")])
        if budget is not None and budget < 1:
            raise ValueError(f"budget must be a positive number of evaluations, got {budget}")
        start_s = time.perf_counter()
        box = flight_box(fitness, self.settings)
        attempts, solved = 0, False
        while not solved and attempts <= self.settings.retries:  # a fresh tree when one found nothing (seed-dependent)
            states, solved = self._solve(fitness, box, int(rng.integers(1, 2**31 - 1)))
            attempts += 1
        path = sample_path(states, box, fitness)
        terms = fitness.terms_of_samples(PathSamples(path.samples_m[None], path.d1_m[None], path.d2_m[None])).row(0)
        best_x = fitted_waypoints(path.samples_m, fitness.basis, fitness.start_m, fitness.goal_m, bounds)
        angle_deg = math.degrees(box.max_path_angle_rad)
        status, message = "completed", f"RRT* found a path (attempt {attempts}); turn radius {box.turn_radius_m:.0f} m, path angle {angle_deg:.2f} deg"
        if not solved:
            status, message = "no_solution", f"RRT* found no path ({attempts} x {self._limit_text()}): the direct Dubins-airplane path is returned"
        if callback is not None and callback(Progress(1, 1, terms["total"])) is True:
            status = "stopped"
        return OptimizeResult(
            optimizer=self.name,
            best_x=best_x,
            best_fitness=terms["total"],
            best_terms=terms,
            best_path=Path(waypoints_m=fitted_controls(best_x, fitness), samples_m=path.samples_m, d1_m=path.d1_m, d2_m=path.d2_m),
            history_evaluations=np.array([1]),
            history_best=np.array([terms["total"]]),
            evaluations=1,
            iterations=1,
            wall_time_s=time.perf_counter() - start_s,
            status=status,
            message=message,
        )

    def _limit_text(self) -> str:
        s = self.settings
        return f"{s.time_s:g} s" + (f" or {s.iterations} iterations" if s.iterations else "")

    def _solve(self, fitness, box: FlightBox, seed: int) -> tuple[np.ndarray, bool]:
        """RRT* then shortcutting; the solution's states ``(m, 4)`` (x, y, z, yaw) and whether it is exact."""
        s = self.settings
        ou.setLogLevel(ou.LogLevel.LOG_NONE)
        ou.RNG.setSeed(seed)
        space = ob.OwenStateSpace(box.turn_radius_m, box.max_path_angle_rad)
        (x0, x1), (y0, y1) = fitness.terrain.x_bounds_m, fitness.terrain.y_bounds_m
        inset = fitness.map_inset_m
        low = np.array([x0 + inset, y0 + inset, box.z_min_m])
        high = np.array([x1 - inset, y1 - inset, box.z_max_m])
        limits = ob.RealVectorBounds(3)
        for axis in range(3):
            limits.setLow(axis, float(low[axis]))
            limits.setHigh(axis, float(high[axis]))
        space.setBounds(limits)
        setup = og.SimpleSetup(space)
        valid_points = clearance_test(fitness, box)
        setup.setStateValidityChecker(lambda state: bool(valid_points(np.array([[state[0], state[1], state[2]]]))[0]))
        information = setup.getSpaceInformation()
        validator = TerrainMotionValidator(information, space, valid_points, box.resolution_m, (low, high))
        information.setMotionValidator(validator)
        # s.headings headings offered at both ends (default 1: along start -> goal)
        bearing = math.atan2(fitness.goal_m[1] - fitness.start_m[1], fitness.goal_m[0] - fitness.start_m[0])
        yaws = bearing + 2 * math.pi * np.arange(s.headings) / s.headings
        starts = [_state(space, fitness.start_m, float(yaw)) for yaw in yaws]
        goals = ob.GoalStates(information)
        for yaw in yaws:
            goals.addState(_state(space, fitness.goal_m, float(yaw)))
        goals.setThreshold(1e-6 * space.getMaximumExtent())
        for state in starts:
            setup.addStartState(state)
        setup.setGoal(goals)
        planner = og.RRTstar(information)
        planner.setRange(RANGE_FRACTION * space.getMaximumExtent())  # long, direct connections: Dubins steering is exact
        planner.setGoalBias(s.goal_bias)
        setup.setPlanner(planner)
        solved = setup.solve(_termination(s.time_s, s.iterations)) and setup.haveExactSolutionPath()
        if not solved:
            return _direct(space, starts[0], goals.getState(0)), False
        if s.simplify_s > 0:
            setup.simplifySolution(_termination(s.simplify_s, s.iterations))
        path = setup.getSolutionPath()
        states = np.array([_row(path.getState(i)) for i in range(path.getStateCount())])
        states[0, :3], states[-1, :3] = fitness.start_m, fitness.goal_m  # within 1e-6 of the extent already
        return _densify(space, path, states), True


def _termination(time_s: float, iterations: int):
    """Stop after ``time_s``, or after ``iterations`` queries of the condition (one per RRT* iteration;
    the simplifier asks it once per attempt): the count makes a run repeatable."""
    timed = ob.timedPlannerTerminationCondition(time_s)
    if not iterations:
        return timed
    count = [0]

    def enough() -> bool:
        count[0] += 1
        return count[0] > iterations

    return ob.plannerOrTerminationCondition(timed, ob.PlannerTerminationCondition(enough))


def _state(space, position_m, yaw_rad: float):
    state = space.allocState()  # owned by the Python object (freed with it)
    state[0], state[1], state[2] = (float(v) for v in position_m)
    state.setYaw(yaw_rad)
    return state


def _row(state) -> list[float]:
    return [state[0], state[1], state[2], state.getYaw()]


def _direct(space, start, goal) -> np.ndarray:
    """The direct Dubins-airplane path from start to goal (no terrain), sampled every metre or so."""
    count = max(int(space.distance(start, goal)), 2)
    out = space.allocState()
    rows = []
    for t in np.linspace(0.0, 1.0, count + 1):
        space.interpolate(start, goal, float(t), out)
        rows.append(_row(out))
    return np.array(rows)


def _densify(space, path, states: np.ndarray) -> np.ndarray:
    """Every solution edge sampled about every metre of its length (the edges are Owen paths)."""
    out = space.allocState()
    rows = [states[0]]
    for i in range(path.getStateCount() - 1):
        a, b = path.getState(i), path.getState(i + 1)
        count = max(int(math.ceil(space.distance(a, b))), 1)
        for t in np.arange(1, count + 1) / count:
            space.interpolate(a, b, float(t), out)
            rows.append(_row(out))
    dense = np.array(rows)
    dense[-1, :3] = states[-1, :3]
    return dense


# --- the conservative box ---------------------------------------------------------------------


def flight_box(fitness, settings: OMPLSettings) -> FlightBox:
    """Turn radius, path angle, smoothing and clearances of a plan (module docstring)."""
    heights, spacing_m = _terrain_grid(fitness.terrain)
    low_m = min(fitness.start_m[2], fitness.goal_m[2], float(heights.min()))
    # no higher than needed: above the ends and the highest terrain by twice the planned clearance
    # (a smaller space to search, and the better limits of lower air); never above the ceiling
    needed_m = max(fitness.start_m[2], fitness.goal_m[2], float(heights.max())) + HEADROOM_CLEARANCES * fitness.planned_clearance_m
    high_m = min(fitness.ceiling_m, needed_m)
    kappa, climb, descent = _worst_limits(fitness, low_m, high_m)
    m = fitness.planning_margin
    turn_radius_m = 1.0 / (HORIZONTAL_SHARE * m * kappa)
    angle = m * min(climb, descent)
    slope_jump = 2.0 * math.tan(angle)  # largest change of dz/ds between two Owen edges
    width_m = slope_jump / (VERTICAL_SHARE * m * kappa)
    change_m = slope_jump * width_m / 4.0
    resolution_m = settings.resolution_m or max(min(fitness.planned_clearance_m / 4.0, turn_radius_m / 10.0), 0.5)
    terrain_slope = SLOPE_SAFETY * _max_slope(heights, spacing_m)
    between_m = (terrain_slope + math.tan(angle)) * resolution_m / 2.0
    clearance_m = fitness.planned_clearance_m + change_m + between_m
    return FlightBox(
        turn_radius_m=turn_radius_m, max_path_angle_rad=angle, smoothing_width_m=width_m, smoothing_change_m=change_m,
        resolution_m=resolution_m, required_clearance_m=clearance_m,
        z_min_m=float(heights.min()) + clearance_m, z_max_m=high_m - change_m,
    )


def _terrain_grid(terrain: Terrain) -> tuple[np.ndarray, tuple[float, float]]:
    (x0, x1), (y0, y1) = terrain.x_bounds_m, terrain.y_bounds_m
    step = min(max(x1 - x0, y1 - y0) / SLOPE_GRID_CELLS, 20.0)
    x = np.linspace(x0, x1, int(math.ceil((x1 - x0) / step)) + 1)
    y = np.linspace(y0, y1, int(math.ceil((y1 - y0) / step)) + 1)
    X, Y = np.meshgrid(x, y)
    return np.asarray(terrain.height(X, Y), dtype=float), (float(y[1] - y[0]), float(x[1] - x[0]))


def _max_slope(heights: np.ndarray, spacing_m: tuple[float, float]) -> float:
    dy, dx = np.gradient(heights, *spacing_m)
    return float(np.max(np.hypot(dx, dy)))


def _worst_limits(fitness, low_m: float, high_m: float) -> tuple[float, float, float]:
    """Largest curvature and smallest climb and descent limits over altitudes ``[low_m, high_m]``."""
    table = fitness.altitude_limits
    if table is None:
        return fitness.max_curvature_per_m, fitness.max_climb_rad, fitness.max_descent_rad
    inside = table.altitude_m[(table.altitude_m > low_m) & (table.altitude_m < high_m)]
    z = np.concatenate([[low_m, high_m], inside])
    return (float(np.max(table.at("max_curvature_per_m", z))), float(np.min(table.at("max_climb_rad", z))),
            float(np.min(table.at("max_descent_rad", z))))


def clearance_test(fitness, box: FlightBox):
    """``valid(points (N, 3)) -> (N,) bool``: above the terrain by the required clearance (the map and
    the ceiling are the state space's bounds, which OMPL's sampler and the motion validator keep)."""
    height, clearance = fitness.terrain.height, box.required_clearance_m

    def valid(points: np.ndarray) -> np.ndarray:
        return points[:, 2] - np.asarray(height(points[:, 0], points[:, 1])) >= clearance

    return valid


class TerrainMotionValidator(ob.MotionValidator):
    """A motion (an Owen path between two states) is valid when the Owen path exists and its states
    every ``resolution_m`` of its length are inside the space's bounds and pass ``valid_points``: one
    vectorized terrain query per motion, every eighth state first (most rejected motions end there)."""

    COARSE = 8

    def __init__(self, information, space, valid_points, resolution_m: float, box_m: tuple[np.ndarray, np.ndarray]):
        super().__init__(information)
        self._space, self._valid, self._resolution_m = space, valid_points, resolution_m
        self._low, self._high = box_m
        self._state = space.allocState()
        self._ends = ()

    def checkMotion(self, a, b, *last_valid) -> bool:
        if self._space.getPath(a, b) is None:
            # no Owen path joins them (distance() then says "the extent" and interpolate() falls back to
            # a line that may climb steeper than the limit: measured 8.1 deg against 5.1 on dem_front)
            return False
        self._ends = (a, b)
        count = max(int(math.ceil(self._space.distance(a, b) / self._resolution_m)), 1)
        fractions = np.arange(count + 1) / count
        coarse = fractions[:: self.COARSE]
        return self._ok(coarse) and self._ok(np.setdiff1d(fractions, coarse))

    def _ok(self, fractions: np.ndarray) -> bool:
        if fractions.size == 0:
            return True
        points = np.empty((fractions.size, 3))
        space, state, a_b = self._space, self._state, self._ends
        for i, t in enumerate(fractions):
            space.interpolate(a_b[0], a_b[1], float(t), state)
            points[i] = state[0], state[1], state[2]
        inside = np.all((points >= self._low) & (points <= self._high), axis=1)
        return bool(np.all(inside) and np.all(self._valid(points)))


# --- the output path --------------------------------------------------------------------------


@dataclass(frozen=True)
class SampledPath:
    """Samples and their derivatives with respect to the horizontal arc length (any parametrization
    serves the curvature and the flight-path angle)."""

    samples_m: np.ndarray
    d1_m: np.ndarray
    d2_m: np.ndarray


def sample_path(states: np.ndarray, box: FlightBox, fitness) -> SampledPath:
    """The dense solution as samples every tenth of a turn radius, the altitude profile smoothed
    over ``box.smoothing_width_m`` (module docstring), with exact derivatives of the smoothed profile."""
    sigma = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(states[:, 0]), np.diff(states[:, 1])))])
    keep = np.concatenate([[True], np.diff(sigma) > 1e-9])
    states, sigma = states[keep], sigma[keep]
    yaw = np.unwrap(states[:, 3])
    count = max(int(math.ceil(sigma[-1] / (box.turn_radius_m / SAMPLES_PER_RADIUS))) + 1, fitness.basis.samples)
    s = np.linspace(0.0, sigma[-1], count)
    x, y = np.interp(s, sigma, states[:, 0]), np.interp(s, sigma, states[:, 1])
    heading = np.interp(s, sigma, yaw)
    turn = np.interp(s, 0.5 * (sigma[1:] + sigma[:-1]), np.diff(yaw) / np.diff(sigma))  # d yaw / d sigma
    z, dz, ddz = smoothed_profile(sigma, states[:, 2], s, box.smoothing_width_m)
    samples = np.column_stack([x, y, z])
    samples[0], samples[-1] = fitness.start_m, fitness.goal_m
    d1 = np.column_stack([np.cos(heading), np.sin(heading), dz])
    d2 = np.column_stack([-np.sin(heading) * turn, np.cos(heading) * turn, ddz])
    return SampledPath(samples, d1, d2)


def smoothed_profile(sigma: np.ndarray, z: np.ndarray, s: np.ndarray, width_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Moving average of the piecewise-linear ``z(sigma)`` over ``width_m`` at ``s``, and its first and
    second derivatives; beyond the ends ``z`` continues along its end slopes, so the ends keep their
    altitudes and a straight climb is unchanged."""
    half = 0.5 * width_m
    slope0 = (z[1] - z[0]) / (sigma[1] - sigma[0])
    slope1 = (z[-1] - z[-2]) / (sigma[-1] - sigma[-2])
    sig = np.concatenate([[sigma[0] - half - 1.0], sigma, [sigma[-1] + half + 1.0]])
    zz = np.concatenate([[z[0] - slope0 * (half + 1.0)], z, [z[-1] + slope1 * (half + 1.0)]])
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (zz[1:] + zz[:-1]) * np.diff(sig))])  # exact for linear pieces
    slopes = np.diff(zz) / np.diff(sig)

    def slope_at(q: np.ndarray) -> np.ndarray:
        return slopes[np.clip(np.searchsorted(sig, q, side="right") - 1, 0, len(slopes) - 1)]

    def integral_at(q: np.ndarray) -> np.ndarray:
        i = np.clip(np.searchsorted(sig, q, side="right") - 1, 0, len(slopes) - 1)
        t = q - sig[i]
        return integral[i] + zz[i] * t + 0.5 * slopes[i] * t * t

    lo, hi = s - half, s + half
    z_avg = (integral_at(hi) - integral_at(lo)) / width_m
    dz = (np.interp(hi, sig, zz) - np.interp(lo, sig, zz)) / width_m
    ddz = (slope_at(hi) - slope_at(lo)) / width_m
    return z_avg, dz, ddz


def fitted_waypoints(samples_m: np.ndarray, basis: SplineBasis, start_m, goal_m, bounds: Bounds) -> np.ndarray:
    """The inner waypoints whose spline (``basis``) best fits the path in least squares (the samples
    resampled at the basis's uniform parameter over arc length), clipped to the box: the spline
    planners' decision vector, for comparisons."""
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(samples_m, axis=0), axis=1))])
    u = np.linspace(0.0, s[-1], basis.samples)
    target = np.column_stack([np.interp(u, s, samples_m[:, i]) for i in range(3)])
    ends = np.outer(basis.B0[:, 0], start_m) + np.outer(basis.B0[:, -1], goal_m)
    inner, *_ = np.linalg.lstsq(basis.B0[:, 1:-1], target - ends, rcond=None)
    return bounds.clip(inner.reshape(-1))


def fitted_controls(x: np.ndarray, fitness) -> np.ndarray:
    """Start, the fitted inner waypoints and goal (the path's ``waypoints_m``)."""
    return fitness.basis.control_points(x, fitness.start_m, fitness.goal_m)[0]
