"""A plain, scalar version of the paper's fitness, written for clarity, not speed.

It rebuilds the spline with :class:`scipy.interpolate.CubicSpline` for one path and loops over the
samples with :mod:`math`, implementing the same reading of §1.2 as :mod:`planners.fitness`. Tests
use it as an oracle for the vectorized fitness, and ``bench/`` as the slow reference.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.interpolate import CubicSpline

from flightworthy.protocols import Terrain
from planners.fitness import PAPER_KAPPA_MAX, PAPER_THETA_MAX_RAD


def oracle_terms(
    x,
    start_m,
    goal_m,
    terrain: Terrain,
    *,
    inner_waypoints: int = 4,
    samples: int = 100,
    kappa_max: float = PAPER_KAPPA_MAX,
    theta_max_rad: float = PAPER_THETA_MAX_RAD,
    curvature_reading: str = "running_total_squared",
) -> dict[str, float]:
    """Fitness terms of one decision vector ``x`` (3k,), as a dict with ``total`` included."""
    waypoints = [list(start_m)] + [list(x[3 * j : 3 * j + 3]) for j in range(inner_waypoints)] + [list(goal_m)]
    knots = [j / (inner_waypoints + 1) for j in range(inner_waypoints + 2)]
    spline = CubicSpline(knots, waypoints, bc_type="not-a-knot")
    params = [i / (samples - 1) for i in range(samples)]
    points = [list(map(float, spline(u))) for u in params]
    velocities = [list(map(float, spline(u, 1))) for u in params]
    accelerations = [list(map(float, spline(u, 2))) for u in params]

    length = 0.0
    for i in range(samples - 1):
        length += math.dist(points[i], points[i + 1])

    curvature_cost = 0.0
    running = 0.0
    for t in range(1, samples - 1):
        kappa = _curvature(velocities[t], accelerations[t])
        if kappa > kappa_max:
            increment = 1000.0 * (kappa - kappa_max) ** 3
        else:
            increment = 50.0 * (kappa / kappa_max) ** 2
        running += increment
        if curvature_reading == "running_total_squared":
            curvature_cost += running**2
        elif curvature_reading == "accumulated":
            curvature_cost = running
        else:  # "per_sample_squared"
            curvature_cost += increment**2

    climb_cost = 0.0
    for i in range(samples - 1):
        dx, dy, dz = (points[i + 1][c] - points[i][c] for c in range(3))
        h = math.sqrt(dx * dx + dy * dy)
        if h > 0:
            theta = math.atan(abs(dz) / h)
            if theta > theta_max_rad:
                climb_cost += (theta - theta_max_rad) ** 2
        elif dz != 0 and theta_max_rad < math.pi / 2:
            climb_cost += 1000.0

    collision_cost = 0.0
    for p in points:
        if p[2] < float(terrain.height(p[0], p[1])):
            collision_cost = 1000.0 * (1.0 + length / 1000.0)
            break

    total = length + curvature_cost + climb_cost + collision_cost
    return {
        "total": total,
        "length": length,
        "curvature": curvature_cost,
        "climb": climb_cost,
        "collision": collision_cost,
    }


def _curvature(v: list[float], a: list[float]) -> float:
    cx = v[1] * a[2] - v[2] * a[1]
    cy = v[2] * a[0] - v[0] * a[2]
    cz = v[0] * a[1] - v[1] * a[0]
    speed = math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2)
    if speed == 0:
        return math.inf
    return math.sqrt(cx * cx + cy * cy + cz * cz) / speed**3


def oracle_population(X: np.ndarray, start_m, goal_m, terrain: Terrain, **options) -> np.ndarray:
    """Totals of a population, one path at a time."""
    return np.array([oracle_terms(x, start_m, goal_m, terrain, **options)["total"] for x in np.atleast_2d(X)])
