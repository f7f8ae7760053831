"""How a checked flight ended (pipeline/cli/check.py, pipeline/flyability/termination.py): from the log
alone or from a tracking summary that provably belongs to it, with the goal radius the flight recorded.

docs/flyability.md, "How the flight ended": a stale tracking.json beside a log cut short never makes
it FLYABLE; the verdict of a log is the same with and without ``--path`` and agrees with ``fly --report``.
"""

from __future__ import annotations

import json
import math
import shutil
from pathlib import Path

import pytest

from pipeline.cli.main import main
from pipeline.config.scenario import load_scenario
from pipeline.flyability.termination import read_log_record, run_id
from pipeline.flyability.trajectory import read_flight_csv

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def flight(tmp_path_factory) -> Path:
    """uav_hills planned with cpso and flown on the point mass with ``--report``: FLYABLE, goal reached."""
    folder = tmp_path_factory.mktemp("flight")
    code = main(["fly", "uav_hills", "--planner", "cpso", "--plant", "point-mass", "--seed", "0", "--report", "--out", str(folder)])
    assert code == 0
    return folder


def _check(log: Path, out: Path, *extra) -> tuple[int, dict]:
    code = main(["check", str(log), "--scenario", "uav_hills", "--no-figures", "--out", str(out), *map(str, extra)])
    return code, json.loads((out / "report.json").read_text())


def test_fly_records_one_goal_radius_in_tracking_and_log(flight):
    tracking = json.loads((flight / "tracking.json").read_text())
    record = read_log_record(flight / "flight.csv")
    flown = read_flight_csv(flight / "flight.csv")
    assert record.goal_radius_m == tracking["goal_radius_m"] > 0
    assert (record.run_id, record.rows) == (tracking["run_id"], tracking["log_rows"]) == (run_id(flown.t_s, flown.position_m), len(flown))


def test_log_checked_alone_agrees_with_fly_report_with_and_without_path(flight, tmp_path):
    alone = tmp_path / "alone"
    alone.mkdir()
    shutil.copy(flight / "flight.csv", alone / "flight.csv")  # no tracking.json beside it
    fly_report = json.loads((flight / "report.json").read_text())
    code, report = _check(alone / "flight.csv", tmp_path / "a")
    code_path, report_path = _check(alone / "flight.csv", tmp_path / "b", "--path", flight / "path.json")
    assert report["termination"] == report_path["termination"] == fly_report["termination"] == "goal_reached"
    assert report["verdict"] == report_path["verdict"] == fly_report["verdict"] == "FLYABLE"
    assert code == code_path == 0
    assert "recorded in the log's first line" in report["termination_source"]


def test_tracking_beside_its_own_log_is_used(flight, tmp_path):
    code, report = _check(flight / "flight.csv", tmp_path / "out")
    assert code == 0 and report["termination"] == "goal_reached"
    assert "tracking.json" in report["termination_source"]
    assert report["tracking"]["run_id"] == json.loads((flight / "tracking.json").read_text())["run_id"]


@pytest.mark.parametrize("fraction", [0.0015, 0.05, 0.25, 0.5, 0.75, 0.9, 0.97, 0.995])
def test_log_cut_short_beside_a_stale_tracking_is_never_flyable(flight, tmp_path, fraction):
    """A flight.csv cut after a fraction of its rows, its whole flight's tracking.json beside it."""
    lines = (flight / "flight.csv").read_text().splitlines(keepends=True)
    record, header, rows = lines[0], lines[1], lines[2:]
    keep = max(2, int(fraction * len(rows)))
    cut = tmp_path / "cut"
    cut.mkdir()
    (cut / "flight.csv").write_text(record + header + "".join(rows[:keep]))
    shutil.copy(flight / "tracking.json", cut / "tracking.json")
    goal = load_scenario("uav_hills").goal_m
    radius = read_log_record(flight / "flight.csv").goal_radius_m
    last = read_flight_csv(cut / "flight.csv").position_m[-1]
    stopped_short = math.dist(last, goal) > radius
    for extra in ((), ("--path", flight / "path.json")):
        code = main(["check", str(cut / "flight.csv"), "--scenario", "uav_hills", "--no-figures", "--out", str(tmp_path / f"out{len(extra)}"),
                     *map(str, extra)])
        if code == 2:  # too short to be a flight (a 'parked vehicle': it moved less than a metre): refused, not judged
            assert fraction < 0.01
            continue
        report = json.loads((tmp_path / f"out{len(extra)}" / "report.json").read_text())
        assert "tracking.json" not in report["termination_source"]  # not the summary of this log
        if stopped_short:
            assert report["verdict"] == "NOT_FLYABLE" and code == 1
            assert report["termination"] == "goal_not_reached"
    assert stopped_short or fraction > 0.9  # the cuts before the last tenth all stop short


def test_named_tracking_of_another_log_is_refused(flight, tmp_path, capsys):
    lines = (flight / "flight.csv").read_text().splitlines(keepends=True)
    (tmp_path / "flight.csv").write_text("".join(lines[:100]))
    code = main(["check", str(tmp_path / "flight.csv"), "--scenario", "uav_hills", "--tracking", str(flight / "tracking.json"),
                 "--no-figures", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2 and "not the summary of this log" in err and "cut short" in err


def test_fly_without_report_judges_a_terrain_strike(flight, tmp_path, capsys):
    """A path that dives to 10 m over the hills: the point mass strikes the terrain; exit 1, not 0."""
    scenario = load_scenario("uav_hills")
    data = json.loads((flight / "path.json").read_text())
    n = 50
    line = [[scenario.start_m[j] + (scenario.goal_m[j] - scenario.start_m[j]) * i / (n - 1) for j in range(3)] for i in range(n)]
    for point in line[1:-1]:
        point[2] = 10.0
    data.update(samples_m=line, waypoints_m=[line[i] for i in (0, 10, 20, 30, 40, n - 1)], refinement=None)
    data.pop("raw", None)
    (tmp_path / "dive.json").write_text(json.dumps(data))
    code = main(["fly", "uav_hills", "--path", str(tmp_path / "dive.json"), "--plant", "point-mass", "--controller", "l1",
                 "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert json.loads((tmp_path / "out" / "tracking.json").read_text())["termination"] == "terrain_strike"
    assert code == 1 and "NOT_FLYABLE" in out
