"""Flying a scenario (pipeline/flying.py): degenerate paths and controller rates are configuration errors
naming the file and key, before the flight starts (docs/flight.md#flightworthy-fly); JSBSim flies at the
terrain's latitude and longitude, or at the default point and says so (plant_reference)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from aircraft.types import InitialCondition
from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from pipeline.flying import check_controller_rate, fly_scenario, plant_reference


def test_a_path_of_identical_samples_is_a_config_error_naming_the_path(tiny_scenario):
    scenario = load_scenario(tiny_scenario())
    samples = np.tile(scenario.start_m, (20, 1))
    with pytest.raises(ConfigError, match=r"path\.json: the path cannot be flown: .*two distinct samples") as error:
        fly_scenario(scenario, samples, seed=0, plant="point-mass", path_source="path.json")
    assert error.value.key == "samples_m"


def test_a_vanishing_controller_rate_is_refused_when_the_scenario_loads(tiny_scenario):
    with pytest.raises(ConfigError, match=r"\[controller\] rate_hz: expected a value >= 1, got 1e-300"):
        load_scenario(tiny_scenario('[controller]\nname = "l1"\nrate_hz = 1e-300\n'))


def test_a_controller_faster_than_the_plant_is_a_config_error_not_an_instant_goal(tiny_scenario):
    scenario = load_scenario(tiny_scenario('[controller]\nname = "l1"\nrate_hz = 100.0\n'))  # aerosonde: 60 Hz
    samples = np.linspace(scenario.start_m, scenario.goal_m, 50)
    with pytest.raises(ConfigError, match=r"\[controller\] rate_hz: the controller rate must be 1 to 60 Hz") as error:
        fly_scenario(scenario, samples, seed=0, plant="jsbsim")
    assert error.value.key == "controller.rate_hz"
    assert check_controller_rate(scenario, plant="point-mass") == pytest.approx(1 / 120)  # 100 Hz is fine at 120 Hz


def test_a_terrain_without_geo_reference_flies_at_the_default_point_and_says_so():
    reference, where = plant_reference(load_scenario("paper").terrain)
    assert (reference.lat_deg, reference.lon_deg) == (45.0, 7.0) == (where["jsbsim_reference_lat_deg"], where["jsbsim_reference_lon_deg"])
    assert where["jsbsim_reference"].startswith("default: the terrain has no geo-reference")


def test_a_geo_referenced_terrain_puts_the_origin_where_its_crs_says():
    terrain = load_scenario("dem_front").terrain
    reference, where = plant_reference(terrain)
    lon, lat = terrain.geo.origin_lonlat()
    assert (reference.lat_deg, reference.lon_deg) == (lat, lon)
    assert 36.4 < lat < 36.8 and -84.5 < lon < -84.0  # Tennessee, not 45 N 7 E
    assert where["jsbsim_reference"] == "the terrain's geo-reference, EPSG:4326"
    assert where["jsbsim_reference_offset_max_m"] < 10.0  # JSBSim's tangent plane vs the map's frame over a 7 km x 6 km map


@pytest.mark.jsbsim
def test_jsbsim_starts_at_the_start_positions_latitude_and_longitude():
    from aircraft.jsbsim_plant import JSBSimPlant

    scenario = load_scenario("dem_front")
    reference, where = plant_reference(scenario.terrain)
    plant = JSBSimPlant("c172p", scenario.terrain, reference=reference)
    try:
        state = plant.reset(InitialCondition(np.array(scenario.start_m), math.radians(160.0), 0.0, 50.0), seed=0)
        lat, lon = plant._fdm["position/lat-geod-deg"], plant._fdm["position/long-gc-deg"]
    finally:
        plant.close()
    np.testing.assert_allclose(state.position_m, scenario.start_m, atol=0.05)  # the ENU frame round trip
    true_lon, true_lat = scenario.terrain.geo.enu_to_lonlat(*scenario.start_m[:2])
    metres = math.hypot((lon - float(true_lon)) * 89_500.0, (lat - float(true_lat)) * 111_000.0)
    assert metres <= where["jsbsim_reference_offset_max_m"] + 0.5


def test_a_flight_is_frozen_and_renders_its_tracking_json(tmp_path):
    import dataclasses
    import json

    from pipeline.flying import write_flight_outputs

    scenario = load_scenario("open_plains")
    samples = np.linspace(scenario.start_m, scenario.goal_m, 60)
    flight = fly_scenario(scenario, samples, seed=1, plant="point-mass")
    with pytest.raises(dataclasses.FrozenInstanceError):
        flight.seed = 2
    assert not flight.path_samples_m.flags.writeable
    files = write_flight_outputs(tmp_path, flight, plot=False)
    assert json.loads(files["tracking.json"].read_text()) == flight.to_dict()
    assert flight.to_dict()["scenario"] == "open_plains" and flight.to_dict()["plant"] == "point-mass"


@pytest.mark.jsbsim
@pytest.mark.slow
@pytest.mark.parametrize("grid", ["utm32n", "ch1903plus"])
def test_a_10_km_jsbsim_flight_on_a_far_grid_is_where_pyproj_puts_it(grid):
    """2 deg of grid convergence: JSBSim's own latitude/longitude over a 10 km flight (straight, a turn, straight)
    is pyproj's conversion of the flown ENU position; the flown velocity integrates to the flown displacement
    (convergence and scale applied); the flown yaw is JSBSim's true heading through the convergence."""
    pytest.importorskip("pyproj")
    from aircraft.jsbsim_plant import JSBSimPlant
    from aircraft.types import Command
    from tests.helpers.geo_terrain import flat_map

    terrain = flat_map(grid)
    frame, where = plant_reference(terrain)
    assert abs(where["grid_convergence_deg"]) > 1.9 and where["jsbsim_reference_offset_max_m"] < 1e-3
    plant = JSBSimPlant("c172p", terrain, reference=frame)
    rows = []
    try:
        state = plant.reset(InitialCondition(np.array([1500.0, 3000.0, 900.0]), math.radians(60.0), 0.0, 50.0), seed=0)
        flown_m = 0.0
        while flown_m < 10_000.0 and plant.termination is None:
            bank = math.radians(20.0) if 4000.0 < flown_m < 5500.0 else 0.0
            previous = state.position_m
            state = plant.step(Command(bank, 0.0, 50.0))
            flown_m += math.dist(previous[:2], state.position_m[:2])
            fdm = plant._fdm
            rows.append((state.t_s, *state.position_m, *state.velocity_mps[:2], state.yaw_rad,
                         fdm["position/lat-geod-deg"], fdm["position/long-gc-deg"], fdm["attitude/psi-rad"]))
    finally:
        plant.close()
    t, x, y, z, vx, vy, yaw, lat, lon, psi = np.array(rows).T
    assert plant.termination is None and len(t) > 20_000
    want_lon, want_lat = terrain.geo.enu_to_lonlat(x, y)
    east_m, north_m = 111_320.0 * math.cos(math.radians(float(lat[0]))), 111_132.0
    assert np.max(np.hypot((lon - want_lon) * east_m, (lat - want_lat) * north_m)) < 1.0
    integrated = np.array([np.trapezoid(vx, t), np.trapezoid(vy, t)])
    assert np.linalg.norm(integrated - [x[-1] - x[0], y[-1] - y[0]]) < 1.0
    heading_off = np.angle(np.exp(1j * (terrain.geo.true_heading_rad(x, y, yaw) - psi)))
    assert np.max(np.abs(heading_off)) < 1e-5


def test_the_wind_from_true_north_blows_along_the_grid_turned_by_the_convergence():
    pytest.importorskip("pyproj")
    from aircraft.plant import Wind
    from pipeline.flying import grid_wind_mps
    from tests.helpers.geo_terrain import flat_map

    terrain = flat_map("utm32n")
    east, north, up = grid_wind_mps(terrain, Wind(10.0, 0.0))  # from true north: blows to true south
    convergence = float(terrain.geo.convergence_deg(7000.0, 7000.0))
    assert math.degrees(math.atan2(east, north)) % 360.0 == pytest.approx(180.0 - convergence, abs=1e-4)
    assert math.hypot(east, north) == pytest.approx(10.0, rel=2e-4) and up == 0.0  # the scale factor, 1.00016
    assert grid_wind_mps(load_scenario("paper").terrain, Wind(10.0, 0.0)) == pytest.approx((0.0, -10.0, 0.0), abs=1e-12)


@pytest.mark.slow
def test_a_cold_compile_cache_says_what_compiles_before_the_flight(tiny_scenario, tmp_path, monkeypatch):
    from flight import codegen, nearest, rti_step

    if codegen.c_compiler() is None:
        pytest.skip("no C compiler on this machine")
    monkeypatch.setenv("FLIGHTWORTHY_CACHE", str(tmp_path / "cache"))  # a first run on this machine
    scenario = load_scenario(tiny_scenario('[controller]\nname = "nmpc"\noptions = { horizon_steps = 4, dt_s = 0.5 }\n'))
    heard = []
    nearest.library.cache_clear()
    rti_step.library.cache_clear()
    try:
        fly_scenario(scenario, np.linspace(scenario.start_m, scenario.goal_m, 50), seed=0, plant="point-mass",
                     on_compile=heard.append)
    finally:
        nearest.library.cache_clear()  # the next flight finds its libraries in the real cache again
        rti_step.library.cache_clear()
    assert "compiling the NMPC for aerosonde (once per machine)" in heard
    assert "compiling the path search's C code (once per machine)" in heard
    assert heard.count(None) == len(heard) // 2 and heard[-1] is None  # each compile's end said
