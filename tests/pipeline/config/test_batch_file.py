"""Batch files (pipeline/config/batch_file.py): validation naming the file and the key, the scenarios' own wind,
the built-in suite."""

from __future__ import annotations

import pytest

from pipeline.batch.jobs import expand_jobs
from pipeline.config.batch_file import default_suite, load_batch, scenario_batch
from pipeline.errors import ConfigError


def test_default_wind_is_the_scenarios_own_and_named_for_it(write_batch):
    jobs = expand_jobs(scenario_batch([str(write_batch("") .parent / "tiny.toml")]))
    assert len(jobs) == 1
    assert jobs[0].wind.name == "w3at90_light" and jobs[0].wind.speed_mps == 3.0
    assert jobs[0].planner == "ipso" and jobs[0].controller == "nmpc" and jobs[0].aircraft == "aerosonde"


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ('[batch]\nscenarios = ["tiny.toml"]\nplaners = ["ipso"]\n', "unknown key 'planers'"),
        ('[batch]\nscenarios = "tiny.toml"\n', "[batch] scenarios: expected an array of non-empty strings, got string 'tiny.toml'"),
        ('[batch]\nscenarios = ["tiny.toml"]\nseeds = 0\n', "[batch] seeds: expected a value >= 1, got 0"),
        ('[batch]\nscenarios = ["tiny.toml"]\nseeds = 1.5\n', "[batch] seeds: expected an integer, got number 1.5"),
        ('[batch]\nscenarios = ["tiny.toml"]\nplanners = ["ipsoo"]\n', "unknown planner 'ipsoo' (did you mean 'ipso'?)"),
        ('[batch]\nscenarios = ["tiny.toml"]\nwinds = [ { name = "x", speed_mps = 1.0, turbulance = "light" } ]\n', "unknown key 'turbulance'"),
        ('[batch]\nscenarios = ["tiny.toml"]\nwinds = [ { name = "x", turbulence = "hurricane" } ]\n', "turbulence: unknown turbulence 'hurricane'"),
        ('[batch]\nscenarios = ["missing.toml"]\n', "missing.toml: scenario file not found"),
        ('[batch]\nscenarios = ["tiny.toml", "tiny.toml"]\n', "[batch] scenarios: expected no duplicates"),
        ('[batch]\nscenarios = ["nosuchbuiltin"]\n', "neither a scenario file nor a built-in"),
        ('scenarios = ["tiny.toml"]\n', "unknown top-level key 'scenarios'"),
        ('[batch\n', "invalid TOML"),
        ('[batch]\nscenarios = ["tiny.toml"]\nturbulence_seeds = 0\n', "[batch] turbulence_seeds: expected a value >= 1, got 0"),
        ('[batch]\nscenarios = ["tiny.toml"]\nturbulence_seeds = 1001\n', "[batch] turbulence_seeds: expected a value <= 1000, got 1001"),
        ('[batch]\nscenarios = ["tiny.toml"]\nturbulence_seeds = 2.5\n', "[batch] turbulence_seeds: expected an integer, got number 2.5"),
        ('[batch]\nscenarios = ["tiny.toml"]\nturbulence_seeds = "10"\n', "[batch] turbulence_seeds: expected an integer"),
        ('[batch]\nscenarios = ["tiny.toml"]\nturbulence_seed = 10\n', "unknown key 'turbulence_seed' (did you mean 'turbulence_seeds'?"),
        ('[batch]\nscenarios = ["tiny.toml"]\nmin_p_flyable = 0.0\n', "[batch] min_p_flyable: expected a value > 0, got 0"),
        ('[batch]\nscenarios = ["tiny.toml"]\nmin_p_flyable = 1.5\n', "[batch] min_p_flyable: expected a value <= 1, got 1.5"),
    ],
)
def test_bad_batch_files_are_rejected_naming_file_and_key(write_batch, body, expected):
    path = write_batch(body)
    with pytest.raises(ConfigError) as caught:
        expand_jobs(load_batch(path))
    assert expected in str(caught.value)


def test_the_builtin_suite_expands(tmp_path):
    suite = default_suite()
    jobs = expand_jobs(suite)
    scenarios = {j.scenario for j in jobs}
    assert len(scenarios) >= 6
    assert {j.planner for j in jobs} == {"ipso", "cpso", "abc", "afsa", "cmaes"}  # ompl needs its extra: not in the suite
    assert len(jobs) == len(scenarios) * 5 * suite.seeds


def test_the_hard_suite_expands_to_its_eight_scenarios_and_every_available_planner(monkeypatch):
    from pipeline import registry
    from pipeline.config.batch_file import load_suite, suite_names

    assert {"default", "hard"} <= set(suite_names())
    suite, missing = load_suite("hard")
    jobs = expand_jobs(suite)
    assert len({j.scenario for j in jobs}) == 8
    assert missing == () and "ompl" in suite.planners  # the test extra installs OMPL
    monkeypatch.setattr(registry, "planner_available", lambda name: name != "ompl")
    suite, missing = load_suite("hard")
    assert missing == ("ompl",) and "ompl" not in suite.planners and len(suite.planners) == 5


def test_an_unknown_suite_names_the_option_and_the_suites():
    from pipeline.config.batch_file import load_suite

    with pytest.raises(ConfigError) as caught:
        load_suite("hrd")
    assert "--suite" in str(caught.value) and "did you mean 'hard'" in str(caught.value)
