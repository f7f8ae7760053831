"""``flightworthy plan``: path.json and path.png, same seed same path, errors exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.cli.main import main
from pipeline.errors import ConfigError
from pipeline.planning import decision_bounds, plan, read_path_json
from pipeline.config.scenario import load_scenario


def _run(tmp_path, name, *extra):
    out = tmp_path / name
    code = main(["plan", "paper", "--planner", "cpso", "--seed", "3", "--budget", "300", "--out", str(out), "--quiet", *extra])
    return code, out


def test_plan_writes_valid_path_json_and_png(tmp_path):
    code, out = _run(tmp_path, "a")
    assert code == 0
    assert (out / "path.png").stat().st_size > 10_000
    data = json.loads((out / "path.json").read_text())
    for key in ("waypoints_m", "samples_m", "fitness", "planner", "seed", "evaluations", "history", "iterations", "wall_time_s", "limits"):
        assert key in data
    assert data["planner"] == "cpso" and data["seed"] == 3 and data["evaluations"] == 300 and data["budget"] == 300
    assert set(data["fitness"]) == {"total", "length", "curvature", "climb", "collision"}
    planned = read_path_json(out / "path.json")
    scenario = load_scenario("paper")
    assert planned.waypoints_m.shape == (6, 3) and planned.samples_m.shape == (100, 3)
    np.testing.assert_allclose(planned.waypoints_m[0], scenario.start_m)
    np.testing.assert_allclose(planned.waypoints_m[-1], scenario.goal_m)
    assert decision_bounds(scenario).contains(planned.waypoints_m[1:-1].reshape(1, -1))
    assert planned.fitness["total"] == pytest.approx(sum(planned.fitness[k] for k in ("length", "curvature", "climb", "collision")))
    assert planned.history_evaluations[-1] == 300


def test_same_seed_same_path(tmp_path):
    _, a = _run(tmp_path, "a")
    _, b = _run(tmp_path, "b")
    pa, pb = (read_path_json(d / "path.json") for d in (a, b))
    pc = plan(load_scenario("paper"), planner="cpso", seed=4, budget=300).result.best_path
    np.testing.assert_array_equal(pa.samples_m, pb.samples_m)
    assert pa.fitness == pb.fitness
    assert not np.array_equal(pa.samples_m, pc.samples_m)


def test_bad_planner_and_bad_budget_exit_2(tmp_path, capsys):
    assert main(["plan", "paper", "--planner", "pso2", "--seed", "1", "--out", str(tmp_path)]) == 2
    assert "unknown planner 'pso2'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        main(["plan", "paper", "--seed", "1", "--budget", "-5", "--out", str(tmp_path)])
    assert exit_info.value.code == 2


def test_unknown_planner_option_in_scenario_is_a_config_error(tmp_path):
    scenario_file = tmp_path / "s.toml"
    scenario_file.write_text(
        'name = "tiny"\n[terrain]\nkind = "gaussian"\nsize_m = [100.0, 100.0]\nceiling_m = 150.0\n'
        'peaks = [ { x_m = 50.0, y_m = 50.0, h_m = 40.0, sx_m = 10.0, sy_m = 10.0 } ]\n'
        '[start]\nposition_m = [5.0, 5.0, 10.0]\n[goal]\nposition_m = [95.0, 95.0, 10.0]\n'
        '[planner]\nname = "ipso"\noptions = { swarm_sise = 10 }\n'
    )
    scenario = load_scenario(scenario_file)
    with pytest.raises(ConfigError, match="swarm_sise") as error:
        plan(scenario, seed=1, budget=100)
    assert error.value.key == "planner.options.swarm_sise"
    # another planner ignores the IPSO options
    assert plan(scenario, planner="cpso", seed=1, budget=100).result.evaluations == 100


def test_read_path_json_errors(tmp_path):
    bad = tmp_path / "path.json"
    bad.write_text("{not json")
    with pytest.raises(ConfigError, match="not valid JSON"):
        read_path_json(bad)
    bad.write_text(json.dumps({"waypoints_m": [[0, 0, 0]], "samples_m": [], "fitness": {}}))
    with pytest.raises(ConfigError, match="waypoints_m"):
        read_path_json(bad)
