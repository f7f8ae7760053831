"""Geo-referenced scenarios (pipeline/config/scenario.py): start and goal in lat/lon or in the DEM's CRS, rasters, provenance."""

from __future__ import annotations

import numpy as np
import pytest

from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError

ASC = "ncols 4\nnrows 3\nxllcorner 500000\nyllcorner 4000000\ncellsize 100\n" + "10 20 30 40\n10 20 30 40\n10 20 30 40\n"


def _scenario(tmp_path, start: str, goal: str = "position_m = [250.0, 150.0, 300.0]", *, terrain_extra: str = "",
              prj: str | None = "EPSG:32616") -> object:
    (tmp_path / "g.asc").write_text(ASC, encoding="ascii")
    if prj is not None:
        (tmp_path / "g.prj").write_text(prj, encoding="ascii")
    path = tmp_path / "s.toml"
    path.write_text(f'name = "geo"\n[terrain]\nkind = "dem"\nfile = "g.asc"\nceiling_m = 1000.0\n{terrain_extra}\n'
                    f"[start]\n{start}\n[goal]\n{goal}\n", encoding="utf-8")
    return path


def test_position_crs_is_the_dem_crs_shifted_to_the_first_node(tmp_path):
    scenario = load_scenario(_scenario(tmp_path, "position_crs = [500075.0, 4000125.0, 200.0]"))
    assert scenario.start_m == (25.0, 75.0, 200.0)  # the first node is the lower-left cell's centre (500050, 4000050)


def test_position_lla_goes_through_the_crs(tmp_path):
    pyproj = pytest.importorskip("pyproj")
    lon, lat = pyproj.Transformer.from_crs("EPSG:32616", "EPSG:4326", always_xy=True).transform(500150.0, 4000100.0)
    scenario = load_scenario(_scenario(tmp_path, f"position_lla = [{lat!r}, {lon!r}, 200.0]"))
    assert np.allclose(scenario.start_m, (100.0, 50.0, 200.0), atol=1e-6)
    location = scenario.to_dict()["location"]
    assert location["start_lla"] == pytest.approx([lat, lon, 200.0], abs=1e-9)
    geo = scenario.to_dict()["terrain"]["geo"]
    assert geo["crs"] == "EPSG:32616" and geo["origin_crs"] == [500050.0, 4000050.0]
    assert geo["transform"] == [100.0, 0.0, 500000.0, 0.0, -100.0, 4000300.0]


@pytest.mark.parametrize(
    "start, message",
    [
        ("position_m = [50.0, 50.0, 200.0]\nposition_lla = [36.1, -87.0, 200.0]",
         "[start] give exactly one of position_m, position_lla, position_crs (got position_m, position_lla)"),
        ("", "[start] give exactly one of position_m, position_lla, position_crs"),
        ("position_lla = [136.1, -87.0, 200.0]", "[start] position_lla: expected [lat_deg, lon_deg, alt_m] with lat in [-90, 90]"),
        ("position_crs = [400000.0, 4000100.0, 200.0]", "[start] position_crs: (-100050, 50) is outside the map"),
    ],
)
def test_bad_geo_positions_name_the_file_and_key(tmp_path, start, message):
    with pytest.raises(ConfigError) as error:
        load_scenario(_scenario(tmp_path, start))
    assert any(message in line for line in error.value.problems), error.value.problems
    assert all(line.startswith(str(tmp_path / "s.toml")) for line in error.value.problems)


def test_geo_positions_need_a_geo_referenced_terrain(tmp_path):
    with pytest.raises(ConfigError, match=r"\[start\] position_crs: needs a geo-referenced terrain"):
        load_scenario(_scenario(tmp_path, "position_crs = [500075.0, 4000125.0, 200.0]", prj=None))
    # [terrain] crs geo-references a file without a .prj
    scenario = load_scenario(_scenario(tmp_path, "position_crs = [500075.0, 4000125.0, 200.0]", prj=None,
                                       terrain_extra='crs = "EPSG:32616"'))
    assert scenario.start_m == (25.0, 75.0, 200.0)


def test_a_broken_dem_header_is_a_config_error_naming_file_and_key(tmp_path):
    path = _scenario(tmp_path, "position_m = [50.0, 50.0, 200.0]")
    (tmp_path / "g.asc").write_text(ASC.replace("cellsize 100", "cellsize 1e308"), encoding="ascii")
    with pytest.raises(ConfigError, match=r"\[terrain\] file: malformed DEM 'g.asc': header key 'cellsize' 1e\+308 m"):
        load_scenario(path)


def test_scenarios_without_geo_reference_say_nothing_new():
    d = load_scenario("paper").to_dict()
    assert "location" not in d and "geo" not in d["terrain"]


@pytest.mark.parametrize("name, origin, start, goal", [
    ("dem_front", (36.528333, -84.256667), (36.541851, -84.186266), (36.544554, -84.253314)),
    ("jacksboro", (36.483333, -84.323333), (36.505862, -84.166887), (36.604988, -84.295397)),
])
def test_builtin_dem_scenarios_state_where_they_are(name, origin, start, goal):
    # the same numbers as the comments of the built-in files (pipeline/config/scenarios/<name>.toml)
    d = load_scenario(name).to_dict()
    assert d["terrain"]["geo"]["crs"] == "EPSG:4326"
    assert (d["terrain"]["geo"]["origin_lat_deg"], d["terrain"]["geo"]["origin_lon_deg"]) == pytest.approx(origin, abs=1e-6)
    assert tuple(d["location"]["start_lla"][:2]) == pytest.approx(start, abs=1e-6)
    assert tuple(d["location"]["goal_lla"][:2]) == pytest.approx(goal, abs=1e-6)


def test_geotiff_scenario_with_lat_lon_ends(tmp_path):
    rasterio = pytest.importorskip("rasterio")
    pytest.importorskip("pyproj")
    from rasterio.transform import from_origin

    heights = np.full((60, 60), 300.0, dtype="float32")
    with rasterio.open(tmp_path / "t.tif", "w", driver="GTiff", width=60, height=60, count=1, dtype="float32",
                       crs="EPSG:4326", transform=from_origin(-84.4, 36.7, 1 / 1200, 1 / 1200)) as out:
        out.write(heights, 1)
    path = tmp_path / "t.toml"
    path.write_text('name = "tif"\n[terrain]\nkind = "dem"\nfile = "t.tif"\nceiling_m = 1000.0\n'
                    "[start]\nposition_lla = [36.69, -84.39, 500.0]\n[goal]\nposition_lla = [36.66, -84.36, 600.0]\n")
    scenario = load_scenario(path)
    back = scenario.to_dict()["location"]
    assert back["start_lla"] == pytest.approx([36.69, -84.39, 500.0], abs=1e-9)
    assert back["goal_lla"] == pytest.approx([36.66, -84.36, 600.0], abs=1e-9)


def test_a_geographic_asc_with_its_prj_is_reprojected(tmp_path):
    pytest.importorskip("rasterio")
    pytest.importorskip("pyproj")
    rows = "\n".join(" ".join(str(300 + r + c) for c in range(40)) for r in range(30))
    (tmp_path / "d.asc").write_text(f"ncols 40\nnrows 30\nxllcorner -84.4\nyllcorner 36.6\ncellsize {1 / 1200!r}\n{rows}\n")
    (tmp_path / "d.prj").write_text("EPSG:4326")
    path = tmp_path / "d.toml"
    path.write_text('name = "deg"\n[terrain]\nkind = "dem"\nfile = "d.asc"\nceiling_m = 1000.0\n'
                    "[start]\nposition_lla = [36.61, -84.39, 500.0]\n[goal]\nposition_lla = [36.62, -84.38, 500.0]\n")
    scenario = load_scenario(path)
    assert scenario.terrain.geo.source_crs == "EPSG:4326" and "+proj=tmerc" in scenario.terrain.geo.crs


def test_position_lla_without_pyproj_is_a_config_error_with_the_install_hint(tmp_path, monkeypatch):
    import sys

    from planners import georef

    monkeypatch.setitem(sys.modules, "pyproj", None)
    monkeypatch.setattr(georef, "_TRANSFORMERS", {})
    with pytest.raises(ConfigError, match=r"\[start\] position_lla: converting between a projected CRS and latitude/longitude needs pyproj"):
        load_scenario(_scenario(tmp_path, "position_lla = [36.1, -87.0, 200.0]"))
    # position_m and position_crs need no pyproj, and the settings still say where the CRS origin is
    scenario = load_scenario(_scenario(tmp_path, "position_crs = [500075.0, 4000125.0, 200.0]"))
    assert scenario.to_dict()["terrain"]["geo"]["origin_crs"] == [500050.0, 4000050.0]


@pytest.mark.parametrize(("crs", "fragment"), [
    ("EPSG:999999", "PROJ cannot build the CRS 'EPSG:999999'"),
    ("not a crs", "PROJ cannot build the CRS"),
    ("EPSG:2263", "'EPSG:2263' has its horizontal coordinates in us survey foot, not metres"),
    ("EPSG:6360", "not a horizontal (projected or geographic) CRS"),
])
@pytest.mark.parametrize("where", ["[terrain] crs", ".prj sidecar"])
def test_a_crs_proj_cannot_use_is_refused_when_the_scenario_loads(tmp_path, crs, fragment, where):
    """Refused for every command at load time (EPSG:999999 planned with exit 0, and only fly refused it;
    EPSG:2263, US survey feet, was read as metres)."""
    pytest.importorskip("pyproj")
    if where == "[terrain] crs":
        path = _scenario(tmp_path, "position_m = [50.0, 50.0, 200.0]", terrain_extra=f'crs = "{crs}"', prj=None)
        key = "[terrain] crs"
    else:
        path = _scenario(tmp_path, "position_m = [50.0, 50.0, 200.0]", prj=crs)
        key = "[terrain] file"
    with pytest.raises(ConfigError) as caught:
        load_scenario(path)
    assert key in str(caught.value) and fragment in str(caught.value)


def test_a_crs_in_metres_with_a_vertical_part_is_accepted(tmp_path):
    pytest.importorskip("pyproj")
    path = _scenario(tmp_path, "position_m = [50.0, 50.0, 200.0]", terrain_extra='crs = "EPSG:32616+5703"', prj=None)
    assert load_scenario(path).terrain.geo.crs == "EPSG:32616+5703"
