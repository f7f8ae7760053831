"""Planning glue (pipeline/planning.py): the scenario's planner options checked at planning, path.json read back."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from pipeline.config.scenario import PlannerConfig, load_scenario
from pipeline.errors import ConfigError
from pipeline.planning import plan, read_path_json


def test_unknown_planner_option_in_scenario_is_a_config_error(tiny_scenario):
    scenario_file = tiny_scenario('[planner]\nname = "ipso"\noptions = { swarm_sise = 10 }\n')
    with pytest.raises(ConfigError, match="swarm_sise") as error:  # refused when the scenario is loaded
        load_scenario(scenario_file)
    assert error.value.key == "planner.options.swarm_sise"
    # plan() checks the options too (a scenario changed in code), and another planner ignores them
    scenario = load_scenario(tiny_scenario()).replace(planner=PlannerConfig(name="ipso", options={"swarm_sise": 10}))
    with pytest.raises(ConfigError, match="swarm_sise") as error:
        plan(scenario, seed=1, budget=100)
    assert error.value.key == "planner.options.swarm_sise"
    assert plan(scenario, planner="cpso", seed=1, budget=100).result.evaluations == 100


def test_read_path_json_errors(tmp_path):
    bad = tmp_path / "path.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match="not valid JSON"):
        read_path_json(bad)
    bad.write_text(json.dumps({"waypoints_m": [[0, 0, 0]], "samples_m": [], "fitness": {}}))
    with pytest.raises(ConfigError, match="waypoints_m"):
        read_path_json(bad)


def test_refinement_defaults_to_nlp_in_aircraft_mode_and_none_in_paper_mode(tiny_scenario):
    from pipeline.planning import refine_method

    assert refine_method(load_scenario("paper")) == "none"
    assert refine_method(load_scenario("uav_hills")) == "nlp"
    assert refine_method(load_scenario("uav_hills"), "none") == "none"
    assert load_scenario(tiny_scenario('[planner]\nrefine = "nlp"\n')).planner.refine == "nlp"
    with pytest.raises(ConfigError, match="refine") as error:
        load_scenario(tiny_scenario('[planner]\nrefine = "ipopt"\n'))
    assert error.value.key == "planner.refine"


def _v1_payload(path_json: dict) -> dict:
    """The same plan as a version-1 file wrote it: no raw, no refinement."""
    old = {k: v for k, v in path_json.items() if k not in ("raw", "refinement")}
    return {**old, "schema_version": 1}


def test_path_json_round_trip_version_2_and_version_1(tmp_path):
    from pipeline.planning import PATH_SCHEMA_VERSION, path_json, write_path_json

    scenario = load_scenario("uav_hills")
    outcome = plan(scenario, planner="cpso", seed=2, budget=200)
    assert outcome.refinement is not None and outcome.refine_method == "nlp"
    file = write_path_json(tmp_path, outcome)
    assert json.loads(file.read_text()) == json.loads(json.dumps(outcome.to_dict()))  # the outcome renders itself
    read = read_path_json(file)
    assert read.schema_version == PATH_SCHEMA_VERSION == 2
    raw = outcome.raw_path  # the planner's own path, as written (resampled in aircraft mode)
    np.testing.assert_array_equal(read.raw_samples_m, raw.samples_m)
    np.testing.assert_array_equal(read.samples_m, outcome.path_to_fly.samples_m)
    assert read.refinement["status"] == outcome.refinement.status
    assert read.refinement["length_m"] == pytest.approx(outcome.path_to_fly.length_m)
    if outcome.refinement.converged:
        assert read.raw is not read and read.raw.samples_m.shape == raw.samples_m.shape
    old_file = tmp_path / "v1.json"
    old_file.write_text(json.dumps(_v1_payload(path_json(outcome))))
    old = read_path_json(old_file)
    assert old.schema_version == 1 and old.refinement is None and old.raw is old
    np.testing.assert_array_equal(old.raw_samples_m, old.samples_m)
    unknown = tmp_path / "v9.json"
    unknown.write_text(json.dumps({**path_json(outcome), "schema_version": 9}))
    with pytest.raises(ConfigError, match="schema_version"):
        read_path_json(unknown)


def test_the_plugin_form_of_the_scenarios_planner_plans_with_its_options():
    scenario = load_scenario("open_plains")
    scenario = scenario.replace(planner=dataclasses.replace(scenario.planner, options={"swarm_size": 12}))
    assert scenario.planner.name == "ipso"
    by_name = plan(scenario, seed=5, budget=120, refine="none")
    by_reference = plan(scenario, planner="planners.ipso:IPSO", seed=5, budget=120, refine="none")
    defaults = plan(load_scenario("open_plains"), planner="planners.ipso:IPSO", seed=5, budget=120, refine="none")
    assert by_reference.planner == "planners.ipso:IPSO" and by_reference.result.optimizer == "ipso"
    np.testing.assert_array_equal(by_reference.path_to_fly.samples_m, by_name.path_to_fly.samples_m)
    assert by_name.result.iterations == by_reference.result.iterations != defaults.result.iterations  # a swarm of 12
