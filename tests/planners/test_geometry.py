"""Path geometry by construction: lines, circles, helices, and invariance under rigid motions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from planners.geometry import (
    arc_length,
    clearance,
    cumulative_arc_length,
    curvature,
    segment_climb_angles,
    segment_lengths,
    velocity_climb_angles,
)
from planners.path import SplineBasis
from planners.terrain import GaussianPeaksTerrain


def _sample(basis: SplineBasis, waypoints: np.ndarray):
    """Samples of one path through ``waypoints`` (start, inner..., goal)."""
    s = basis.sample(waypoints[1:-1].ravel()[None], waypoints[0], waypoints[-1])
    return s.points_m[0], s.d1_m[0], s.d2_m[0]


def test_straight_path_has_zero_curvature_and_length_equal_to_distance():
    start, goal = np.array([5.0, 5.0, 10.0]), np.array([95.0, 80.0, 60.0])
    # evenly spaced waypoints on the segment: the spline reproduces the line and its parametrization
    fractions = np.linspace(0.0, 1.0, 6)
    waypoints = start + fractions[:, None] * (goal - start)
    points, d1, d2 = _sample(SplineBasis(4, 100), waypoints)
    assert np.all(curvature(d1, d2) < 1e-12)
    assert arc_length(points) == pytest.approx(np.linalg.norm(goal - start), rel=1e-12)
    np.testing.assert_allclose(segment_climb_angles(points), math.atan2(50.0, math.hypot(90.0, 75.0)), atol=1e-12)


def test_collinear_uneven_waypoints_still_give_zero_curvature():
    # Unevenly spaced waypoints on a line: the spline stays on the line (zero curvature wherever it
    # moves) but may run back and forth along it, so its length is at least the distance.
    rng = np.random.default_rng(0)
    start, goal = np.array([5.0, 5.0, 10.0]), np.array([95.0, 80.0, 60.0])
    fractions = np.sort(rng.uniform(0.05, 0.95, 4))
    waypoints = np.vstack([start, start + fractions[:, None] * (goal - start), goal])
    points, d1, d2 = _sample(SplineBasis(4, 100), waypoints)
    speed = np.linalg.norm(d1, axis=1)
    kappa = curvature(d1, d2)[speed > 1e-6 * speed.max()]
    assert np.all(kappa * np.linalg.norm(goal - start) < 1e-6)
    assert arc_length(points) >= np.linalg.norm(goal - start) - 1e-9


def _circle_curvature_error(radius_m: float, inner: int) -> float:
    """Largest relative curvature error of the spline through points on 3/4 of a circle, middle 60 %."""
    theta = np.linspace(0.0, 1.5 * np.pi, inner + 2)
    waypoints = np.stack([radius_m * np.cos(theta) + 40.0, radius_m * np.sin(theta) - 7.0, np.full_like(theta, 30.0)], axis=1)
    _, d1, d2 = _sample(SplineBasis(inner, 200), waypoints)
    middle = curvature(d1, d2)[40:160]
    return float(np.max(np.abs(middle * radius_m - 1.0)))


def test_circle_sampled_by_the_spline_has_curvature_one_over_radius():
    # The spline through points on a circle is not a circle: 4 inner waypoints over 270 deg are
    # within 15 % of 1/R away from the ends, 12 within 2 %, and the error falls as waypoints are added.
    errors = [_circle_curvature_error(50.0, k) for k in (4, 6, 8, 12, 16)]
    assert errors[0] < 0.15
    assert errors[3] < 0.02
    assert all(later < earlier for earlier, later in zip(errors, errors[1:]))
    # curvature scales as 1/R: the same shape at another radius has the same relative error
    assert _circle_curvature_error(500.0, 8) == pytest.approx(errors[2], rel=1e-9)


def test_helix_has_constant_climb_angle_and_curvature():
    radius, pitch = 30.0, 4.0  # z rises by `pitch` per radian
    t = np.linspace(0.0, 4 * np.pi, 400)
    points = np.stack([radius * np.cos(t), radius * np.sin(t), pitch * t], axis=1)
    velocity = np.stack([-radius * np.sin(t), radius * np.cos(t), np.full_like(t, pitch)], axis=1)
    accel = np.stack([-radius * np.cos(t), -radius * np.sin(t), np.zeros_like(t)], axis=1)
    np.testing.assert_allclose(velocity_climb_angles(velocity), math.atan2(pitch, radius), atol=1e-12)
    np.testing.assert_allclose(curvature(velocity, accel), radius / (radius**2 + pitch**2), rtol=1e-12)
    # chords of a uniformly sampled helix all climb at the same angle (steeper than the helix: chord < arc)
    chord = segment_climb_angles(points)
    np.testing.assert_allclose(chord, chord[0], atol=1e-12)
    dt = t[1] - t[0]
    assert chord[0] == pytest.approx(math.atan2(pitch * dt, 2 * radius * math.sin(dt / 2)), abs=1e-12)


def test_helix_through_the_spline_climbs_at_a_near_constant_angle():
    radius, pitch = 40.0, 3.0
    theta = np.linspace(0.0, 3 * np.pi, 14)
    waypoints = np.stack([radius * np.cos(theta), radius * np.sin(theta), pitch * theta], axis=1)
    _, d1, _ = _sample(SplineBasis(12, 300), waypoints)
    gamma = velocity_climb_angles(d1)[60:240]
    assert np.all(np.abs(gamma - math.atan2(pitch, radius)) < 0.01 * math.atan2(pitch, radius) + 1e-3)


def test_lengths_cumulative_and_climb_signs():
    points = np.array([[0.0, 0.0, 0.0], [3.0, 4.0, 0.0], [3.0, 4.0, 2.0], [6.0, 8.0, -3.0]])
    np.testing.assert_allclose(segment_lengths(points), [5.0, 2.0, math.sqrt(50.0)])
    np.testing.assert_allclose(cumulative_arc_length(points), [0.0, 5.0, 7.0, 7.0 + math.sqrt(50.0)])
    np.testing.assert_allclose(segment_climb_angles(points), [0.0, math.pi / 2, -math.pi / 4])
    # batch axes pass through
    assert arc_length(np.stack([points, 2 * points])).tolist() == pytest.approx([7 + math.sqrt(50), 14 + 2 * math.sqrt(50)])


def test_curvature_of_a_cusp_is_infinite():
    assert curvature(np.zeros((1, 3)), np.ones((1, 3)))[0] == math.inf


def test_clearance_is_height_above_terrain():
    terrain = GaussianPeaksTerrain((100.0, 100.0), np.array([[50.0, 50.0, 40.0, 10.0, 10.0]]))
    points = np.array([[50.0, 50.0, 45.0], [50.0, 50.0, 30.0], [0.0, 0.0, 5.0]])
    np.testing.assert_allclose(clearance(points, terrain), [5.0, -10.0, 5.0 - 40.0 * math.exp(-50.0)])


finite = st.floats(min_value=-500.0, max_value=500.0, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(
    seed=st.integers(min_value=0, max_value=2**32 - 1),
    shift=st.tuples(finite, finite, finite),
    angle=st.floats(min_value=-math.pi, max_value=math.pi),
)
def test_curvature_length_and_climb_invariant_under_translation_and_rotation_about_z(seed, shift, angle):
    rng = np.random.default_rng(seed)
    waypoints = rng.uniform([0, 0, 0], [100, 100, 50], size=(6, 3))
    c, s = math.cos(angle), math.sin(angle)
    rotation = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    moved = waypoints @ rotation.T + np.asarray(shift)
    basis = SplineBasis(4, 60)
    p0, v0, a0 = _sample(basis, waypoints)
    p1, v1, a1 = _sample(basis, moved)
    np.testing.assert_allclose(arc_length(p1), arc_length(p0), rtol=1e-9)
    np.testing.assert_allclose(curvature(v1, a1), curvature(v0, a0), rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(segment_climb_angles(p1), segment_climb_angles(p0), atol=1e-7)
