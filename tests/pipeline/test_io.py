"""pipeline/io.py: atomic writes leave complete files with ordinary permissions and no temp files."""

import json
import os

import pytest

from pipeline.io import write_json_atomic, write_text_atomic


def test_written_files_are_complete_and_readable_by_others(tmp_path):
    path = write_json_atomic(tmp_path / "a" / "report.json", {"x": 1.5})
    assert json.loads(path.read_text()) == {"x": 1.5}
    mode = os.stat(path).st_mode & 0o777
    assert mode & 0o044, f"mode {oct(mode)} hides the file from group and others"
    assert [p.name for p in path.parent.iterdir()] == ["report.json"]


def test_nan_is_refused_and_the_old_file_survives(tmp_path):
    path = write_text_atomic(tmp_path / "report.json", "old")
    with pytest.raises(ValueError):
        write_json_atomic(path, {"x": float("nan")})
    assert path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["report.json"]
