"""The wind triangle (flightworthy/wind.py): known answers for head, tail and cross winds, the climb through the
air a ground gradient needs, the numpy and CasADi forms against the scalar one, and the planners' climb through
the air (planners.wind) the same triangle."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from flightworthy.wind import air_flight_path_rad, air_velocity, crab_course_rad

EAST = (1.0, 0.0, 0.0)


def test_a_headwind_and_a_tailwind_change_the_ground_speed_not_the_course():
    head = air_velocity(EAST, 25.0, (-10.0, 0.0, 0.0))
    tail = air_velocity(EAST, 25.0, (10.0, 0.0, 0.0))
    assert (head.ground_speed_mps, tail.ground_speed_mps) == pytest.approx((15.0, 35.0))
    assert (head.course_rad, tail.course_rad) == pytest.approx((0.0, 0.0), abs=1e-12)
    assert (head.flight_path_rad, tail.flight_path_rad) == pytest.approx((0.0, 0.0), abs=1e-12)


def test_a_crosswind_is_met_by_the_crab_angle_asin_w_over_v():
    air = air_velocity(EAST, 25.0, (0.0, 10.0, 0.0))  # blowing to the north, from the left of an eastbound track
    assert air.course_rad == pytest.approx(-math.asin(10.0 / 25.0))  # heads right of the track, into the wind
    assert air.ground_speed_mps == pytest.approx(math.sqrt(25.0**2 - 10.0**2))
    assert crab_course_rad(EAST, 25.0, 0.0, (0.0, 10.0, 0.0)) == pytest.approx(air.course_rad)


@pytest.mark.parametrize("from_deg", [0.0, 45.0, 90.0, 135.0, 180.0, 225.0, 270.0, 315.0])
def test_air_velocity_plus_wind_points_along_the_climbing_direction(from_deg):
    gamma_path = math.radians(6.0)
    tangent = np.array([math.cos(gamma_path) * math.cos(0.3), math.cos(gamma_path) * math.sin(0.3), math.sin(gamma_path)])
    wind = np.array([-8.0 * math.sin(math.radians(from_deg)), -8.0 * math.cos(math.radians(from_deg)), 0.0])
    air = air_velocity(tangent, 25.0, wind)
    a = 25.0 * np.array([math.cos(air.flight_path_rad) * math.cos(air.course_rad),
                         math.cos(air.flight_path_rad) * math.sin(air.course_rad), math.sin(air.flight_path_rad)])
    np.testing.assert_allclose(a + wind, air.ground_speed_mps * tangent, atol=1e-9)
    assert crab_course_rad(tangent, 25.0, air.flight_path_rad, wind) == pytest.approx(air.course_rad, abs=1e-12)


def test_a_tailwind_needs_a_steeper_climb_through_the_air_for_the_same_gradient():
    tangent = (math.cos(math.radians(5.0)), 0.0, math.sin(math.radians(5.0)))
    calm = air_velocity(tangent, 25.0, (0.0, 0.0, 0.0)).flight_path_rad
    tail = air_velocity(tangent, 25.0, (10.0, 0.0, 0.0)).flight_path_rad
    head = air_velocity(tangent, 25.0, (-10.0, 0.0, 0.0)).flight_path_rad
    assert calm == pytest.approx(math.radians(5.0))
    assert head < calm < tail
    # downwind the ground speed is about V + W: the climb rate must grow with it
    assert math.sin(tail) * 25.0 == pytest.approx(math.tan(math.radians(5.0)) * (25.0 * math.cos(tail) + 10.0))


def test_no_air_velocity_flies_against_a_wind_stronger_than_the_airspeed():
    assert air_velocity(EAST, 10.0, (-12.0, 0.0, 0.0)) is None
    assert air_velocity(EAST, 10.0, (0.0, 12.0, 0.0)) is None


def test_the_array_and_casadi_climb_angles_are_the_scalar_ones():
    rng = np.random.default_rng(7)
    gamma = rng.uniform(-0.2, 0.2, 20)
    course = rng.uniform(-math.pi, math.pi, 20)
    tangents = np.stack([np.cos(gamma) * np.cos(course), np.cos(gamma) * np.sin(course), np.sin(gamma)], axis=1)
    wind = np.array([6.0, -5.0, 0.0])
    expected = [air_velocity(t, 22.0, wind).flight_path_rad for t in tangents]
    np.testing.assert_allclose(air_flight_path_rad(tangents, 22.0, wind), expected, atol=1e-12)
    t, v, w = ca.SX.sym("t", 3), ca.SX.sym("v"), ca.SX.sym("w", 3)
    f = ca.Function("gamma", [t, v, w], [air_flight_path_rad(t, v, w, m=ca)])
    np.testing.assert_allclose([float(f(row, 22.0, wind)) for row in tangents], expected, atol=1e-12)


def test_the_planners_climb_through_the_air_is_the_same_triangle():
    from planners.wind import air_climb_rad, ground_speed_mps

    rng = np.random.default_rng(3)
    gamma, course = rng.uniform(-0.25, 0.25, 50), rng.uniform(-math.pi, math.pi, 50)
    tangents = np.stack([np.cos(gamma) * np.cos(course), np.cos(gamma) * np.sin(course), np.sin(gamma)], axis=1)
    wind = np.array([-7.0, 4.0, 0.0])
    np.testing.assert_allclose(air_climb_rad(tangents, wind, 25.0), air_flight_path_rad(tangents, 25.0, wind), atol=1e-15)
    np.testing.assert_allclose(ground_speed_mps(tangents, wind, 25.0),
                               [air_velocity(t, 25.0, wind).ground_speed_mps for t in tangents], rtol=1e-12)
