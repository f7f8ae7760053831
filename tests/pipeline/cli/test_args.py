"""The command line's parser and shared types (pipeline/cli/args.py): did-you-mean for options, commands and
choices; ``--wind`` values checked with a clear message, negative ones included."""

from __future__ import annotations

import math

import pytest

from pipeline.cli.args import parse_wind
from pipeline.cli.main import main


def usage_error(capsys, argv) -> str:
    with pytest.raises(SystemExit) as caught:
        main(argv)
    assert caught.value.code == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return err.strip().splitlines()[-1]


def test_a_misspelt_option_command_or_choice_gets_a_suggestion(tmp_path, capsys):
    line = usage_error(capsys, ["plan", "paper", "--seed", "1", "--out", str(tmp_path), "--planer", "ipso"])
    assert "unrecognized arguments: --planer (did you mean '--planner'?)" in line
    line = usage_error(capsys, ["plna", "paper"])
    assert "invalid choice: 'plna'" in line and "(did you mean 'plan'?)" in line
    line = usage_error(capsys, ["batch", "--out", str(tmp_path), "--executor", "proces"])
    assert "(did you mean 'process'?)" in line
    line = usage_error(capsys, ["plan", "paper", "--seed", "1", "--out", str(tmp_path), "--zzzz"])
    assert line.endswith("unrecognized arguments: --zzzz")  # nothing close: no guess
    line = usage_error(capsys, ["check", "flight.csv", "--scenaro", "paper", "--out", str(tmp_path)])
    assert line.endswith("required: --scenario; unrecognized --scenaro (did you mean '--scenario'?)")


def test_a_misspelt_scenario_name_gets_a_suggestion(tmp_path, capsys):
    assert main(["plan", "uav_hils", "--seed", "1", "--out", str(tmp_path)]) == 2
    assert "'uav_hils' is neither a scenario file nor a built-in scenario (did you mean 'uav_hills'?)" in capsys.readouterr().err


def test_wind_values():
    assert parse_wind("8@270") == (8.0, pytest.approx(math.radians(270.0)))
    assert parse_wind("0@0") == (0.0, 0.0)


@pytest.mark.parametrize(("value", "message"), [
    ("5@400", "wind direction must be in [0, 360) degrees (where it blows from), got 400"),
    ("5@360", "wind direction must be in [0, 360)"),
    ("5@-10", "wind direction must be in [0, 360)"),
    ("-5@270", "wind speed must be >= 0 m/s, got -5 in '-5@270'; the direction says where it blows from "
               "(a wind towards 270 deg is 5@90)"),
    ("500@10", "wind speed must be between 0 and 100 m/s, got 500"),
    ("east", "expected SPEED_MPS@FROM_DEG"),
])
def test_bad_wind_is_a_clear_usage_error(tmp_path, capsys, value, message):
    line = usage_error(capsys, ["fly", "uav_hills", "--out", str(tmp_path), "--wind", value])
    assert "argument --wind:" in line and message in line, line


def test_a_missing_compiler_is_said_once_when_an_nmpc_flies(monkeypatch, capsys):
    from flight import codegen
    from pipeline.cli.args import say_no_compiler

    monkeypatch.setattr(codegen, "c_compiler", lambda: None)
    say_no_compiler("nmpc", "l1")
    err = capsys.readouterr().err
    assert err.count("note: no C compiler found") == 1 and "the NMPC runs its Python step (the same numbers, slower)" in err
    say_no_compiler("l1")  # nothing is compiled for L1
    assert capsys.readouterr().err == ""
