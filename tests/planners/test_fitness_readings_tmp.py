"""The three selectable readings of the paper's curvature accumulation (planners/fitness.py)."""

import numpy as np
import pytest

from planners.fitness import CURVATURE_READINGS, PaperFitness, curvature_penalty
from planners.fitness_oracle import oracle_terms
from planners.terrain import GaussianPeaksTerrain, random_peaks

# interior curvatures 0.25, 0.5, 1.0 (end samples ignored): increments 12.5, 50, 125
KAPPA = np.array([9.0, 0.25, 0.5, 1.0, 9.0])


@pytest.mark.parametrize(
    "reading, expected",
    [
        ("running_total_squared", 12.5**2 + 62.5**2 + 187.5**2),
        ("accumulated", 12.5 + 50.0 + 125.0),
        ("per_sample_squared", 12.5**2 + 50.0**2 + 125.0**2),
    ],
)
def test_each_reading_on_a_hand_computed_case(reading, expected):
    assert curvature_penalty(KAPPA, 0.5, reading) == pytest.approx(expected, rel=1e-15)


@pytest.mark.parametrize("reading", CURVATURE_READINGS)
def test_vectorized_agrees_with_the_oracle_for_every_reading(reading):
    rng = np.random.default_rng(11)
    terrain = GaussianPeaksTerrain((100.0, 100.0), random_peaks(20, (20.0, 80.0), (6.0, 14.0), (100.0, 100.0), rng))
    start, goal = (5.0, 5.0, 10.0), (95.0, 95.0, 10.0)
    X = rng.uniform([0.0, 0.0, 0.0] * 4, [100.0, 100.0, 150.0] * 4, size=(25, 12))
    fitness = PaperFitness(terrain, start, goal, curvature_reading=reading)
    terms = fitness.terms(X)
    for i, x in enumerate(X):
        oracle = oracle_terms(x, start, goal, terrain, curvature_reading=reading)
        for key, value in terms.row(i).items():
            assert value == pytest.approx(oracle[key], rel=1e-9, abs=1e-12)


def test_unknown_reading_is_rejected():
    terrain = GaussianPeaksTerrain((100.0, 100.0), np.empty((0, 5)))
    with pytest.raises(ValueError, match="curvature reading"):
        PaperFitness(terrain, (0.0, 0.0, 1.0), (1.0, 1.0, 1.0), curvature_reading="squares")


def _scenario_file(tmp_path, fitness_table: str):
    path = tmp_path / "s.toml"
    path.write_text(
        'name = "s"\n[terrain]\nkind = "gaussian"\nsize_m = [100.0, 100.0]\nceiling_m = 150.0\n'
        "peaks = [ { x_m = 50.0, y_m = 50.0, h_m = 40.0, sx_m = 10.0, sy_m = 10.0 } ]\n"
        "[start]\nposition_m = [5.0, 5.0, 10.0]\n[goal]\nposition_m = [95.0, 95.0, 10.0]\n" + fitness_table
    )
    return path


def test_the_scenario_selects_the_reading_for_the_paper_fitness(tmp_path):
    from pipeline.flyability.limits import PAPER_LIMITS, make_fitness
    from pipeline.config.scenario import load_scenario

    scenario = load_scenario(_scenario_file(tmp_path, '[fitness]\ncurvature_reading = "accumulated"\n'))
    assert make_fitness(scenario, PAPER_LIMITS).curvature_reading == "accumulated"
    default = load_scenario(_scenario_file(tmp_path, ""))
    assert make_fitness(default, PAPER_LIMITS).curvature_reading == "running_total_squared"


def test_a_bad_reading_in_the_scenario_exits_2_naming_the_key(tmp_path, capsys):
    from pipeline.cli.main import main

    path = _scenario_file(tmp_path, '[fitness]\ncurvature_reading = "squares"\n')
    assert main(["terrain", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert "curvature_reading" in err and "s.toml" in err
