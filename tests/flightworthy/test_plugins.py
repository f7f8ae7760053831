"""flightworthy.plugins: the one loader of "package.module:Name" and how a planner class is built."""

from __future__ import annotations

import pytest

from flightworthy.plugins import PluginError, build_planner, is_plugin, load_plugin


class WithOptions:
    def __init__(self, settings):
        self.settings = settings

    @classmethod
    def from_options(cls, options):
        return cls(("engine", dict(options or {})))

    def minimize(self, fitness, bounds, *, rng, budget=None, callback=None):
        raise RuntimeError("not run in this test")


class Plain:
    def __init__(self, options):
        self.settings = options

    def minimize(self, fitness, bounds, *, rng, budget=None, callback=None):
        raise RuntimeError("not run in this test")


def test_a_planner_is_built_by_its_from_options_else_by_its_constructor():
    assert build_planner(WithOptions, {"a": 1}).settings == ("engine", {"a": 1})
    assert build_planner(Plain, None).settings == {}


def test_load_plugin_checks_the_kind_and_names_the_missing_module():
    assert load_plugin(f"{__name__}:WithOptions", kind="planner") is WithOptions
    assert is_plugin("a.b:C") and not is_plugin("ipso") and not is_plugin("a.b:")
    with pytest.raises(PluginError, match="is not a controller") as caught:
        load_plugin(f"{__name__}:Plain", kind="controller")
    assert caught.value.missing_module is None
    with pytest.raises(PluginError, match="cannot import module 'no_such_module_xyz.inner'") as caught:
        load_plugin("no_such_module_xyz.inner:Thing")
    assert caught.value.missing_module == "no_such_module_xyz"
    with pytest.raises(PluginError, match=r"has no 'Plane' \(did you mean 'Plain'\?\)"):
        load_plugin(f"{__name__}:Plane")
