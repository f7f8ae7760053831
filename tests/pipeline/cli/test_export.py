"""``flightworthy export`` and ``--export`` (pipeline/cli/export.py), and ``check`` on a PX4 ULog: files written, missions checked, bad input exit 2."""

from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.cli.main import main
from pipeline.config.scenario import load_scenario
from pipeline.planning import plan, write_path_json


@pytest.fixture(scope="module")
def paper_plan(tmp_path_factory):
    folder = tmp_path_factory.mktemp("plan")
    write_path_json(folder, plan(load_scenario("paper"), seed=3, budget=300))
    return folder / "path.json"


def test_export_writes_a_checked_mission_and_says_where_it_is(tmp_path, capsys, paper_plan):
    code = main(["export", str(paper_plan), "--scenario", "paper", "--format", "qgc-plan", "--out", str(tmp_path / "m.plan")])
    out = capsys.readouterr().out
    assert code in (0, 1)
    assert "no geo-reference" in out and "45 N, 7 E" in out
    assert ("the mission keeps the limits" in out) == (code == 0)
    items = json.loads((tmp_path / "m.plan").read_text())["mission"]["items"]
    assert items[0]["command"] == 22


@pytest.mark.slow
def test_export_kml_map_png_reads_the_kml_back(tmp_path, capsys, paper_plan):
    code = main(["export", str(paper_plan), "--scenario", "paper", "--format", "kml", "--out", str(tmp_path / "m.kml"),
                 "--map-png", str(tmp_path / "m.png")])
    assert code in (0, 1)
    assert (tmp_path / "m.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--format", "tacview"], "a replay needs a flown track"),
        (["--format", "kml", "--map-png", "x.png", "--tolerance-m", "0"], "--tolerance-m: expected 0.01 to 10000 m"),
        (["--format", "qgc-plan", "--tolerance-m", "inf"], "got inf"),
        (["--format", "qgc-plan", "--tolerance-m", "1e-300"], "got 1e-300"),
        (["--format", "qgc-plan", "--tolerance-m", "nan"], "got nan"),
        (["--format", "geojson", "--map-png", "x.png"], "--map-png needs --format kml"),
    ],
)
def test_export_bad_input_exits_2_before_writing(tmp_path, capsys, paper_plan, extra, message):
    code = main(["export", str(paper_plan), "--scenario", "paper", "--out", str(tmp_path / "out.x"), *extra])
    assert code == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out.x").exists()


def test_plan_export_option_writes_beside_path_json(tmp_path, capsys):
    code = main(["plan", "paper", "--seed", "1", "--budget", "200", "--quiet", "--out", str(tmp_path),
                 "--export", "mavlink-wpl", "--export", "geojson"])
    assert code == 0
    assert (tmp_path / "mission.waypoints").read_text().startswith("QGC WPL 110\n")
    assert json.loads((tmp_path / "map.geojson").read_text())["type"] == "FeatureCollection"
    assert main(["plan", "paper", "--seed", "1", "--out", str(tmp_path / "t"), "--export", "tacview"]) == 2


def test_check_reads_a_px4_ulog_in_the_scenario_frame(tmp_path, capsys):
    pytest.importorskip("pyulog")
    from tests.helpers.ulog_file import write_global_position_ulog

    scenario = load_scenario("dem_front")
    geo = scenario.terrain.geo
    t = np.arange(0.0, 60.0, 0.5)
    u = t / t[-1]
    start, goal = np.array(scenario.start_m), np.array(scenario.goal_m)
    xyz = start + u[:, None] * (goal - start) + np.array([0.0, 0.0, 300.0]) * np.sin(np.pi * u)[:, None]
    lon, lat = geo.enu_to_lonlat(xyz[:, 0], xyz[:, 1])
    path = write_global_position_ulog(tmp_path / "log.ulg", t, lat, lon, xyz[:, 2])
    code = main(["check", str(path), "--scenario", "dem_front", "--out", str(tmp_path / "out"), "--no-figures"])
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert code == {"FLYABLE": 0, "NOT_FLYABLE": 1}[report["verdict"]]
    assert report["checks"]["flown"]["samples"] == len(t)
    assert report["termination"] == "goal_reached"  # the last sample is at the goal: the frame is right
    assert report["provenance"]["settings"]["location"]["start_lla"][0] == pytest.approx(36.5418505, abs=1e-6)


def test_export_refuses_a_path_planned_for_another_scenario(tmp_path, capsys):
    assert main(["plan", "uav_hills", "--planner", "cpso", "--seed", "1", "--budget", "200", "--refine", "none",
                 "--out", str(tmp_path / "p"), "--quiet"]) == 0
    code = main(["export", str(tmp_path / "p" / "path.json"), "--scenario", "open_plains", "--format", "kml",
                 "--out", str(tmp_path / "map.kml")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "uav_hills" in err[0], err
    assert not (tmp_path / "map.kml").exists()
