"""pipeline.reproduce.experiment: which experiments the flags ask for, and one experiment's record of itself."""

from __future__ import annotations

import pytest

from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from pipeline.reproduce.experiment import ABLATION, COMPARE, experiments_to_run, run_experiment


@pytest.mark.parametrize("flags, expected", [
    ({}, [COMPARE]),
    ({"ablation": True}, [ABLATION]),
    ({"init_study_asked": True}, []),
    ({"init_study_asked": True, "compare": True}, [COMPARE]),
])
def test_the_comparison_runs_unless_something_else_is_asked_for(flags, expected):
    assert experiments_to_run(**{"compare": False, "ablation": False, "init_study_asked": False, **flags}) == expected


def test_the_comparison_and_the_ablation_refuse_one_folder():
    with pytest.raises(ConfigError, match="write the same files"):
        experiments_to_run(compare=True, ablation=True, init_study_asked=False)


def test_an_experiment_records_its_settings():
    scenario = load_scenario("paper")
    result = run_experiment(scenario, "paper", ABLATION, runs=1, root_seed=3, budget="equal", evaluations=60)
    assert result.budget == 60 and result.reference == "full" and not result.paper
    assert {r.algorithm for r in result.records} == set(result.settings["arms"]) == {arm.label for arm in result.arms}
    assert all(r.evaluations == 60 for r in result.records)
    assert result.settings_lines[1] == "budget: equal budget: 60 fitness evaluations per run"
