"""The ompl reference planner (planners/ompl_dubins.py): a feasible path on a small scenario that passes the
planned checker (in memory and read back from path.json), repeatable runs with an iteration count, the
smoothed altitude profile's bounds, the motion validator's limits, a helical climb, and no path at all
(never a stand-in) when the search finds none in its budget, which planning, the command line and a
batch job report as "no path found". Skipped without the optional extra flightworthy[ompl]."""

from __future__ import annotations

import dataclasses
import json
import math
from importlib import resources

import numpy as np
import pytest

pytest.importorskip("ompl")

from pipeline.config.scenario import load_scenario
from pipeline.errors import EXIT_JOB_ERROR, NoPathFound
from pipeline.flyability.checker import check
from pipeline.flyability.trajectory import planned_trajectory, trajectory_from_path
from pipeline.planning import build_problem, plan, read_path_json, write_path_json
from planners.ompl_dubins import (
    PLANNER_NAMES,
    OMPLPlanner,
    OMPLSettings,
    SampledPath,
    clearance_test,
    end_problems,
    flight_box,
    path_problems,
    smoothed_profile,
    wrap_yaw,
)
from planners.optimizer import make_optimizer

# a budget in which no search finds front_spiral's climbing turn (the first path takes thousands of iterations)
NO_PATH_OPTIONS = {"iterations": 50, "time_s": 30.0, "retries": 0}

REPEATABLE = {"iterations": 100, "time_s": 60.0}  # the count ends the run, not the clock


@pytest.fixture(scope="module")
def uav_hills():
    scenario = load_scenario("uav_hills")
    return scenario, build_problem(scenario)


@pytest.fixture(scope="module")
def planned(uav_hills):
    scenario, problem = uav_hills
    return make_optimizer("ompl", REPEATABLE).minimize(problem.fitness, problem.bounds, rng=np.random.default_rng(3), budget=5000)


def test_finds_a_path_that_passes_the_planned_checker(uav_hills, planned, tmp_path):
    scenario, problem = uav_hills
    path = planned.best_path
    assert planned.status == "completed" and "found a path" in planned.message
    np.testing.assert_allclose(path.samples_m[[0, -1]], [scenario.start_m, scenario.goal_m])
    assert planned.evaluations == 1 and planned.best_terms["total"] == planned.best_fitness
    assert planned.best_terms["curvature"] == planned.best_terms["climb"] == planned.best_terms["collision"] == 0.0
    in_memory = check(trajectory_from_path(path.samples_m, 25.0, d1_m=path.d1_m, d2_m=path.d2_m), problem.limits, scenario.terrain)
    assert in_memory.violations == ()
    assert in_memory.min_clearance_m >= problem.limits.min_clearance_m
    # what a reader of path.json checks: an arc-length spline through the samples
    from pipeline.planning import PlanOutcome

    written = write_path_json(tmp_path, PlanOutcome(scenario.name, "ompl", 3, 5000, planned, problem.limits))
    back = read_path_json(written)
    assert check(planned_trajectory(back.waypoints_m, back.samples_m, 25.0), problem.limits, scenario.terrain).violations == ()
    assert back.waypoints_m.shape == (scenario.planner.waypoints + 2, 3)  # fitted for the spline planners' comparisons


def test_same_seed_and_iteration_count_give_the_same_path(uav_hills, planned):
    scenario, problem = uav_hills
    again = make_optimizer("ompl", REPEATABLE).minimize(problem.fitness, problem.bounds, rng=np.random.default_rng(3))
    np.testing.assert_array_equal(again.best_path.samples_m, planned.best_path.samples_m)


def test_plans_through_the_pipeline_seam():
    outcome = plan(load_scenario("open_plains"), planner="ompl", seed=3, budget=10)
    assert outcome.result.optimizer == "ompl" and outcome.result.evaluations <= 10


def test_paper_mode_is_refused(uav_hills):
    scenario = load_scenario("paper")
    fitness, bounds = build_problem(scenario)
    with pytest.raises(ValueError, match="aircraft"):
        make_optimizer("ompl").minimize(fitness, bounds, rng=np.random.default_rng(0))


def test_smoothed_profile_keeps_ends_and_slopes_and_bounds_the_vertical_curvature():
    sigma = np.array([0.0, 300.0, 600.0, 900.0])
    slope = math.tan(math.radians(5.0))
    z = 100.0 + slope * np.array([0.0, 300.0, 300.0, 0.0])  # climb, level, descend: two kinks
    s = np.linspace(0.0, 900.0, 901)
    width_m = 120.0
    z_avg, dz, ddz = smoothed_profile(sigma, z, s, width_m)
    np.testing.assert_allclose(z_avg[[0, -1]], z[[0, -1]], atol=1e-9)
    assert np.all(np.abs(dz) <= slope + 1e-12)
    assert np.max(np.abs(ddz)) == pytest.approx(slope / width_m)
    assert np.max(np.abs(z_avg - np.interp(s, sigma, z))) <= 2 * slope * width_m / 4
    np.testing.assert_allclose(np.gradient(z_avg, s)[5:-5], dz[5:-5], atol=5e-3 * slope)  # its derivative (central differences)
    straight = smoothed_profile(sigma[[0, -1]], z[[0, 1]] * [1, 1], s, width_m)[0]
    np.testing.assert_allclose(straight, 100.0 + (z[1] - 100.0) * s / 900.0, atol=1e-9)


def test_motion_validator_refuses_states_no_owen_path_joins():
    """OMPL's Owen space has no path for some pairs (then interpolate() does not follow one): such a
    motion must be invalid, or RRT* adds an edge the samples cross in a straight, too-steep line."""
    from ompl import base as ob

    from planners.ompl_dubins import TerrainMotionValidator

    space = ob.OwenStateSpace(100.0, 0.12)
    limits = ob.RealVectorBounds(3)
    limits.setLow(0.0)
    limits.setHigh(2000.0)
    space.setBounds(limits)
    information = ob.SpaceInformation(space)
    information.setStateValidityChecker(lambda state: True)
    box = (np.zeros(3), np.full(3, 2000.0))
    validator = TerrainMotionValidator(information, space, lambda points, near, at_end, step: np.ones(len(points)), 10.0, box)
    a, b = space.allocState(), space.allocState()
    a[0], a[1], a[2] = 100.0, 100.0, 100.0
    a.setYaw(0.0)
    rng = np.random.default_rng(0)
    verdicts = set()
    for _ in range(400):
        b[0], b[1], b[2] = 100.0 + rng.uniform(100.0, 600.0), 100.0 + rng.uniform(-300.0, 300.0), 100.0 + rng.uniform(0.0, 400.0)
        b.setYaw(rng.uniform(-math.pi, math.pi))
        verdicts.add((space.getPath(a, b) is None, validator.checkMotion(a, b)))
    assert (True, False) in verdicts and (False, True) in verdicts  # both kinds of pair were tried
    assert (True, True) not in verdicts


def test_a_descent_steeper_than_its_limit_is_refused_although_the_space_allows_it():
    """OMPL's space takes one flight-path limit (the goal direction's); the other direction's is the
    motion validator's: an Owen edge keeps one flight-path angle, so the test is exact."""
    from ompl import base as ob

    from planners.ompl_dubins import TerrainMotionValidator, _state

    space = ob.OwenStateSpace(100.0, math.radians(10.0))
    limits = ob.RealVectorBounds(3)
    limits.setLow(0.0)
    limits.setHigh(5000.0)
    space.setBounds(limits)
    information = ob.SpaceInformation(space)
    information.setStateValidityChecker(lambda state: True)
    box = (np.zeros(3), np.full(3, 5000.0))
    validator = TerrainMotionValidator(information, space, lambda points, near, at_end, step: np.ones(len(points)), 10.0, box,
                                       (math.tan(math.radians(10.0)), math.tan(math.radians(5.0))))
    a = _state(space, (100.0, 1000.0, 1000.0), 0.0)
    for dz, valid in ((150.0, True), (-60.0, True), (-150.0, False)):  # over 1000 m: 8.5 deg up, 3.4 and 8.5 down
        b = _state(space, (1100.0, 1000.0, 1000.0 + dz), 0.0)
        assert validator.checkMotion(a, b) is valid, dz


def test_a_heading_due_west_is_inside_ompls_bounds():
    """OMPL's SO(2) bounds are [-pi, pi): a start due west of its goal (bearing exactly pi) was an invalid
    start state, and the search ended at once without a path."""
    from ompl import base as ob

    from planners.ompl_dubins import _state

    assert wrap_yaw(math.pi) == -math.pi and wrap_yaw(3 * math.pi / 2) == pytest.approx(-math.pi / 2)
    space = ob.OwenStateSpace(100.0, 0.1)
    limits = ob.RealVectorBounds(3)
    limits.setLow(0.0)
    limits.setHigh(1000.0)
    space.setBounds(limits)
    assert space.satisfiesBounds(_state(space, (500.0, 500.0, 500.0), math.pi))


def test_the_smoothing_change_is_kept_only_near_a_junction_and_the_ends_need_the_planned_clearance():
    scenario = load_scenario("narrow_valley")
    fitness = build_problem(scenario).fitness
    box = flight_box(fitness, OMPLSettings())
    margin = clearance_test(fitness, box)
    point = np.array([[2000.0, 1200.0, 0.0]])
    ground_m = float(scenario.terrain.height(point[:, 0], point[:, 1])[0])
    point[0, 2] = ground_m + 100.0
    plain, junction = margin(point, False, False, box.resolution_m)[0], margin(point, True, False, box.resolution_m)[0]
    assert plain - junction == pytest.approx(box.smoothing_change_m)
    assert margin(point, False, True, box.resolution_m)[0] == pytest.approx(100.0 - box.planned_clearance_m)
    assert margin(point, False, False, 1.0)[0] > plain  # a finer check needs less allowance for the terrain between
    # the start is 35 m above the valley floor: more than the planned clearance, less than a checked state
    # 8 m from the next one would need; the planner starts there all the same
    assert end_problems(fitness, box) == ""


def test_a_start_below_the_planned_clearance_is_refused_before_any_search(tmp_path):
    scenario = load_scenario("uav_hills")
    fitness = build_problem(scenario).fitness
    box = flight_box(fitness, OMPLSettings())
    low_start = dataclasses.replace(fitness, start_m=np.array([fitness.start_m[0], fitness.start_m[1],
                                                             float(scenario.terrain.height(fitness.start_m[:1], fitness.start_m[1:2])[0]) + 10.0]))
    assert "less than the planned clearance" in end_problems(low_start, box)
    result = make_optimizer("ompl").minimize(low_start, build_problem(scenario).bounds, rng=np.random.default_rng(1))
    assert result.status == "no_solution" and result.best_path is None and "no search was made" in result.message


def test_the_final_check_finds_a_path_through_the_terrain():
    scenario = load_scenario("uav_hills")
    fitness = build_problem(scenario).fitness
    straight = np.linspace(fitness.start_m, fitness.goal_m, 200)
    straight[1:-1, 2] = 0.0  # on the ground between the ends
    d1 = np.gradient(straight, axis=0)
    problems = path_problems(SampledPath(straight, d1, np.gradient(d1, axis=0)), fitness)
    assert any("collision" in p for p in problems) and any("above ground" in p for p in problems)


def test_a_climb_that_needs_a_helix_is_found_and_flyable_as_planned():
    """spiral_climb: 450 m up in 1.2 km, the UAV climbs 10.6 deg as planned: at least 2.4 km of path."""
    scenario = load_scenario("spiral_climb")
    problem = build_problem(scenario)
    result = make_optimizer("ompl", {"iterations": 100, "time_s": 60.0}).minimize(problem.fitness, problem.bounds,
                                                                                    rng=np.random.default_rng(1))
    assert result.status == "completed", result.message
    path = result.best_path
    rise_m = scenario.goal_m[2] - scenario.start_m[2]
    assert path.length_m >= rise_m / math.tan(problem.limits.planning_margin * problem.fitness.max_climb_rad)
    planned = check(trajectory_from_path(path.samples_m, 25.0, d1_m=path.d1_m, d2_m=path.d2_m), problem.limits, scenario.terrain)
    assert planned.violations == ()


@pytest.fixture(scope="module")
def front_spiral_no_path():
    scenario = load_scenario("front_spiral")
    problem = build_problem(scenario)
    planner = OMPLPlanner(OMPLSettings(**NO_PATH_OPTIONS))
    return scenario, problem, planner.minimize(problem.fitness, problem.bounds, rng=np.random.default_rng(1))


def test_no_path_in_the_budget_is_no_path_not_a_stand_in(front_spiral_no_path):
    """front_spiral (the c172p climbs 700 m in 2.2 km: a climbing turn): in 50 iterations no tree finds it."""
    _, problem, result = front_spiral_no_path
    assert result.status == "no_solution" and result.best_path is None
    assert result.evaluations == 0 and result.best_fitness == math.inf and np.all(np.isnan(result.best_x))
    message = result.message
    assert message.startswith(f"no path found: {PLANNER_NAMES[OMPLSettings().planner]} in OMPL's Dubins-airplane space")
    assert "1 tree of 30 s or 50 iterations" in message
    assert "8 headings at start and goal" in message and "turn radius" in message


def _no_path_scenario(tmp_path):
    text = resources.files("pipeline.config.scenarios").joinpath("front_spiral.toml").read_text(encoding="utf-8")
    options = ", ".join(f"{key} = {value}" for key, value in NO_PATH_OPTIONS.items())
    assert 'name = "ipso"' in text
    file = tmp_path / "front_spiral_ompl.toml"
    file.write_text(text.replace('name = "front_spiral"', 'name = "front_spiral_ompl"')
                    .replace('name = "ipso"', f'name = "ompl"\noptions = {{ {options} }}'), encoding="utf-8")
    return file


def test_planning_raises_no_path_found_and_the_command_exits_3_writing_no_path(tmp_path, capsys):
    from pipeline.cli.main import main

    file = _no_path_scenario(tmp_path)
    with pytest.raises(NoPathFound, match=r"planner 'ompl' \(seed 1\): no path found: ") as raised:
        plan(load_scenario(file), seed=1)
    assert raised.value.result.status == "no_solution"
    out = tmp_path / "out"
    assert main(["plan", str(file), "--seed", "1", "--out", str(out), "--report"]) == EXIT_JOB_ERROR
    assert "no path found" in capsys.readouterr().err
    assert not (out / "path.json").exists()


def test_a_batch_job_without_a_path_is_error_at_planning_and_flies_nothing(tmp_path):
    from pipeline.batch.job import run_job
    from pipeline.batch.jobs import expand_jobs
    from pipeline.config.batch_file import load_batch

    batch = tmp_path / "batch.toml"
    batch.write_text(f'[batch]\nscenarios = ["{_no_path_scenario(tmp_path)}"]\nseeds = 1\n', encoding="utf-8")
    (spec,) = expand_jobs(load_batch(batch))
    summary = run_job(spec, tmp_path / "out")
    assert summary.verdict == "ERROR" and "no path found" in summary.metrics.error
    folder = tmp_path / "out" / spec.rel_dir
    report = json.loads((folder / "report.json").read_text())
    assert report["error"]["stage"] == "planning" and report["reasons"][0].startswith("planning failed: planner 'ompl'")
    assert not report["error"]["traceback"]
    assert sorted(p.name for p in folder.iterdir()) == ["job.log", "report.html", "report.json"]
