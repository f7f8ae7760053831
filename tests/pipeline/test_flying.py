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
