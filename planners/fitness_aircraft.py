"""Aircraft-aware, scale-free path fitness, interface of :class:`planners.fitness.PaperFitness`
(docs/algorithms.md, "Limits and aircraft-mode planning").

The paper's constants assume a 100-unit map: in metres its climb penalty ``(theta - theta_max)^2``
is negligible beside a length of thousands, and its collision step has no slope. Here every term
is dimensionless. With ``D = |goal - start|`` (3-D), the samples ``p_i`` of the spline, the
arc-length weight ``w_i`` of each sample or segment (``sum w_i = L``, the path length),
``C = violation_weight`` (default 10) and the planning margin ``m`` (``planning_margin``, default 1,
in ``(0, 1]``)::

    F_length    = L / D                                         (1 for the straight line)
    F_curvature = C [any r > 0] + C sum_i (r_i + r_i^2) w_i / D,   r_i = max(0, kappa_i / (m kappa_max) - 1)
    F_climb     = C [any r > 0] + C sum_j (r_j + r_j^2) w_j / D,   r_j = max(0, gamma_j / (m gamma_climb) - 1)
                                                                       or max(0, -gamma_j / (m gamma_descent) - 1)
    F_collision = C [any d > 0] + C sum_i (d_i + d_i^2) w_i / D,   d_i = (max(0, floor_i - z_i)
                                                                          + out_i + max(0, z_i - ceiling)) / h_ref
    F_total     = F_length + F_curvature + F_climb + F_collision

* ``kappa_i = |v x a| / |v|^3`` at the interior samples (as the paper; ends excluded), weight = half
  the two adjacent segments;
* ``gamma_j = atan2(dz, horizontal)`` per segment (signed: climbs and descents have their own
  limits), weight = the segment's length;
* ``floor_i = terrain(x_i, y_i) + c`` at the samples between the (fixed) start and goal, with the
  planned clearance ``c = min_clearance + e_v`` (``vertical_margin_m``: the airframe's expected
  vertical tracking error), ``h_ref = max(c, 0.01 D)``: a penetration of one clearance (or 1 % of
  the trip when the clearance is 0) counts as a relative violation of 1; the samples are as dense
  as the terrain's detail asks (``pipeline.planning.fitness_samples``), so no ridge fits between two;
* ``out_i`` = horizontal distance of sample ``i`` outside the map inset by ``d`` (``lateral_inset_m``,
  the corridor around the plan; reduced to the start's and goal's own distance from the edge when
  they are closer) plus the height above ``ceiling - e_v`` (``ceiling``: the airspace's upper bound,
  ``inf`` when not given): leaving the map or the airspace is graded like a penetration of the ground.

The planning margin plans to ``m`` times the turn, climb and descent limits, while a checker judges
the flown path by the limits themselves: a path tracked at exactly its limit overshoots it slightly
(a controller riding a saturated command), so with ``m < 1`` the flown path keeps the limit; the
margins ``e_v`` and ``d`` leave the flight room to stray from its plan (docs/algorithms.md,
"Margins for the flight"). ``m = 1`` and zero margins are the plain fitness.

Why this shape: the bracket ``C [any r > 0]`` makes any violated limit cost at least ``C = 10``
start-goal distances, more than the length of any sensible path, so a feasible path always beats
an infeasible one that is not ten times longer; the graded sum (linear + quadratic, weighted by
the fraction of the trip in violation) gives the swarm a slope towards feasibility that grows with
the size and the duration of the excess. Every quantity is a ratio of like units, so scaling the
map, the path and the length limits (``kappa_max / s``, clearance ``* s``, ceiling ``* s``) by
``s`` leaves the cost unchanged, and the number of samples only refines the integrals.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planners.altitude_limits import AltitudeLimits
from planners.fitness import FitnessTerms
from planners.geometry import curvature, segment_climb_angles, segment_lengths
from planners.path import Path, PathSamples, SplineBasis
from planners.wind import air_climb_rad, air_curvature_per_m


def graded_violation(ratio: np.ndarray, weights: np.ndarray, distance: float, weight: float) -> np.ndarray:
    """``C [any r > 0] + C sum (r + r^2) w / D`` over the last axis (``r`` already ``>= 0``)."""
    ratio = np.where(np.isfinite(ratio), ratio, 1e12)  # a cusp (kappa = inf) is a huge, finite violation
    graded = np.sum((ratio + ratio * ratio) * weights, axis=-1) / distance
    return weight * (np.any(ratio > 0, axis=-1) + graded)


@dataclass(frozen=True)
class AircraftFitness:
    """Scale-free fitness with an aircraft's limits. See the module docstring for the formula.

    Limits are plain floats (``planners`` does not import ``pipeline``); build it with
    ``pipeline.flyability.limits.make_fitness``. ``max_descent_rad`` is a positive magnitude. The limit fields
    are the airframe's; the fitness plans to the ``planned_*`` properties (``planning_margin``).
    With ``altitude_limits`` each interior sample's curvature is judged by the limit at its
    altitude and each segment's climb or descent by the limit at the segment's mean altitude
    (:class:`planners.altitude_limits.AltitudeLimits`); the scalar limits are then the reference
    altitude's, kept for reports.
    """

    terrain: object
    start_m: tuple[float, float, float]
    goal_m: tuple[float, float, float]
    basis: SplineBasis
    max_curvature_per_m: float
    max_climb_rad: float
    max_descent_rad: float
    min_clearance_m: float = 0.0
    violation_weight: float = 10.0
    ceiling_m: float = math.inf
    planning_margin: float = 1.0
    altitude_limits: AltitudeLimits | None = None  # limits along the path by altitude (replace the three above)
    vertical_margin_m: float = 0.0  # above the clearance and below the ceiling
    lateral_inset_m: float = 0.0  # inside the map's edge
    wind_mps: tuple[float, float, float] = (0.0, 0.0, 0.0)  # the steady wind the path will be flown in (ENU)
    airspeed_mps: float = 25.0  # the airspeed it will be flown at (its limits hold through the air)

    def __post_init__(self) -> None:
        if not (self.max_curvature_per_m > 0 and self.max_climb_rad > 0 and self.max_descent_rad > 0):
            raise ValueError("curvature, climb and descent limits must be positive")
        if self.min_clearance_m < 0 or self.vertical_margin_m < 0 or self.lateral_inset_m < 0:
            raise ValueError("min_clearance_m, vertical_margin_m and lateral_inset_m must be >= 0")
        if not 0 < self.planning_margin <= 1:
            raise ValueError(f"planning_margin must be in (0, 1], got {self.planning_margin}")
        if self.distance_m <= 0:
            raise ValueError("start and goal coincide: the scale-free fitness needs a start-goal distance")

    @property
    def dimension(self) -> int:
        return self.basis.dimension

    @property
    def distance_m(self) -> float:
        return float(np.linalg.norm(np.subtract(self.goal_m, self.start_m)))

    @property
    def planned_clearance_m(self) -> float:
        """The clearance the fitness plans to: ``min_clearance_m + vertical_margin_m``."""
        return self.min_clearance_m + self.vertical_margin_m

    @property
    def depth_scale_m(self) -> float:
        return max(self.planned_clearance_m, 0.01 * self.distance_m)

    @property
    def map_inset_m(self) -> float:
        """How far inside the map's edge the path must stay: the lateral inset, or less when the start
        or the goal is closer to the edge than that (the fixed ends must stay feasible)."""
        (x0, x1), (y0, y1) = self.terrain.x_bounds_m, self.terrain.y_bounds_m
        ends = np.array([self.start_m[:2], self.goal_m[:2]], dtype=float)
        room = np.min(np.concatenate([ends[:, 0] - x0, x1 - ends[:, 0], ends[:, 1] - y0, y1 - ends[:, 1]]))
        return float(max(0.0, min(self.lateral_inset_m, room)))

    @property
    def planned_ceiling_m(self) -> float:
        """The ceiling the fitness plans below: ``ceiling_m - vertical_margin_m`` (never below the ends)."""
        return max(self.ceiling_m - self.vertical_margin_m, self.start_m[2], self.goal_m[2])

    def outside_m(self, points_m: np.ndarray) -> np.ndarray:
        """Distance of each point outside the inset map (horizontally) plus above the ceiling, metres."""
        inset = self.map_inset_m
        (x0, x1), (y0, y1) = self.terrain.x_bounds_m, self.terrain.y_bounds_m
        x, y, z = points_m[..., 0], points_m[..., 1], points_m[..., 2]
        dx = np.maximum(np.maximum(x0 + inset - x, x - (x1 - inset)), 0.0)
        dy = np.maximum(np.maximum(y0 + inset - y, y - (y1 - inset)), 0.0)
        above = np.maximum(z - self.planned_ceiling_m, 0.0) if math.isfinite(self.ceiling_m) else np.zeros_like(z)
        return np.hypot(dx, dy) + above

    def sample(self, X: np.ndarray) -> PathSamples:
        return self.basis.sample(X, self.start_m, self.goal_m)

    def path(self, x: np.ndarray) -> Path:
        return self.basis.path(x, self.start_m, self.goal_m)

    def terms(self, X: np.ndarray) -> FitnessTerms:
        return self.terms_of_samples(self.sample(X))

    def terms_of_samples(self, samples: PathSamples) -> FitnessTerms:
        """The terms of already sampled paths (any parametrization, any number of samples): what
        :meth:`terms` computes after sampling the splines, for paths that are not this spline
        (the ``ompl`` reference planner's Dubins-airplane paths)."""
        points = samples.points_m
        D, C = self.distance_m, self.violation_weight
        seg = segment_lengths(points)  # (P, n-1)
        length = seg.sum(axis=-1)
        node_w = 0.5 * (seg[..., :-1] + seg[..., 1:])  # weight of each interior sample (P, n-2)

        m = self.planning_margin
        kappa_max, climb_max, descent_max = self._limits_along(points)
        windy = any(self.wind_mps)
        with np.errstate(invalid="ignore", divide="ignore"):
            if windy:  # the path through the air (planners.wind): the curvature and climbs the aircraft flies
                kappa = air_curvature_per_m(samples.d1_m[..., 1:-1, :], samples.d2_m[..., 1:-1, :], self.wind_mps, self.airspeed_mps)
            else:
                kappa = curvature(samples.d1_m, samples.d2_m)[..., 1:-1]
            r_kappa = np.maximum(kappa / (m * kappa_max) - 1.0, 0.0)

        gamma = air_climb_rad(np.diff(points, axis=-2), self.wind_mps, self.airspeed_mps) if windy else segment_climb_angles(points)
        r_climb = (np.maximum(gamma / (m * climb_max) - 1.0, 0.0)
                   + np.maximum(-gamma / (m * descent_max) - 1.0, 0.0))

        inner = points[..., 1:-1, :]
        floor = self.terrain.height(inner[..., 0], inner[..., 1]) + self.planned_clearance_m
        depth = (np.maximum(floor - inner[..., 2], 0.0) + self.outside_m(inner)) / self.depth_scale_m

        return FitnessTerms(
            length=length / D,
            curvature=graded_violation(r_kappa, node_w, D, C),
            climb=graded_violation(r_climb, seg, D, C),
            collision=graded_violation(depth, node_w, D, C),
        )

    def _limits_along(self, points: np.ndarray):
        """Curvature limits at the interior samples and climb / descent limits per segment (at its
        mean altitude): the scalar limits, or the altitude-dependent ones where given."""
        table = self.altitude_limits
        if table is None:
            return self.max_curvature_per_m, self.max_climb_rad, self.max_descent_rad
        z = points[..., 2]
        z_segment = 0.5 * (z[..., :-1] + z[..., 1:])
        return (table.at("max_curvature_per_m", z[..., 1:-1]), table.at("max_climb_rad", z_segment),
                table.at("max_descent_rad", z_segment))

    def __call__(self, X: np.ndarray) -> np.ndarray:
        return self.terms(X).total
