"""Batch files read by the one settings engine: the scenario files' rules and defaults, every problem at once."""

from __future__ import annotations

import math

import pytest

from pipeline.config.batch_file import load_batch
from pipeline.config.scenario import WindConfig
from pipeline.errors import ConfigError


def write(tmp_path, body: str):
    path = tmp_path / "batch.toml"
    path.write_text(body)
    return path


def test_a_wind_without_direction_blows_from_where_a_scenario_s_does(tmp_path):
    config = load_batch(write(tmp_path, '[batch]\nscenarios = ["uav_hills"]\nwinds = [ { name = "breeze", speed_mps = 4 } ]\n'))
    (wind,) = config.winds
    assert math.radians(wind.from_deg) == pytest.approx(WindConfig().from_rad)
    assert wind.speed_mps == 4.0 and isinstance(wind.speed_mps, float) and wind.turbulence == "none"


def test_every_problem_of_a_batch_file_at_once(tmp_path):
    body = ('[batch]\nscenarios = ["uav_hills"]\nseeds = 2.0\nroot_seed = true\nplaners = ["ipso"]\n'
            'winds = [ { name = "Gust", speed_mps = -1.0, turbulence = "moderat" } ]\n')
    path = write(tmp_path, body)
    with pytest.raises(ConfigError) as caught:
        load_batch(path)
    lines = caught.value.problems
    assert all(line.startswith(f"{path}: [batch") for line in lines)
    texts = [line[len(str(path)) + 2:] for line in lines]
    assert texts == [
        "[batch] unknown key 'planers' (did you mean 'planners'? known: description, root_seed, scenarios, planners, seeds, "
        "controllers, aircraft, winds, refine, turbulence_seeds, min_p_flyable)",
        "[batch] root_seed: expected an integer, got boolean True",
        "[batch] seeds: expected an integer, got number 2.0",
        "[batch.winds[0]] name: expected a name [a-z0-9_] of at most 64 characters, got 'Gust'",
        "[batch.winds[0]] speed_mps: expected a value >= 0, got -1",
        "[batch.winds[0]] turbulence: unknown turbulence 'moderat' (did you mean 'moderate'?); expected one of 'none', 'light', 'moderate', 'severe'",
    ]


def test_duplicate_names_and_empty_lists_are_refused(tmp_path):
    for body, expected in (
        ('[batch]\nscenarios = []\n', "[batch] scenarios: expected at least 1 entry, got 0"),
        ('[batch]\nscenarios = ["uav_hills", "uav_hills"]\n', "[batch] scenarios: expected no duplicates"),
        ('[batch]\nscenarios = ["uav_hills"]\nwinds = [ { name = "a" }, { name = "a" } ]\n', "[batch] winds: names must be unique"),
        ('[batch]\nscenarios = ["uav_hills"]\naircraft = ["x:Y"]\n', "[batch] aircraft: bad name 'x:Y'"),
    ):
        with pytest.raises(ConfigError) as caught:
            load_batch(write(tmp_path, body))
        assert expected in str(caught.value), str(caught.value)
