"""``flightworthy terrain``: the figure, and exit code 2 with one clear message per bad scenario, DEM or reading."""

# ruff: noqa: E501 (a table of config cases, one per line)

from __future__ import annotations

import shutil

import matplotlib.image
import pytest

from pipeline.cli.main import main
from tests.helpers import DATA_DIR as DATA

GOOD = """
name = "ridge"
[terrain]
kind = "gaussian"
size_m = [1000.0, 1000.0]
ceiling_m = 1500.0
peaks = [ { x_m = 300.0, y_m = 400.0, h_m = 250.0, sx_m = 80.0, sy_m = 120.0 } ]
[start]
position_m = [50.0, 50.0, 200.0]
[goal]
position_m = [950.0, 950.0, 300.0]
[planner]
name = "ipso"
"""

DEM = """
name = "dem"
[terrain]
kind = "dem"
file = "grid.asc"
ceiling_m = 500.0
[start]
position_m = [10.0, 10.0, 300.0]
[goal]
position_m = [100.0, 80.0, 300.0]
"""


def _edit(old: str, new: str, base: str = GOOD):
    assert old in base
    return base.replace(old, new)


# (case id, scenario text, message expected in stderr). Each is a bad input docs/hardening.md covers.
BAD_SCENARIOS = [
    ("unknown-key-planner", _edit('name = "ipso"', 'swarm_sise = 40'), "ridge.toml: [planner] unknown key 'swarm_sise'"),
    ("unknown-key-top", "colour = 'red'\n" + GOOD, "ridge.toml: unknown top-level key 'colour'"),
    ("unknown-key-terrain", _edit('kind = "gaussian"', 'kind = "gaussian"\nroughness = 2'), "ridge.toml: [terrain] unknown key 'roughness'"),
    ("unknown-key-peak", _edit("sy_m = 120.0 }", "sy_m = 120.0, z_m = 3 }"), "ridge.toml: [terrain.peaks[0]] unknown key 'z_m'"),
    ("unknown-key-kind", _edit('kind = "gaussian"', 'kind = "dem"\nfile = "x.asc"'), "ridge.toml: [terrain] unknown key 'size_m'"),
    ("unknown-section", GOOD + "[autopilot]\ngain = 1\n", "unknown top-level key 'autopilot'"),
    ("type-size", _edit("size_m = [1000.0, 1000.0]", 'size_m = "big"'), "[terrain] size_m: expected an array of 2 finite numbers, got string 'big'"),
    ("type-vector-length", _edit("position_m = [50.0, 50.0, 200.0]", "position_m = [50.0, 50.0]"), "[start] position_m: expected an array of 3 finite numbers"),
    ("type-ceiling", _edit("ceiling_m = 1500.0", 'ceiling_m = "high"'), "[terrain] ceiling_m: expected a finite number, got string 'high'"),
    ("type-integer", GOOD + "samples = 99.5\n", "[planner] samples: expected an integer, got number 99.5"),
    ("type-bool-not-number", GOOD + "[wind]\nspeed_mps = true\n", "[wind] speed_mps: expected a finite number, got boolean True"),
    ("type-section", 'planner = "ipso"\n' + GOOD.replace('[planner]\nname = "ipso"\n', ""), "ridge.toml: planner: expected a table, got string 'ipso'"),
    ("type-options", GOOD + "options = 3\n", "[planner] options: expected a table, got integer 3"),
    ("enum-kind", _edit('kind = "gaussian"', 'kind = "fractal"'), "[terrain] kind: expected one of 'gaussian', 'dem', got 'fractal'"),
    ("enum-planner", _edit('name = "ipso"', 'name = "swarm"'), "[planner] name: unknown planner 'swarm'; expected one of 'ipso', 'cpso', 'abc', 'afsa', 'cmaes', 'ompl' or 'package.module:Name'"),
    ("enum-budget", GOOD + 'budget = "fast"\n', "[planner] budget: expected one of 'paper', 'equal', got 'fast'"),
    ("enum-limits", GOOD + '[limits]\nmode = "strict"\n', "[limits] mode: expected one of 'paper', 'aircraft', got 'strict'"),
    ("enum-aircraft", GOOD + '[aircraft]\nname = "a380"\n', "[aircraft] name: unknown aircraft 'a380'; expected one of 'aerosonde', 'c172p'"),
    ("enum-controller", GOOD + '[controller]\nname = "pid"\n', "[controller] name: unknown controller 'pid'; expected one of 'nmpc', 'l1' or 'package.module:Name'"),
    ("enum-turbulence", GOOD + '[wind]\nturbulence = "extreme"\n', "[wind] turbulence: unknown turbulence 'extreme'; expected one of 'none', 'light', 'moderate', 'severe'"),
    ("range-samples", GOOD + "samples = 2\n", "[planner] samples: expected a value >= 3, got 2"),
    ("range-climb", GOOD + "[limits]\nmax_climb_deg = 95.0\n", "[limits] max_climb_deg: expected a value <= 90, got 95"),
    ("range-slope", _edit("sx_m = 80.0", "sx_m = 0.0"), "[terrain.peaks[0]] sx_m: expected a value >= 0.1, got 0"),
    ("range-random", _edit("peaks = [ { x_m = 300.0, y_m = 400.0, h_m = 250.0, sx_m = 80.0, sy_m = 120.0 } ]", "random_peaks = { count = 5, seed = 1, h_m = [300.0, 50.0], s_m = [40.0, 150.0] }"), "[terrain.random_peaks] h_m: needs [low, high] with low <= high"),
    ("name-pattern", _edit('name = "ridge"', 'name = "My Ridge"'), "name: expected lower-case letters, digits"),
    ("missing-name", _edit('name = "ridge"', ""), "ridge.toml: missing required key 'name'"),
    ("missing-ceiling", _edit("ceiling_m = 1500.0", ""), "[terrain] missing required key 'ceiling_m'"),
    ("missing-goal", GOOD.replace("[goal]\nposition_m = [950.0, 950.0, 300.0]\n", ""), "missing required table [goal]"),
    ("peaks-and-random", _edit("ceiling_m = 1500.0", "ceiling_m = 1500.0\nrandom_peaks = { count = 5, seed = 1, h_m = [50.0, 300.0], s_m = [40.0, 150.0] }"), "give exactly one of 'peaks'"),
    ("start-outside", _edit("position_m = [50.0, 50.0, 200.0]", "position_m = [-5.0, 50.0, 200.0]"), "[start] position_m: (-5, 50) is outside the map x in [0, 1000] m, y in [0, 1000] m"),
    ("goal-outside", _edit("position_m = [950.0, 950.0, 300.0]", "position_m = [950.0, 1200.0, 300.0]"), "[goal] position_m: (950, 1200) is outside the map"),
    ("start-below-terrain", _edit("position_m = [50.0, 50.0, 200.0]", "position_m = [300.0, 400.0, 200.0]"), "[start] position_m: z = 200 m is below the terrain (250.0 m) at (300, 400)"),
    ("goal-above-ceiling", _edit("position_m = [950.0, 950.0, 300.0]", "position_m = [950.0, 950.0, 1600.0]"), "[goal] position_m: z = 1600 m is above the ceiling (1500 m"),
    ("start-equals-goal", _edit("position_m = [950.0, 950.0, 300.0]", "position_m = [50.0, 50.0, 200.0]"), "[goal] position_m: is the same point as [start] position_m"),
    ("toml-syntax", GOOD + "[planner\n", "ridge.toml: invalid TOML"),
    ("dem-missing-file", DEM.replace("grid.asc", "nowhere.asc"), "dem.toml: [terrain] file: DEM file not found:"),
    ("dem-bad-format", DEM.replace("grid.asc", "grid.xyz"), "[terrain] file: unsupported DEM format '.xyz'"),
    ("dem-unknown-package", DEM.replace("grid.asc", "package:atlantis"), "[terrain] file: unknown package DEM 'atlantis' (known: jacksboro)"),
    ("dem-crop-order", DEM.replace('file = "grid.asc"', 'file = "grid.asc"\ncrop_m = [50.0, 0.0, 10.0, 90.0]'), "[terrain] crop_m: needs [x0, y0, x1, y1] with x0 < x1"),
    ("dem-crop-too-small", DEM.replace('file = "grid.asc"', 'file = "grid.asc"\ncrop_m = [0.0, 0.0, 5.0, 5.0]'), "[terrain] crop_m: crop [0.0, 0.0, 5.0, 5.0] keeps fewer than 2 x 2 nodes of the grid [0, 120] x [0, 90] m"),
    ("dem-start-outside", DEM.replace("[10.0, 10.0, 300.0]", "[130.0, 10.0, 300.0]"), "[start] position_m: (130, 10) is outside the map x in [0, 120] m, y in [0, 90] m"),
    ("dem-below-terrain", DEM.replace("[10.0, 10.0, 300.0]", "[10.0, 10.0, 100.0]"), "[start] position_m: z = 100 m is below the terrain"),
]

BAD_ASC = [
    ("asc-missing-header", "nrows 4\nxllcorner 0\nyllcorner 0\ncellsize 30\n" + "1 2 3 4 5\n" * 4, "malformed DEM 'grid.asc': header is missing ncols"),
    ("asc-count", "ncols 5\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 30\n" + "1 2 3 4 5\n" * 3, "malformed DEM 'grid.asc': expected nrows x ncols = 4 x 5 = 20 values, found 15"),
    ("asc-value", "ncols 5\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 30\n" + "1 2 3 4 5\n" * 3 + "1 2 oops 4 5\n", "malformed DEM 'grid.asc': grid value 'oops' is not a number"),
    ("asc-degrees", "ncols 5\nnrows 4\nxllcorner 0\nyllcorner 0\ncellsize 0.00083\n" + "1 2 3 4 5\n" * 4, "looks like degrees"),
    ("asc-binary", b"\x89PNG\r\n\x1a\n\x00\x00".decode("latin-1"), "malformed DEM 'grid.asc': not an ASCII grid"),
]


def _run_expecting_error(capsys, argv) -> str:
    code = main(argv)
    captured = capsys.readouterr()
    assert code == 2
    assert "Traceback" not in captured.err and "Traceback" not in captured.out
    lines = captured.err.strip().splitlines()
    assert lines and all(line.startswith("flightworthy ") and ": error: " in line for line in lines), captured.err  # a line per problem
    return captured.err


@pytest.mark.parametrize(("text", "message"), [case[1:] for case in BAD_SCENARIOS], ids=[case[0] for case in BAD_SCENARIOS])
def test_bad_scenario_gives_its_message_and_exit_code_2(tmp_path, capsys, text, message):
    name = "dem.toml" if text.lstrip().startswith('name = "dem"') else "ridge.toml"
    shutil.copy(DATA / "nodata.asc", tmp_path / "grid.asc")
    (tmp_path / "grid.xyz").write_bytes(b"II*\x00")
    (tmp_path / name).write_text(text)
    err = _run_expecting_error(capsys, ["terrain", str(tmp_path / name), "--out", str(tmp_path / "out")])
    assert message in err
    assert err.startswith("flightworthy terrain: error: ") and str(tmp_path / name) in err
    assert not (tmp_path / "out" / "terrain.png").exists()


@pytest.mark.parametrize(("content", "message"), [case[1:] for case in BAD_ASC], ids=[case[0] for case in BAD_ASC])
def test_malformed_asc_gives_its_message_and_exit_code_2(tmp_path, capsys, content, message):
    (tmp_path / "grid.asc").write_bytes(content.encode("latin-1"))
    (tmp_path / "dem.toml").write_text(DEM)
    err = _run_expecting_error(capsys, ["terrain", str(tmp_path / "dem.toml"), "--out", str(tmp_path)])
    assert f"dem.toml: [terrain] file: {message}" in err or message in err
    assert "[terrain] file:" in err


def test_malformed_npz_gives_its_message_and_exit_code_2(tmp_path, capsys):
    import numpy as np

    np.savez(tmp_path / "grid.npz", x_m=np.arange(3.0), y_m=np.arange(2.0), z_m=np.zeros((3, 2)))
    (tmp_path / "dem.toml").write_text(DEM.replace("grid.asc", "grid.npz"))
    err = _run_expecting_error(capsys, ["terrain", str(tmp_path / "dem.toml"), "--out", str(tmp_path)])
    assert "[terrain] file: malformed DEM 'grid.npz': z_m has shape (3, 2)" in err


def test_missing_scenario_gives_exit_code_2(tmp_path, capsys):
    err = _run_expecting_error(capsys, ["terrain", str(tmp_path / "none.toml"), "--out", str(tmp_path)])
    assert "none.toml: scenario file not found" in err
    err = _run_expecting_error(capsys, ["terrain", "not-a-builtin", "--out", str(tmp_path)])
    assert "'not-a-builtin' is neither a scenario file nor a built-in scenario (built-ins: " in err


def test_terrain_writes_a_png(tmp_path, capsys):
    out = tmp_path / "new" / "folder"
    assert main(["terrain", "paper", "--out", str(out)]) == 0
    png = out / "terrain.png"
    assert capsys.readouterr().out.strip() == str(png)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = matplotlib.image.imread(png)
    assert image.shape[0] > 400 and image.shape[1] > 800
    assert image[..., :3].std() > 0.05  # not a blank canvas


def test_a_bad_reading_in_the_scenario_exits_2_naming_the_key(tmp_path, capsys, tiny_scenario):
    path = tiny_scenario('[fitness]\ncurvature_reading = "squares"\n', name="s")
    assert main(["terrain", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "curvature_reading" in err and "s.toml" in err
