"""What a DEM file lacked is said on screen and on the report page (pipeline/flyability/report.py terrain_warnings,
pipeline/cli/args.py say_terrain_notes; docs/geo.md, "Terrain sources"): heights filled in where the file has NODATA,
with how many, the share of the map and where, and heights converted from feet."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from pipeline.cli.main import main
from pipeline.config.scenario import load_scenario
from pipeline.flyability.report import terrain_warnings

DATA = Path(__file__).resolve().parents[2] / "data"


def _tiny_dem(folder: Path) -> Path:
    shutil.copy(DATA / "nodata.asc", folder / "nodata.asc")
    shutil.copy(DATA / "dem_ok.toml", folder / "dem_ok.toml")
    return folder / "dem_ok.toml"


def test_the_filled_nodes_are_counted_with_their_share_and_box(tmp_path):
    terrain = load_scenario(_tiny_dem(tmp_path)).to_dict()["terrain"]
    # nodata.asc: four NODATA cells, at (90, 90), (30, 60), (60, 60) and (120, 0) in the ENU frame
    assert terrain["nodata"] == {"count": 4, "fraction": 0.2, "box_m": [30.0, 0.0, 120.0, 90.0]}
    text, = terrain_warnings(terrain)
    assert text.startswith("4 terrain nodes (20 % of the map) had no height in") and "within x 30-120 m, y 0-90 m" in text
    assert "height_unit" not in terrain  # metres: nothing to say


def test_a_crop_counts_only_the_filled_nodes_it_keeps(tmp_path):
    path = _tiny_dem(tmp_path)
    path.write_text(path.read_text().replace('file = "nodata.asc"', 'file = "nodata.asc"\ncrop_m = [0.0, 0.0, 60.0, 90.0]')
                    .replace("110.0, 80.0", "50.0, 80.0"))
    terrain = load_scenario(path).to_dict()["terrain"]
    assert terrain["nodata_filled"] == 2 and terrain["nodata"]["box_m"] == [30.0, 60.0, 60.0, 60.0]


def test_check_says_it_on_screen_and_on_the_page(tmp_path, capsys):
    scenario = _tiny_dem(tmp_path)
    t = np.arange(0.0, 5.0, 0.05)
    rows = [f"{v:.2f},{10.0 + 20.0 * v:.3f},{10.0 + 14.0 * v:.3f},{200.0 + 10.0 * v:.3f}" for v in t]
    (tmp_path / "flight.csv").write_text("t_s,x_m,y_m,z_m\n" + "\n".join(rows) + "\n")
    code = main(["check", str(tmp_path / "flight.csv"), "--scenario", str(scenario), "--out", str(tmp_path / "out"), "--no-figures"])
    assert code in (0, 1)
    out = capsys.readouterr().out
    assert "warning: 4 terrain nodes (20 % of the map) had no height in" in out
    assert "4 terrain nodes (20 % of the map) had no height in" in (tmp_path / "out" / "report.html").read_text()


def test_plan_says_it_when_the_scenario_loads(tmp_path, capsys):
    scenario = _tiny_dem(tmp_path)
    main(["plan", str(scenario), "--seed", "1", "--budget", "200", "--out", str(tmp_path / "out"), "--quiet"])
    assert "note: 4 terrain nodes (20 % of the map) had no height in" in capsys.readouterr().err


def test_heights_in_feet_are_said_converted(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    from rasterio.transform import from_origin

    with rasterio.open(tmp_path / "ft.tif", "w", driver="GTiff", width=5, height=4, count=1, dtype="float32",
                       crs="EPSG:32616", transform=from_origin(500_000.0, 4_000_000.0, 30.0, 30.0)) as out:
        out.write(np.full((4, 5), 300.0, dtype="float32"), 1)
        out.set_band_unit(1, "ft")
    path = tmp_path / "s.toml"
    path.write_text('name = "feet"\n[terrain]\nkind = "dem"\nfile = "ft.tif"\nceiling_m = 400.0\n'
                    "[start]\nposition_m = [10.0, 10.0, 200.0]\n[goal]\nposition_m = [110.0, 80.0, 250.0]\n")
    scenario = load_scenario(path)
    assert float(scenario.terrain.height(50.0, 50.0)) == pytest.approx(300.0 * 0.3048)
    assert terrain_warnings(scenario.to_dict()["terrain"]) == [f"the heights of '{tmp_path / 'ft.tif'}' are in feet, converted to metres"]
