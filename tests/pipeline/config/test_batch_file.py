"""Batch files: validation before any job, deterministic expansion, stable seeds, CLI exit code 2."""

from __future__ import annotations

import pytest

from pipeline.batch.jobs import expand_jobs
from pipeline.config.batch_file import default_suite, load_batch, scenario_batch
from pipeline.cli.main import main
from pipeline.errors import ConfigError
from pipeline.seeds import derive_seed

SCENARIO = """
name = "tiny"
[terrain]
kind = "gaussian"
size_m = [1000.0, 1000.0]
ceiling_m = 400.0
peaks = [ { x_m = 500.0, y_m = 500.0, h_m = 60.0, sx_m = 150.0, sy_m = 150.0 } ]
[start]
position_m = [100.0, 100.0, 120.0]
[goal]
position_m = [900.0, 900.0, 120.0]
[aircraft]
name = "aerosonde"
[wind]
speed_mps = 3.0
from_deg = 90.0
turbulence = "light"
"""


def write_batch(tmp_path, body: str, name: str = "batch.toml"):
    (tmp_path / "tiny.toml").write_text(SCENARIO)
    path = tmp_path / name
    path.write_text(body)
    return path


def test_expansion_order_labels_and_seeds(tmp_path):
    path = write_batch(tmp_path, """
[batch]
root_seed = 5
scenarios = ["tiny.toml"]
planners = ["ipso", "cpso"]
seeds = 2
controllers = ["nmpc", "l1"]
winds = [ { name = "calm", speed_mps = 0.0, from_deg = 0.0, turbulence = "none" },
          { name = "gusty", speed_mps = 5.0, from_deg = 270.0, turbulence = "moderate" } ]
""")
    jobs = expand_jobs(load_batch(path))
    assert len(jobs) == 2 * 2 * 2 * 2
    assert jobs[0].rel_dir == "tiny/ipso-nmpc-aerosonde-calm/seed-0"
    assert jobs[1].rel_dir == "tiny/ipso-nmpc-aerosonde-calm/seed-1"
    assert jobs[-1].rel_dir == "tiny/cpso-l1-aerosonde-gusty/seed-1"
    assert len({j.rel_dir for j in jobs}) == len(jobs)
    assert len({j.seed for j in jobs}) == len(jobs)
    assert jobs[0].seed == derive_seed(5, "tiny", "ipso", "nmpc", "aerosonde", "calm", 0)
    assert len({j.settings_key for j in jobs}) == len(jobs)
    assert expand_jobs(load_batch(path)) == jobs  # deterministic


def test_adding_a_planner_does_not_change_other_seeds(tmp_path):
    one = expand_jobs(load_batch(write_batch(tmp_path, '[batch]\nscenarios = ["tiny.toml"]\nplanners = ["ipso"]\n', "a.toml")))
    two = expand_jobs(load_batch(write_batch(tmp_path, '[batch]\nscenarios = ["tiny.toml"]\nplanners = ["abc", "ipso"]\n', "b.toml")))
    assert one[0] == two[1]


def test_default_wind_is_the_scenarios_own_and_named_for_it(tmp_path):
    jobs = expand_jobs(scenario_batch([str(write_batch(tmp_path, "") .parent / "tiny.toml")]))
    assert len(jobs) == 1
    assert jobs[0].wind.name == "w3at90_light" and jobs[0].wind.speed_mps == 3.0
    assert jobs[0].planner == "ipso" and jobs[0].controller == "nmpc" and jobs[0].aircraft == "aerosonde"


def test_settings_key_follows_the_scenario_contents(tmp_path):
    path = write_batch(tmp_path, '[batch]\nscenarios = ["tiny.toml"]\n')
    before = expand_jobs(load_batch(path))[0]
    (tmp_path / "tiny.toml").write_text(SCENARIO.replace("h_m = 60.0", "h_m = 61.0"))
    after = expand_jobs(load_batch(path))[0]
    assert before.seed == after.seed and before.settings_key != after.settings_key


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ('[batch]\nscenarios = ["tiny.toml"]\nplaners = ["ipso"]\n', "unknown key 'planers'"),
        ('[batch]\nscenarios = "tiny.toml"\n', "key 'scenarios' must be a list"),
        ('[batch]\nscenarios = ["tiny.toml"]\nseeds = 0\n', "key 'seeds' must be an integer >= 1"),
        ('[batch]\nscenarios = ["tiny.toml"]\nseeds = 1.5\n', "key 'seeds' must be an integer"),
        ('[batch]\nscenarios = ["tiny.toml"]\nplanners = ["ipsoo"]\n', "unknown planner 'ipsoo' (did you mean 'ipso'?)"),
        ('[batch]\nscenarios = ["tiny.toml"]\nwinds = [ { name = "x", speed_mps = 1.0, turbulance = "light" } ]\n', "unknown key 'turbulance'"),
        ('[batch]\nscenarios = ["tiny.toml"]\nwinds = [ { name = "x", turbulence = "hurricane" } ]\n', "turbulence must be one of"),
        ('[batch]\nscenarios = ["missing.toml"]\n', "missing.toml: scenario file not found"),
        ('[batch]\nscenarios = ["tiny.toml", "tiny.toml"]\n', "without duplicates"),
        ('[batch]\nscenarios = ["nosuchbuiltin"]\n', "neither a scenario file nor a built-in"),
        ('scenarios = ["tiny.toml"]\n', "unknown top-level key 'scenarios'"),
        ('[batch\n', "not valid TOML"),
    ],
)
def test_bad_batch_files_are_rejected_naming_file_and_key(tmp_path, body, expected):
    path = write_batch(tmp_path, body)
    with pytest.raises(ConfigError) as caught:
        expand_jobs(load_batch(path))
    assert expected in str(caught.value)


def test_a_bad_scenario_is_rejected_before_any_job_starts(tmp_path, capsys):
    (tmp_path / "broken.toml").write_text(SCENARIO.replace('name = "aerosonde"', 'name = "concorde"').replace('"tiny"', '"broken"'))
    path = write_batch(tmp_path, '[batch]\nscenarios = ["tiny.toml", "broken.toml"]\n')
    out = tmp_path / "out"
    assert main(["batch", str(path), "--out", str(out), "--executor", "serial"]) == 2
    error = capsys.readouterr().err
    assert "broken.toml" in error and "aircraft" in error and "Traceback" not in error
    assert not out.exists() or not any(out.rglob("report.json"))


def test_usage_errors_exit_2(tmp_path, capsys):
    assert main(["batch", "--out", str(tmp_path), "--workers", "0"]) == 2
    assert main(["batch", "--out", str(tmp_path), "--seeds", "0"]) == 2
    assert main(["batch", str(tmp_path / "nope.toml"), "--out", str(tmp_path)]) == 2
    with pytest.raises(SystemExit) as caught:
        main(["batch", "--out", str(tmp_path), "--executor", "cloud"])
    assert caught.value.code == 2
def test_the_builtin_suite_expands(tmp_path):
    suite = default_suite()
    jobs = expand_jobs(suite)
    scenarios = {j.scenario for j in jobs}
    assert len(scenarios) >= 6
    assert {j.planner for j in jobs} == {"ipso", "cpso", "abc", "afsa"}
    assert len(jobs) == len(scenarios) * 4 * suite.seeds


def test_command_inputs_batch_file_scenarios_or_folder(tmp_path):
    from pipeline.cli.batch import config_from_inputs

    batch = write_batch(tmp_path, '[batch]\nscenarios = ["tiny.toml"]\nplanners = ["abc"]\n')
    assert config_from_inputs([str(batch)]).planners == ("abc",)
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    (scenarios / "b.toml").write_text(SCENARIO.replace('"tiny"', '"b"'))
    (scenarios / "a.toml").write_text(SCENARIO.replace('"tiny"', '"a"'))
    folder = config_from_inputs([str(scenarios)])
    assert [j.scenario for j in expand_jobs(folder)] == ["a", "b"]
    listed = config_from_inputs([str(scenarios / "b.toml"), "open_plains"])
    assert [j.scenario for j in expand_jobs(listed)] == ["b", "open_plains"]
    with pytest.raises(ConfigError, match="only argument"):
        config_from_inputs([str(batch), "open_plains"])
    assert config_from_inputs([]).source.endswith("default.toml")
