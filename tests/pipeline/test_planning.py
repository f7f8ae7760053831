"""Planning glue (pipeline/planning.py): the scenario's planner options checked at planning, path.json read back."""

from __future__ import annotations

import json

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
