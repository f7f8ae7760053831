"""Report pages that say what they are (pipeline/flyability/html.py, pipeline/reporting.py): the job's planner,
controller, aircraft, wind and seed in the title and banner; the air the job met, with the plan judged in the
wind beside the same plan in calm air; the same sections from ``plan/fly/check --report`` as from a batch job."""

from __future__ import annotations

import re

import pytest

from pipeline.flyability.html import page_identity, render_html
from pipeline.flyability.limits import energy_window_s
from tests.helpers.figure_cases import windy_turn_report


def _title(page: str) -> str:
    return re.search(r"<title>(.*?)</title>", page).group(1)


def test_title_and_banner_name_the_planner_controller_aircraft_wind_and_seed():
    _, made = windy_turn_report(figures=False)
    expected = "NOT_FLYABLE — open_plains · ipso · nmpc · aerosonde · wind 8 m/s from 270°, light turbulence · seed 7"
    assert _title(made.html) == expected
    banner = re.search(r"<h1[^>]*>(.*?)</h1>", made.html).group(1)
    assert re.sub(r"<[^>]+>", " · ", banner).replace(" ·  · ", " · ").rstrip(" ·") == expected
    # five planners of one scenario: five titles (the page used to say "FLYABLE — dem_front" for each)
    titles = {_title(render_html({**made.report, "planner": {"name": name}})) for name in ("abc", "afsa", "cmaes", "cpso", "ipso")}
    assert len(titles) == 5


def test_a_plan_report_names_no_controller_and_says_calm_air():
    report = {"verdict": "FLYABLE", "scenario": "open_plains", "basis": "planned", "seed": 3, "planner": {"name": "cpso"},
              "provenance": {"settings": {"aircraft": {"name": "aerosonde"}, "controller": {"name": "nmpc"},
                                          "wind": {"speed_mps": 0.0, "from_deg": 270.0, "turbulence": "none"}}}}
    assert page_identity(report) == ("open_plains", ["cpso", "aerosonde", "calm", "seed 3"])


def test_a_failed_batch_job_page_says_which_job_failed():
    from pipeline.batch.job import error_result
    from pipeline.batch.jobs import JobSpec
    from pipeline.config.batch_file import WindCase

    spec = JobSpec(scenario="dem_front", scenario_ref="dem_front", planner="cmaes", controller="nmpc", aircraft="c172p",
                   wind=WindCase("w6at270_moderate", 6.0, 270.0, "moderate"), repetition=0, root_seed=1, seed=99,
                   settings_key="k")
    page = error_result(spec, "planning failed: boom").html
    assert _title(page) == "ERROR — dem_front · cmaes · c172p · wind 6 m/s from 270°, moderate turbulence · seed 99"


def test_the_plan_in_the_wind_beside_the_plan_in_calm_air():
    # a 200 m ground circle: within the 137 m planning turn in calm air, too tight through the air downwind
    scenario, made = windy_turn_report(figures=False)
    air = made.report["air"]
    assert air["planned_in_calm_air"]["flyable"] is True and air["planned_in_wind"]["flyable"] is False
    assert air["planned_in_wind"]["reasons"][0].startswith("planned: turns too tight")
    section = made.html[made.html.index("<h2>Air</h2>"):made.html.index("<h2>Checks</h2>")]
    assert "Wind 8 m/s from 270°, light turbulence (map axes: 8.0 m/s east, 0.0 m/s north)" in section
    assert "in the wind (8.0 m/s)" in section and "in calm air" in section
    assert section.count("<b>NOT_FLYABLE</b>") == 1 and section.count("<b>FLYABLE</b>") == 1
    assert "planned: turns too tight" in section and "within the planning limits" in section
    assert f"read from the rate of energy height over {energy_window_s(scenario):.1f} s" in section


def test_limits_table_shows_what_the_plan_and_what_the_flight_is_judged_by():
    _, made = windy_turn_report(figures=False)
    table = made.html[made.html.index("<h2>Limits judged by</h2>"):]
    table = table[:table.index("</table>")]
    assert "the plan (planning limits)" in table and "the flight (the airframe&#x27;s own)" in table
    assert "<th class='l'>max bank angle (deg)</th><td>–</td><td>30.0</td>" in table
    assert "<th class='l'>max load factor (g)</th><td>–</td><td>by the airspeed</td>" in table


@pytest.mark.slow
def test_the_flight_page_has_the_air_figure():
    _, made = windy_turn_report(figures=True)
    captions = re.findall(r"<figcaption>(.*?)</figcaption>", made.html)
    assert captions == ["Terrain with the planned path and the flown trajectory (violations marked)", "Altitude along the track",
                        "Curvature and climb along the track",
                        "The flight in the air: bank, airspeed and climb through the air against their limits", "Cross-track error"]


@pytest.mark.slow
def test_plan_report_has_the_refinement_section_and_the_raw_plans_check(tmp_path):
    from pipeline.config.scenario import load_scenario
    from pipeline.planning import plan
    from pipeline.reporting import write_plan_report

    scenario = load_scenario("open_plains")
    outcome = plan(scenario, planner="ipso", seed=1, budget=300)  # refined (aircraft mode): the raw plan descends too steep
    report = write_plan_report(tmp_path, scenario, outcome, figures=False)
    record = report["refinement"]
    assert record["method"] == "nlp" and record["converged"] is True
    assert record["raw_planned"] == {"flyable": False, "violations": {"descent": 1}}
    assert record["refined_planned"] == {"flyable": True, "violations": {}}
    page = (tmp_path / "report.html").read_text()
    assert "<h2>Refinement</h2>" in page and "raw plan, planned check</th><td>NOT_FLYABLE (sustained: descent ×1)" in page
