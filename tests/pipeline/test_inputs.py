"""Reading the files a user names (pipeline/inputs.py): regular files only, bounded sizes, bounded JSON."""

from __future__ import annotations

import json
import os

import pytest

from pipeline.errors import ConfigError
from pipeline.inputs import MAX_JSON_NESTING, read_json_file, read_regular_bytes, regular_file, side_file_problem


def _message(call) -> str:
    with pytest.raises(ConfigError) as caught:
        call()
    return str(caught.value)


def test_fifo_device_and_folder_are_refused_without_reading(tmp_path):
    fifo = tmp_path / "log.csv"
    os.mkfifo(fifo)  # no writer: reading it would block forever
    assert "FIFO" in _message(lambda: read_regular_bytes(fifo, max_bytes=100, what="a log"))
    assert "FIFO" in _message(lambda: regular_file(fifo))
    assert "device" in _message(lambda: read_regular_bytes("/dev/zero", max_bytes=100))
    assert "is a folder" in _message(lambda: read_regular_bytes(tmp_path, max_bytes=100))
    assert "file not found" in _message(lambda: read_regular_bytes(tmp_path / "none", max_bytes=100))
    assert "NUL" in _message(lambda: read_regular_bytes(str(tmp_path / "a\x00b"), max_bytes=100))
    assert "cannot read" in _message(lambda: read_regular_bytes(tmp_path / ("x" * 300), max_bytes=100))


def test_size_is_bounded_before_reading(tmp_path):
    big = tmp_path / "big.json"
    big.write_bytes(b" " * 1001)
    assert "1001 bytes, more than 1000" in _message(lambda: read_regular_bytes(big, max_bytes=1000))
    assert read_regular_bytes(big, max_bytes=1001) == b" " * 1001


@pytest.mark.parametrize(("text", "fragments"), [
    ('{"a": [1, ' + "9" * 400 + "]}", ["a[1]", "400 digits", "64-bit"]),
    ('{"seed": ' + "9" * 5000 + "}", ["not valid JSON"]),  # beyond int()'s own 4300-digit limit
    ("[" * 100_000 + "]" * 100_000, ["nested more than"]),
    ('{"a":' * 40 + "1" + "}" * 40, ["nested more than", str(MAX_JSON_NESTING)]),
    ('{"a": 1', ["not valid JSON"]),
])
def test_json_beyond_bounds_names_file_and_key(tmp_path, text, fragments):
    path = tmp_path / "path.json"
    path.write_text(text)
    message = _message(lambda: read_json_file(path))
    assert str(path) in message
    for fragment in fragments:
        assert fragment in message


def test_json_not_utf8_is_refused(tmp_path):
    path = tmp_path / "tracking.json"
    path.write_bytes(b'{"termination": "caf\xe9"}')
    assert "not UTF-8" in _message(lambda: read_json_file(path))
    path.write_text(json.dumps({"termination": "café", "seed": 2**63 - 1}), encoding="utf-8")
    assert read_json_file(path) == {"termination": "café", "seed": 2**63 - 1}


def test_side_file_that_is_a_fifo_is_named(tmp_path):
    grid = tmp_path / "dem.tif"
    grid.write_bytes(b"")
    assert side_file_problem(grid) is None
    (tmp_path / "dem.tif.aux.xml").write_text("<x/>")
    (tmp_path / "other.prj").write_text("x")
    assert side_file_problem(grid) is None
    os.mkfifo(tmp_path / "dem.prj")
    assert "dem.prj" in side_file_problem(grid) and "FIFO" in side_file_problem(grid)
