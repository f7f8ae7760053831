"""flightworthy.settings: one set of coercion rules, every problem at once, one message style."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest

from flight.l1 import l1_options
from flight.nmpc_options import nmpc_options
from flightworthy.settings import Field, Reader, SettingsError, settings_from_mapping


@dataclass(frozen=True)
class Example:
    count: int = 3
    gain: float = 1.5
    enabled: bool = True
    label: str = "a"
    bank_rad: float = 0.1
    w_bank_per_rad: float = 2.0
    clearance_m: float | None = None
    steps: tuple[int, ...] = ()

    def __post_init__(self) -> None:
        if self.count < 1:
            raise ValueError(f"count must be >= 1, got {self.count}")


def problems_of(options) -> list[str]:
    with pytest.raises(SettingsError) as caught:
        settings_from_mapping(Example, options, section="example")
    return [p.text for p in caught.value.problems]


@pytest.mark.parametrize(
    ("options", "expected"),
    [
        ({"count": 2.7}, "[example] count: expected an integer, got number 2.7"),
        ({"count": 3.0}, "[example] count: expected an integer, got number 3.0"),  # a float is not an int
        ({"count": True}, "[example] count: expected an integer, got boolean True"),  # a bool is not a number
        ({"gain": False}, "[example] gain: expected a finite number, got boolean False"),
        ({"gain": math.nan}, "[example] gain: expected a finite number, got number nan"),
        ({"enabled": "false"}, "[example] enabled: expected true or false, got string 'false'"),  # strings are not booleans
        ({"enabled": 0}, "[example] enabled: expected true or false, got integer 0"),
        ({"label": 1}, "[example] label: expected a string, got integer 1"),
        ({"steps": [1, 2.0]}, "[example] steps: expected an array of integers, got array [1, 2.0]"),
        ({"cuont": 1}, "[example] unknown key 'cuont' (did you mean 'count'? known:"),
        ({"count": 0}, "[example] count must be >= 1, got 0"),  # the dataclass's own check
        ({"bank_deg": 5.0, "bank_rad": 0.1}, "[example] bank_rad: give either 'bank_deg' or 'bank_rad', not both"),
        ({"bank_deg": "x", "bank_rad": 0.1}, "[example] bank_rad: give either 'bank_deg' or 'bank_rad', not both"),
    ],
)
def test_each_rule_gives_its_line(options, expected):
    lines = problems_of(options)
    assert any(line.startswith(expected) for line in lines), lines


def test_every_problem_is_reported_at_once():
    lines = problems_of({"count": 2.7, "enabled": "false", "nope": 1, "label": 3})
    assert len(lines) == 4, lines
    assert lines[0].startswith("[example] unknown key 'nope'")
    assert sorted(line.split(":")[0] for line in lines[1:]) == ["[example] count", "[example] enabled", "[example] label"]


def test_an_int_is_a_float_degrees_are_converted_and_none_stays_none():
    s = settings_from_mapping(Example, {"gain": 2, "bank_deg": 30, "clearance_m": None, "steps": [4, 5]}, section="example")
    assert s.gain == 2.0 and isinstance(s.gain, float)
    assert s.bank_rad == pytest.approx(math.radians(30))
    assert s.clearance_m is None and s.steps == (4, 5)


def test_a_weight_per_radian_gets_no_degree_twin():
    lines = problems_of({"w_bank_per_deg": 1.0})
    assert lines[0].startswith("[example] unknown key 'w_bank_per_deg'")


def test_reader_collects_nested_tables_and_names_each_key():
    spec = {"size_m": Field("vector", length=2, low=0.0, open_low=True),
            "peak": Field("table", spec={"h_m": Field("number", low=0.0), "n": Field("integer")})}
    reader = Reader()
    values = reader.table({"size_m": [1.0, -2.0], "peak": {"h_m": -1.0, "n": 1.5, "x": 0}}, spec, "terrain")
    texts = [p.text for p in reader.problems]
    assert texts == [
        "[terrain] size_m: expected a value > 0, got -2",
        "[terrain.peak] unknown key 'x' (known: h_m, n)",
        "[terrain.peak] h_m: expected a value >= 0, got -1",
        "[terrain.peak] n: expected an integer, got number 1.5",
    ]
    assert [p.dotted_key for p in reader.problems] == ["terrain.size_m", "terrain.peak.x", "terrain.peak.h_m", "terrain.peak.n"]
    with pytest.raises(SettingsError):
        reader.raise_if_any()
    assert values is not None


@pytest.mark.parametrize("read", [nmpc_options, l1_options])
def test_the_controllers_options_follow_the_same_rules(read):
    key = "horizon_steps" if read is nmpc_options else "period_s"
    with pytest.raises(ValueError, match=f"{key}: expected"):
        read({key: "10"})
    with pytest.raises(ValueError, match="unknown key 'bank_margin'"):
        read({"bank_margin": 5.0})
    assert read({"bank_margin_deg": 4.0}).bank_margin_rad == pytest.approx(math.radians(4.0))


def test_nmpc_real_time_iteration_string_false_is_refused():
    with pytest.raises(ValueError, match="real_time_iteration: expected true or false, got string 'false'"):
        nmpc_options({"real_time_iteration": "false"})
    with pytest.raises(ValueError, match="horizon_steps: expected an integer, got number 2.7"):
        nmpc_options({"horizon_steps": 2.7})
    assert nmpc_options({"real_time_iteration": False}).real_time_iteration is False
