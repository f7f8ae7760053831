"""Scenario files (pipeline/config/scenario.py): built-ins, defaults, unit conversion, DEM scenarios, to_dict, replace, pickling."""

from __future__ import annotations

import json
import math
import pickle
import shutil
from pathlib import Path

import numpy as np
import pytest

from pipeline.config.scenario import (
    SECTIONS,
    LimitsConfig,
    PlannerConfig,
    Scenario,
    builtin_names,
    load_scenario,
)
from pipeline.errors import ConfigError
from planners.terrain import GaussianPeaksTerrain, GridTerrain
from tests.helpers import DATA_DIR as DATA

MINIMAL = """
name = "ridge"
[terrain]
kind = "gaussian"
size_m = [1000.0, 800.0]
ceiling_m = 1500.0
peaks = [ { x_m = 300.0, y_m = 400.0, h_m = 250.0, sx_m = 80.0, sy_m = 120.0 },
          { x_m = 700, y_m = 200, h_m = 100, sx_m = 50, sy_m = 50 } ]
[start]
position_m = [50.0, 50.0, 200.0]
[goal]
position_m = [950.0, 750.0, 300.0]
"""


def write(tmp_path: Path, text: str, name: str = "ridge.toml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_builtins_include_paper_and_jacksboro_and_all_load():
    names = builtin_names()
    assert {"paper", "jacksboro"} <= set(names)
    for name in names:
        scenario = load_scenario(name)
        assert scenario.source == f"builtin:{name}"
        assert scenario.name == name
        json.dumps(scenario.to_dict(), allow_nan=False)


def test_paper_builtin_is_the_papers_set_up():
    s = load_scenario("paper")
    assert isinstance(s.terrain, GaussianPeaksTerrain)
    assert s.terrain.x_bounds_m == (0.0, 100.0) and s.terrain.y_bounds_m == (0.0, 100.0)
    assert s.ceiling_m == 150.0
    assert s.terrain.peaks.shape == (20, 5)
    assert 80.0 < s.terrain.max_height_m < s.ceiling_m
    # opposite corners, both above flat ground
    assert s.start_m[0] < 10 and s.start_m[1] < 10 and s.goal_m[0] > 90 and s.goal_m[1] > 90
    for p in (s.start_m, s.goal_m):
        assert p[2] > s.terrain.height(p[0], p[1]) + 5
    # the straight line between them crosses mountains
    u = np.linspace(0, 1, 200)
    line = np.outer(1 - u, s.start_m) + np.outer(u, s.goal_m)
    assert np.any(line[:, 2] < s.terrain.height(line[:, 0], line[:, 1]))
    assert s.limits.mode == "paper" and s.planner == PlannerConfig(name="ipso", budget="paper", waypoints=4, samples=100)


def test_jacksboro_builtin_is_a_real_dem_for_a_light_aircraft():
    s = load_scenario("jacksboro")
    assert isinstance(s.terrain, GridTerrain)
    assert s.terrain_config.kind == "dem" and s.terrain_config.file == "package:jacksboro"
    assert min(s.terrain_config.size_m) > 10_000  # km scale
    assert s.limits.mode == "aircraft" and s.aircraft.name == "c172p"
    assert s.ceiling_m > s.terrain.max_height_m + 500
    for p in (s.start_m, s.goal_m):
        assert p[2] - s.terrain.height(p[0], p[1]) > 300  # a safe height above ground at both ends


def test_defaults_for_omitted_sections(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    assert s.description == ""
    assert s.planner == PlannerConfig()
    assert s.planner.options == {} and s.controller.options == {}
    assert (s.planner.name, s.planner.budget, s.planner.evaluations, s.planner.waypoints, s.planner.samples) == ("ipso", "paper", 5000, 4, 100)
    assert s.limits == LimitsConfig(mode="paper")
    assert s.aircraft.name == "c172p"
    assert (s.controller.name, s.controller.rate_hz) == ("nmpc", 10.0)
    assert (s.wind.speed_mps, s.wind.from_rad, s.wind.turbulence) == (0.0, math.radians(270.0), "none")
    assert (s.flight.goal_radius_m, s.flight.max_time_s) == (0.0, 0.0)
    assert s.start_m == (50.0, 50.0, 200.0) and isinstance(s.start_m, tuple)
    np.testing.assert_array_equal(s.terrain.peaks[1], [700, 200, 100, 50, 50])


def _plugin_package(root, monkeypatch):
    """A user planner package on sys.path: scenario files resolve plug-ins when they are loaded."""
    (root / "mypkg").mkdir()
    (root / "mypkg" / "__init__.py").write_text("")
    (root / "mypkg" / "planners.py").write_text(
        "class Greedy:\n    def __init__(self, options):\n        self.options = options\n"
        "    def minimize(self, fitness, bounds, *, rng, budget, callback=None):\n        raise NotImplementedError\n"
    )
    monkeypatch.syspath_prepend(str(root))


def test_every_section_parsed_with_degrees_converted(tmp_path, monkeypatch):
    _plugin_package(tmp_path, monkeypatch)
    text = MINIMAL + """
[planner]
name = "mypkg.planners:Greedy"
budget = "equal"
evaluations = 1200
waypoints = 6
samples = 80
options = { swarm_size = 30, schedule = { kind = "linear", steps = [1, 2] } }
[limits]
mode = "aircraft"
max_curvature_per_m = 0.01
max_climb_deg = 10.0
max_descent_deg = 7.5
min_clearance_m = 50.0
[aircraft]
name = "aerosonde"
[controller]
name = "l1"
rate_hz = 20
options = { period_s = 15.0 }
[wind]
speed_mps = 8
from_deg = 90.0
turbulence = "moderate"
[flight]
goal_radius_m = 40.0
max_time_s = 900.0
"""
    s = load_scenario(write(tmp_path, text))
    assert s.planner.name == "mypkg.planners:Greedy" and s.planner.budget == "equal" and s.planner.evaluations == 1200
    assert s.planner.options["schedule"]["steps"] == (1, 2)
    assert s.limits.max_climb_rad == pytest.approx(math.radians(10.0))
    assert s.limits.max_descent_rad == pytest.approx(math.radians(7.5))
    assert s.limits.max_curvature_per_m == 0.01 and s.limits.min_clearance_m == 50.0
    assert s.aircraft.name == "aerosonde" and s.controller.rate_hz == 20.0 and isinstance(s.controller.rate_hz, float)
    assert s.wind.from_rad == pytest.approx(math.pi / 2) and s.wind.speed_mps == 8.0
    assert s.flight.goal_radius_m == 40.0
    d = s.to_dict()
    assert d["limits"]["max_climb_deg"] == pytest.approx(10.0) and d["wind"]["from_deg"] == pytest.approx(90.0)
    assert d["planner"]["options"] == {"swarm_size": 30, "schedule": {"kind": "linear", "steps": [1, 2]}}
    # the resolved sections read back through the same tables give the same settings
    again = load_scenario(write(tmp_path, MINIMAL + _sections_toml(d), "again.toml"))
    for section in SECTIONS:
        assert getattr(again, section) == getattr(s, section)


def _sections_toml(d: dict) -> str:
    lines = []
    for section in SECTIONS:
        lines.append(f"[{section}]")
        for key, value in d[section].items():
            if value is None:
                continue
            lines.append(f"{key} = {_toml_value(value)}")
    return "\n" + "\n".join(lines) + "\n"


def _toml_value(value) -> str:
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{k} = {_toml_value(v)}" for k, v in value.items()) + " }"
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    return json.dumps(value)


def test_random_peaks_are_reproducible_from_the_seed(tmp_path):
    text = MINIMAL.replace(
        MINIMAL[MINIMAL.index("peaks = ["):MINIMAL.index("[start]")],
        'random_peaks = { count = 7, seed = 3, h_m = [50.0, 300.0], s_m = [40.0, 150.0] }\n',
    ).replace("50.0, 200.0]", "50.0, 900.0]").replace("750.0, 300.0]", "750.0, 900.0]")
    a, b = load_scenario(write(tmp_path, text)), load_scenario(write(tmp_path, text, "b.toml"))
    np.testing.assert_array_equal(a.terrain.peaks, b.terrain.peaks)
    assert a.terrain.peaks.shape == (7, 5)
    assert np.all((a.terrain.peaks[:, 2] >= 50) & (a.terrain.peaks[:, 2] <= 300))
    assert a.to_dict()["terrain"]["random_peaks"] == {"count": 7, "seed": 3, "h_m": [50.0, 300.0], "s_m": [40.0, 150.0]}
    other = load_scenario(write(tmp_path, text.replace("seed = 3", "seed = 4"), "c.toml"))
    assert not np.array_equal(other.terrain.peaks, a.terrain.peaks)


def test_dem_scenario_relative_to_its_file_and_cropped(tmp_path):
    folder = tmp_path / "elsewhere"
    folder.mkdir()
    shutil.copy(DATA / "nodata.asc", folder / "nodata.asc")
    shutil.copy(DATA / "dem_ok.toml", folder / "dem_ok.toml")
    s = load_scenario(folder / "dem_ok.toml")
    assert isinstance(s.terrain, GridTerrain) and s.terrain.x_bounds_m == (0.0, 120.0)
    d = s.to_dict()["terrain"]
    assert d["file"] == str(folder / "nodata.asc") and d["nodata_filled"] == 4 and d["shape"] == [4, 5]
    assert len(d["grid_sha256"]) == 64
    cropped_text = (folder / "dem_ok.toml").read_text().replace('file = "nodata.asc"', 'file = "nodata.asc"\ncrop_m = [0.0, 0.0, 90.0, 90.0]')
    cropped = load_scenario(write(folder, cropped_text.replace("110.0, 80.0", "80.0, 80.0"), "cropped.toml"))
    assert cropped.terrain.x_bounds_m == (0.0, 90.0) and cropped.to_dict()["terrain"]["crop_m"] == [0.0, 0.0, 90.0, 90.0]
    assert cropped.to_dict()["terrain"]["grid_sha256"] != d["grid_sha256"]


def test_npz_dem_scenario(tmp_path):
    x, y = np.linspace(0, 200, 5), np.linspace(0, 100, 3)
    np.savez(tmp_path / "hill.npz", x_m=x, y_m=y, z_m=np.outer(np.ones(3), x) * 0.1)
    text = 'name = "hill"\n[terrain]\nkind = "dem"\nfile = "hill.npz"\nceiling_m = 100.0\n[start]\nposition_m = [0.0, 0.0, 10.0]\n[goal]\nposition_m = [200.0, 100.0, 50.0]\n'  # noqa: E501
    s = load_scenario(write(tmp_path, text, "hill.toml"))
    assert float(s.terrain.height(100.0, 50.0)) == pytest.approx(10.0)


def test_replace_pickle_and_to_dict_json(tmp_path):
    s = load_scenario(write(tmp_path, MINIMAL))
    changed = s.replace(planner=PlannerConfig(name="cpso", options={"w": 1.5}))
    assert changed.planner.name == "cpso" and s.planner.name == "ipso"
    assert changed.planner.options["w"] == 1.5 and changed.to_dict()["planner"]["options"] == {"w": 1.5}
    with pytest.raises(TypeError):
        changed.planner.options["w"] = 2.0  # read-only
    clone = pickle.loads(pickle.dumps(changed))
    assert clone.to_dict() == changed.to_dict()
    text = json.dumps(s.to_dict(), allow_nan=False)
    assert json.loads(text)["terrain"]["peaks"][0] == {"x_m": 300.0, "y_m": 400.0, "h_m": 250.0, "sx_m": 80.0, "sy_m": 120.0}
    assert isinstance(s, Scenario) and s.to_dict()["source"] == str(tmp_path / "ridge.toml")


def test_unknown_reference_is_a_config_error():
    with pytest.raises(ConfigError, match="neither a scenario file nor a built-in"):
        load_scenario("no-such-scenario")
    with pytest.raises(ConfigError, match="scenario file not found"):
        load_scenario("missing/dir/x.toml")


def test_the_documented_scenario_loads_with_the_documented_defaults(tmp_path):
    """docs/scenario-format.md's annotated scenario (its first ```toml block) is a valid file whose
    optional sections are the defaults; README's example scenario is a valid file too."""
    root = Path(__file__).resolve().parents[3]
    readme_block = (root / "README.md").read_text(encoding="utf-8").split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "readme.toml").write_text(readme_block, encoding="utf-8")
    assert load_scenario(tmp_path / "readme.toml").name == "ridge"
    block = (root / "docs" / "scenario-format.md").read_text(encoding="utf-8").split("```toml\n", 1)[1].split("```", 1)[0]
    path = tmp_path / "readme.toml"
    path.write_text(block, encoding="utf-8")
    scenario = load_scenario(path)
    assert scenario.name == "ridge"
    for section, (cls, _) in SECTIONS.items():
        documented = getattr(scenario, section)
        assert documented == cls(), f"README's [{section}] differs from the defaults: {documented} vs {cls()}"


def test_aircraft_mode_caps_the_ceiling_below_the_service_ceiling(tmp_path):
    """A goal above the airframe's service ceiling (less 150 m) is a configuration error in aircraft mode."""
    from aircraft.airframe import load_airframe
    from pipeline.config.scenario import SERVICE_CEILING_MARGIN_M

    ceiling = load_airframe("c172p").envelope_table.service_ceiling_m - SERVICE_CEILING_MARGIN_M
    text = (
        'name = "high"\n[terrain]\nkind = "gaussian"\nsize_m = [20000.0, 20000.0]\nceiling_m = 6000.0\n'
        'peaks = [ { x_m = 10000.0, y_m = 10000.0, h_m = 100.0, sx_m = 500.0, sy_m = 500.0 } ]\n'
        '[start]\nposition_m = [1000.0, 1000.0, 3000.0]\n[goal]\nposition_m = [19000.0, 19000.0, GOAL]\n'
        '[limits]\nmode = "aircraft"\n[aircraft]\nname = "c172p"\n'
    )
    path = tmp_path / "high.toml"
    path.write_text(text.replace("GOAL", f"{ceiling - 10.0:.1f}"))
    assert load_scenario(path).ceiling_m == pytest.approx(ceiling)  # capped, from the file's 6000 m
    path.write_text(text.replace("GOAL", f"{ceiling + 10.0:.1f}"))
    with pytest.raises(ConfigError, match=r"\[goal\] position_m: z = .* is above the ceiling"):
        load_scenario(path)
    path.write_text(text.replace("GOAL", "4500.0").replace('mode = "aircraft"', 'mode = "paper"'))
    assert load_scenario(path).ceiling_m == 6000.0  # paper mode: the paper's airspace, not an airframe's


def test_controller_options_out_of_range_are_refused_when_the_scenario_loads(tmp_path):
    base = (Path(__file__).resolve().parents[3] / "pipeline" / "config" / "scenarios" / "uav_hills.toml").read_text()
    for options, expected in (('name = "l1"\noptions = { period_s = 0.0 }', "period_s must be > 0"),
                              ('name = "nmpc"\noptions = { max_iter = -1 }', "max_iter must be an integer >= 1"),
                              ('name = "nmpc"\noptions = { horizon_steps = 100000000 }', "horizon_steps must be at most 200")):
        text = base.split("[controller]")[0] + "[controller]\n" + options + "\n"
        path = tmp_path / "c.toml"
        path.write_text(text)
        with pytest.raises(ConfigError, match=expected):
            load_scenario(path)


def test_options_typos_are_reported_with_the_sections_other_problems(tiny_scenario):
    """A typo in [planner] or [controller] options is reported at once with the file's other errors
    (it used to appear only once the section's other keys were fixed)."""
    path = tiny_scenario('[planner]\nname = "ipso"\nwaypoints = 0\noptions = { swarm_sise = 10 }\n'
                         '[controller]\nname = "nmpc"\nrate_hz = 0.1\noptions = { horizon_sise = 3 }\n')
    with pytest.raises(ConfigError) as caught:
        load_scenario(path)
    text = str(caught.value)
    for fragment in ("[planner] waypoints", "[planner.options] unknown key 'swarm_sise'", "[controller] rate_hz",
                     "[controller.options] unknown key 'horizon_sise'"):
        assert fragment in text, (fragment, text)


@pytest.mark.parametrize(("goal", "fragment"), [
    ("[100.0, 100.0, 120.0]", "[goal] position_m: is the same point as [start] position_m"),
    ("[100.0, 100.000001, 120.0]", "[goal] is 1e-06 m from [start]"),
    ("[100.5, 100.0, 120.0]", "[goal] is 0.5 m from [start]: the flight ends within the goal radius, at least 7.5 m"),
])
def test_a_goal_within_reach_of_the_start_is_refused(tiny_scenario, goal, fragment):
    """A goal 1 um from the start was 'refined' from 3449 m to a 0 m path and judged FLYABLE on the plan."""
    path = tiny_scenario(replace={"[900.0, 900.0, 120.0]": goal})
    with pytest.raises(ConfigError) as caught:
        load_scenario(path)
    assert fragment in str(caught.value)


def test_a_short_trip_is_accepted_with_an_explicit_goal_radius(tiny_scenario):
    path = tiny_scenario("[flight]\ngoal_radius_m = 1.0\n", replace={"[900.0, 900.0, 120.0]": "[105.0, 100.0, 120.0]"})
    assert load_scenario(path).goal_m == (105.0, 100.0, 120.0)


def test_a_malformed_airframe_file_is_a_configuration_error_in_every_mode(tmp_path, monkeypatch):
    import aircraft.airframe as airframe_module

    folder = tmp_path / "airframes"
    shutil.copytree(airframe_module.AIRFRAMES_DIR, folder)
    (folder / "broken.toml").write_text((folder / "aerosonde.toml").read_text().replace("kp = 3.0", "kp = true"))
    monkeypatch.setattr(airframe_module, "AIRFRAMES_DIR", folder)
    base = (Path(__file__).resolve().parents[3] / "pipeline" / "config" / "scenarios" / "paper.toml").read_text()
    path = tmp_path / "p.toml"
    path.write_text(base + '\n[aircraft]\nname = "broken"\n' if "[aircraft]" not in base else base.replace('name = "c172p"', 'name = "broken"'))
    with pytest.raises(ConfigError, match=r"\[aircraft\] name: broken.toml: \[autopilot.roll\] kp"):
        load_scenario(path)
