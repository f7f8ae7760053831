"""The refinement's initial guess from a planner's path: its loops cut, then fitted into the NLP's spline basis.

A swarm's path often ties a loop (on the built-in suite 23 of 24 raw plans cross themselves in
plan view). A loop is a local minimum of the length that the curvature limit keeps from
shrinking, so IPOPT started on it creeps for its whole iteration budget (docs/algorithms.md,
"Refinement"). Two steps turn the planner's path into a start IPOPT converges from:

* :func:`remove_loops` -- where the path's plan-view projection crosses itself, the part between
  the two crossing segments is cut out (the outermost crossing first, until none is left) and the
  path goes through the crossing point, at the mean of the two branches' altitudes there.
* :func:`fit_waypoints` -- the spline basis's inner waypoints whose samples best match (least
  squares) that path taken at evenly spaced arc lengths: a fit, not an interpolation, so the
  corners the cut leaves are rounded instead of being forced through.

Segment intersection by the cross-product test (O'Rourke, *Computational Geometry in C*, 2nd ed.
1998, sec. 7.2), all segment pairs at once.

Where the height to gain or lose needs more path than the straight distance gives
(:func:`height_change_need`), :func:`spiral_starts` offers a climbing (or descending) spiral: from
the start along a tangent to a circle of 1.15 planned turn radii, round it as many times as the
height needs at the planned limit (with 15 % to spare), out along a tangent to the goal, the height
changing at one gradient all the way. Its centre and direction are chosen where the terrain leaves
the spiral the most clearance (a grid of candidate centres inside the map, both directions).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planners.geometry import cumulative_arc_length
from planners.path import SplineBasis

SPIRAL_RADIUS_FACTOR = 1.15  # the spiral's radius in planned turn radii (room for the NLP to tighten a turn)
SPIRAL_LENGTH_FACTOR = 1.15  # the spiral start's length over the least the height change needs
SPIRAL_CENTRES_PER_SIDE = 12
SPIRAL_STARTS = 2  # the best candidates offered


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


def outermost_crossing(xy_m: np.ndarray) -> tuple[int, int, float, float] | None:
    """``(i, j, t, u)``: segments ``i < j - 1`` of the polyline ``xy_m`` that cross at ``p_i + t d_i = p_j + u d_j``,
    the pair farthest apart along the path (None when the polyline does not cross itself)."""
    p, d = xy_m[:-1], np.diff(xy_m, axis=0)
    i, j = np.triu_indices(len(d), k=2)  # neighbours share an end point: not a crossing
    denominator = _cross(d[i], d[j])
    offset = p[j] - p[i]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = _cross(offset, d[j]) / denominator
        u = _cross(offset, d[i]) / denominator
    hit = (denominator != 0) & (t >= 0) & (t < 1) & (u >= 0) & (u < 1)
    if not hit.any():
        return None
    k = np.flatnonzero(hit)[np.argmax((j - i)[hit])]
    return int(i[k]), int(j[k]), float(t[k]), float(u[k])


def remove_loops(points_m: np.ndarray) -> np.ndarray:
    """``points_m`` (n, 3) with every plan-view loop cut out at its crossing (ends kept)."""
    points_m = np.asarray(points_m, dtype=float)
    while (crossing := outermost_crossing(points_m[:, :2])) is not None:
        i, j, t, u = crossing
        on_i = points_m[i] + t * (points_m[i + 1] - points_m[i])
        on_j = points_m[j] + u * (points_m[j + 1] - points_m[j])
        points_m = np.concatenate([points_m[: i + 1], [0.5 * (on_i + on_j)], points_m[j + 1 :]])
    return points_m


def fit_waypoints(points_m: np.ndarray, basis: SplineBasis) -> np.ndarray:
    """Inner waypoints (k, 3) of ``basis`` whose samples best fit ``points_m`` at evenly spaced arc lengths.

    The spline's ends are ``points_m``'s ends; sample ``i`` is matched to the point at arc length
    ``i / (n - 1)`` of the whole, one linear least-squares problem per coordinate.
    """
    points_m = np.asarray(points_m, dtype=float)
    s = cumulative_arc_length(points_m)
    if s[-1] <= 0:  # a degenerate path: the straight line between its ends
        return np.linspace(points_m[0], points_m[-1], basis.inner_waypoints + 2)[1:-1]
    targets = np.linspace(0.0, s[-1], basis.samples)
    along = np.stack([np.interp(targets, s, points_m[:, axis]) for axis in range(3)], axis=1)
    B = basis.B0
    rhs = along - np.outer(B[:, 0], points_m[0]) - np.outer(B[:, -1], points_m[-1])
    inner, *_ = np.linalg.lstsq(B[:, 1:-1], rhs, rcond=None)
    return inner


def circles(points_m: np.ndarray) -> float:
    """How much a path turns in plan view, in full circles: its total absolute heading change over 2 pi."""
    d = np.diff(np.asarray(points_m, float)[:, :2], axis=0)
    d = d[np.hypot(d[:, 0], d[:, 1]) > 0]
    if len(d) < 2:
        return 0.0
    heading = np.arctan2(d[:, 1], d[:, 0])
    return float(np.abs(np.angle(np.exp(1j * np.diff(heading)))).sum() / (2.0 * math.pi))


def loop_count(points_m: np.ndarray) -> int:
    """How many plan-view loops :func:`remove_loops` would cut out of a path."""
    points_m = np.asarray(points_m, dtype=float)
    count = 0
    while (crossing := outermost_crossing(points_m[:, :2])) is not None:
        i, j, _, _ = crossing
        points_m = np.concatenate([points_m[: i + 1], points_m[j + 1 :]])
        count += 1
    return count


@dataclass(frozen=True)
class HeightNeed:
    """What the height change between the ends asks of the path at the planned limits.

    ``angle_limit_rad`` is the planned climb (or descent) limit, the least over the altitudes between
    the ends; ``path_m`` the shortest path that changes the height at it; ``turns`` the circles of the
    spiral radius (:data:`SPIRAL_RADIUS_FACTOR` planned turn radii) the missing horizontal distance
    takes (0 when the straight distance is enough)."""

    height_m: float
    horizontal_m: float
    angle_needed_rad: float
    angle_limit_rad: float
    path_m: float
    turns: float
    radius_m: float

    @property
    def climbing(self) -> bool:
        return self.height_m > 0


def height_change_need(problem) -> HeightNeed:
    """:class:`HeightNeed` of a :class:`planners.refine.RefineProblem` (its ends, limits and margin)."""
    start, goal = np.asarray(problem.start_m, float), np.asarray(problem.goal_m, float)
    height = float(goal[2] - start[2])
    horizontal = float(np.hypot(*(goal[:2] - start[:2])))
    band = np.linspace(min(start[2], goal[2]), max(start[2], goal[2]), 17)
    quantity = "max_climb_rad" if height > 0 else "max_descent_rad"
    limit = problem.margin * float(np.min(problem.limit_at(quantity, band)))
    radius = SPIRAL_RADIUS_FACTOR / (problem.margin * float(np.min(problem.limit_at("max_curvature_per_m", band))))
    needed_horizontal = abs(height) / math.tan(limit)
    extra = needed_horizontal - horizontal
    return HeightNeed(height, horizontal, math.atan2(abs(height), max(horizontal, 1e-9)), limit,
                      float(math.hypot(max(needed_horizontal, horizontal), height)),
                      max(0.0, extra / (2.0 * math.pi * radius)), radius)


def spiral_starts(problem) -> list[tuple[str, np.ndarray]]:
    """Climbing or descending spirals from start to goal, ``(name, points (N, 3))``, best first; none
    when the straight distance is enough for the height change (module docstring)."""
    need = height_change_need(problem)
    if need.turns <= 0:
        return []
    target_horizontal_m = SPIRAL_LENGTH_FACTOR * abs(need.height_m) / math.tan(need.angle_limit_rad)
    candidates = []
    for centre in _spiral_centres(problem, need.radius_m):
        for direction in (1.0, -1.0):
            points = _spiral_through(problem, centre, need.radius_m, direction, target_horizontal_m)
            if points is not None:
                candidates.append((_clearance_score(points, problem), -len(points), points, direction))
    candidates.sort(key=lambda c: (c[0], c[1]), reverse=True)
    word = "climbing" if need.climbing else "descending"
    return [(f"{word} spiral ({'left' if direction > 0 else 'right'} turns, {circles(points):.1f} circles)", points)
            for _, _, points, direction in candidates[:SPIRAL_STARTS]]


def _spiral_centres(problem, radius_m: float) -> list[np.ndarray]:
    (x0, x1), (y0, y1) = problem.terrain.x_bounds_m, problem.terrain.y_bounds_m
    room = radius_m + problem.map_inset_m + 0.05 * radius_m
    if x1 - x0 <= 2 * room or y1 - y0 <= 2 * room:
        return []
    xs = np.linspace(x0 + room, x1 - room, SPIRAL_CENTRES_PER_SIDE)
    ys = np.linspace(y0 + room, y1 - room, SPIRAL_CENTRES_PER_SIDE)
    return [np.array([x, y]) for x in xs for y in ys]


def _tangent_angle(point: np.ndarray, centre: np.ndarray, radius_m: float, direction: float, leaving: bool) -> float | None:
    """The angle on the circle where a line from ``point`` touches it, turning ``direction`` (+1 left)."""
    offset = point - centre
    distance = float(np.hypot(*offset))
    if distance <= radius_m * 1.01:
        return None
    spread = math.acos(radius_m / distance)
    base = math.atan2(offset[1], offset[0])
    # arriving on a left (counter-clockwise) turn the tangent point lies counter-clockwise of the point's
    # bearing from the centre, leaving it clockwise (the motion along the line and the circle agree)
    sign = direction if not leaving else -direction
    return base + sign * spread


def _spiral_through(problem, centre: np.ndarray, radius_m: float, direction: float, target_m: float) -> np.ndarray | None:
    start, goal = np.asarray(problem.start_m, float), np.asarray(problem.goal_m, float)
    entry = _tangent_angle(start[:2], centre, radius_m, direction, leaving=False)
    exit_ = _tangent_angle(goal[:2], centre, radius_m, direction, leaving=True)
    if entry is None or exit_ is None:
        return None
    p_in = centre + radius_m * np.array([math.cos(entry), math.sin(entry)])
    p_out = centre + radius_m * np.array([math.cos(exit_), math.sin(exit_)])
    legs_m = float(np.hypot(*(p_in - start[:2])) + np.hypot(*(goal[:2] - p_out)))
    sweep = ((exit_ - entry) * direction) % (2.0 * math.pi)
    while legs_m + sweep * radius_m < target_m:
        sweep += 2.0 * math.pi
    angles = entry + direction * np.linspace(0.0, sweep, max(8, int(math.ceil(sweep / (math.pi / 16)))))
    arc = centre + radius_m * np.column_stack([np.cos(angles), np.sin(angles)])
    xy = np.vstack([start[:2], arc, goal[:2]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(xy, axis=0).T))])
    z = start[2] + (goal[2] - start[2]) * s / s[-1]
    return np.column_stack([xy, z])


def _clearance_score(points: np.ndarray, problem) -> float:
    """The least height of the spiral above the planned clearance (negative: it would dip below it)."""
    step = max(5.0, 0.02 * float(cumulative_arc_length(points)[-1]) / 10)
    s = cumulative_arc_length(points)
    at = np.linspace(0.0, s[-1], max(20, int(s[-1] / step)))
    dense = np.column_stack([np.interp(at, s, points[:, i]) for i in range(3)])
    return float(np.min(dense[:, 2] - problem.terrain.height(dense[:, 0], dense[:, 1])) - problem.planned_clearance_m)
