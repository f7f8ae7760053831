"""``flightworthy check``: a malformed flight.csv or scenario exits 2 with a clear message; a log that follows its
plan is checked end to end."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.cli.main import main
from tests.helpers.flight_csv import CASES, HEADER, good_rows
from tests.helpers.flight_csv import write_flight_csv as write


@pytest.mark.parametrize("case", ["missing column", "non-monotone time", "NaN"])
def test_cli_exits_2_with_a_clear_message(tmp_path, capsys, case):
    lines, fragments = CASES[case]
    path = write(tmp_path, lines)
    code = main(["check", str(path), "--scenario", "paper", "--out", str(tmp_path / "out")])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("flightworthy check: error: ")
    assert all(fragment in err for fragment in fragments)
    assert "Traceback" not in err
    assert not (tmp_path / "out" / "report.json").exists()


def test_cli_bad_scenario_exits_2(tmp_path, capsys):
    path = write(tmp_path, [HEADER] + good_rows())
    assert main(["check", str(path), "--scenario", "no_such_scenario", "--out", str(tmp_path / "o")]) == 2


def test_cli_checks_a_log_against_its_plan(tmp_path, capsys):
    """End to end: plan (paper scenario, small budget), a log that follows the plan exactly, check."""
    import json

    from pipeline.config.scenario import load_scenario
    from pipeline.flyability.report import planned_from
    from pipeline.planning import plan, write_path_json

    scenario = load_scenario("paper")
    outcome = plan(scenario, seed=5, budget=300)
    write_path_json(tmp_path, outcome)
    planned = planned_from(outcome, 20.0)
    t = np.arange(0.0, planned.t_s[-1], 0.05)
    columns = [t] + [np.interp(t, planned.t_s, planned.position_m[:, j]) for j in range(3)]
    columns += [np.interp(t, planned.t_s, planned.velocity_mps[:, j]) for j in range(3)]
    lines = ["t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps"] + [",".join(f"{c[i]:.6f}" for c in columns) for i in range(len(t))]
    csv_path = write(tmp_path, lines)
    code = main(["check", str(csv_path), "--scenario", "paper", "--path", str(tmp_path / "path.json"),
                 "--speed-mps", "20", "--termination", "goal_reached", "--out", str(tmp_path / "out"), "--no-figures"])
    report = json.loads((tmp_path / "out" / "report.json").read_text())
    assert code == {"FLYABLE": 0, "NOT_FLYABLE": 1}[report["verdict"]]
    assert report["checks"]["planned"]["derivative_method"] == "exact"
    assert report["checks"]["flown"]["derivative_method"] == "savgol-velocity"
    assert report["planner"]["fitness"]["total"] == pytest.approx(float(outcome.result.best_terms["total"]))
    assert report["seed"] == 5 and report["termination"] == "goal_reached"
    # the log follows the plan, so both see the same clearance (the flown check samples it finer)
    planned_min = report["checks"]["planned"]["min_clearance_m"]
    assert report["checks"]["flown"]["min_clearance_m"] == pytest.approx(planned_min, abs=1.0)
    assert capsys.readouterr().out.startswith(report["verdict"])
