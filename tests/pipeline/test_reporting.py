"""Reports (pipeline/reporting.py with pipeline/flyability/report.py and html.py): report.json (the docs/report-schema.md
contract keys, valid strict JSON), report.html (self-contained), error reports, the plan report of a scenario."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.flyability.html import render_html
from pipeline.flyability.report import error_report, exit_code
from pipeline.flyability.trajectory import Trajectory
from pipeline.flyability.verdict import ERROR, NOT_FLYABLE
from pipeline.reporting import CheckRequest, make_check_report, verdict_lines, write_plan_report, write_report
from planners.fitness import PaperFitness
from planners.path import SplineBasis
from tests.helpers.trajectories import LIMITS, line
from tests.helpers.trajectories import FlatMap as Flat


@pytest.fixture(scope="module")
def made():
    planned = line(climb_rate_mps=6.0, climb_window=(10.0, 14.0))
    flown = line(climb_rate_mps=5.0, climb_window=(11.0, 15.0))
    return make_check_report(CheckRequest(terrain=Flat(), limits=LIMITS, planned=planned, flown=flown,
                             termination="goal_reached", seed=42, speed_mps=25.0,
                             planner={"name": "ipso", "fitness": {"total": 1.0, "length": 1.0}}))


@pytest.mark.slow
def test_report_json_contract(made, tmp_path):
    paths = made.write(tmp_path)
    report = json.loads(paths["json"].read_text(), parse_constant=lambda c: pytest.fail(f"non-JSON constant {c}"))
    for key in ("schema_version", "verdict", "reasons", "violations", "tracking", "termination", "seed",
                "planner", "provenance", "limits"):
        assert key in report
    assert report["verdict"] == NOT_FLYABLE and report["seed"] == 42 and report["termination"] == "goal_reached"
    assert set(report["violations"]) == {"planned", "flown"}
    for source in ("planned", "flown"):
        (violation,) = report["violations"][source]
        for key in ("kind", "t_start_s", "t_end_s", "worst", "limit", "margin", "sustained", "position_m"):
            assert key in violation
        assert violation["kind"] == "climb" and violation["sustained"] is True
        assert violation["margin"] < 0 and len(violation["position_m"]) == 3
    assert report["violations"]["flown"][0]["t_start_s"] == pytest.approx(11.0, abs=0.6)
    (reason,) = report["reasons"]  # grouped: one line per source and kind
    assert reason.startswith("flown: climbs too steep: steepest climb ") and "1 sustained interval at t = 1" in reason
    assert report["diagnosis"].startswith("the planner asked for climbs the aircraft cannot sustain at 1")
    assert report["checks"]["flown"]["skipped_kinds"] == {}  # measured against the planned path
    assert report["checks"]["flown"]["deviation_from"] == "planned path"
    assert report["tracking"]["cross_track_rms_m"] == pytest.approx(0.3 / math.sqrt(2), rel=0.05)
    versions = report["provenance"]["versions"]
    assert {"flightworthy", "numpy", "jsbsim", "casadi"} <= set(versions) and versions["numpy"] == np.__version__
    assert "python" in report["provenance"] and "platform" in report["provenance"]


@pytest.mark.slow
def test_report_html_is_self_contained(made, tmp_path):
    text = made.write(tmp_path)["html"].read_text()
    first_heading = re.search(r"<h1[^>]*>(.*?)</h1>", text).group(1)
    assert first_heading.startswith(NOT_FLYABLE)
    sources = re.findall(r"src=['\"]([^'\"]*)['\"]", text)
    assert len(sources) == 4  # overview, altitude profile, curvature/climb, cross-track
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    assert not re.search(r"(href|src)=['\"](https?:|//|file:)", text)
    assert "<link" not in text and "<script" not in text


def test_non_finite_values_become_null(tmp_path):
    # A planned path that stops dead has infinite curvature: the report stays strict JSON.
    t = np.arange(0.0, 5.0, 0.05)
    p = np.column_stack([25.0 * t, 0 * t, np.full_like(t, 100.0)])
    v = np.tile([25.0, 0.0, 0.0], (len(t), 1))
    v[50] = 0.0
    trajectory = Trajectory(t, p, v, acceleration_mps2=np.zeros_like(p))
    made = make_check_report(CheckRequest(terrain=Flat(), limits=LIMITS, planned=trajectory, figures=False))
    made.write(tmp_path)
    report = json.loads((tmp_path / "report.json").read_text())
    (violation,) = report["violations"]["planned"]
    assert violation["worst"] is None and report["checks"]["planned"]["max_curvature_per_m"] is None


def test_error_report(tmp_path):
    try:
        raise RuntimeError("trim failed at 50 m/s")
    except RuntimeError as error:
        report = error_report(error, stage="fly", seed=7)
    write_report(tmp_path, report)
    loaded = json.loads((tmp_path / "report.json").read_text())
    assert loaded["verdict"] == ERROR and exit_code(loaded) == 3
    assert "trim failed" in loaded["error"]["message"] and "Traceback" in loaded["error"]["traceback"]
    assert loaded["violations"] == {"planned": [], "flown": []}
    html = (tmp_path / "report.html").read_text()
    assert re.search(r"<h1[^>]*>ERROR", html) and "trim failed" in html


def test_plan_report_on_the_paper_scenario(tmp_path):
    scenario = load_scenario("paper")
    fitness = PaperFitness(scenario.terrain, scenario.start_m, scenario.goal_m, SplineBasis(4, 100))
    inner = np.array([[20.0, 20.0, 120.0], [40.0, 40.0, 140.0], [60.0, 60.0, 140.0], [80.0, 80.0, 120.0]])
    path = fitness.path(inner.ravel())
    report = write_plan_report(tmp_path, scenario, path, speed_mps=20.0, figures=False)
    assert report["basis"] == "planned" and report["scenario"] == "paper"
    # judged by the airframe (c172p: ~550 m turn radius), not by the paper's planning limits
    assert report["limits"]["mode"] == "aircraft" and report["planning_limits"]["mode"] == "paper"
    assert report["limits"]["max_curvature_per_m"] < 0.01 and report["planned_speed_mps"] == 20.0
    assert report["verdict"] == "NOT_FLYABLE"  # a 100 m map is far too small for a light aircraft
    assert report["checks"]["planned"]["derivative_method"] == "exact"
    assert report["checks"]["flown"] is None
    assert report["provenance"]["settings"]["name"] == "paper"
    assert exit_code(report) == 1
    assert "<h1" in render_html(report)


def test_tracking_table_in_words_and_units():
    tracking = {"path_length_m": 15570.0, "max_abs_roll_rad": 0.5434, "solve_time_median_s": 0.0076,
                "plant_cpu_share": 0.37, "goal_radius_m": 81.3, "fallbacks": 0, "new_thing_deg": 3.0,
                "solver_status_codes": {"0": "solved"}}
    page = render_html({"verdict": "FLYABLE", "reasons": [], "violations": {"planned": [], "flown": []},
                        "checks": {}, "tracking": tracking})
    for shown in ("planned path length</th><td class='l'>15.57 km", "steepest bank angle</th><td class='l'>31.1 deg",
                  "solve time, median</th><td class='l'>7.6 ms", "share of CPU: simulation</th><td class='l'>37 %",
                  "goal radius</th><td class='l'>81.3 m", "fallbacks</th><td class='l'>0<",
                  "new thing</th><td class='l'>3 deg", "solver status codes: 0 solved"):
        assert shown in page
    assert "max_abs_roll_rad" not in page and "path_length_m" not in page


def test_page_links_and_map_warnings():
    # a flight that leaves the 1200 x 200 m map northwards by up to 50 m
    flown = line()
    position = flown.position_m.copy()
    position[100:200, 1] = 150.0
    flown = Trajectory(flown.t_s, position, flown.velocity_mps)
    links = (("scenario s", "../../report.html"), ("all scenarios (batch index)", "../../../index.html"))
    made = make_check_report(CheckRequest(terrain=Flat(), limits=LIMITS, flown=flown, termination="goal_reached", figures=False,
                             links=links))
    assert made.report["outside_map"] == {"planned": None, "flown": {"samples": 100, "of": len(position), "max_distance_m": 50.0}}
    assert "<a href='../../report.html'>scenario s</a>" in made.html and "href='../../../index.html'" in made.html
    warning = "the flight leaves the map: 100 of 800 samples outside, up to 50 m beyond its edge"
    assert warning in made.html
    lines = verdict_lines(made.report)
    assert lines[0] == f"verdict {made.report['verdict']}"
    assert all(line.startswith("  ") for line in lines[1:]) and any(warning in line for line in lines)
    assert len(lines) == 1 + len(made.report["reasons"]) + 1 + 1  # reasons, diagnosis, the warning: one per line


def test_a_report_is_a_frozen_object_that_renders_itself(made):
    import dataclasses

    from pipeline.flyability.report import Report

    content = made.content
    assert isinstance(content, Report) and content.verdict is made.verdict and content.flown is made.flown
    with pytest.raises(dataclasses.FrozenInstanceError):
        content.seed = 3
    with pytest.raises(TypeError):
        content.tracking["x"] = 1.0  # read-only mappings too
    rendered = content.to_dict()
    without_time = {k: v for k, v in made.report.items() if k != "provenance"}  # provenance says when it was rendered
    assert {k: v for k, v in rendered.items() if k != "provenance"} == without_time and json.dumps(rendered, allow_nan=False)


def test_a_check_renders_itself_as_the_report_records_it(made):
    from pipeline.io import json_safe

    for source in ("planned", "flown"):
        rendered = json_safe(getattr(made, source).to_dict())
        assert rendered == {"summary": made.report["checks"][source], "violations": made.report["violations"][source]}
