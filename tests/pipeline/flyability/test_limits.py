"""Limits (pipeline/flyability/limits.py): resolution from the scenario and the airframe, the planning margin,
and make_fitness picking the planner's fitness and its settings."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from aircraft.types import Envelope
from pipeline.config.scenario import LimitsConfig, load_scenario
from pipeline.errors import ConfigError
from pipeline.flyability.limits import PAPER_LIMITS, Limits, make_fitness, resolve_limits
from planners.fitness import PaperFitness
from planners.fitness_aircraft import AircraftFitness

ENVELOPE = Envelope(
    cruise_speed_mps=25.0, min_speed_mps=15.0, max_speed_mps=35.0, max_bank_rad=math.radians(30),
    min_turn_radius_m=120.0, max_climb_rad=math.radians(8), max_descent_rad=math.radians(6), min_clearance_m=40.0,
)


def test_resolve_limits_paper_aircraft_and_overrides():
    assert resolve_limits(LimitsConfig()) == PAPER_LIMITS
    limits = resolve_limits(LimitsConfig(mode="aircraft"), ENVELOPE)
    assert limits == Limits("aircraft", 1 / 120.0, math.radians(8), math.radians(6), 40.0)
    over = resolve_limits(LimitsConfig(mode="aircraft", max_climb_rad=0.05, min_clearance_m=10.0), ENVELOPE)
    assert over.max_climb_rad == 0.05 and over.min_clearance_m == 10.0 and over.max_curvature_per_m == 1 / 120.0
    assert resolve_limits(LimitsConfig(max_curvature_per_m=0.1)).max_curvature_per_m == 0.1
    with pytest.raises(ConfigError, match="envelope"):
        resolve_limits(LimitsConfig(mode="aircraft"))
    with pytest.raises(ConfigError, match="max_climb_rad"):
        resolve_limits(LimitsConfig(max_climb_rad=-1.0))


def test_make_fitness_by_mode():
    scenario = load_scenario("paper")
    paper = make_fitness(scenario, PAPER_LIMITS)
    assert isinstance(paper, PaperFitness) and paper.kappa_max == 0.5
    aircraft = make_fitness(scenario, resolve_limits(LimitsConfig(mode="aircraft"), ENVELOPE))
    assert isinstance(aircraft, AircraftFitness)
    assert aircraft.min_clearance_m == 40.0 and aircraft.max_descent_rad == pytest.approx(math.radians(6))
    X = np.random.default_rng(0).uniform(0, 100, (5, 12))
    assert aircraft(X).shape == (5,) and aircraft.path(X[0]).samples_m.shape == (100, 3)


def test_scenario_limits_in_aircraft_mode_use_the_airframe():
    from aircraft.airframe import load_airframe
    from pipeline.flyability.limits import scenario_limits

    scenario = load_scenario("paper")
    scenario = scenario.replace(limits=dataclasses.replace(scenario.limits, mode="aircraft"))
    envelope = load_airframe(scenario.aircraft.name).envelope
    limits = scenario_limits(scenario)
    assert limits.max_curvature_per_m == pytest.approx(1 / envelope.min_turn_radius_m)
    assert limits.min_clearance_m == envelope.min_clearance_m


def test_limits_planning_margin_default_override_and_paper_mode():
    from pipeline.flyability.limits import DEFAULT_PLANNING_MARGIN

    assert resolve_limits(LimitsConfig(mode="aircraft"), ENVELOPE).planning_margin == DEFAULT_PLANNING_MARGIN
    assert resolve_limits(LimitsConfig(mode="aircraft", planning_margin=0.75), ENVELOPE).planning_margin == 0.75
    assert PAPER_LIMITS.planning_margin == 1.0
    with pytest.raises(ConfigError, match="planning_margin"):
        resolve_limits(LimitsConfig(planning_margin=0.9))  # paper mode has the paper's fitness


def test_scenario_planning_margin_key_reaches_the_fitness(tmp_path):
    from pipeline.flyability.limits import scenario_limits

    text = (Path_of_builtin("uav_hills").read_text().replace('mode = "aircraft"', 'mode = "aircraft"\nplanning_margin = 0.8'))
    file = tmp_path / "hills.toml"
    file.write_text(text)
    scenario = load_scenario(file)
    fitness = make_fitness(scenario, scenario_limits(scenario))
    assert fitness.planning_margin == 0.8 and fitness.ceiling_m == scenario.ceiling_m
    file.write_text(text.replace("planning_margin = 0.8", "planning_margin = 1.5"))
    with pytest.raises(ConfigError, match="planning_margin"):
        load_scenario(file)


def Path_of_builtin(name: str):
    from pathlib import Path

    import pipeline.config.scenarios

    return Path(pipeline.config.scenarios.__file__).with_name(f"{name}.toml")


def test_the_scenario_selects_the_reading_for_the_paper_fitness(tiny_scenario):
    scenario = load_scenario(tiny_scenario('[fitness]\ncurvature_reading = "accumulated"\n', name="s"))
    assert make_fitness(scenario, PAPER_LIMITS).curvature_reading == "accumulated"
    default = load_scenario(tiny_scenario("", name="s"))
    assert make_fitness(default, PAPER_LIMITS).curvature_reading == "running_total_squared"
