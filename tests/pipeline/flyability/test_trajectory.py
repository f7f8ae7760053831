"""flight.csv reading: every malformation is a ConfigError naming file, column and row; exit code 2 via the CLI."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.cli.main import main
from pipeline.errors import ConfigError
from pipeline.flyability.trajectory import read_flight_csv

HEADER = ("t_s,x_m,y_m,z_m,vx_mps,vy_mps,vz_mps,roll_rad,pitch_rad,yaw_rad,airspeed_mps,"
          "terrain_m,cross_track_m")


def good_rows(n: int = 10) -> list[str]:
    rows = []
    for i in range(n):
        t = 0.05 * i
        rows.append(f"{t:.2f},{5 + 20 * t:.3f},5.0,10.0,20.0,0.0,0.0,0.0,0.02,0.0,20.0,0.5,0.1")
    return rows


def write(tmp_path, lines: list[str], name: str = "flight.csv"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + ("\n" if lines else ""), encoding="utf-8")
    return path


def test_reads_a_good_log(tmp_path):
    trajectory = read_flight_csv(write(tmp_path, [HEADER] + good_rows()))
    assert len(trajectory) == 10
    assert np.allclose(trajectory.position_m[3], [5 + 20 * 0.15, 5.0, 10.0])
    assert np.allclose(trajectory.velocity_mps[:, 0], 20.0)
    assert np.allclose(trajectory.terrain_m, 0.5) and np.allclose(trajectory.cross_track_m, 0.1)
    assert not trajectory.position_m.flags.writeable


def test_positions_only_log_from_another_simulator(tmp_path):
    rows = [",".join(r.split(",")[:4]) for r in good_rows()]
    trajectory = read_flight_csv(write(tmp_path, ["z_m,t_s,x_m,y_m"] + [",".join([r.split(",")[3], *r.split(",")[:3]]) for r in rows]))
    assert trajectory.velocity_mps is None and trajectory.terrain_m is None
    assert np.allclose(trajectory.position_m[:, 2], 10.0)


def modify(rows, row_index, column, value):
    cells = rows[row_index].split(",")
    cells[HEADER.split(",").index(column)] = value
    out = list(rows)
    out[row_index] = ",".join(cells)
    return out


CASES = {
    "missing column": ([HEADER.replace(",z_m", "")] + [",".join(np.delete(r.split(","), 3)) for r in good_rows()],
                       ["missing required column", "z_m"]),
    "non-monotone time": ([HEADER] + modify(good_rows(), 6, "t_s", "0.20"), ["t_s", "row 8", "does not increase"]),
    "repeated time": ([HEADER] + modify(good_rows(), 4, "t_s", "0.15"), ["t_s", "row 6"]),
    "NaN": ([HEADER] + modify(good_rows(), 2, "vy_mps", "nan"), ["vy_mps", "row 4", "not finite"]),
    "infinity": ([HEADER] + modify(good_rows(), 2, "x_m", "inf"), ["x_m", "row 4", "not finite"]),
    "non-numeric": ([HEADER] + modify(good_rows(), 5, "z_m", "high"), ["z_m", "row 7", "'high' is not a number"]),
    "empty cell": ([HEADER] + modify(good_rows(), 1, "y_m", ""), ["y_m", "row 3"]),
    "short row": ([HEADER] + good_rows(3) + ["0.5,1.0"], ["row 5", "cells"]),
    "empty file": ([], ["empty flight log"]),
    "header only": ([HEADER], ["no data rows"]),
    "partial velocity": ([HEADER.replace("vz_mps", "vq_mps")] + good_rows(), ["vz_mps"]),
}


@pytest.mark.parametrize("case", list(CASES))
def test_malformed_log_names_file_column_and_row(tmp_path, case):
    lines, fragments = CASES[case]
    path = write(tmp_path, lines)
    with pytest.raises(ConfigError) as info:
        read_flight_csv(path)
    message = str(info.value)
    assert message.startswith(str(path))
    for fragment in fragments:
        assert fragment in message


def test_missing_file(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        read_flight_csv(tmp_path / "nope.csv")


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

    from pipeline.planning import plan, write_path_json
    from pipeline.flyability.report import planned_from
    from pipeline.config.scenario import load_scenario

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
