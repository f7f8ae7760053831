"""pipeline.registry: names come from where things live; plug-ins load with a did-you-mean and a contract check."""

from __future__ import annotations

import shutil
import textwrap

import pytest

import aircraft.airframe as airframe_module
from pipeline import registry
from pipeline.config.scenario import load_scenario
from pipeline.errors import ConfigError
from planners.optimizer import OPTIMIZERS

PLUGINS = textwrap.dedent("""
    class Follower:
        def __init__(self, *, envelope, lags, options, wind_mps, terrain):
            self.options = options
        def reset(self, reference, state0):
            pass
        def step(self, state):
            raise RuntimeError("not flown in this test")

    class Wanderer:
        def __init__(self, options):
            self.options = options
        def minimize(self, fitness, bounds, *, rng, budget, callback=None):
            raise RuntimeError("not run in this test")

    class Halfway:
        def reset(self, reference, state0):
            pass

    helper = 3
    """)


@pytest.fixture
def user_package(tmp_path, monkeypatch):
    (tmp_path / "userpkg").mkdir()
    (tmp_path / "userpkg" / "__init__.py").write_text("")
    (tmp_path / "userpkg" / "control.py").write_text(PLUGINS)
    monkeypatch.syspath_prepend(str(tmp_path))
    return "userpkg.control"


def test_names_come_from_where_things_live():
    assert registry.names("planner") == tuple(OPTIMIZERS)
    assert registry.names("aircraft") == tuple(airframe_module.airframe_names())
    assert set(registry.names("controller")) == {"nmpc", "l1"} == set(registry.CONTROLLERS)
    assert registry.names("turbulence") == ("none", "light", "moderate", "severe")


def test_a_controller_plugin_is_accepted_by_scenario_files(tiny_scenario, user_package):
    scenario = load_scenario(tiny_scenario(f'[controller]\nname = "{user_package}:Follower"\noptions = {{ gain = 2.0 }}\n'))
    assert scenario.controller.name == f"{user_package}:Follower"


def test_a_plugin_that_is_not_of_its_kind_is_refused_at_load(tiny_scenario, user_package):
    cases = {
        f"{user_package}:Halfway": "is not a controller: expected a class with reset(), step()",
        f"{user_package}:helper": "is not a controller",
        f"{user_package}:Folower": "has no 'Folower' (did you mean 'Follower'?)",
        "os:system": "is not a controller",
        "no_such_module_xyz:Thing": "cannot import module 'no_such_module_xyz'",
    }
    for name, expected in cases.items():
        with pytest.raises(ConfigError, match="controller\\] name") as caught:
            load_scenario(tiny_scenario(f'[controller]\nname = "{name}"\n'))
        assert expected in str(caught.value), (name, str(caught.value))
    with pytest.raises(ConfigError, match="is not a planner"):
        load_scenario(tiny_scenario(f'[planner]\nname = "{user_package}:Follower"\n'))
    assert load_scenario(tiny_scenario(f'[planner]\nname = "{user_package}:Wanderer"\n')).planner.name.endswith("Wanderer")


def test_a_new_airframe_file_is_accepted_by_scenario_files(tmp_path, tiny_scenario, monkeypatch):
    folder = tmp_path / "airframes"
    shutil.copytree(airframe_module.AIRFRAMES_DIR, folder)
    text = (folder / "aerosonde.toml").read_text().replace('name = "aerosonde"', 'name = "aerosonde_mk2"', 1)
    (folder / "aerosonde_mk2.toml").write_text(text)
    monkeypatch.setattr(airframe_module, "AIRFRAMES_DIR", folder)
    assert "aerosonde_mk2" in registry.names("aircraft")
    scenario = load_scenario(tiny_scenario(replace={'name = "aerosonde"': 'name = "aerosonde_mk2"'}))
    assert scenario.aircraft.name == "aerosonde_mk2"
    assert airframe_module.load_airframe("aerosonde_mk2").name == "aerosonde_mk2"


def test_unknown_names_get_a_suggestion():
    assert registry.check_name("planner", "ipsoo") == (
        "unknown planner 'ipsoo' (did you mean 'ipso'?); expected one of 'ipso', 'cpso', 'abc', 'afsa', 'cmaes', 'ompl' or 'package.module:Name'")
    assert "did you mean 'nmpc'?" in registry.check_name("controller", "nmcp")
    assert "did you mean 'moderate'?" in registry.check_name("turbulence", "moderat")
    assert registry.check_name("aircraft", "c172p") is None
    assert "package.module:Name" not in registry.check_name("aircraft", "x:Y")  # airframes are files, not plug-ins


def test_an_airframe_file_reports_every_problem(tmp_path, monkeypatch):
    folder = tmp_path / "airframes"
    shutil.copytree(airframe_module.AIRFRAMES_DIR, folder)
    text = (folder / "aerosonde.toml").read_text()
    text = text.replace("altitude_m = 1000.0", 'altitude_m = "high"').replace("kp = 3.0", "kp = true").replace("roll_s = 0.217", "")
    (folder / "broken.toml").write_text(text)
    monkeypatch.setattr(airframe_module, "AIRFRAMES_DIR", folder)
    with pytest.raises(airframe_module.AirframeFileError) as caught:
        airframe_module.load_airframe("broken")
    lines = str(caught.value).splitlines()
    assert lines == [
        "broken.toml: [measured] altitude_m: expected a finite number, got string 'high'",
        "broken.toml: [autopilot.roll] kp: expected a finite number, got boolean True",
        "broken.toml: [time_constants] missing required key 'roll_s'",
    ]


def test_a_plugin_class_that_cannot_be_built_is_refused_at_load(tiny_scenario, tmp_path, monkeypatch):
    (tmp_path / "oddpkg.py").write_text(textwrap.dedent("""
        class NoOptions:
            def __init__(self):
                pass
            def minimize(self, fitness, bounds, *, rng, budget, callback=None):
                raise RuntimeError("not run in this test")

        class Positional:
            def __init__(self, envelope, lags, options, wind_mps, terrain, extra):
                pass
            def reset(self, reference, state0):
                pass
            def step(self, state):
                pass
        """))
    monkeypatch.syspath_prepend(str(tmp_path))
    with pytest.raises(ConfigError, match="cannot be built as a planner NoOptions\\(options\\)"):
        load_scenario(tiny_scenario('[planner]\nname = "oddpkg:NoOptions"\n'))
    with pytest.raises(ConfigError, match="cannot be built as a controller Positional"):
        load_scenario(tiny_scenario('[controller]\nname = "oddpkg:Positional"\n'))


def test_every_registered_planner_is_also_accepted_by_its_plugin_reference():
    for name, reference in OPTIMIZERS.items():
        assert registry.check_name("planner", reference) is None, name
