"""The airframe file's [tracking] margins (aircraft/tracking_margins.py, read by aircraft/airframe.py): every level
read from the file as written, an unknown level refused, and a missing or malformed table reported one line per
problem naming file, table and key."""

from __future__ import annotations

import re
import shutil
import tomllib

import pytest

import aircraft.airframe as airframe_module
from aircraft.airframe import AIRFRAMES, load_airframe
from aircraft.tracking_margins import TrackingMargins
from aircraft.types import TURBULENCE_LEVELS


@pytest.mark.parametrize("name", AIRFRAMES)
def test_every_level_of_the_file_is_on_the_airframe(name):
    airframe = load_airframe(name)
    table = tomllib.loads(airframe.source.read_text(encoding="utf-8"))["tracking"]
    assert TrackingMargins.levels == TURBULENCE_LEVELS
    for level in TURBULENCE_LEVELS:
        assert airframe.tracking.vertical_error_m(level) == table["vertical_error_m"][level]
        assert airframe.tracking.lateral_error_m(level) == table["lateral_error_m"][level]
        assert airframe.tracking.vertical_error_m(level) > 0 and airframe.tracking.lateral_error_m(level) > 0


def test_an_unknown_level_names_the_known_ones():
    margins = load_airframe("aerosonde").tracking
    with pytest.raises(ValueError, match="unknown turbulence level 'extreme'; known: none, light, moderate, severe"):
        margins.vertical_error_m("extreme")
    with pytest.raises(ValueError, match="unknown turbulence level"):
        margins.lateral_error_m("Moderate")


@pytest.mark.parametrize("values", [(1.0, 2.0, 3.0), (1.0, 2.0, -3.0, 4.0), (1.0, float("nan"), 3.0, 4.0)])
def test_margins_need_one_non_negative_value_per_level(values):
    with pytest.raises(ValueError, match=r"TrackingMargins.vertical_m: expected 4 values >= 0"):
        TrackingMargins(vertical_m=values, lateral_m=(1.0, 2.0, 3.0, 4.0))


def _load_broken(tmp_path, monkeypatch, name: str, edit) -> list[str]:
    """The lines of the error loading a copy of aerosonde.toml changed by ``edit`` (a new name per case)."""
    folder = tmp_path / "airframes"
    shutil.copytree(airframe_module.AIRFRAMES_DIR, folder)
    (folder / f"{name}.toml").write_text(edit((folder / "aerosonde.toml").read_text()))
    monkeypatch.setattr(airframe_module, "AIRFRAMES_DIR", folder)
    with pytest.raises(airframe_module.AirframeFileError) as caught:
        load_airframe(name)
    return str(caught.value).splitlines()


def _set(text: str, key: str, value: str) -> str:
    """``text`` with the [tracking] line of ``key`` set to ``value``."""
    start = text.index("\n[tracking]")
    head, tail = text[:start], text[start:]
    tail, count = re.subn(rf"\n{key} = [^\n]*", f"\n{key} = {value}", tail, count=1)
    assert count == 1, key
    return head + tail


def test_a_missing_table_is_one_line_naming_file_and_key(tmp_path, monkeypatch):
    lines = _load_broken(tmp_path, monkeypatch, "no_tracking", lambda t: t[:t.index("\n[tracking]") + 1])
    assert lines == ["no_tracking.toml: missing required key 'tracking'"]


def test_a_missing_level_and_a_bad_value_are_reported_together(tmp_path, monkeypatch):
    def edit(text):
        text = _set(text, "vertical_error_m", "{ none = 1.0, light = 2.0, moderate = 3.0 }")
        return _set(text, "lateral_error_m", '{ none = 1.0, light = -2.0, moderate = "3", severe = 4.0 }')

    lines = _load_broken(tmp_path, monkeypatch, "bad_tracking", edit)
    assert lines == [
        "bad_tracking.toml: [tracking.vertical_error_m] missing required key 'severe'",
        "bad_tracking.toml: [tracking.lateral_error_m] light: expected a value >= 0, got -2",
        "bad_tracking.toml: [tracking.lateral_error_m] moderate: expected a finite number, got string '3'",
    ]


def test_an_unknown_level_or_a_non_finite_value_is_refused(tmp_path, monkeypatch):
    def edit(text):
        text = _set(text, "vertical_error_m", "{ none = 1.0, light = 2.0, moderate = 3.0, severe = 4.0, extreme = 9.0 }")
        return _set(text, "lateral_error_m", "{ none = 1.0, light = 2.0, moderate = inf, severe = 4.0 }")

    lines = _load_broken(tmp_path, monkeypatch, "odd_tracking", edit)
    assert len(lines) == 2
    assert lines[0].startswith("odd_tracking.toml: [tracking.vertical_error_m] unknown key 'extreme'")
    assert "known: none, light, moderate, severe" in lines[0]
    assert lines[1] == "odd_tracking.toml: [tracking.lateral_error_m] moderate: expected a finite number, got number inf"
