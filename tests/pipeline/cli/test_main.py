"""The command line's entry (pipeline/cli/main.py): --help, --version, and the ``scenarios`` listing."""

from __future__ import annotations

import re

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


HEAVY_MODULES = ("matplotlib", "casadi", "scipy", "scipy.stats", "jsbsim", "numpy")


@pytest.mark.parametrize("argv", [["--help"], ["scenarios"], ["check", "--help"], ["plan", "--help"]])
def test_light_commands_import_no_heavy_module(argv):
    """--help and the listing start fast because they import none of the heavy libraries (a fresh
    interpreter: this test process has imported them all already)."""
    import json
    import subprocess
    import sys

    code = ("import json, sys\nfrom pipeline.cli.main import main\n"
            f"try:\n    main({argv!r})\nexcept SystemExit:\n    pass\n"
            f"print(json.dumps([m for m in {HEAVY_MODULES!r} if m in sys.modules]), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=True)
    assert json.loads(done.stderr.strip().splitlines()[-1]) == []


@pytest.mark.parametrize("argv", [["--help"], ["plan", "--help"], ["fly", "--help"], ["batch", "--help"]])
def test_help_names_every_registered_planner(argv, capsys):
    from pipeline.cli.main import main
    from pipeline.registry import planner_names

    with pytest.raises(SystemExit):
        main(argv)
    text = " ".join(capsys.readouterr().out.split())
    assert len(planner_names()) >= 6
    assert [name for name in planner_names() if not re.search(rf"\b{name}\b", text)] == []
    assert "flightworthy[ompl]" in text  # the one planner with an extra says so


def test_scenarios_reads_map_sizes_without_building_terrain(capsys):
    from pipeline.cli.scenarios import scenario_row

    assert scenario_row("x", {"terrain": {"kind": "dem", "crop_m": [1000.0, 0.0, 8000.0, 6000.0]}, "description": "d"}) == (
        "x", "dem", "7000 x 6000 m", "d")
    assert scenario_row("y", {"terrain": {"kind": "gaussian", "size_m": [20000.0, 10000.0]}})[2] == "20.0 x 10.0 km"


def test_check_without_figures_imports_no_plotting_nor_flight_library(tmp_path):
    import json
    import subprocess
    import sys

    from tests.helpers.flight_csv import HEADER, good_rows, write_flight_csv

    # positions only: the helper's terrain_m column (0.5 m) is not the paper map's terrain, which check refuses
    log = write_flight_csv(tmp_path, [",".join(row.split(",")[:4]) for row in (HEADER, *good_rows(60))])
    argv = ["check", str(log), "--scenario", "paper", "--out", str(tmp_path / "out"), "--no-figures"]
    code = (f"import json, sys\nfrom pipeline.cli.main import main\ncode = main({argv!r})\n"
            "print(json.dumps([code, [m for m in ('matplotlib', 'casadi', 'scipy.stats', 'jsbsim') if m in sys.modules]]))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True)
    exit_code, heavy = json.loads(done.stdout.strip().splitlines()[-1])
    assert exit_code in (0, 1) and heavy == []
