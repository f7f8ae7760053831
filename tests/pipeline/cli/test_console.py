"""A closed console (pipeline/cli/console.py): files written and the exit code kept when stdout's reader is gone."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from pipeline.cli.console import _Guarded

PROGRAM = [sys.executable, "-c", "import sys; from pipeline.cli.main import main; sys.exit(main())"]


def _closed_pipe_run(argv: list[str], *, unbuffered: bool) -> int:
    """Run ``flightworthy argv`` with stdout a pipe whose reader is gone before the command writes (``| true``)."""
    env = {**os.environ, "PYTHONUNBUFFERED": "1" if unbuffered else ""}
    process = subprocess.Popen([*PROGRAM, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    process.stdout.close()  # the reader goes away at once
    _, err = process.communicate(timeout=300)
    assert b"Traceback" not in err and b"BrokenPipe" not in err, err.decode()
    return process.returncode


@pytest.mark.slow
@pytest.mark.parametrize("unbuffered", [True, False])
def test_plan_writes_its_files_when_stdout_is_closed(tmp_path, tiny_scenario, unbuffered):
    scenario = tiny_scenario()
    argv = ["plan", str(scenario), "--seed", "0", "--budget", "60", "--quiet", "--report"]
    expected = subprocess.run([*PROGRAM, *argv, "--out", str(tmp_path / "console")], capture_output=True, timeout=300).returncode
    code = _closed_pipe_run([*argv, "--out", str(tmp_path / "closed")], unbuffered=unbuffered)
    assert code == expected
    names = sorted(p.name for p in (tmp_path / "console").iterdir())
    assert names == ["path.json", "path.png", "report.html", "report.json"]
    assert sorted(p.name for p in (tmp_path / "closed").iterdir()) == names


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("bash") is None or shutil.which("head") is None, reason="needs bash and head")
def test_fly_report_through_head_keeps_files_and_exit_code(tmp_path, tiny_scenario):
    """``flightworthy fly ... --report | head -1``: the exit code of the command (not of head), every file there."""
    scenario = tiny_scenario()
    argv = ["fly", str(scenario), "--planner", "cpso", "--plant", "point-mass", "--controller", "l1", "--report"]
    expected = subprocess.run([*PROGRAM, *argv, "--out", str(tmp_path / "console")], capture_output=True, timeout=300).returncode
    command = " ".join(f"'{a}'" for a in [*PROGRAM, *argv, "--out", str(tmp_path / "piped")])
    done = subprocess.run(["bash", "-c", f"{command} | head -1 > /dev/null; exit ${{PIPESTATUS[0]}}"], capture_output=True, timeout=300)
    assert done.returncode == expected, done.stderr.decode()
    assert b"Traceback" not in done.stderr
    expected_names = sorted(p.name for p in (tmp_path / "console").iterdir())
    assert {"flight.csv", "tracking.json", "report.json", "report.html", "path.json"} <= set(expected_names)
    assert sorted(p.name for p in (tmp_path / "piped").iterdir()) == expected_names


def test_guarded_stream_survives_a_closed_pipe():
    read_end, write_end = os.pipe()
    stream = os.fdopen(write_end, "w", buffering=1)
    guarded = _Guarded(stream)
    try:
        guarded.write("first line\n")
        assert os.read(read_end, 100) == b"first line\n"
        os.close(read_end)
        guarded.write("the reader is gone\n")
        guarded.flush()
        assert guarded.reader_gone
        assert guarded.write("more\n") == 5  # dropped, not raised
    finally:
        stream.close()


def test_guarded_stream_raises_other_errors(tmp_path):
    stream = open(Path(tmp_path) / "x.txt", "w")
    guarded = _Guarded(stream)
    stream.close()
    with pytest.raises(ValueError):
        guarded.write("closed file: not a closed pipe")
