"""The RTI NMPC's compiled step (flight/rti_step.py) against its Python code: the QP's inputs and the
commands bit for bit, step by step, with and without wind, envelope table, terrain clearance, at control
periods shorter and longer than the horizon's interval, through injected failures; and the Python code
when there is no compiler or the envelope table is not an EnvelopeTable. Point-mass plant throughout."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.point_mass import PointMassPlant
from aircraft.types import EnvelopeTable, Termination
from flight import rti_step
from flight.closed_loop import fly, initial_condition
from flight.controller import FALLBACK_GUIDANCE_LAW, FALLBACK_SHIFTED_PLAN
from flight.log import tracking_summary
from flight.nmpc_rti import RTIController
from flight.paths import s_curve_climb, straight_line
from flight.reference import reference_from_samples
from planners.terrain import GaussianPeaksTerrain
from tests.helpers.tracking import ENVELOPE, LAGS, fly_point_mass

pytestmark = pytest.mark.skipif(rti_step.library() is None, reason="no C compiler here: the Python step is the only one")

UNCOMPILED = {"solver": "rti", "compile": False}  # the QP data uncompiled: this file tests the step around them
# Levels around the S-curve's climb from 500 m, so that the bounds change level during the flight.
TABLE = EnvelopeTable(
    altitude_m=np.array([0.0, 520.0, 560.0, 3000.0]), min_speed_mps=np.array([32.0, 33.0, 34.5, 40.0]),
    max_speed_mps=np.array([66.0, 65.0, 63.0, 55.0]), max_climb_rad=np.radians([7.0, 6.0, 4.5, 1.0]),
    max_descent_rad=np.radians([6.0, 6.0, 5.5, 5.0]), min_turn_radius_m=np.array([545.0, 545.0, 570.0, 700.0]),
    flight_speed_mps=np.array([50.0, 50.0, 51.0, 55.0]), cruise_speed_mps=50.0, max_bank_rad=math.radians(30.0),
    min_clearance_m=50.0, service_ceiling_m=3000.0)
QP_INPUTS = ("p", "U", "lbu", "ubu")


class _Lockstep:
    """Flies ``compiled``'s commands; ``python`` (its C step switched off) steps on the same states.

    Records, per step, whether both wrote the same QP inputs and returned the same command."""

    name = "lockstep"

    def __init__(self, compiled: RTIController, python: RTIController):
        self.compiled, self.python, self.mismatches, self.steps = compiled, python, [], 0

    def reset(self, reference, state0):
        self.compiled.reset(reference, state0)
        self.python.reset(reference, state0)
        self.python._compiled_step = None
        assert self.compiled._compiled_step is not None

    def step(self, state):
        command, stats = self.compiled.step(state)
        other, other_stats = self.python.step(state)
        a, b = self.compiled._data.inputs, self.python._data.inputs
        differing = [name for name in QP_INPUTS if not np.array_equal(a[name], b[name])]
        if command != other or stats.fallback != other_stats.fallback:
            differing.append("command")
        if differing:
            self.mismatches.append((self.steps, differing))
        self.steps += 1
        return command, stats


def _pair(options: dict, **kwargs) -> _Lockstep:
    return _Lockstep(RTIController(ENVELOPE, LAGS, options, **kwargs), RTIController(ENVELOPE, LAGS, options, **kwargs))


@pytest.mark.parametrize(("rate_hz", "wind", "table"), [
    (5.0, (0.0, 0.0, 0.0), None),  # one shift per step (the horizon's interval is 0.4 s)
    (10.0, (3.0, -4.0, 0.5), TABLE),  # half an interval per step: every other start is the last solution
    (1.0, (-6.0, 2.0, 0.0), TABLE),  # 2.5 intervals per step
], ids=["5 Hz calm, no table", "10 Hz wind, table", "1 Hz wind, table"])
def test_the_compiled_step_gives_the_python_steps_qp_inputs_and_commands(rate_hz, wind, table):
    twin = _pair(UNCOMPILED, wind_mps=wind, envelope_table=table)
    log = fly_point_mass(s_curve_climb(650.0, turn_rad=np.pi / 3), twin, wind=wind, rate_hz=rate_hz)
    assert log.termination is Termination.GOAL_REACHED  # past the path's end, where the horizon continues straight
    assert twin.steps >= 50 and twin.mismatches == []


def test_the_compiled_step_follows_the_python_step_through_injected_failures():
    failing = (3, 10, 11, 12, *range(30, 70))  # the shifted plan, then the guidance law (as in test_nmpc_rti)
    twin = _pair({**UNCOMPILED, "inject_failure_steps": failing})
    log = fly_point_mass(s_curve_climb(650.0, turn_rad=np.pi / 3), twin, rate_hz=5.0)
    steps = log.controller_steps
    assert steps["fallback"][10] == FALLBACK_SHIFTED_PLAN and steps["fallback"][69] == FALLBACK_GUIDANCE_LAW
    assert twin.mismatches == []


def test_the_compiled_step_with_terrain_clearance_gives_the_python_steps_numbers():
    hill = GaussianPeaksTerrain((3000.0, 1000.0), np.array([[1000.0, 500.0, 90.0, 400.0, 400.0]]))
    reference = reference_from_samples(straight_line(2000.0, start_m=(0.0, 500.0, 100.0)))
    twin = _pair({**UNCOMPILED, "terrain_clearance_m": 40.0}, terrain=hill)
    log = fly(PointMassPlant(LAGS, terrain=hill), twin, reference, initial=initial_condition(reference, 50.0),
              seed=0, controller_rate_hz=5.0, goal_radius_m=20.0, max_time_s=60.0, terrain=hill)
    assert tracking_summary(log)["min_clearance_m"] > 30.0
    assert twin.steps > 100 and twin.mismatches == []


class _TableLike:
    """An envelope table that is not an EnvelopeTable: the controller interpolates it in Python."""

    def at(self, altitude_m):
        return ENVELOPE


def test_without_a_compiler_or_with_another_kind_of_table_the_python_step_flies(monkeypatch):
    other_table = RTIController(ENVELOPE, LAGS, UNCOMPILED, envelope_table=_TableLike())
    fly_point_mass(straight_line(300.0), other_table, rate_hz=5.0)
    assert other_table._compiled_step is None
    monkeypatch.setattr(rti_step, "library", lambda: None)
    controller = RTIController(ENVELOPE, LAGS, UNCOMPILED)
    log = fly_point_mass(straight_line(300.0), controller, rate_hz=5.0)
    assert controller._compiled_step is None and log.termination is Termination.GOAL_REACHED
