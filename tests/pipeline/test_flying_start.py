"""A flight starts in the air mass (pipeline.flying.fly_scenario; docs/flight.md, "The start in the air mass"):
trimmed at its cruise airspeed through the air with the wind already blowing, crabbed into it, climbing through
the air at the angle the path's start needs, and the controller's first command that state's: no transient at t = 0."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from aircraft.airframe import load_airframe
from aircraft.plant import Wind
from aircraft.point_mass import PointMassPlant
from flight.closed_loop import initial_condition
from flight.reference import reference_from_samples
from pipeline.config.air import grid_wind_mps
from pipeline.config.scenario import parse_scenario
from pipeline.flying import fly_scenario, make_controller, start_condition

WIND_MPS = {"aerosonde": 10.0, "c172p": 12.0}  # 40 % and 24 % of their cruise speeds
DIRECTIONS_DEG = (0.0, 90.0, 180.0, 270.0)  # the path runs east: 90 a headwind, 270 a tailwind
WINDOW_S = 10.0  # the start window measured


def _straight(name: str, climb_deg: float = 0.0, heading_deg: float = 30.0) -> np.ndarray:
    """A straight path of 20 s at cruise plus the strongest tailwind, from 300 m above flat ground."""
    length_m = 20.0 * (load_airframe(name).envelope.cruise_speed_mps + WIND_MPS[name])
    s = np.linspace(0.0, length_m, 200)
    gamma, heading = math.radians(climb_deg), math.radians(heading_deg)
    direction = np.array([math.cos(gamma) * math.cos(heading), math.cos(gamma) * math.sin(heading), math.sin(gamma)])
    return np.array([1500.0, 1500.0, 300.0]) + s[:, None] * direction


def _scenario(name: str, path: np.ndarray, *, from_deg: float, turbulence: str = "none", controller: str = "nmpc"):
    side_m = float(path[:, :2].max() + 1500.0)
    data = {
        "name": "start_in_wind",
        "terrain": {"kind": "gaussian", "size_m": [side_m, side_m], "ceiling_m": 2000.0,
                    "peaks": [{"x_m": side_m / 2, "y_m": side_m / 2, "h_m": 0.0, "sx_m": 500.0, "sy_m": 500.0}]},
        "start": {"position_m": path[0].tolist()}, "goal": {"position_m": path[-1].tolist()},
        "limits": {"mode": "aircraft"}, "aircraft": {"name": name},
        "controller": {"name": controller, "rate_hz": 5.0},
        "wind": {"speed_mps": WIND_MPS[name], "from_deg": from_deg, "turbulence": turbulence},
        "flight": {"max_time_s": WINDOW_S},
    }
    return parse_scenario(data, file="test_flying_start", base_dir=Path("."), source="test_flying_start")


def _window(name: str, *, from_deg: float, plant: str = "jsbsim", controller: str = "nmpc", turbulence: str = "none",
            seed: int = 1, climb_deg: float = 0.0):
    path = _straight(name, climb_deg)
    outcome = fly_scenario(_scenario(name, path, from_deg=from_deg, turbulence=turbulence, controller=controller), path,
                           seed=seed, plant=plant)
    return outcome, load_airframe(name).envelope_table.at(float(path[0, 2]))


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("controller", ["nmpc", "l1"])
@pytest.mark.parametrize("name", ["aerosonde", "c172p"])
@pytest.mark.parametrize("from_deg", DIRECTIONS_DEG)
def test_a_jsbsim_flight_in_wind_keeps_its_cruise_airspeed_and_its_track_from_the_start(name, from_deg, controller):
    outcome, here = _window(name, from_deg=from_deg, controller=controller)
    c = outcome.log.columns
    assert outcome.log.termination.value == "timeout" and c["t_s"][-1] >= WINDOW_S - 0.1  # the whole window flown
    assert np.max(np.abs(c["airspeed_mps"] - here.cruise_speed_mps)) < 1.0
    assert np.max(np.abs(c["lateral_cross_track_m"])) < 1.0
    assert np.max(np.abs(c["vertical_cross_track_m"])) < 1.0


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("controller", ["nmpc", "l1"])
@pytest.mark.parametrize("plant", ["jsbsim", "point-mass"])
@pytest.mark.parametrize("name", ["aerosonde", "c172p"])
@pytest.mark.parametrize("from_deg", [90.0, 270.0])
def test_a_climbing_start_in_wind_climbs_through_the_air_at_the_angle_its_gradient_needs(name, from_deg, plant, controller):
    """A path climbing at 40 % of the airframe's climb limit, the wind 60 deg off its nose or tail: downwind the
    climb through the air is steeper than the path's gradient, upwind shallower, and the flight keeps to the path
    from the first step (a climb through the air at the path's gradient strays 0.1-3 m in these flights)."""
    climb_deg = 0.4 * math.degrees(load_airframe(name).envelope.max_climb_rad)
    outcome, here = _window(name, from_deg=from_deg, plant=plant, controller=controller, climb_deg=climb_deg)
    c = outcome.log.columns
    assert np.max(np.abs(c["airspeed_mps"] - here.cruise_speed_mps)) < 0.1
    assert np.max(np.abs(c["lateral_cross_track_m"])) < 0.2
    assert np.max(np.abs(c["vertical_cross_track_m"])) < 0.05


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("name", ["aerosonde", "c172p"])
@pytest.mark.parametrize("from_deg", DIRECTIONS_DEG)
def test_a_start_in_wind_and_light_turbulence_never_stalls(name, from_deg):
    """Five turbulence seeds: no stall and the airspeed above the minimum operating speed throughout the window."""
    for seed in range(1, 6):
        outcome, here = _window(name, from_deg=from_deg, turbulence="light", seed=seed)
        c = outcome.log.columns
        assert outcome.log.termination.value == "timeout", f"seed {seed}: {outcome.log.termination.value}"
        assert np.min(c["airspeed_mps"]) > here.min_speed_mps, f"seed {seed}"


@pytest.mark.parametrize("name", ["aerosonde", "c172p"])
@pytest.mark.parametrize("controller", ["nmpc", "l1"])
@pytest.mark.parametrize("from_deg", [0.0, 90.0, 225.0, 270.0])
def test_the_controllers_first_command_is_the_trimmed_start(name, controller, from_deg):
    """Wings level, the start's climb through the air and its airspeed: what the plant was trimmed at."""
    airframe = load_airframe(name)
    path = _straight(name, climb_deg=0.4 * math.degrees(airframe.envelope.max_climb_rad))
    scenario = _scenario(name, path, from_deg=from_deg, controller=controller)
    wind_mps = grid_wind_mps(scenario.terrain, Wind(WIND_MPS[name], math.radians(from_deg)))
    reference = reference_from_samples(path)
    start = start_condition(reference, airframe.envelope_table, wind_mps)
    state0 = PointMassPlant.from_airframe(airframe, wind_mps=wind_mps, terrain=scenario.terrain).reset(start, seed=0)
    control = make_controller(controller, envelope=airframe.envelope, lags=PointMassPlant.from_airframe(airframe).lags,
                              options={}, wind_mps=wind_mps, terrain=scenario.terrain, envelope_table=airframe.envelope_table)
    control.reset(reference, state0)
    command, _ = control.step(state0)
    assert abs(command.bank_rad) < math.radians(0.5)
    assert command.flight_path_rad == pytest.approx(start.flight_path_rad, abs=math.radians(0.2))
    assert command.airspeed_mps == pytest.approx(start.airspeed_mps, abs=0.05)


@pytest.mark.parametrize("from_deg", [0.0, 45.0, 90.0, 180.0, 270.0])
def test_the_start_flies_the_paths_gradient_over_the_ground_through_the_wind(from_deg):
    """initial_condition: air velocity plus wind along the path's tangent; in still air the path's own angles."""
    path = _straight("aerosonde", climb_deg=4.0)
    reference = reference_from_samples(path)
    tangent = reference.at(0.0).tangent
    wind = np.array([*Wind(10.0, math.radians(from_deg)).east_north_mps, 0.0])
    start = initial_condition(reference, 25.0, wind)
    air = 25.0 * np.array([math.cos(start.flight_path_rad) * math.cos(start.course_rad),
                           math.cos(start.flight_path_rad) * math.sin(start.course_rad), math.sin(start.flight_path_rad)])
    ground = air + wind
    np.testing.assert_allclose(ground / np.linalg.norm(ground), tangent, atol=1e-9)
    calm = initial_condition(reference, 25.0)
    assert (calm.course_rad, calm.flight_path_rad) == (math.atan2(tangent[1], tangent[0]), float(reference.at(0.0).flight_path_rad))
    held = initial_condition(reference, 25.0, wind, max_climb_rad=math.radians(2.0))
    assert held.flight_path_rad == math.radians(2.0)
    ground = 25.0 * math.cos(held.flight_path_rad) * np.array([math.cos(held.course_rad), math.sin(held.course_rad)]) + wind[:2]
    assert abs(ground[0] * tangent[1] - ground[1] * tangent[0]) < 1e-9  # still on the track, if below the gradient


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("from_deg", [0.0, 90.0])
def test_on_a_projected_map_the_start_in_wind_is_crabbed_in_the_maps_own_frame(tmp_path, from_deg):
    """2 deg of grid convergence (UTM 32N far east of its meridian): the crab from the wind in grid axes and
    JSBSim's true wind and heading agree, so the start keeps its airspeed and its track."""
    pytest.importorskip("pyproj")
    import dataclasses

    from pipeline.config.scenario import load_scenario
    from tests.helpers.geo_terrain import write_far_scenario

    scenario = load_scenario(write_far_scenario(tmp_path, "utm32n"))
    scenario = dataclasses.replace(scenario, flight=dataclasses.replace(scenario.flight, max_time_s=WINDOW_S))
    path = np.linspace(scenario.start_m, scenario.goal_m, 200)
    outcome = fly_scenario(scenario, path, aircraft="aerosonde", wind=(10.0, math.radians(from_deg)), seed=1)
    c = outcome.log.columns
    assert abs(outcome.tracking["grid_convergence_deg"]) > 1.9
    assert np.max(np.abs(c["airspeed_mps"] - c["airspeed_mps"][0])) < 0.1
    assert np.max(np.abs(c["lateral_cross_track_m"])) < 0.05  # crabbed for the true wind's axes instead: 0.13 m
    assert np.max(np.abs(c["vertical_cross_track_m"])) < 0.05
