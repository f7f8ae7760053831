"""The checker (pipeline/flyability/checker.py) on trajectories whose answers are known by construction, and on
planned paths against the paper-mode fitness.

Circle (curvature 1/R), helix (constant climb angle and curvature r / (r^2 + b^2)), a level flight
into rising terrain (strike time known), a straight line with turbulence-sized noise (no curvature
violation), and synthetic climb profiles whose violation intervals are known sample by sample.

On the built-in ``paper`` terrain, random paths: a path whose PaperFitness has no collision term has no
clearance violation at zero clearance, and a path with a collision term has one; the checker's curvature
on a planned path is the fitness's analytic spline curvature.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.flyability.checker import check, runs
from pipeline.flyability.limits import PAPER_LIMITS, Limits
from pipeline.flyability.report import planned_from
from pipeline.flyability.trajectory import Trajectory, planned_trajectory, trajectory_from_path
from planners.fitness import PaperFitness
from planners.geometry import curvature
from planners.path import SplineBasis

LOG_DT_S = 0.05  # flight logs are written at 20 Hz
SPEED_MPS = 20.0  # of the planned paths


class PlaneTerrain:
    """z = z0 + slope * x: flat (slope 0) or a ramp."""

    def __init__(self, z0_m: float = 0.0, slope: float = 0.0):
        self.z0_m, self.slope = z0_m, slope

    def height(self, x_m, y_m):
        x, y = np.broadcast_arrays(np.asarray(x_m, float), np.asarray(y_m, float))
        return self.z0_m + self.slope * x


def limits(kappa=0.01, climb_deg=10.0, descent_deg=10.0, clearance_m=0.0) -> Limits:
    return Limits("aircraft", kappa, math.radians(climb_deg), math.radians(descent_deg), clearance_m)


def circle(radius_m, speed_mps, duration_s, *, with_velocity=True):
    t = np.arange(0.0, duration_s, LOG_DT_S)
    w = speed_mps / radius_m
    p = np.column_stack([radius_m * np.cos(w * t), radius_m * np.sin(w * t), np.full_like(t, 300.0)])
    v = np.column_stack([-speed_mps * np.sin(w * t), speed_mps * np.cos(w * t), np.zeros_like(t)])
    return Trajectory(t, p, v if with_velocity else None)


def helix(radius_m, speed_h_mps, vz_mps, duration_s):
    t = np.arange(0.0, duration_s, LOG_DT_S)
    w = speed_h_mps / radius_m
    p = np.column_stack([radius_m * np.cos(w * t), radius_m * np.sin(w * t), 500.0 + vz_mps * t])
    v = np.column_stack([-speed_h_mps * np.sin(w * t), speed_h_mps * np.cos(w * t), np.full_like(t, vz_mps)])
    return Trajectory(t, p, v)


# ---------------------------------------------------------------------------------------- circle


@pytest.mark.parametrize("with_velocity", [True, False], ids=["logged-velocity", "positions-only"])
def test_circle_curvature_is_one_over_radius(with_velocity):
    radius, speed = 150.0, 25.0
    result = check(circle(radius, speed, 60.0, with_velocity=with_velocity), limits(), PlaneTerrain(), source="flown")
    kappa_r = result.curvature_per_m * radius
    interior = slice(40, -40)  # one window away from the ends, where the fit is centred
    # Centred-window bias ~ (omega h)^2 / 10 = 0.03 % here; the off-centre end fits a few times more.
    assert np.max(np.abs(kappa_r[interior] - 1.0)) < 0.005
    assert np.max(np.abs(kappa_r - 1.0)) < 0.03
    assert np.all(np.abs(result.climb_rad) < 1e-9)


def test_planned_circle_curvature_from_spline_is_exact():
    radius = 200.0
    phi = np.linspace(0.0, 1.5 * np.pi, 400)
    samples = np.column_stack([radius * np.cos(phi), radius * np.sin(phi), np.full_like(phi, 100.0)])
    trajectory = trajectory_from_path(samples, 30.0)
    result = check(trajectory, limits(), PlaneTerrain(), source="planned")
    assert result.derivative_method == "exact"
    assert np.allclose(result.curvature_per_m[2:-2] * radius, 1.0, atol=1e-4)
    assert trajectory.t_s[-1] == pytest.approx(1.5 * np.pi * radius / 30.0, rel=1e-4)


@pytest.mark.parametrize("ratio", [0.9, 0.98, 1.02, 1.1])
@pytest.mark.parametrize("with_velocity", [True, False], ids=["logged-velocity", "positions-only"])
def test_circle_flagged_exactly_when_curvature_exceeds_limit(ratio, with_velocity):
    radius = 150.0
    kappa_max = ratio / radius  # ratio < 1: 1/R > kappa_max
    result = check(circle(radius, 25.0, 40.0, with_velocity=with_velocity), limits(kappa=kappa_max),
                   PlaneTerrain(), source="flown")
    curvature = [v for v in result.violations if v.kind == "curvature"]
    if ratio < 1:
        assert len(curvature) == 1
        v = curvature[0]
        assert (v.i_start, v.i_end) == (0, len(result.t_s) - 1)
        assert v.sustained and v.worst > kappa_max and v.margin < 0
        assert v.limit == kappa_max
    else:
        assert curvature == []


# ---------------------------------------------------------------------------------------- helix


@pytest.mark.parametrize("vz_mps", [2.0, -3.0])
def test_helix_has_constant_climb_angle_and_curvature(vz_mps):
    radius, speed_h = 300.0, 24.0
    result = check(helix(radius, speed_h, vz_mps, 80.0), limits(), PlaneTerrain(), source="flown")
    gamma = math.atan2(vz_mps, speed_h)
    assert np.max(np.abs(result.climb_rad - gamma)) < 1e-6
    b = vz_mps / (speed_h / radius)  # z = b * phi
    kappa = radius / (radius**2 + b**2)
    assert np.max(np.abs(result.curvature_per_m[40:-40] / kappa - 1.0)) < 0.005


def test_helix_climb_and_descent_flagged_by_their_own_limits():
    speed_h = 24.0
    up = check(helix(300.0, speed_h, 4.0, 30.0), limits(climb_deg=8.0, descent_deg=12.0), PlaneTerrain())
    down = check(helix(300.0, speed_h, -4.0, 30.0), limits(climb_deg=8.0, descent_deg=12.0), PlaneTerrain())
    steep = math.atan2(4.0, speed_h)  # 9.5 deg: above the climb limit, below the descent limit
    assert [v.kind for v in up.violations] == ["climb"]
    assert up.violations[0].worst == pytest.approx(steep, abs=1e-6)
    assert up.violations[0].margin == pytest.approx(math.radians(8.0) - steep, abs=1e-6)
    assert down.violations == ()
    down_strict = check(helix(300.0, speed_h, -4.0, 30.0), limits(climb_deg=12.0, descent_deg=8.0), PlaneTerrain())
    assert [v.kind for v in down_strict.violations] == ["descent"]
    assert down_strict.violations[0].worst == pytest.approx(steep, abs=1e-6)  # magnitude, positive


# ---------------------------------------------------------------------------------- terrain strike


def test_level_flight_into_a_ramp_is_a_terrain_strike_at_the_right_time():
    speed, altitude, slope, floor = 25.0, 200.0, 0.1, 30.0
    t = np.arange(0.0, 100.0, LOG_DT_S)
    p = np.column_stack([speed * t, np.full_like(t, 50.0), np.full_like(t, altitude)])
    v = np.tile([speed, 0.0, 0.0], (len(t), 1))
    result = check(Trajectory(t, p, v), limits(clearance_m=floor), PlaneTerrain(0.0, slope), source="flown")
    # clearance = altitude - slope * V t: below the floor after (altitude - floor) / (slope V) = 68 s,
    # below ground after altitude / (slope V) = 80 s.
    t_floor = (altitude - floor) / (slope * speed)
    t_strike = altitude / (slope * speed)
    (violation,) = result.violations
    assert violation.kind == "clearance" and violation.terrain_strike
    assert t_floor < violation.t_start_s <= t_floor + LOG_DT_S + 1e-9
    assert t_strike < violation.terrain_strike_t_s <= t_strike + LOG_DT_S + 1e-9
    assert violation.t_end_s == pytest.approx(t[-1])
    assert violation.worst == pytest.approx(altitude - slope * speed * t[-1])
    assert result.first_terrain_strike_t_s == violation.terrain_strike_t_s
    assert result.min_clearance_m == pytest.approx(violation.worst)


def test_clearance_uses_the_trajectory_terrain_column_without_a_terrain_model():
    t = np.arange(0.0, 10.0, LOG_DT_S)
    p = np.column_stack([25.0 * t, 0 * t, np.full_like(t, 100.0)])
    ground = np.where(t > 5.0, 120.0, 0.0)
    result = check(Trajectory(t, p, terrain_m=ground), limits(), None, source="flown")
    (violation,) = result.violations
    assert violation.terrain_strike and violation.t_start_s == pytest.approx(t[t > 5.0][0])


# ------------------------------------------------------------------------------------------- noise


def straight_line(duration_s, speed_mps):
    t = np.arange(0.0, duration_s, LOG_DT_S)
    p = np.column_stack([speed_mps * t, np.zeros_like(t), np.full_like(t, 300.0)])
    v = np.tile([speed_mps, 0.0, 0.0], (len(t), 1))
    return t, p, v


def test_turbulence_sized_position_noise_gives_no_violation_on_a_straight_line():
    # 0.3 m (1 sigma) position noise on every axis at 20 Hz, no velocity column: what a simulator
    # without velocity output, or GPS-grade positions, would give. Limit: 100 m turn radius.
    rng = np.random.default_rng(12)
    t, p, _ = straight_line(300.0, 25.0)
    noisy = p + rng.normal(0.0, 0.3, p.shape)
    lim = limits(kappa=0.01, climb_deg=5.0, descent_deg=5.0)
    result = check(Trajectory(t, noisy), lim, PlaneTerrain(), source="flown")
    assert result.violations == ()
    assert result.extremes()["max_curvature_per_m"] < 0.3 * lim.max_curvature_per_m
    # The noise is not harmless: raw double differences would flag the straight line everywhere.
    d1 = (noisy[2:] - noisy[:-2]) / (2 * LOG_DT_S)
    d2 = (noisy[2:] - 2 * noisy[1:-1] + noisy[:-2]) / LOG_DT_S**2
    raw_kappa = np.linalg.norm(np.cross(d1, d2), axis=1) / np.linalg.norm(d1, axis=1) ** 3
    assert np.mean(raw_kappa > lim.max_curvature_per_m) > 0.5


def test_turbulence_sized_velocity_noise_gives_no_violation_on_a_straight_line():
    # Gust-sized velocity fluctuations: 0.5 m/s (1 sigma) white noise on each logged velocity
    # component at 20 Hz (moderate turbulence on a small UAV), positions consistent with it.
    rng = np.random.default_rng(13)
    t, p, v = straight_line(300.0, 25.0)
    v_noisy = v + rng.normal(0.0, 0.5, v.shape)
    p_noisy = p + np.cumsum(v_noisy - v, axis=0) * LOG_DT_S
    lim = limits(kappa=0.01, climb_deg=5.0, descent_deg=5.0)
    result = check(Trajectory(t, p_noisy, v_noisy), lim, PlaneTerrain(), source="flown")
    assert result.derivative_method == "savgol-velocity"
    assert result.violations == ()
    assert result.extremes()["max_curvature_per_m"] < 0.3 * lim.max_curvature_per_m


def test_non_uniform_sampling_is_resampled():
    rng = np.random.default_rng(4)
    t = np.cumsum(rng.uniform(0.03, 0.07, 1200))
    radius, speed = 150.0, 25.0
    w = speed / radius
    p = np.column_stack([radius * np.cos(w * t), radius * np.sin(w * t), np.full_like(t, 300.0)])
    v = np.column_stack([-speed * np.sin(w * t), speed * np.cos(w * t), np.zeros_like(t)])
    result = check(Trajectory(t, p, v), limits(), PlaneTerrain(), source="flown")
    assert np.max(np.abs(result.curvature_per_m[50:-50] * radius - 1.0)) < 0.01


# ------------------------------------------------------------------------------ interval merging


def climb_profile(mask: np.ndarray, peak_index: int, dt_s: float = LOG_DT_S):
    """A straight, exactly differentiated line climbing at 10 deg where ``mask`` is set (12 deg at
    ``peak_index``), 2 deg elsewhere."""
    n = len(mask)
    t = dt_s * np.arange(n)
    gamma = np.where(mask, math.radians(10.0), math.radians(2.0))
    gamma[peak_index] = math.radians(12.0)
    v = np.column_stack([25.0 * np.cos(gamma), np.zeros(n), 25.0 * np.sin(gamma)])
    p = np.column_stack([np.zeros(n), np.zeros(n), 100.0 + np.zeros(n)]) + np.cumsum(v, axis=0) * dt_s
    return Trajectory(t, p, v, acceleration_mps2=np.zeros((n, 3))), gamma


def test_intervals_and_sustained_split_are_exact():
    n = 200
    mask = np.zeros(n, dtype=bool)
    mask[0:1] = True  # first sample alone: 0 s, transient
    mask[5:25] = True  # 19 steps = 0.95 s: transient
    mask[40:61] = True  # 20 steps = 1.00 s: sustained (exactly the threshold)
    mask[70] = True
    mask[72:74] = True  # a one-sample gap splits runs
    mask[150:200] = True  # runs to the last sample
    trajectory, gamma = climb_profile(mask, peak_index=7)
    result = check(trajectory, limits(climb_deg=8.0), PlaneTerrain(), source="flown", min_duration_s=1.0)
    got = [(v.i_start, v.i_end, v.sustained) for v in result.violations]
    assert got == [(0, 0, False), (5, 24, False), (40, 60, True), (70, 70, False), (72, 73, False), (150, 199, True)]
    for v in result.violations:
        assert v.kind == "climb" and v.source == "flown"
        assert v.t_start_s == trajectory.t_s[v.i_start] and v.t_end_s == trajectory.t_s[v.i_end]
        assert v.worst == pytest.approx(np.max(gamma[v.i_start : v.i_end + 1]), abs=1e-12)
        assert v.start_position_m == tuple(trajectory.position_m[v.i_start])
    assert result.violations[1].worst == pytest.approx(math.radians(12.0))
    assert [v.sustained for v in result.transient] == [False] * 4
    assert len(result.sustained) == 2
    # The same intervals with a shorter rule are all sustained except the single samples.
    loose = check(trajectory, limits(climb_deg=8.0), PlaneTerrain(), min_duration_s=0.05)
    assert [v.sustained for v in loose.violations] == [False, True, True, False, True, True]


def test_runs_on_edge_masks():
    assert runs(np.array([], dtype=bool)) == []
    assert runs(np.zeros(5, dtype=bool)) == []
    assert runs(np.ones(5, dtype=bool)) == [(0, 4)]
    assert runs(np.array([1, 0, 1, 1, 0, 0, 1], dtype=bool)) == [(0, 0), (2, 3), (6, 6)]


def test_violations_ordered_by_time_and_kinds_do_not_merge():
    # A steep climb inside a tight turn: curvature and climb intervals overlap but stay separate.
    result = check(helix(100.0, 24.0, 6.0, 20.0), limits(kappa=0.005, climb_deg=10.0), PlaneTerrain())
    assert sorted(v.kind for v in result.violations) == ["climb", "curvature"]
    assert [v.t_start_s for v in result.violations] == sorted(v.t_start_s for v in result.violations)


def test_check_is_invariant_under_translation_and_rotation_about_z():
    base = helix(200.0, 24.0, 1.5, 30.0)
    angle = 0.7
    rot = np.array([[math.cos(angle), -math.sin(angle), 0], [math.sin(angle), math.cos(angle), 0], [0, 0, 1]])
    shift = np.array([1234.0, -567.0, 0.0])
    moved = Trajectory(base.t_s, base.position_m @ rot.T + shift, base.velocity_mps @ rot.T)
    a = check(base, limits(kappa=0.0045), PlaneTerrain())
    b = check(moved, limits(kappa=0.0045), PlaneTerrain())
    assert np.allclose(a.curvature_per_m, b.curvature_per_m, rtol=1e-9, atol=1e-12)
    assert np.allclose(a.climb_rad, b.climb_rad, atol=1e-12)
    assert [(v.kind, v.i_start, v.i_end) for v in a.violations] == [(v.kind, v.i_start, v.i_end) for v in b.violations]


def test_tolerance_lets_a_flight_ride_its_limit():
    # A descent held at 1 % beyond its limit (a saturated command): a violation without tolerance,
    # none with 2 %; 3 % beyond is a violation either way. The limit and margin stay nominal.
    limit = math.radians(5.4)
    for excess, flagged_with_tolerance in ((1.01, False), (1.03, True)):
        speed_h = 25.0
        vz = -speed_h * math.tan(excess * limit)
        trajectory = helix(1e6, speed_h, vz, 10.0)  # practically straight
        strict = check(trajectory, limits(descent_deg=5.4), PlaneTerrain())
        tolerant = check(trajectory, limits(descent_deg=5.4), PlaneTerrain(), tolerance=0.02)
        assert [v.kind for v in strict.violations] == ["descent"]
        assert bool(tolerant.violations) == flagged_with_tolerance
        for v in tolerant.violations:
            assert v.limit == pytest.approx(limit) and v.margin == pytest.approx(limit - v.worst)


# ------------------------------------------------------------------ planned paths and the paper fitness


@pytest.fixture(scope="module")
def paper():
    scenario = load_scenario("paper")
    fitness = PaperFitness(scenario.terrain, scenario.start_m, scenario.goal_m, SplineBasis(4, 100))
    return scenario, fitness


def random_population(scenario, rng, count):
    (x0, x1), (y0, y1) = scenario.terrain.x_bounds_m, scenario.terrain.y_bounds_m
    # Waypoints high in the airspace: the low start and goal make most paths dip into the terrain
    # somewhere, this keeps roughly half of them clear.
    lower = np.tile([x0, y0, 0.6 * scenario.ceiling_m], 4)
    upper = np.tile([x1, y1, scenario.ceiling_m], 4)
    return rng.uniform(lower, upper, size=(count, 12))


def test_clearance_violation_iff_paper_collision_term_or_a_dip_between_samples(paper):
    # the paper's fitness judges collision at its samples (paper mode keeps it as written); the checker
    # judges the polyline between them too, so it also sees a dip into the terrain no sample shows
    from planners.clearance import segment_min_clearance_m

    scenario, fitness = paper
    X = random_population(scenario, np.random.default_rng(2026), 400)
    terms = fitness.terms(X)
    samples = fitness.sample(X)
    collides = terms.collision > 0
    assert 0.1 < collides.mean() < 0.9  # both outcomes are well represented
    for i in range(len(X)):
        trajectory = trajectory_from_path(samples.points_m[i], SPEED_MPS, d1_m=samples.d1_m[i], d2_m=samples.d2_m[i])
        assert len(trajectory) == samples.points_m.shape[1]  # the same samples, none dropped
        result = check(trajectory, PAPER_LIMITS, scenario.terrain, source="planned")
        clearance = [v for v in result.violations if v.kind == "clearance"]
        between = segment_min_clearance_m(samples.points_m[i], scenario.terrain).min() < 0
        assert bool(clearance) == bool(collides[i] or between), f"path {i}"
        assert all(v.terrain_strike for v in clearance)  # zero clearance: below the floor is below ground


def test_planned_curvature_is_the_fitness_curvature(paper):
    scenario, fitness = paper
    X = random_population(scenario, np.random.default_rng(7), 20)
    samples = fitness.sample(X)
    kappa = curvature(samples.d1_m, samples.d2_m)
    for i in range(len(X)):
        path = fitness.path(X[i])
        result = check(planned_from(path, SPEED_MPS), PAPER_LIMITS, scenario.terrain)
        assert result.derivative_method == "exact"
        assert np.allclose(result.curvature_per_m, kappa[i], rtol=1e-9, atol=1e-12)
        flagged = np.zeros(len(kappa[i]), dtype=bool)
        for v in result.violations:
            if v.kind == "curvature":
                flagged[v.i_start : v.i_end + 1] = True
        assert np.array_equal(flagged, kappa[i] > PAPER_LIMITS.max_curvature_per_m)


def test_path_json_round_trip_recovers_exact_derivatives(paper):
    scenario, fitness = paper
    x = random_population(scenario, np.random.default_rng(3), 1)[0]
    path = fitness.path(x)
    exact = planned_from(path, SPEED_MPS)
    # As read back from path.json: lists of floats, derivatives rebuilt from the waypoints.
    rebuilt = planned_trajectory(path.waypoints_m.tolist(), path.samples_m.tolist(), SPEED_MPS)
    assert np.allclose(rebuilt.acceleration_mps2, exact.acceleration_mps2, rtol=1e-9, atol=1e-9)
    # Samples that are not of that spline fall back to an arc-length spline through them.
    fallback = planned_trajectory(None, path.samples_m, SPEED_MPS)
    k_exact = check(exact, PAPER_LIMITS, scenario.terrain).curvature_per_m
    k_fallback = check(fallback, PAPER_LIMITS, scenario.terrain).curvature_per_m
    assert np.median(np.abs(k_fallback - k_exact) / k_exact) < 0.05
