"""Point-mass plant + NMPC / L1 tracking, reference geometry, and the NMPC's fallback path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.point_mass import InnerLoopLags, PointMassPlant, point_mass_derivative, rk4_step
from aircraft.types import Command, Envelope, InitialCondition, Termination
from flight.closed_loop import fly, initial_condition
from flight.controller import FALLBACK_GUIDANCE_LAW, FALLBACK_NONE, FALLBACK_SHIFTED_PLAN, STATUS_FAILED
from flight.l1 import L1Controller
from flight.log import FLIGHT_COLUMNS, tracking_summary
from flight.nmpc import NMPCController
from flight.paths import circle_with_entry, s_curve_climb, straight_line
from flight.reference import reference_from_samples

ENVELOPE = Envelope(cruise_speed_mps=50.0, min_speed_mps=33.0, max_speed_mps=65.0, max_bank_rad=math.radians(30.0),
                    min_turn_radius_m=545.0, max_climb_rad=math.radians(6.0), max_descent_rad=math.radians(6.0),
                    min_clearance_m=50.0)
LAGS = InnerLoopLags(tau_roll_s=1.1, tau_flight_path_s=0.9, tau_airspeed_s=7.0)


def _fly(samples, controller, *, wind=(0.0, 0.0, 0.0), max_time_s=400.0, rate_hz=10.0):
    reference = reference_from_samples(samples)
    plant = PointMassPlant(LAGS, wind_mps=wind)
    initial = initial_condition(reference, ENVELOPE.cruise_speed_mps, wind)
    return fly(plant, controller, reference, initial=initial,
               seed=0, controller_rate_hz=rate_hz, goal_radius_m=20.0, max_time_s=max_time_s)


# -- plant ----------------------------------------------------------------------------------
def test_plant_holds_a_coordinated_turn_at_the_textbook_radius():
    bank = math.radians(20.0)
    plant = PointMassPlant(LAGS)
    plant.reset(InitialCondition((0.0, 0.0, 500.0), 0.0, 0.0, 50.0))
    xs = []
    for _ in range(int(120 * 120)):
        state = plant.step(Command(bank, 0.0, 50.0))
        xs.append(state.position_m[:2])
    xs = np.array(xs[-6000:])  # after the roll-in: points on a circle; algebraic (Kasa) circle fit
    A = np.column_stack([2 * xs, np.ones(len(xs))])
    cx, cy, c = np.linalg.lstsq(A, (xs**2).sum(axis=1), rcond=None)[0]
    radius = math.sqrt(c + cx**2 + cy**2)
    assert radius == pytest.approx(50.0**2 / (9.80665 * math.tan(bank)), rel=2e-3)
    # Positive bank turns right: the course decreases (clockwise seen from above).
    assert point_mass_derivative([0, 0, 0, 0.3, 0.0, 50.0, bank], [bank, 0, 50], [0, 0, 0], LAGS)[3] < 0


def test_rk4_matches_fine_euler_and_wind_adds_to_ground_velocity():
    state = [0.0, 0.0, 100.0, 0.5, 0.05, 45.0, 0.2]
    u, wind = [-0.3, 0.02, 52.0], [3.0, -2.0, 0.5]
    coarse = rk4_step(state, u, wind, LAGS, 0.2)
    fine = list(state)
    for _ in range(20000):
        d = point_mass_derivative(fine, u, wind, LAGS)
        fine = [s + 1e-5 * k for s, k in zip(fine, d)]
    assert np.allclose(coarse, fine, atol=1e-3)
    plant = PointMassPlant(LAGS, wind_mps=wind)
    s0 = plant.reset(InitialCondition((0.0, 0.0, 100.0), 0.0, 0.0, 40.0))
    assert np.allclose(s0.velocity_mps, [43.0, -2.0, 0.5])


def test_plant_detects_terrain_strike():
    class Wall:
        def height(self, x, y):
            return np.where(np.asarray(x) > 200.0, 1000.0, 0.0)

    plant = PointMassPlant(LAGS, terrain=Wall())
    plant.reset(InitialCondition((0.0, 0.0, 100.0), 0.0, 0.0, 50.0))
    for _ in range(120 * 10):
        plant.step(Command(0.0, 0.0, 50.0))
        if plant.termination is not None:
            break
    assert plant.termination is Termination.TERRAIN_STRIKE


# -- reference --------------------------------------------------------------------------------
def test_reference_of_a_circle_has_its_curvature_and_unit_tangents():
    theta = np.linspace(0.0, 1.5 * np.pi, 100)
    samples = np.column_stack([400 * np.cos(theta), 400 * np.sin(theta), 200 + 20 * theta])
    ref = reference_from_samples(samples)
    inner = ref.at(np.linspace(50, ref.length_m - 50, 50))
    climb = 20.0 / 400.0
    assert np.allclose(inner.curvature_per_m, 1 / (400 * (1 + climb**2)), rtol=1e-3)
    assert np.allclose(inner.horizontal_curvature_per_m, 1 / 400, rtol=1e-3)
    assert np.allclose(np.linalg.norm(inner.tangent, axis=1), 1.0)
    assert np.allclose(inner.flight_path_rad, math.atan(climb), atol=1e-4)
    assert ref.length_m == pytest.approx(1.5 * np.pi * 400 * math.hypot(1, climb), rel=1e-4)


def test_projection_is_monotone_and_signs_left_and_up():
    ref = reference_from_samples(straight_line(1000.0, start_m=(0, 0, 100)))
    p = ref.project((300.0, 5.0, 98.0))
    assert p.s_m == pytest.approx(300.0) and p.lateral_m == pytest.approx(5.0) and p.vertical_m == pytest.approx(-2.0)
    # A loop passing near its own start: the windowed projection does not jump back.
    loop = circle_with_entry(300.0, lead_in_m=50.0, ramp_m=100.0, turns=1.0, start_m=(0, 0, 100))
    lref = reference_from_samples(loop)
    s = 0.0
    for q in lref.position_m[::40]:
        s_new = lref.project(q, s, window_m=100.0).s_m
        assert s_new >= s
        s = s_new
    assert s > 0.95 * lref.length_m


# -- closed loop -----------------------------------------------------------------------------
def test_nmpc_tracks_a_climbing_straight_line_on_the_point_mass():
    log = _fly(straight_line(1500.0, course_rad=0.7, flight_path_rad=math.radians(2.0)),
               NMPCController(ENVELOPE, LAGS))
    summary = tracking_summary(log)
    assert log.termination is Termination.GOAL_REACHED
    assert summary["cross_track_rms_m"] < 0.5
    assert summary["fallbacks"] == 0
    assert set(FLIGHT_COLUMNS) <= set(log.columns)
    with pytest.raises(ValueError):
        log.columns["x_m"][0] = 1.0  # read-only


def test_nmpc_tracks_a_circle_above_the_minimum_radius_better_than_l1():
    samples = circle_with_entry(1.1 * ENVELOPE.min_turn_radius_m, turns=0.75)
    nmpc = tracking_summary(_fly(samples, NMPCController(ENVELOPE, LAGS)))
    l1 = tracking_summary(_fly(samples, L1Controller(ENVELOPE)))
    assert nmpc["termination"] == l1["termination"] == "goal_reached"
    assert nmpc["cross_track_rms_m"] < 0.5
    assert nmpc["cross_track_rms_m"] < l1["cross_track_rms_m"]
    assert nmpc["max_abs_roll_rad"] <= ENVELOPE.max_bank_rad


def test_nmpc_compensates_a_crosswind_with_the_wind_it_is_given():
    wind = (-4.0, 8.0, 0.0)  # from the south-east, across an S-curve
    controller = NMPCController(ENVELOPE, LAGS, wind_mps=wind)
    summary = tracking_summary(_fly(s_curve_climb(650.0), controller, wind=wind))
    assert summary["cross_track_rms_m"] < 0.5


def test_l1_tracks_a_straight_line_from_an_offset():
    reference = reference_from_samples(straight_line(2500.0))
    plant = PointMassPlant(LAGS)
    initial = InitialCondition((0.0, 40.0, 520.0), 0.0, 0.0, 50.0)  # 40 m left and 20 m above
    log = fly(plant, L1Controller(ENVELOPE), reference, initial=initial, seed=0, controller_rate_hz=10.0,
              goal_radius_m=20.0, max_time_s=100.0)
    lateral = np.abs(log.columns["lateral_cross_track_m"])
    vertical = np.abs(log.columns["vertical_cross_track_m"])
    assert log.termination is Termination.GOAL_REACHED
    assert lateral[0] == pytest.approx(40.0, abs=0.1)
    assert lateral[-100:].max() < 0.5 and vertical[-100:].max() < 0.5


def test_injected_solver_failures_are_survived_through_both_fallbacks():
    # Steps 20-24 fail: the last plan (6 s horizon) covers them. Steps 60-139 fail for 8 s, longer
    # than the horizon: the shifted plan runs out and the L1 guidance law takes over.
    failing = tuple(range(20, 25)) + tuple(range(60, 140))
    controller = NMPCController(ENVELOPE, LAGS, {"inject_failure_steps": failing})
    log = _fly(s_curve_climb(650.0), controller)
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
