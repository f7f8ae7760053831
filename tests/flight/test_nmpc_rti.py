"""The real-time-iteration NMPC (flight/nmpc_rti.py) against the converged sqpmethod reference on the same
closed-loop problems, compiled against uncompiled (no C compiler), injected QP failures through the fallbacks,
its solve-time bound, and the terrain clearance it keeps. Point-mass plant throughout (docs/flight.md#nmpc)."""

from __future__ import annotations

import numpy as np
import pytest

from aircraft.types import Termination
from flight import rti_step
from flight.codegen import c_compiler
from flight.controller import FALLBACK_GUIDANCE_LAW, FALLBACK_SHIFTED_PLAN, STATUS_FAILED
from flight.log import tracking_summary
from flight.nmpc import NMPCController
from flight.nmpc_factory import make_nmpc
from flight.nmpc_rti import RTIController
from flight.paths import s_curve_climb, straight_line
from tests.helpers.tracking import ENVELOPE, LAGS, fly_point_mass

UNCOMPILED = {"solver": "rti", "compile": False}
# Largest first-command differences from the converged reference along the S-curve below (measured
# 2026-12-17 over 225 steps: 6.9e-5 rad bank, 4.3e-7 rad climb, 1.1e-4 m/s with the default move blocking;
# 5.5e-5 rad, 3.5e-7 rad, 6.3e-5 m/s with one command per stage), with room for rounding.
BANK_TOLERANCE_RAD = 1e-3
CLIMB_TOLERANCE_RAD = 1e-4
AIRSPEED_TOLERANCE_MPS = 1e-3


class _Twin:
    """Flies ``lead``'s commands; ``other`` steps on the same states and its commands are recorded."""

    name = "twin"

    def __init__(self, lead, other):
        self.lead, self.other, self.pairs = lead, other, []

    def reset(self, reference, state0):
        self.lead.reset(reference, state0)
        self.other.reset(reference, state0)

    def step(self, state):
        command, stats = self.lead.step(state)
        self.pairs.append((command, self.other.step(state)[0]))
        return command, stats


def _differences(pairs) -> np.ndarray:
    return np.array([[abs(a.bank_rad - b.bank_rad), abs(a.flight_path_rad - b.flight_path_rad),
                      abs(a.airspeed_mps - b.airspeed_mps)] for a, b in pairs])


@pytest.mark.parametrize("blocking", [{}, {"move_blocks": 0}], ids=["default blocks", "one command per stage"])
def test_first_command_matches_the_converged_reference_on_recorded_closed_loop_problems(blocking):
    reference = NMPCController(ENVELOPE, LAGS, {"solver": "sqpmethod", **blocking})
    twin = _Twin(reference, RTIController(ENVELOPE, LAGS, {**UNCOMPILED, **blocking}))
    log = fly_point_mass(s_curve_climb(650.0, turn_rad=np.pi / 3), twin, rate_hz=5.0)
    assert log.termination is Termination.GOAL_REACHED
    worst = _differences(twin.pairs).max(axis=0)
    assert worst[0] < BANK_TOLERANCE_RAD and worst[1] < CLIMB_TOLERANCE_RAD and worst[2] < AIRSPEED_TOLERANCE_MPS, worst


def test_rti_is_the_default_and_tracks_as_well_as_the_reference():
    controller = make_nmpc(ENVELOPE, LAGS, {"compile": False})
    assert isinstance(controller, RTIController)
    summary = tracking_summary(fly_point_mass(s_curve_climb(650.0, turn_rad=np.pi / 3), controller, rate_hz=5.0))
    assert summary["termination"] == "goal_reached" and summary["fallbacks"] == 0
    assert summary["cross_track_rms_m"] < 0.5


@pytest.mark.slow
@pytest.mark.skipif(c_compiler() is None, reason="no C compiler on this machine")
def test_without_a_c_compiler_the_uncompiled_qp_data_give_the_same_flight(tmp_path, monkeypatch):
    monkeypatch.setenv("FLIGHTWORTHY_CACHE", str(tmp_path / "cache"))
    small = {"solver": "rti", "horizon_steps": 4, "dt_s": 0.5}  # a small function compiles in a second or two
    compiled = RTIController(ENVELOPE, LAGS, small)
    monkeypatch.delenv("CC", raising=False)
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))  # no cc, gcc or clang to be found
    assert c_compiler() is None
    rti_step.library.cache_clear()  # the step around the QP is found again: in Python now
    try:
        uncompiled = RTIController(ENVELOPE, LAGS, small)
        assert compiled.compiled and not uncompiled.compiled
        twin = _Twin(compiled, uncompiled)
        fly_point_mass(straight_line(600.0, flight_path_rad=0.03), twin, rate_hz=5.0)
        assert compiled._compiled_step is not None and uncompiled._compiled_step is None
    finally:
        rti_step.library.cache_clear()  # the next user builds (or finds) the compiled one again
    assert _differences(twin.pairs).max() < 1e-9


def test_injected_qp_failures_go_through_both_fallbacks():
    # Steps 10-12 fail: the last plan (6 s) covers them. Steps 30-69 fail for 8 s at 5 Hz, longer than
    # the horizon: the shifted plan runs out and the L1 guidance law takes over.
    failing = (10, 11, 12, *range(30, 70))
    controller = RTIController(ENVELOPE, LAGS, {**UNCOMPILED, "inject_failure_steps": failing})
    log = fly_point_mass(s_curve_climb(650.0, turn_rad=np.pi / 3), controller, rate_hz=5.0)
    summary, steps = tracking_summary(log), log.controller_steps
    assert log.termination is Termination.GOAL_REACHED
    assert summary["solver_failures"] == summary["fallbacks"] == len(failing)
    assert np.all(steps["solver_status"][list(failing)] == STATUS_FAILED)
    assert np.all(steps["fallback"][10:13] == FALLBACK_SHIFTED_PLAN)
    assert steps["fallback"][69] == FALLBACK_GUIDANCE_LAW
    assert summary["cross_track_max_m"] < 20.0


def test_a_solve_over_its_time_bound_counts_as_failed():
    controller = RTIController(ENVELOPE, LAGS, {**UNCOMPILED, "max_solve_time_s": 1e-9})
    log = fly_point_mass(straight_line(300.0), controller, rate_hz=5.0)
    summary = tracking_summary(log)
    assert summary["solver_failures"] == summary["controller_steps"] and summary["fallbacks_guidance_law"] > 0


def test_soft_terrain_clearance_lifts_the_aircraft_over_a_hill_the_path_grazes():
    from aircraft.point_mass import PointMassPlant
    from flight.closed_loop import fly, initial_condition
    from flight.reference import reference_from_samples
    from planners.terrain import GaussianPeaksTerrain

    hill = GaussianPeaksTerrain((3000.0, 1000.0), np.array([[1000.0, 500.0, 90.0, 400.0, 400.0]]))
    reference = reference_from_samples(straight_line(2000.0, start_m=(0.0, 500.0, 100.0)))  # 10 m above the top
    controller = RTIController(ENVELOPE, LAGS, {**UNCOMPILED, "terrain_clearance_m": 40.0}, terrain=hill)
    log = fly(PointMassPlant(LAGS, terrain=hill), controller, reference, initial=initial_condition(reference, 50.0),
              seed=0, controller_rate_hz=5.0, goal_radius_m=20.0, max_time_s=60.0, terrain=hill)
    assert tracking_summary(log)["min_clearance_m"] > 30.0


def test_a_second_iteration_runs_when_the_first_step_moves_the_bank_more_than_the_threshold():
    controller = RTIController(ENVELOPE, LAGS, {**UNCOMPILED, "second_iteration_bank_rad": 1e-9})
    log = fly_point_mass(s_curve_climb(650.0, turn_rad=np.pi / 3), controller, rate_hz=5.0)
    assert log.termination is Termination.GOAL_REACHED
    assert np.all(log.controller_steps["solver_iterations"] == 2)
    assert tracking_summary(log)["cross_track_rms_m"] < 0.5


def test_a_second_controller_with_the_same_options_reuses_the_built_qp_and_flies_the_same():
    first = RTIController(ENVELOPE, LAGS, UNCOMPILED)
    second = RTIController(ENVELOPE, LAGS, UNCOMPILED)
    other = RTIController(ENVELOPE, LAGS, {**UNCOMPILED, "horizon_steps": 6})
    assert second.problem is first.problem and other.problem is not first.problem
    twin = _Twin(first, second)
    fly_point_mass(straight_line(400.0, flight_path_rad=0.03), twin, rate_hz=5.0)
    assert _differences(twin.pairs).max() == 0.0


def test_move_blocking_gives_the_qp_one_command_per_block():
    blocked = RTIController(ENVELOPE, LAGS, UNCOMPILED)  # 15 stages in 8 blocks
    per_stage = RTIController(ENVELOPE, LAGS, {**UNCOMPILED, "move_blocks": 0})
    assert blocked.problem.blocks == (1, 1, 1, 1, 2, 3, 3, 3)
    assert (blocked.problem.n_dU, per_stage.problem.n_dU) == (24, 45)
    assert blocked.problem.sparsity["h"].size() == (24, 24)
