"""The command line's entry (pipeline/cli/main.py): --help, --version, and the ``scenarios`` listing."""

from __future__ import annotations

import pytest

from pipeline.cli.main import main


def test_help_and_version(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--help"])
    assert exit_info.value.code == 0
    out = capsys.readouterr().out
    assert "scenarios" in out and "terrain" in out
    with pytest.raises(SystemExit) as exit_info:
        main(["--version"])
    assert exit_info.value.code == 0
    assert capsys.readouterr().out.startswith("flightworthy ")
    with pytest.raises(SystemExit) as exit_info:
        main(["terrain", "paper"])  # --out is required: argparse usage error
    assert exit_info.value.code == 2


def test_scenarios_lists_the_builtins(capsys):
    assert main(["scenarios"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].split()[:4] == ["name", "terrain", "map", "size"]
    rows = {line.split()[0]: line for line in lines[1:]}
    assert "gaussian" in rows["paper"] and "100 x 100 m" in rows["paper"] and "IPSO paper" in rows["paper"]
    assert "dem" in rows["jacksboro"] and "km" in rows["jacksboro"]
