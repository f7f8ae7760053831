"""planners.wind: the ground-track limits that keep the air-relative ones on every course."""

from __future__ import annotations

import numpy as np
import pytest

from planners.wind import air_climb_rad, air_curvature_per_m, ground_track_limits

AIRSPEED_MPS = 25.0
KAPPA_MAX, CLIMB_MAX, DESCENT_MAX = 1.0 / 110.0, np.radians(9.0), np.radians(7.0)


@pytest.mark.parametrize("wind_mps", [(0.0, 0.0, 0.0), (10.0, 0.0, 0.0), (-3.0, 8.0, 0.0), (0.0, -15.0, 0.0)])
def test_a_circle_at_the_ground_limit_keeps_the_air_curvature_on_every_course(wind_mps):
    kappa_g, _, _ = ground_track_limits(KAPPA_MAX, CLIMB_MAX, DESCENT_MAX, wind_mps, AIRSPEED_MPS)
    radius_m = 1.0 / kappa_g
    u = np.linspace(0.0, 2.0 * np.pi, 721)
    v = np.column_stack([-radius_m * np.sin(u), radius_m * np.cos(u), np.zeros_like(u)])
    a = np.column_stack([-radius_m * np.cos(u), -radius_m * np.sin(u), np.zeros_like(u)])
    kappa_air = air_curvature_per_m(v, a, wind_mps, AIRSPEED_MPS)
    assert kappa_air.max() <= KAPPA_MAX * (1 + 1e-9)
    assert kappa_air.max() >= 0.97 * KAPPA_MAX  # downwind it needs the whole limit: not needlessly wide


@pytest.mark.parametrize("wind_mps", [(10.0, 0.0, 0.0), (-3.0, 8.0, 0.0)])
def test_straight_climbs_and_descents_at_the_ground_gradient_keep_the_air_limits_on_every_course(wind_mps):
    _, climb_g, descent_g = ground_track_limits(KAPPA_MAX, CLIMB_MAX, DESCENT_MAX, wind_mps, AIRSPEED_MPS)
    course = np.linspace(0.0, 2.0 * np.pi, 361)
    for slope, limit in ((np.tan(climb_g), CLIMB_MAX), (-np.tan(descent_g), -DESCENT_MAX)):
        v = np.column_stack([np.cos(course), np.sin(course), np.full_like(course, slope)])
        gamma_air = air_climb_rad(v, wind_mps, AIRSPEED_MPS)
        worst = gamma_air.max() if limit > 0 else gamma_air.min()
        assert abs(worst) <= abs(limit) * (1 + 1e-9)
        assert abs(worst) >= (1 - 1e-4) * abs(limit)  # the tailwind course uses the whole limit


def test_calm_air_leaves_the_limits_as_they_are():
    assert ground_track_limits(KAPPA_MAX, CLIMB_MAX, DESCENT_MAX, (0.0, 0.0, 0.0), AIRSPEED_MPS) == (KAPPA_MAX, CLIMB_MAX, DESCENT_MAX)
