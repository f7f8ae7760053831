"""Trajectories (pipeline/flyability/trajectory.py): reading flight.csv; every malformation is a ConfigError naming
file, column and row."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import ConfigError
from pipeline.flyability.trajectory import read_flight_csv
from tests.helpers.flight_csv import CASES, HEADER, good_rows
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
