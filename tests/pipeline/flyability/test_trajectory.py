"""Trajectories (pipeline/flyability/trajectory.py): reading flight.csv; every malformation is a ConfigError naming
file, column and row."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from pipeline.flyability.trajectory import check_terrain_column, read_flight_csv
from tests.helpers.flight_csv import CASES, HEADER, good_rows, modify
from tests.helpers.flight_csv import write_flight_csv as write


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


def _rows_with(row_index: int, column: str, value: str, n: int = 10) -> list[str]:
    return [HEADER] + modify(good_rows(n), row_index, column, value)


# case -> (the file's lines, fragments of the one-line error)
IMPOSSIBLE_LOGS = {
    "one data row": ([HEADER] + good_rows(1), ["1 data row(s)", "at least 2"]),
    "time step 5e-324": ([HEADER, good_rows(2)[0], "5e-324" + good_rows(2)[1][4:]], ["t_s, row 3", "time step 4.941e-324 s", "less than"]),
    "last row at 1e7 s": (_rows_with(9, "t_s", "1e7"), ["t_s, row 11", "more than 10 s"]),
    "last row at 1e300 s": (_rows_with(9, "t_s", "1e300"), ["t_s, row 11", "is beyond"]),
    "a position of 1e308": (_rows_with(4, "y_m", "1e308"), ["y_m, row 6", "is beyond"]),
    "a position of -1e308": (_rows_with(4, "z_m", "-1e308"), ["z_m, row 6", "is beyond"]),
    "1e400 overflows": (_rows_with(4, "x_m", "1e400"), ["x_m, row 6", "not finite"]),
    "an unterminated quote": ([HEADER] + good_rows(3) + ['"0.5,1.0,2.0'], ["row 5", "is not a number"]),
    "a quote in the header": (['"t_s,x_m,y_m,z_m'] + [",".join(r.split(",")[:4]) for r in good_rows()], ["unreadable header"]),
    "underscore digits": (_rows_with(3, "x_m", "1_000"), ["x_m, row 5", "'1_000' is not a number"]),
    "non-ASCII digits": (_rows_with(3, "z_m", "\u0661\u0662"), ["z_m, row 5", "is not a number"]),
    "full-width digits": (_rows_with(3, "t_s", "\uff11"), ["t_s, row 5", "is not a number"]),
    "hex float": (_rows_with(3, "x_m", "0x1p3"), ["x_m, row 5", "is not a number"]),
    "an unused column with text": (_rows_with(3, "roll_rad", "abc"), ["roll_rad, row 5", "is not a number"]),
    "1e (no exponent)": (_rows_with(3, "x_m", "1e"), ["x_m, row 5", "'1e' is not a number"]),
    "a long row": ([HEADER] + good_rows(3) + [good_rows(4)[3] + ",7"], ["row 5", "row has 14 cells, expected 13"]),
    "a duplicated column": ([HEADER + ",x_m"] + [r + ",99.0" for r in good_rows()], ["column 'x_m' appears twice"]),
    "a 1000 m spike in one sample": (_rows_with(5, "z_m", "1010.0"), ["row 7", "jumps 1000.0 m in 0.05 s", "not a physical trajectory"]),
    "a position repeated": ([HEADER] + modify(good_rows(), 5, "x_m", good_rows()[4].split(",")[1]),
                            ["row 7", "repeats row 6's 0.05 s later", "a stalled sensor or a duplicated sample"]),
}


@pytest.mark.parametrize("case", list(IMPOSSIBLE_LOGS))
def test_an_impossible_log_is_refused_in_one_line(tmp_path, case):
    lines, fragments = IMPOSSIBLE_LOGS[case]
    path = write(tmp_path, lines)
    with pytest.raises(ConfigError) as info:
        read_flight_csv(path)
    assert len(info.value.problems) == 1
    message = info.value.problems[0]
    assert message.startswith(str(path)) and len(message) < 400, message
    for fragment in fragments:
        assert fragment in message, message


def test_time_order_messages_print_plain_numbers(tmp_path):
    with pytest.raises(ConfigError) as info:
        read_flight_csv(write(tmp_path, _rows_with(6, "t_s", "0.20")))
    assert "time 0.2 does not increase (previous row has 0.25)" in str(info.value)
    assert "np.float64" not in str(info.value)


def test_comment_and_blank_lines_keep_the_file_line_numbers(tmp_path):
    lines = ["# from another simulator", HEADER, ""] + modify(good_rows(), 3, "x_m", "oops")
    with pytest.raises(ConfigError, match="column x_m, row 7: 'oops' is not a number"):
        read_flight_csv(write(tmp_path, lines))
    assert len(read_flight_csv(write(tmp_path, ["# comment", HEADER, ""] + good_rows()))) == 10


def test_crlf_and_a_byte_order_mark_are_read(tmp_path):
    path = tmp_path / "flight.csv"
    path.write_bytes(b"\xef\xbb\xbf" + "\r\n".join([HEADER] + good_rows()).encode() + b"\r\n")
    assert len(read_flight_csv(path)) == 10


def test_the_logged_terrain_must_be_the_scenario_terrain(tmp_path):
    scenario = load_scenario("uav_hills")
    rows = []
    for i in range(10):
        x, y = 150.0 + i, 200.0
        rows.append(f"{0.05 * i:.2f},{x},{y},90.0,{scenario.terrain.height(x, y):.3f}")
    header = "t_s,x_m,y_m,z_m,terrain_m"
    check_terrain_column(read_flight_csv(write(tmp_path, [header] + rows)), scenario.terrain)  # agrees: no error
    cells = rows[4].split(",")
    rows[4] = ",".join(cells[:4] + ["1e6"])
    with pytest.raises(ConfigError, match="terrain_m: the log's terrain 1000000.0 m at .* differs from the scenario's"):
        check_terrain_column(read_flight_csv(write(tmp_path, [header] + rows)), scenario.terrain)
