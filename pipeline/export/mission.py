"""A planned path as an autopilot mission: waypoints chosen by the path's own bends, and that mission checked.

* :func:`mission_waypoints` -- the fewest-points polyline whose straight legs stay within
  ``tolerance_m`` (3-D) of the planned path: Ramer-Douglas-Peucker simplification of the path's
  samples (Douglas & Peucker 1973, "Algorithms for the reduction of the number of points required
  to represent a digitized line or its caricature", doi:10.3138/FM57-6770-U75U-7727). It keeps a
  sample wherever the path bends away from the chord by more than the tolerance, so waypoints
  fall densely in tight turns and sparsely on straight stretches (densification by curvature).
* :func:`flyby_path` -- what a fixed-wing autopilot flies through those waypoints: straight legs
  joined by fly-by turns at the airframe's minimum turn radius (an arc tangent to both legs, as
  PX4's and ArduPilot's L1 / NPFG guidance fly a waypoint they do not have to pass; Beard &
  McLain, *Small Unmanned Aircraft*, Princeton 2012, §11.2, "fillet" paths). Altitude changes
  linearly with horizontal distance along each leg.
* :func:`check_mission` -- that path through the project's checker (terrain clearance, climb,
  descent, curvature against the judging limits), each violation said in words at its waypoint,
  e.g. "this mission cuts the corner at waypoint 7 to 12 m above ground" (on a fly-by arc) or
  "this mission's leg to waypoint 3 comes to 4 m into the ground" (on a straight leg).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flightworthy.protocols import Terrain
from pipeline.export.formats import DEFAULT_TOLERANCE_M
from pipeline.flyability.checker import FLOWN_TOLERANCE, CheckResult, check
from pipeline.flyability.trajectory import plan_deviation_m, trajectory_from_path

ARC_STEP_RAD = math.radians(5.0)  # sampling of the fly-by arcs
LEG_STEP_M = 20.0  # sampling of the straight legs (the clearance check needs the terrain between waypoints)


@dataclass(frozen=True)
class MissionCheck:
    """The exported mission judged: waypoints (ENU, m), the fly-by path and what the checker found.

    ``deviation_max_m`` is the largest distance of the fly-by path from the planned path (the
    corners an autopilot cuts); ``messages`` one sentence per violation, naming its waypoint.
    """

    waypoints_m: np.ndarray
    tolerance_m: float
    turn_radius_m: float
    path_m: np.ndarray
    result: CheckResult
    deviation_max_m: float
    messages: tuple[str, ...]

    @property
    def ok(self) -> bool:
        return not self.result.sustained

    def to_dict(self) -> dict:
        return {
            "waypoints": len(self.waypoints_m), "leg_tolerance_m": self.tolerance_m,
            "turn_radius_m": self.turn_radius_m, "turns": "fly-by arcs at the airframe's minimum turn radius",
            "deviation_from_plan_max_m": self.deviation_max_m, "min_clearance_m": self.result.min_clearance_m,
            "keeps_limits": self.ok, "messages": list(self.messages),
        }


def mission_waypoints(samples_m, tolerance_m: float = DEFAULT_TOLERANCE_M) -> np.ndarray:
    """The planned path's samples reduced to waypoints whose legs stay within ``tolerance_m`` of it."""
    points = np.asarray(samples_m, dtype=float)
    if not tolerance_m > 0:
        raise ValueError(f"tolerance_m must be positive, got {tolerance_m}")
    keep = np.zeros(len(points), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(points) - 1)]
    while stack:  # iterative: a long path must not hit the recursion limit
        i, j = stack.pop()
        if j - i < 2:
            continue
        distance = _distance_to_segment(points[i + 1:j], points[i], points[j])
        k = int(np.argmax(distance))
        if distance[k] > tolerance_m:
            keep[i + 1 + k] = True
            stack.extend([(i, i + 1 + k), (i + 1 + k, j)])
    return points[keep]


def _distance_to_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ab = b - a
    length2 = float(ab @ ab)
    u = np.zeros(len(p)) if length2 == 0 else np.clip((p - a) @ ab / length2, 0.0, 1.0)
    return np.linalg.norm(p - (a + u[:, None] * ab), axis=1)


def flyby_path(waypoints_m, turn_radius_m: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Samples of the fly-by path and their derivatives with respect to horizontal arc length.

    Returns ``(position_m, d1, d2, waypoint_index)``: ``d1 = (tx, ty, dz/dh)``, ``d2`` the
    horizontal curvature vector on arcs (zero on legs), and for each sample the index of the
    waypoint whose turn (or the leg into which) it belongs to. Where the turns at both ends of a
    leg would need more than the leg, both are tightened in proportion (the checker then reports
    the curvature: the waypoints are too close for the airframe).
    """
    w = np.asarray(waypoints_m, dtype=float)
    horizontal = np.linalg.norm(np.diff(w[:, :2], axis=0), axis=1)
    turns = np.array([_turn_rad(w, k) for k in range(1, len(w) - 1)])
    reach = _tangent_lengths(turns, horizontal, turn_radius_m)
    corners = [_corner(w, k, turns[k - 1], reach[k - 1]) for k in range(1, len(w) - 1)]
    pieces, start = [], w[0, :2]
    for k in range(len(w) - 1):
        end = corners[k][0] if k < len(corners) else w[-1, :2]
        pieces.append(("leg", start, end, k + 1))
        if k < len(corners):
            pieces.append(("arc", *corners[k], k + 1))
            start = corners[k][3]
    return _sampled(pieces, w, horizontal)


def _turn_rad(w: np.ndarray, k: int) -> float:
    """Signed heading change at waypoint ``k`` (left positive)."""
    into, out = _unit(w[k, :2] - w[k - 1, :2]), _unit(w[k + 1, :2] - w[k, :2])
    return math.atan2(into[0] * out[1] - into[1] * out[0], float(into @ out))


def _tangent_lengths(turns: np.ndarray, horizontal: np.ndarray, radius_m: float) -> np.ndarray:
    """How far before and after each waypoint its turn starts and ends: ``R tan(|turn| / 2)``, scaled
    down where the two turns at a leg's ends would overlap on it (a tighter turn, then reported)."""
    need = radius_m * np.tan(np.abs(turns) / 2.0)
    ends = np.concatenate([[0.0], need, [0.0]])  # the path's ends turn nowhere
    share = np.minimum(1.0, horizontal / np.maximum(ends[:-1] + ends[1:], 1e-12))  # per leg
    return need * np.minimum(share[:-1], share[1:])


def _corner(w: np.ndarray, k: int, turn: float, reach: float):
    """Tangent points and arc of the fly-by turn at waypoint ``k``: (entry, centre, radius, exit, sweep)."""
    p, into, out = w[k, :2], _unit(w[k, :2] - w[k - 1, :2]), _unit(w[k + 1, :2] - w[k, :2])
    if abs(turn) < 1e-9 or reach <= 0.0:
        return p, p, 0.0, p, 0.0
    radius = reach / math.tan(abs(turn) / 2.0)
    entry, exit_ = p - into * reach, p + out * reach
    left = np.array([-into[1], into[0]]) * math.copysign(1.0, turn)
    return entry, entry + left * radius, radius, exit_, turn


def _unit(v: np.ndarray) -> np.ndarray:
    norm = float(np.linalg.norm(v))
    return v / norm if norm > 0 else np.array([1.0, 0.0])


def _sampled(pieces, w: np.ndarray, horizontal: np.ndarray):
    xy, d1, d2, owner = [], [], [], []
    for piece in pieces:
        if piece[0] == "leg":
            _, a, b, k = piece
            n = max(2, int(math.ceil(np.linalg.norm(b - a) / LEG_STEP_M)) + 1)
            u = np.linspace(0.0, 1.0, n)[:, None]
            xy.append(a + u * (b - a))
            tangent = np.broadcast_to(_unit(b - a), (n, 2))
            d1.append(tangent)
            d2.append(np.zeros((n, 2)))
        else:
            _, entry, centre, radius, exit_, turn, k = piece
            if radius == 0.0:
                continue
            n = max(3, int(math.ceil(abs(turn) / ARC_STEP_RAD)) + 1)
            start = math.atan2(entry[1] - centre[1], entry[0] - centre[0])
            phi = start + np.linspace(0.0, turn, n)
            radial = np.column_stack([np.cos(phi), np.sin(phi)])
            xy.append(centre + radius * radial)
            sign = math.copysign(1.0, turn)
            d1.append(sign * np.column_stack([-radial[:, 1], radial[:, 0]]))
            d2.append(-radial / radius)
        owner.append(np.full(n, k))
    xy, d1, d2, owner = np.vstack(xy), np.vstack(d1), np.vstack(d2), np.concatenate(owner)
    z, slope = _altitude(xy, w, horizontal)
    keep = np.concatenate([[True], np.linalg.norm(np.diff(xy, axis=0), axis=1) > 1e-9])
    position = np.column_stack([xy, z])[keep]
    first = np.column_stack([d1, slope])[keep]
    second = np.column_stack([d2, np.zeros(len(d2))])[keep]
    return position, first, second, owner[keep]


def _altitude(xy: np.ndarray, w: np.ndarray, horizontal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Altitude linear in horizontal distance between waypoints, mapped by the nearest leg's progress."""
    h = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(xy, axis=0), axis=1))])
    h_waypoints = np.concatenate([[0.0], np.cumsum(horizontal)]) * (h[-1] / max(horizontal.sum(), 1e-12))
    z = np.interp(h, h_waypoints, w[:, 2])
    leg = np.clip(np.searchsorted(h_waypoints, h, side="right") - 1, 0, len(w) - 2)
    rise = np.diff(w[:, 2]) / np.maximum(np.diff(h_waypoints), 1e-12)
    return z, rise[leg]


def check_mission(waypoints_m, terrain: Terrain, limits, *, planned_m=None, speed_mps: float,
                  tolerance_m: float = DEFAULT_TOLERANCE_M, min_duration_s: float = 1.0) -> MissionCheck:
    """Fly the mission's fly-by path through the checker against ``terrain`` and ``limits``."""
    waypoints = np.asarray(waypoints_m, dtype=float)
    radius = 1.0 / limits.max_curvature_per_m if limits.max_curvature_per_m > 0 else 0.0
    position, d1, d2, owner = flyby_path(waypoints, radius)
    trajectory = trajectory_from_path(position, speed_mps, d1_m=d1, d2_m=d2)
    result = check(trajectory, limits, terrain, source="planned", min_duration_s=min_duration_s,
                   tolerance=FLOWN_TOLERANCE)
    deviation = 0.0
    if planned_m is not None:
        lateral, vertical = plan_deviation_m(position, np.asarray(planned_m, dtype=float))
        deviation = float(np.max(np.hypot(lateral, vertical)))
    on_arc = np.linalg.norm(d2[:, :2], axis=1) > 0
    messages = tuple(_message(v, owner, on_arc) for v in result.sustained)
    return MissionCheck(waypoints, float(tolerance_m), radius, position, result, deviation, messages)


def _message(violation, owner: np.ndarray, on_arc: np.ndarray) -> str:
    """One sentence, at the waypoint of the violation's first sample (its turn, or the leg into it)."""
    i = min(violation.i_start, len(owner) - 1)
    at = int(owner[i])
    if violation.kind == "clearance":
        worst = violation.worst
        height = f"{worst:.0f} m above ground" if worst >= 0 else f"{-worst:.0f} m into the ground"
        where = f" cuts the corner at waypoint {at}" if on_arc[i:violation.i_end + 1].any() else f"'s leg to waypoint {at} comes"
        return f"this mission{where} to {height} (at least {violation.limit:.0f} m needed)"
    unit = violation.unit
    worst, limit = violation.worst, violation.limit
    if unit == "rad":
        worst, limit, unit = math.degrees(worst), math.degrees(limit), "deg"
    return f"this mission breaks the {violation.kind} limit near waypoint {at}: {worst:.3g} {unit} (limit {limit:.3g} {unit})"
