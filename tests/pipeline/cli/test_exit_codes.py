"""The CLI's exit codes (pipeline.errors): 2 for bad input before any work, 4 for an internal error, one line each."""

from __future__ import annotations

import pytest

import pipeline.planning
from pipeline.cli import plan as plan_command
from pipeline.cli.main import main
from pipeline.errors import EXIT_INTERNAL, EXIT_OK, EXIT_USAGE


@pytest.fixture
def no_planning(monkeypatch):
    """Fail the test if any planning starts: the errors below must come first."""
    def refuse(*args, **kwargs):
        raise AssertionError("planning started before the input was checked")
    monkeypatch.setattr(pipeline.planning, "plan", refuse)


def run(capsys, argv) -> tuple[int, list[str]]:
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse's own usage errors
        code = exit_.code
    err = capsys.readouterr().err
    assert "Traceback" not in err
    return code, err.strip().splitlines()


def test_out_pointing_at_a_file_is_refused_before_planning(tmp_path, capsys, no_planning):
    existing = tmp_path / "taken"
    existing.write_text("keep me")
    for out in (existing, existing / "below", ""):
        code, lines = run(capsys, ["plan", "uav_hills", "--seed", "1", "--out", str(out)])
        assert code == EXIT_USAGE
        assert "argument --out" in lines[-1]
    assert existing.read_text() == "keep me"


def test_nmpc_option_string_false_is_a_configuration_error_before_planning(tmp_path, tiny_scenario, capsys, no_planning):
    scenario = tiny_scenario('[controller]\nname = "nmpc"\noptions = { real_time_iteration = "false" }\n')
    code, lines = run(capsys, ["fly", str(scenario), "--seed", "1", "--out", str(tmp_path / "out")])
    assert code == EXIT_USAGE
    assert lines == [f"flightworthy fly: error: {scenario}: [controller.options] real_time_iteration: expected true or false, got string 'false'"]
    assert not (tmp_path / "out").exists()


def test_every_problem_of_a_file_is_one_line(tmp_path, tiny_scenario, capsys, no_planning):
    scenario = tiny_scenario('[planner]\nwaypoints = 2.5\nname = "ipsoo"\n', replace={'name = "aerosonde"': 'name = "aerosonde"\nspeed = 3'})
    code, lines = run(capsys, ["plan", str(scenario), "--seed", "1", "--out", str(tmp_path / "out")])
    assert code == EXIT_USAGE
    assert len(lines) == 3, lines
    assert all(line.startswith(f"flightworthy plan: error: {scenario}: [") for line in lines)
    assert any("did you mean 'ipso'?" in line for line in lines)


def test_a_batch_with_an_unknown_controller_stops_before_any_job(tmp_path, capsys):
    batch = tmp_path / "batch.toml"
    batch.write_text('[batch]\nscenarios = ["uav_hills"]\ncontrollers = ["nmcp"]\n')
    out = tmp_path / "out"
    code, lines = run(capsys, ["batch", str(batch), "--out", str(out), "--executor", "serial"])
    assert code == EXIT_USAGE
    assert lines[-1] == (f"flightworthy batch: error: {batch}: [batch] controllers: unknown controller 'nmcp' "
                         "(did you mean 'nmpc'?); expected one of 'nmpc', 'l1' or 'package.module:Name'")
    assert not out.exists() or not any(out.rglob("report.json"))


def test_check_with_a_folder_as_path_is_a_configuration_error(tmp_path, capsys):
    log = tmp_path / "flight.csv"
    log.write_text("t_s,x_m,y_m,z_m\n0,0,0,100\n1,20,0,100\n2,40,0,100\n")
    code, lines = run(capsys, ["check", str(log), "--scenario", "uav_hills", "--path", str(tmp_path), "--out", str(tmp_path / "o")])
    assert code == EXIT_USAGE
    assert lines[-1].endswith("is a folder, expected a path.json file")


def test_an_unexpected_exception_is_one_line_with_the_internal_code(tmp_path, capsys, monkeypatch):
    def broken(args):
        raise RuntimeError("a bug\nover two lines")
    monkeypatch.setattr(plan_command, "run", broken)
    argv = ["plan", "uav_hills", "--seed", "1", "--out", str(tmp_path / "o")]
    code, lines = run(capsys, argv)
    assert code == EXIT_INTERNAL == 4
    assert lines == ["flightworthy plan: internal error: RuntimeError: a bug over two lines (run with --debug for the traceback)"]
    assert main([*argv, "--debug"]) == EXIT_INTERNAL
    err = capsys.readouterr().err
    assert "Traceback (most recent call last)" in err
    assert err.strip().splitlines()[-1] == "flightworthy plan: internal error: RuntimeError: a bug over two lines"


def test_a_missing_resource_names_the_file(tmp_path, capsys, monkeypatch):
    def full_disk(args):
        raise OSError(28, "No space left on device", str(tmp_path / "o" / "path.json"))
    monkeypatch.setattr(plan_command, "run", full_disk)
    code, lines = run(capsys, ["plan", "uav_hills", "--seed", "1", "--out", str(tmp_path / "o")])
    assert code == EXIT_INTERNAL
    assert lines[-1].startswith(f"flightworthy plan: internal error: {tmp_path / 'o' / 'path.json'}: No space left on device")


def test_help_and_listing_succeed(capsys):
    assert main(["scenarios"]) == EXIT_OK
    assert "uav_hills" in capsys.readouterr().out


def test_names_on_the_command_line_are_checked_before_planning(tmp_path, capsys, no_planning):
    out = tmp_path / "out"
    code, lines = run(capsys, ["fly", "uav_hills", "--aircraft", "cessna", "--controller", "nmcp", "--out", str(out)])
    assert code == EXIT_USAGE
    assert lines == [
        "flightworthy fly: error: --aircraft: unknown aircraft 'cessna'; expected one of 'aerosonde', 'c172p'",
        "flightworthy fly: error: --controller: unknown controller 'nmcp' (did you mean 'nmpc'?); expected one of 'nmpc', 'l1' or 'package.module:Name'",
    ]
    assert not out.exists()
    code, lines = run(capsys, ["plan", "uav_hills", "--planner", "ipsoo", "--seed", "1", "--out", str(out)])
    assert code == EXIT_USAGE and "did you mean 'ipso'?" in lines[-1]
