"""``flightworthy batch``: its inputs (a batch file, scenarios, a folder), a bad scenario stopping it before any
job, usage errors with exit code 2."""

from __future__ import annotations

import pytest

from pipeline.batch.jobs import expand_jobs
from pipeline.cli.main import main
from pipeline.errors import ConfigError


def test_a_bad_scenario_is_rejected_before_any_job_starts(tmp_path, capsys, write_batch, tiny_scenario):
    tiny_scenario(name="broken", replace={'name = "aerosonde"': 'name = "concorde"'})
    path = write_batch('[batch]\nscenarios = ["tiny.toml", "broken.toml"]\n')
    out = tmp_path / "out"
    assert main(["batch", str(path), "--out", str(out), "--executor", "serial"]) == 2
    error = capsys.readouterr().err
    assert "broken.toml" in error and "aircraft" in error and "Traceback" not in error
    assert not out.exists() or not any(out.rglob("report.json"))


def test_usage_errors_exit_2(tmp_path, capsys):
    assert main(["batch", "--out", str(tmp_path), "--workers", "0"]) == 2
    assert main(["batch", "--out", str(tmp_path), "--seeds", "0"]) == 2
    assert main(["batch", str(tmp_path / "nope.toml"), "--out", str(tmp_path)]) == 2
    assert main(["batch", "--suite", "hrd", "--out", str(tmp_path)]) == 2
    assert main(["batch", "open_plains", "--suite", "hard", "--out", str(tmp_path)]) == 2
    assert "--suite" in capsys.readouterr().err
    with pytest.raises(SystemExit) as caught:
        main(["batch", "--out", str(tmp_path), "--executor", "cloud"])
    assert caught.value.code == 2


def test_command_inputs_batch_file_scenarios_or_folder(tmp_path, write_batch, tiny_scenario):
    from pipeline.cli.batch import config_from_inputs

    batch = write_batch('[batch]\nscenarios = ["tiny.toml"]\nplanners = ["abc"]\n')
    assert config_from_inputs([str(batch)]).planners == ("abc",)
    scenarios = tmp_path / "scenarios"
    scenarios.mkdir()
    tiny_scenario(name="b", folder=scenarios)
    tiny_scenario(name="a", folder=scenarios)
    folder = config_from_inputs([str(scenarios)])
    assert [j.scenario for j in expand_jobs(folder)] == ["a", "b"]
    listed = config_from_inputs([str(scenarios / "b.toml"), "open_plains"])
    assert [j.scenario for j in expand_jobs(listed)] == ["b", "open_plains"]
    with pytest.raises(ConfigError, match="only argument"):
        config_from_inputs([str(batch), "open_plains"])
    assert config_from_inputs([]).source.endswith("default.toml")


def test_the_last_line_counts_every_verdict_and_says_what_the_exit_code_means():
    from pipeline.batch.runner import BatchResult
    from pipeline.cli.batch import final_line

    class Done:
        def __init__(self, verdict):
            self.verdict = verdict

    done = tuple(Done(v) for v in ("FLYABLE", "NOT_FLYABLE", "NOT_FLYABLE"))
    line = final_line(BatchResult(summaries=done, total=4, skipped=0, interrupted=False))
    assert line == "3 of 4 jobs: 1 FLYABLE, 2 NOT_FLYABLE, 0 ERROR; exit 1 (some verdict NOT_FLYABLE)"
    all_good = BatchResult(summaries=(Done("FLYABLE"),), total=1, skipped=0, interrupted=False)
    assert final_line(all_good).endswith("exit 0 (every verdict FLYABLE)")


@pytest.mark.parametrize("quiet", [True, False])
def test_progress_on_stderr_and_quiet_keeps_only_the_last_line(tmp_path, capsys, monkeypatch, write_batch, quiet):
    import pipeline.batch.runner as runner
    from tests.helpers.batch_testkit import toy_job, toy_jobs

    real = runner.run_batch

    def toy_batch(jobs, out, **kwargs):  # the command's wiring, on the toy job kind
        return real(toy_jobs(planners=("good", "bad"), scenarios=("alpha",), seeds=1), out, job_function=toy_job,
                    scenario_reports=False, **kwargs)

    monkeypatch.setattr(runner, "run_batch", toy_batch)
    batch = write_batch('[batch]\nscenarios = ["tiny.toml"]\nplanners = ["abc", "cpso"]\n')  # 2 jobs, as the toy batch
    code = main(["batch", str(batch), "--out", str(tmp_path / "out"), "--executor", "serial", *(["--quiet"] if quiet else [])])
    lines = capsys.readouterr().err.strip().splitlines()
    assert code == 1
    assert lines[-1] == "flightworthy batch: 2 of 2 jobs: 1 FLYABLE, 1 NOT_FLYABLE, 0 ERROR; exit 1 (some verdict NOT_FLYABLE)"
    if quiet:
        assert len(lines) == 1
    else:
        assert any(line.startswith("batch: 2/2 jobs  FLYABLE 1  NOT_FLYABLE 1  ERROR 0  elapsed") for line in lines)


def test_a_report_the_batch_cannot_write_is_one_line_not_a_traceback(tmp_path, capsys, monkeypatch, write_batch):
    import pipeline.batch.runner as runner
    from tests.helpers.batch_testkit import toy_job, toy_jobs

    real = runner.run_batch

    def toy_batch(jobs, out, **kwargs):  # toy scenarios ("toy:alpha") cannot be loaded: the scenario report fails
        return real(toy_jobs(planners=("good",), scenarios=("alpha",), seeds=1), out, job_function=toy_job, **kwargs)

    monkeypatch.setattr(runner, "run_batch", toy_batch)
    batch = write_batch('[batch]\nscenarios = ["tiny.toml"]\nplanners = ["abc"]\n')
    assert main(["batch", str(batch), "--out", str(tmp_path / "out"), "--executor", "serial", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert lines[0].startswith("flightworthy batch: error: could not write the report of scenario alpha: ")
    assert lines[-1].endswith("exit 0 (every verdict FLYABLE)") and len(lines) == 2


def test_export_writes_every_planned_jobs_mission_beside_its_outputs(tmp_path, capsys, monkeypatch, write_batch):
    import json
    from pathlib import Path

    import pipeline.batch.runner as runner
    from flight.log import FLIGHT_COLUMNS
    from pipeline.batch.jobs import job_scenario
    from pipeline.config.scenario import load_scenario
    from pipeline.planning import plan, write_path_json

    def planned_only(jobs, out, **kwargs):  # real plans in the jobs' folders, no flight (tacview needs one)
        for job in jobs:
            directory = Path(out) / job.rel_dir
            directory.mkdir(parents=True)
            scenario = job_scenario(load_scenario(job.scenario_ref), job)
            write_path_json(directory, plan(scenario, planner=job.planner, seed=job.seed, budget=200, refine="nlp"))
            (directory / "flight.csv").write_text(",".join(FLIGHT_COLUMNS) + "\n")  # a flight that never started
        return runner.BatchResult(summaries=(), total=len(jobs), skipped=0, interrupted=False)

    monkeypatch.setattr(runner, "run_batch", planned_only)
    batch = write_batch('[batch]\nscenarios = ["tiny.toml"]\nplanners = ["abc", "cpso"]\n')
    out = tmp_path / "out"
    code = main(["batch", str(batch), "--out", str(out), "--executor", "serial", "--quiet",
                 "--export", "geojson", "--export", "qgc-plan", "--export", "tacview"])
    assert code == 0
    folders = sorted(p.parent for p in out.rglob("path.json"))
    assert len(folders) == 2
    for folder in folders:
        geojson = json.loads((folder / "map.geojson").read_text())
        assert geojson["type"] == "FeatureCollection" and geojson["features"]
        mission = json.loads((folder / "mission.plan").read_text())
        assert mission["fileType"] == "Plan" and mission["mission"]["items"]
        assert not (folder / "flight.acmi").exists()  # no track to replay
    assert "Traceback" not in capsys.readouterr().err
