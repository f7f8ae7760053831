"""The NMPC (flight/nmpc.py) on the point-mass plant: tracking lines, circles and S-curves in wind, its fallbacks
through injected solver failures, soft terrain clearance; its prediction model with RK4 sub-steps, the shifted
warm start, the buffered solver against the plain CasADi call, and the closed loop's time accounting."""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np
import pytest

from aircraft.point_mass import PointMassPlant, rk4_step
from aircraft.types import Termination
from flight.closed_loop import fly, initial_condition
from flight.controller import FALLBACK_GUIDANCE_LAW, FALLBACK_NONE, FALLBACK_SHIFTED_PLAN, STATUS_FAILED
from flight.l1 import L1Controller
from flight.log import FLIGHT_COLUMNS, tracking_summary
from flight.nmpc import NMPCController, nmpc_options
from flight.nmpc_model import interval
from flight.nmpc_options import block_lengths
from flight.paths import circle_with_entry, s_curve_climb, straight_line
from flight.reference import reference_from_samples
from tests.helpers.tracking import ENVELOPE, LAGS, fly_point_mass


# -- closed loop -----------------------------------------------------------------------------
def test_nmpc_tracks_a_climbing_straight_line_on_the_point_mass():
    log = fly_point_mass(straight_line(1500.0, course_rad=0.7, flight_path_rad=math.radians(2.0)),
               NMPCController(ENVELOPE, LAGS))
    summary = tracking_summary(log)
    assert log.termination is Termination.GOAL_REACHED
    assert summary["cross_track_rms_m"] < 0.5
    assert summary["fallbacks"] == 0
    assert set(FLIGHT_COLUMNS) <= set(log.columns)
    with pytest.raises(ValueError):
        log.columns["x_m"][0] = 1.0  # read-only


@pytest.mark.slow
def test_nmpc_tracks_a_circle_above_the_minimum_radius_better_than_l1():
    samples = circle_with_entry(1.1 * ENVELOPE.min_turn_radius_m, turns=0.75)
    nmpc = tracking_summary(fly_point_mass(samples, NMPCController(ENVELOPE, LAGS)))
    l1 = tracking_summary(fly_point_mass(samples, L1Controller(ENVELOPE)))
    assert nmpc["termination"] == l1["termination"] == "goal_reached"
    assert nmpc["cross_track_rms_m"] < 0.5
    assert nmpc["cross_track_rms_m"] < l1["cross_track_rms_m"]
    assert nmpc["max_abs_roll_rad"] <= ENVELOPE.max_bank_rad


@pytest.mark.slow
def test_nmpc_compensates_a_crosswind_with_the_wind_it_is_given():
    wind = (-4.0, 8.0, 0.0)  # from the south-east, across an S-curve
    controller = NMPCController(ENVELOPE, LAGS, wind_mps=wind)
    summary = tracking_summary(fly_point_mass(s_curve_climb(650.0), controller, wind=wind))
    assert summary["cross_track_rms_m"] < 0.5


@pytest.mark.slow
def test_injected_solver_failures_are_survived_through_both_fallbacks():
    # Steps 20-24 fail: the last plan (6 s horizon) covers them. Steps 60-139 fail for 8 s, longer
    # than the horizon: the shifted plan runs out and the L1 guidance law takes over.
    failing = tuple(range(20, 25)) + tuple(range(60, 140))
    controller = NMPCController(ENVELOPE, LAGS, {"inject_failure_steps": failing})
    log = fly_point_mass(s_curve_climb(650.0), controller)
    summary = tracking_summary(log)
    steps = log.controller_steps
    assert log.termination is Termination.GOAL_REACHED
    assert summary["solver_failures"] == len(failing)
    assert summary["fallbacks"] == len(failing)
    assert summary["fallbacks_shifted_plan"] > 0 and summary["fallbacks_guidance_law"] > 0
    assert np.all(steps["solver_status"][list(failing)] == STATUS_FAILED)
    assert np.all(steps["fallback"][20:25] == FALLBACK_SHIFTED_PLAN)
    assert steps["fallback"][139] == FALLBACK_GUIDANCE_LAW and steps["fallback"][140] == FALLBACK_NONE
    assert summary["cross_track_max_m"] < 20.0  # still on the path after 8 s without the optimizer


@pytest.mark.slow
def test_soft_terrain_clearance_lifts_the_aircraft_over_a_hill_the_path_grazes():
    from planners.terrain import GaussianPeaksTerrain

    hill = GaussianPeaksTerrain((3000.0, 1000.0), np.array([[1000.0, 500.0, 90.0, 400.0, 400.0]]))
    samples = straight_line(2000.0, start_m=(0.0, 500.0, 100.0))  # 10 m above the hill top

    def min_clearance(options):
        controller = NMPCController(ENVELOPE, LAGS, options, terrain=hill)
        reference = reference_from_samples(samples)
        log = fly(PointMassPlant(LAGS, terrain=hill), controller, reference,
                  initial=initial_condition(reference, 50.0), seed=0, controller_rate_hz=10.0, goal_radius_m=20.0,
                  max_time_s=60.0, terrain=hill)
        return tracking_summary(log)["min_clearance_m"]

    assert min_clearance({}) == pytest.approx(10.0, abs=1.0)
    assert min_clearance({"terrain_clearance_m": 40.0}) > 25.0


def test_substeps_split_an_interval_into_equal_rk4_steps_in_python_and_in_the_casadi_problem():
    options = nmpc_options({"horizon_steps": 4, "dt_s": 0.6, "rk4_substeps": 3})
    state, command, wind = [0.0, 0.0, 100.0, 0.5, 0.05, 45.0, 0.2], [-0.3, 0.02, 52.0], [3.0, -2.0, 0.5]
    expected = state
    for _ in range(3):
        expected = rk4_step(expected, command, wind, LAGS, 0.2)
    assert np.allclose(interval(state, command, wind, LAGS, options), expected, rtol=0, atol=1e-12)
    # the prediction model the NLP is built from is the same interval
    problem = NMPCController(ENVELOPE, LAGS, options).problem
    casadi_next = np.asarray(problem.F(state, command, wind)).ravel()
    assert np.allclose(casadi_next, expected, rtol=0, atol=1e-9)
    assert not np.allclose(casadi_next, rk4_step(state, command, wind, LAGS, 0.6), rtol=0, atol=1e-6)
    for bad in ({"rk4_substeps": 0}, {"horizon_steps": 0}, {"dt_s": 0.0}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            nmpc_options(bad)


def test_warm_start_is_the_previous_plan_shifted_by_the_elapsed_time():
    reference = reference_from_samples(s_curve_climb(650.0))
    controller = NMPCController(ENVELOPE, LAGS, {"horizon_steps": 8})
    state0 = PointMassPlant(LAGS).reset(initial_condition(reference, 50.0), seed=0)
    controller.reset(reference, state0)
    controller.step(state0)  # a first plan
    problem, N = controller.problem, controller.problem.N
    Xp, Up = problem.split(controller._w)
    x0 = np.arange(7.0)
    params = controller._parameters(x0, state0, controller.envelope.cruise_speed_mps)
    dt = controller.options.dt_s
    grid = np.arange(N + 1)
    for elapsed_s in (0.0, 0.37 * dt, 2.5 * dt, N * dt, (N + 3.2) * dt, -0.5 * dt):
        X, U = problem.split(controller._warm_start(x0, state0.t_s + elapsed_s, params))
        times = max(elapsed_s / dt, 0.0) + grid  # np.interp holds the plan's end (and its start)
        expected = np.vstack([np.interp(times, grid, Xp[i]) for i in range(7)])
        expected[:, 0] = x0
        assert np.allclose(X, expected, rtol=0, atol=1e-9), elapsed_s
        shift = np.minimum(np.floor(times[:N] + 1e-9).astype(int), N - 1)
        assert np.array_equal(U, Up[:, shift]), elapsed_s


def test_buffered_solver_returns_what_the_plain_casadi_call_returns():
    reference = reference_from_samples(s_curve_climb(650.0))
    controller = NMPCController(ENVELOPE, LAGS, {"horizon_steps": 8})
    state0 = PointMassPlant(LAGS).reset(initial_condition(reference, 50.0), seed=0)
    controller.reset(reference, state0)
    controller.step(state0)  # a first plan, and multipliers to warm-start from
    problem = controller.problem
    x0 = controller._measured_state(state0)
    params = controller._parameters(x0, state0, controller.envelope.cruise_speed_mps)
    w0 = controller._warm_start(x0, state0.t_s + 0.1, params)
    for lam_x, lam_g in ((None, None), (controller._lam_x, controller._lam_g)):
        buffered = problem.solver.solve(w0, params, lam_x, lam_g)
        args = {"x0": w0, "p": params, "lbx": problem.lbw, "ubx": problem.ubw, "lbg": problem.lbg, "ubg": problem.ubg}
        if lam_x is not None:
            args.update(lam_x0=lam_x, lam_g0=lam_g)
        plain = problem.solver.solver(**args)
        for name in ("x", "lam_x", "lam_g"):
            assert np.array_equal(buffered[name], plain[name].full().ravel()), name
        assert buffered["stats"]["return_status"] == problem.solver.solver.stats()["return_status"]
        assert buffered["stats"]["iter_count"] >= 1
    assert buffered["x"] is not problem.solver.outputs["x"]  # a copy: the next solve must not change it
    twin = copy.deepcopy(controller)  # a copy has its own buffer and arrays, and solves alike
    assert twin.problem.solver.inputs["x0"] is not problem.solver.inputs["x0"]
    again = twin.problem.solver.solve(w0, params, lam_x, lam_g)
    assert np.array_equal(again["x"], buffered["x"])


def test_nmpc_with_long_intervals_and_substeps_tracks_a_circle_in_real_time_iteration():
    reference = reference_from_samples(circle_with_entry(1.1 * ENVELOPE.min_turn_radius_m, turns=0.75))
    controller = NMPCController(ENVELOPE, LAGS, {"horizon_steps": 15, "dt_s": 0.4, "rk4_substeps": 2,
                                                 "real_time_iteration": True})
    log = fly(PointMassPlant(LAGS), controller, reference, initial=initial_condition(reference, 50.0), seed=0,
              controller_rate_hz=5.0, goal_radius_m=20.0, max_time_s=400.0)
    summary = tracking_summary(log)
    assert summary["termination"] == "goal_reached"
    assert summary["cross_track_rms_m"] < 0.5
    assert summary["fallbacks"] == 0
    # The time accounting: plant and controller are parts of the CPU time, the shares add up to one.
    assert 0.0 < log.plant_cpu_s and 0.0 < log.controller_cpu_s
    assert log.plant_cpu_s + log.controller_cpu_s <= log.cpu_time_s
    shares = summary["plant_cpu_share"] + summary["controller_cpu_share"] + summary["loop_cpu_share"]
    assert math.isclose(shares, 1.0, rel_tol=1e-9)
    assert 0.0 < summary["solver_cpu_share"] <= summary["controller_cpu_share"]
    assert summary["plant_only_cpu_real_time_factor"] > summary["cpu_real_time_factor"]


def test_move_blocking_holds_each_command_over_its_block_in_the_converged_solve():
    def lengths(horizon_steps, move_blocks):
        return block_lengths(nmpc_options({"horizon_steps": horizon_steps, "move_blocks": move_blocks}))

    assert lengths(15, 8) == (1, 1, 1, 1, 2, 3, 3, 3) and lengths(30, 8) == (1, 1, 1, 1, 6, 6, 7, 7)
    assert lengths(15, 1) == (15,) and lengths(15, 0) == lengths(15, 15) == lengths(15, 40) == (1,) * 15
    for bad in (-1, 201):
        with pytest.raises(ValueError, match="move_blocks"):
            nmpc_options({"move_blocks": bad})
    reference = reference_from_samples(s_curve_climb(650.0))
    controller = NMPCController(ENVELOPE, LAGS, {"solver": "sqpmethod", "horizon_steps": 6, "move_blocks": 3})
    state0 = PointMassPlant(LAGS).reset(initial_condition(reference, 50.0), seed=0)
    off_path = replace(state0, position_m=state0.position_m + np.array([0.0, 30.0, -10.0]))  # commands that vary
    controller.reset(reference, off_path)
    controller.step(off_path)
    U = controller.problem.split(controller._w)[1]  # blocks of 1, 2 and 3 stages
    assert np.allclose(U[:, 1], U[:, 2], rtol=0, atol=1e-8) and np.allclose(U[:, 3:], U[:, 3:4], rtol=0, atol=1e-8)
    assert not np.allclose(U[:, 0], U[:, 1], rtol=0, atol=1e-6)  # different blocks are free
