"""`plan --report` and `fly --report` write the flyability report; a flight that never started is NOT_FLYABLE."""

import json

import numpy as np

from pipeline.flyability.checker import check
from pipeline.cli.main import main
from pipeline.flyability.limits import PAPER_LIMITS
from pipeline.config.scenario import load_scenario
from pipeline.flyability.trajectory import trajectory_from_path
from pipeline.flyability.verdict import NOT_FLYABLE, decide


def _report(folder):
    report = json.loads((folder / "report.json").read_text())
    html = (folder / "report.html").read_text()
    assert report["verdict"] in html and "<img" in html
    return report


def test_plan_report_judges_the_plan_and_its_exit_code_follows_the_verdict(tmp_path):
    out = tmp_path / "plan"
    code = main(["plan", "uav_hills", "--planner", "cpso", "--seed", "1", "--budget", "400", "--quiet", "--out", str(out), "--report"])
    report = _report(out)
    assert report["basis"] == "planned"
    assert code == {"FLYABLE": 0, "NOT_FLYABLE": 1}[report["verdict"]]


def test_fly_report_judges_the_flight_of_a_path_json(tmp_path):
    plan_dir, fly_dir = tmp_path / "plan", tmp_path / "fly"
    main(["plan", "uav_hills", "--planner", "cpso", "--seed", "1", "--budget", "400", "--quiet", "--out", str(plan_dir)])
    code = main(["fly", "uav_hills", "--path", str(plan_dir / "path.json"), "--plant", "point-mass", "--out", str(fly_dir), "--report"])
    report = _report(fly_dir)
    assert report["basis"] == "flown"
    assert report["termination"] == json.loads((fly_dir / "tracking.json").read_text())["termination"]
    assert code == {"FLYABLE": 0, "NOT_FLYABLE": 1}[report["verdict"]]


def test_a_flight_that_never_started_is_not_flyable_and_keeps_the_plan_reasons():
    scenario = load_scenario("paper")
    line = np.linspace(scenario.start_m, scenario.goal_m, 50)  # straight through the peaks
    planned = check(trajectory_from_path(line, 10.0), PAPER_LIMITS, scenario.terrain, source="planned")
    verdict = decide(planned=planned, flown=None, termination="trim_failed")
    assert verdict.verdict == NOT_FLYABLE
    assert verdict.reasons[-1] == "the flight did not start (termination: trim_failed)"
    assert any(reason.startswith("planned: ") for reason in verdict.reasons[:-1])
    assert decide(planned=planned, flown=None).reasons[-1] != verdict.reasons[-1]
