"""Bad input through the real commands: exit 2 naming the file and the key, never an internal error or a hang.

Each case is one of the hostile inputs of docs/hardening.md ("Files read", "Outputs", "Bounds on the
command line"), run through ``pipeline.cli.main.main`` in this process under a time limit.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest

from pipeline.cli.main import main
from pipeline.errors import EXIT_USAGE

LIMIT_S = 120


class _Hang(BaseException):
    pass


@contextlib.contextmanager
def _time_limit(seconds: float):
    def alarm(signum, frame):
        raise _Hang(f"still running after {seconds} s")

    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def run_cli(argv, capsys) -> tuple[int, str]:
    """The exit code (argparse's usage errors included) and stderr of ``flightworthy argv``."""
    with _time_limit(LIMIT_S):
        try:
            code = main([str(a) for a in argv])
        except SystemExit as stop:  # argparse: a bad argument value
            code = stop.code
    return code, capsys.readouterr().err


@pytest.fixture(scope="module")
def flown(tmp_path_factory):
    """A plan and a point-mass flight of uav_hills: path.json, flight.csv, tracking.json."""
    folder = tmp_path_factory.mktemp("flown")
    code = main(["fly", "uav_hills", "--planner", "cpso", "--plant", "point-mass", "--seed", "0", "--out", str(folder)])
    assert code in (0, 1)
    return folder


def _edited_path(flown: Path, folder: Path, edit) -> Path:
    data = json.loads((flown / "path.json").read_text())
    edit(data)
    path = folder / "edited.json"
    path.write_text(json.dumps(data))
    return path


def _assert_refused(code: int, err: str, *fragments: str) -> None:
    assert code == EXIT_USAGE, err
    assert "internal error" not in err and "Traceback" not in err
    for fragment in fragments:
        assert fragment in err, (fragment, err)


BIG = 10**400


@pytest.mark.parametrize(("key", "edit"), [
    ("waypoints_m[1][0]", lambda d: d["waypoints_m"][1].__setitem__(0, BIG)),
    ("samples_m[1][0]", lambda d: d["samples_m"][1].__setitem__(0, BIG)),
    ("fitness.total", lambda d: d["fitness"].__setitem__("total", BIG)),
    ("history.best[0]", lambda d: d["history"]["best"].__setitem__(0, BIG)),
])
@pytest.mark.parametrize("command", ["fly", "check", "export"])
def test_integers_beyond_float_range_in_path_json(flown, tmp_path, capsys, key, edit, command):
    path = _edited_path(flown, tmp_path, edit)
    argv = {
        "fly": ["fly", "uav_hills", "--path", path, "--plant", "point-mass", "--out", tmp_path / "out"],
        "check": ["check", flown / "flight.csv", "--scenario", "uav_hills", "--path", path, "--no-figures", "--out", tmp_path / "out"],
        "export": ["export", path, "--scenario", "uav_hills", "--format", "kml", "--out", tmp_path / "out.kml"],
    }[command]
    code, err = run_cli(argv, capsys)
    _assert_refused(code, err, str(path), key, "64-bit")


@pytest.mark.parametrize("text", ["[" * 100_000 + "]" * 100_000, '{"a":' * 100_000 + "1" + "}" * 100_000])
def test_json_nested_100000_deep(flown, tmp_path, capsys, text):
    path = tmp_path / "deep.json"
    path.write_text(text)
    code, err = run_cli(["check", flown / "flight.csv", "--scenario", "uav_hills", "--path", path, "--no-figures",
                         "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(path), "nested more than")


@pytest.mark.parametrize("content", [b"t_s\xe9,x_m,y_m,z_m\n0,1,2,3\n0.1,2,2,3\n", "t_s,x_m,y_m,z_m\n0,1,2,3\n".encode("utf-16")])
def test_flight_log_not_utf8(tmp_path, capsys, content):
    log = tmp_path / "flight.csv"
    log.write_bytes(content)
    code, err = run_cli(["check", log, "--scenario", "uav_hills", "--no-figures", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(log), "header")


@pytest.mark.parametrize(("content", "fragment"), [
    (b'{"termination": "goal_reached\xe9"}', "not UTF-8"),
    (b"[" * 100_000 + b"]" * 100_000, "nested more than"),
    (b'{"termination": "goal_reached", "goal_radius_m": ' + b"9" * 400 + b"}", "goal_radius_m"),
])
def test_bad_tracking_json_beside_the_log(flown, tmp_path, capsys, content, fragment):
    (tmp_path / "flight.csv").write_bytes((flown / "flight.csv").read_bytes())
    (tmp_path / "tracking.json").write_bytes(content)
    code, err = run_cli(["check", tmp_path / "flight.csv", "--scenario", "uav_hills", "--tracking", tmp_path / "tracking.json",
                         "--no-figures", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, "tracking.json", fragment)


def test_unreadable_tracking_json_beside_the_log_is_not_used(flown, tmp_path, capsys):
    """Not named: a broken side file is no summary of this log; the log is judged alone, with a note."""
    (tmp_path / "flight.csv").write_bytes((flown / "flight.csv").read_bytes())
    (tmp_path / "tracking.json").write_bytes(b"[" * 100_000)
    with _time_limit(LIMIT_S):
        code = main(["check", str(tmp_path / "flight.csv"), "--scenario", "uav_hills", "--no-figures", "--out", str(tmp_path / "out")])
    out = capsys.readouterr().out
    assert code in (0, 1) and "tracking.json not used" in out and "inferred from the log" in out


# ------------------------------------------------------------------------------------------ FIFOs


def _fifo(path: Path) -> Path:
    os.mkfifo(path)  # nobody writes it: a reader that opens it waits forever
    return path


def test_fifo_flight_log(tmp_path, capsys):
    log = _fifo(tmp_path / "flight.csv")
    code, err = run_cli(["check", log, "--scenario", "uav_hills", "--no-figures", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(log), "FIFO")


def test_fifo_ulog(tmp_path, capsys):
    log = _fifo(tmp_path / "flight.ulg")
    code, err = run_cli(["check", log, "--scenario", "uav_hills", "--no-figures", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(log), "FIFO")


@pytest.mark.parametrize("command", ["fly", "check", "export"])
def test_fifo_path_json(flown, tmp_path, capsys, command):
    path = _fifo(tmp_path / "path.json")
    argv = {
        "fly": ["fly", "uav_hills", "--path", path, "--plant", "point-mass", "--out", tmp_path / "out"],
        "check": ["check", flown / "flight.csv", "--scenario", "uav_hills", "--path", path, "--no-figures", "--out", tmp_path / "out"],
        "export": ["export", path, "--scenario", "uav_hills", "--format", "kml", "--out", tmp_path / "out.kml"],
    }[command]
    code, err = run_cli(argv, capsys)
    _assert_refused(code, err, str(path), "FIFO")


def test_fifo_tracking_json(flown, tmp_path, capsys):
    (tmp_path / "flight.csv").write_bytes((flown / "flight.csv").read_bytes())
    tracking = _fifo(tmp_path / "tracking.json")
    code, err = run_cli(["check", tmp_path / "flight.csv", "--scenario", "uav_hills", "--tracking", tracking,
                         "--no-figures", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(tracking), "FIFO")


def test_fifo_scenario_and_batch_file(tmp_path, capsys):
    scenario = _fifo(tmp_path / "s.toml")
    code, err = run_cli(["plan", scenario, "--seed", "0", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(scenario), "FIFO")
    code, err = run_cli(["batch", scenario, "--executor", "serial", "--quiet", "--out", tmp_path / "b"], capsys)
    _assert_refused(code, err, str(scenario), "FIFO")


GRID = 'name = "g"\n[terrain]\nkind = "dem"\nfile = "{file}"\nceiling_m = 400.0\n[start]\nposition_m = [100.0, 100.0, 120.0]\n' \
       '[goal]\nposition_m = [900.0, 900.0, 120.0]\n[aircraft]\nname = "aerosonde"\n'


def _npz(path: Path, z=None) -> Path:
    x = np.arange(0.0, 1000.0, 10.0)
    np.savez(path, x_m=x, y_m=x, z_m=np.full((len(x), len(x)), 10.0) if z is None else z)
    return path


@pytest.mark.parametrize("side", [None, "dem.prj", "dem.npz.aux.xml"])
def test_fifo_dem_or_its_side_file(tmp_path, capsys, side):
    if side is None:
        _fifo(tmp_path / "dem.npz")
    else:
        _npz(tmp_path / "dem.npz")
        _fifo(tmp_path / side)
    scenario = tmp_path / "s.toml"
    scenario.write_text(GRID.format(file="dem.npz"))
    code, err = run_cli(["plan", scenario, "--seed", "0", "--budget", "30", "--quiet", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(scenario), "[terrain] file", "FIFO", side or "dem.npz")


# ------------------------------------------------------------------------------------------ outputs


def _outputs(tmp_path: Path) -> dict[str, Path | str]:
    (tmp_path / "a_file").write_text("x")
    os.symlink(tmp_path / "nowhere", tmp_path / "dangling")
    os.symlink("/dev/full", tmp_path / "to_full")
    os.mkfifo(tmp_path / "fifo")
    return {
        "below a file": tmp_path / "a_file" / "sub",
        "a dangling symlink": tmp_path / "dangling",
        "below a dangling symlink": tmp_path / "dangling" / "sub",
        "a 300-byte name": tmp_path / ("x" * 300),
        "a device": Path("/dev/null"),
        "a symlink to /dev/full": tmp_path / "to_full",
        "a FIFO": tmp_path / "fifo",
        "in /proc": Path("/proc/flightworthy-out"),
        "in /sys": Path("/sys/flightworthy-out"),
        "an empty name": "",
    }


OUTPUT_CASES = ["below a file", "a dangling symlink", "below a dangling symlink", "a 300-byte name", "a device",
                "a symlink to /dev/full", "a FIFO", "in /proc", "in /sys", "an empty name"]


def _untouched(tmp_path: Path) -> None:
    assert os.path.islink(tmp_path / "to_full") and os.readlink(tmp_path / "to_full") == "/dev/full"
    assert (tmp_path / "a_file").read_text() == "x"
    assert os.path.islink(tmp_path / "dangling") and not os.path.exists(tmp_path / "dangling")
    assert os.path.exists("/dev/null") and not os.path.isfile("/dev/null")


@pytest.mark.parametrize("case", OUTPUT_CASES)
def test_export_out_that_cannot_be_written(flown, tmp_path, capsys, case):
    out = _outputs(tmp_path)[case]
    code, err = run_cli(["export", flown / "path.json", "--scenario", "uav_hills", "--format", "qgc-plan", "--out", out], capsys)
    _assert_refused(code, err, "--out")
    _untouched(tmp_path)


@pytest.mark.parametrize("case", [c for c in OUTPUT_CASES if c not in ("a device", "a symlink to /dev/full")] + ["a device"])
@pytest.mark.parametrize("command", ["plan", "batch"])
def test_out_folder_that_cannot_be_written_stops_before_any_work(tmp_path, capsys, command, case):
    out = _outputs(tmp_path)[case]
    argv = {"plan": ["plan", "uav_hills", "--seed", "0", "--budget", "30", "--quiet", "--out", out],
            "batch": ["batch", "uav_hills", "--executor", "serial", "--quiet", "--out", out]}[command]
    code, err = run_cli(argv, capsys)
    _assert_refused(code, err, "--out")
    assert "planning" not in err and "jobs" not in err  # refused while parsing, before any work
    _untouched(tmp_path)
    assert not os.path.exists("/proc/flightworthy-out")


def test_map_png_to_a_device_is_refused(flown, tmp_path, capsys):
    os.symlink("/dev/full", tmp_path / "to_full")
    code, err = run_cli(["export", flown / "path.json", "--scenario", "uav_hills", "--format", "kml",
                         "--out", tmp_path / "m.kml", "--map-png", tmp_path / "to_full"], capsys)
    _assert_refused(code, err, "--map-png", "device")
    assert not (tmp_path / "m.kml").exists()


def test_out_folder_probe_leaves_nothing_behind(tmp_path, capsys):
    """A refused command whose --out did not exist leaves no folder (the check made and removed it)."""
    out = tmp_path / "new" / "deeper"
    code, err = run_cli(["plan", "no_such_scenario", "--seed", "0", "--out", out], capsys)
    assert code == EXIT_USAGE and not (tmp_path / "new").exists()


# ------------------------------------------------------------------------------------------ the command line's bounds


@pytest.mark.parametrize(("argv", "fragments"), [
    (["batch", "uav_hills", "--seeds", "1001"], ["--seeds: expected a value <= 1000, got 1001"]),
    (["batch", "uav_hills", "--root-seed", str(2**64)], ["--root-seed: expected a value <= 9223372036854775807"]),
    (["batch", "uav_hills", "--root-seed", "-1", "--seeds", "0"], ["--root-seed: expected a value >= 0", "--seeds: expected a value >= 1"]),
    (["batch", "uav_hills", "--workers", "100000"], ["--workers: expected 1 to 1024"]),
    (["batch", "--planners", "ipos"], ["--planners: unknown planner 'ipos' (did you mean 'ipso'?)"]),
    (["batch", "uav_hills", "--planners", "ipos", "abcd", "--seeds", "0"], ["'ipos'", "'abcd'", "--seeds"]),
    (["batch", "uav_hills", "--executor", "dask", "--dask-address", "not an address"], ["--dask-address: not a Dask scheduler address"]),
    (["batch", "uav_hills", "--executor", "dask", "--dask-address", "foo://h:1"], ["unknown scheme 'foo'"]),
    (["plan", "uav_hills", "--seed", "0", "--budget", "1000001"], ["--budget: expected a value <= 1000000, got 1000001"]),
    (["reproduce", "--runs", "100000"], ["--runs", "[1, 1000]"]),
    (["reproduce", "--root-seed", str(2**64)], ["--root-seed"]),
    (["reproduce", "--evaluations", "1000001"], ["--evaluations"]),
    (["reproduce", "--workers", "5000"], ["--workers"]),
])
def test_command_line_overrides_have_the_files_bounds(tmp_path, capsys, argv, fragments):
    """Refused before any job or run starts, naming the option (never the batch or suite file)."""
    code, err = run_cli([*argv, "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, *fragments)
    assert "default.toml" not in err and "command line:" not in err
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------------ grids and CRSs


@pytest.mark.parametrize("command", ["plan", "fly", "check", "export", "batch", "terrain"])
def test_a_crs_proj_cannot_build_is_refused_by_every_command(flown, tmp_path, capsys, command):
    pytest.importorskip("pyproj")
    _npz(tmp_path / "dem.npz")
    scenario = tmp_path / "s.toml"
    scenario.write_text(GRID.format(file="dem.npz").replace('ceiling_m = 400.0', 'ceiling_m = 400.0\ncrs = "EPSG:999999"'))
    out = tmp_path / "out"
    argv = {
        "plan": ["plan", scenario, "--seed", "0", "--budget", "30", "--quiet", "--out", out],
        "fly": ["fly", scenario, "--plant", "point-mass", "--out", out],
        "check": ["check", flown / "flight.csv", "--scenario", scenario, "--no-figures", "--out", out],
        "export": ["export", flown / "path.json", "--scenario", scenario, "--format", "kml", "--out", tmp_path / "m.kml"],
        "batch": ["batch", scenario, "--executor", "serial", "--quiet", "--out", out],
        "terrain": ["terrain", scenario, "--out", out],
    }[command]
    code, err = run_cli(argv, capsys)
    _assert_refused(code, err, str(scenario), "[terrain] crs", "PROJ cannot build the CRS 'EPSG:999999'")


@pytest.mark.parametrize(("z", "fragment"), [
    (np.zeros((100, 100), dtype=[("a", float), ("b", float)]), "expected plain real numbers"),
    (np.zeros((100, 100), dtype=complex), "dtype complex128"),
])
def test_npz_dem_with_a_structured_or_complex_dtype(tmp_path, capsys, z, fragment):
    _npz(tmp_path / "dem.npz", z)
    scenario = tmp_path / "s.toml"
    scenario.write_text(GRID.format(file="dem.npz"))
    code, err = run_cli(["plan", scenario, "--seed", "0", "--budget", "30", "--quiet", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, "[terrain] file", fragment)


@pytest.mark.parametrize(("value", "fragment"), [("9" * 400, "terrain.peaks[0].h_m: an integer of 400 digits"),
                                                 ("9" * 5000, "invalid TOML"), ("-" + "9" * 400, "400 digits")])
def test_integers_beyond_float_range_in_a_scenario(tmp_path, capsys, tiny_scenario, value, fragment):
    """tomllib returns integers of any size: a float field overflowed (OverflowError, exit 4)."""
    path = tiny_scenario(replace={"h_m = 60.0": f"h_m = {value}"})
    code, err = run_cli(["plan", path, "--seed", "0", "--out", tmp_path / "out"], capsys)
    _assert_refused(code, err, str(path), fragment)


@pytest.mark.parametrize("command", ["batch", "batch-folder", "plan", "check", "check-path", "export"])
def test_an_input_name_too_long_for_the_file_system(flown, tmp_path, capsys, command):
    """A 300-byte name is no file: Path.is_dir() raised ENAMETOOLONG in the batch's argument handling (exit 4)."""
    long = tmp_path / ("x" * 300)
    argv = {"batch": ["batch", f"{long}.toml", "--executor", "serial", "--out", tmp_path / "out"],
            "batch-folder": ["batch", long, "--executor", "serial", "--out", tmp_path / "out"],
            "plan": ["plan", f"{long}.toml", "--seed", "0", "--out", tmp_path / "out"],
            "check": ["check", f"{long}.csv", "--scenario", "uav_hills", "--out", tmp_path / "out"],
            "check-path": ["check", flown / "flight.csv", "--scenario", "uav_hills", "--path", f"{long}.json", "--out", tmp_path / "out"],
            "export": ["export", f"{long}.json", "--scenario", "uav_hills", "--format", "kml", "--out", tmp_path / "m.kml"]}[command]
    code, err = run_cli(argv, capsys)
    _assert_refused(code, err, "xxxxxxxxxx")
