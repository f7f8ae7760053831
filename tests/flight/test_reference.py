"""The faster code paths of the tracking loop agree with the general ones.

* ``Reference.at`` on one arc length (a plain-float fast path) equals the vectorized evaluation;
* an NMPC with longer shooting intervals split into RK4 sub-steps (``rk4_substeps``) still tracks;
* the closed loop's time accounting (plant, controller, the rest) adds up;
* the NMPC's solver called through CasADi's function buffer returns what the plain call returns.
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from aircraft.point_mass import PointMassPlant, rk4_step
from flight.closed_loop import fly, initial_condition
from flight.log import tracking_summary
from flight.nmpc import NMPCController, _interval, nmpc_options
from flight.paths import circle_with_entry, s_curve_climb
from flight.reference import reference_from_samples
from test_flight_point_mass import ENVELOPE, LAGS

FIELDS = ("s_m", "position_m", "tangent", "curvature_per_m", "horizontal_curvature_per_m", "flight_path_rad",
          "course_rad")


def test_scalar_reference_lookup_equals_the_vectorized_one():
    reference = reference_from_samples(s_curve_climb(650.0))
    arc_lengths = np.concatenate([[-5.0, 0.0, 0.2], np.linspace(1.0, reference.length_m, 37),
                                  [reference.length_m + 3.0]])
    vectorized = reference.at(arc_lengths)
    for k, s in enumerate(arc_lengths):
        scalar = reference.at(float(s))
        for name in FIELDS:
            assert np.allclose(getattr(scalar, name), getattr(vectorized, name)[k], rtol=0, atol=1e-12), (s, name)
    assert np.isclose(np.linalg.norm(reference.at(123.4).tangent), 1.0)


def test_substeps_split_an_interval_into_equal_rk4_steps_in_python_and_in_the_casadi_problem():
    options = nmpc_options({"horizon_steps": 4, "dt_s": 0.6, "rk4_substeps": 3})
    state, command, wind = [0.0, 0.0, 100.0, 0.5, 0.05, 45.0, 0.2], [-0.3, 0.02, 52.0], [3.0, -2.0, 0.5]
    expected = state
    for _ in range(3):
        expected = rk4_step(expected, command, wind, LAGS, 0.2)
    assert np.allclose(_interval(state, command, wind, LAGS, options), expected, rtol=0, atol=1e-12)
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
    params = controller._parameters(x0, state0)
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
    params = controller._parameters(x0, state0)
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
