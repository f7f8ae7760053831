"""The optimizer seam (planners/optimizer.py): the contract suite over every registered optimizer,
user optimizers by module string, the budgeted fitness, and the bounds' clips."""

from __future__ import annotations

import numpy as np
import pytest

from planners.fitness import PaperFitness
from planners.optimizer import OPTIMIZERS, STATE_SPACE_PLANNERS, Bounds, BudgetedFitness, OptimizeResult, SettingsError, make_optimizer
from planners.path import Path, SplineBasis
from planners.terrain import GaussianPeaksTerrain

NAMES = sorted(set(OPTIMIZERS) - STATE_SPACE_PLANNERS)  # every optimizer of the spline fitness
PEAKS = np.array([[50, 50, 60, 15, 15], [30, 70, 40, 10, 12], [70, 30, 40, 12, 10]], float)


@pytest.fixture(scope="module")
def problem():
    terrain = GaussianPeaksTerrain((100.0, 100.0), PEAKS)
    fitness = PaperFitness(terrain, (5.0, 5.0, 10.0), (95.0, 95.0, 10.0), SplineBasis(4, 100))
    bounds = Bounds(np.tile([0.0, 0.0, 0.0], 4), np.tile([100.0, 100.0, 150.0], 4), unit=1.0)
    return fitness, bounds


class Recorder:
    """Independent counting wrapper: counts every row the optimizer hands to the fitness, keeps them."""

    def __init__(self, fitness):
        self.fitness = fitness
        self.terrain = fitness.terrain
        self.rows: list[np.ndarray] = []

    def __call__(self, X):
        X = np.atleast_2d(X)
        self.rows.append(np.array(X, copy=True))
        return self.fitness(X)

    def terms(self, X):
        return self.fitness.terms(X)

    def path(self, x):
        return self.fitness.path(x)

    @property
    def count(self) -> int:
        return sum(len(r) for r in self.rows)


@pytest.mark.parametrize("name", NAMES)
def test_budget_never_exceeded_and_positions_in_bounds(name, problem):
    fitness, bounds = problem
    for budget in (37, 433):  # not multiples of any population size
        recorder = Recorder(fitness)
        result = make_optimizer(name).minimize(recorder, bounds, rng=np.random.default_rng(1), budget=budget)
        assert recorder.count <= budget
        assert result.evaluations == recorder.count
        assert result.status == "budget_exhausted"
        evaluated = np.vstack(recorder.rows)
        assert bounds.contains(evaluated)
        assert bounds.contains(result.best_x)
        # the reported best is a row that was really evaluated, with its fitness
        assert np.isclose(result.best_fitness, fitness(result.best_x[None])[0])
        assert result.best_fitness == pytest.approx(fitness(evaluated).min())


@pytest.mark.parametrize("name", NAMES)
def test_result_object(name, problem):
    fitness, bounds = problem
    result = make_optimizer(name).minimize(fitness, bounds, rng=np.random.default_rng(2), budget=300)
    assert isinstance(result, OptimizeResult)
    assert result.optimizer == name
    assert isinstance(result.best_path, Path)
    assert set(result.best_terms) == {"total", "length", "curvature", "climb", "collision"}
    assert result.best_terms["total"] == pytest.approx(result.best_fitness)
    assert result.history_evaluations[-1] == result.evaluations
    assert np.all(np.diff(result.history_evaluations) > 0)
    assert np.all(np.diff(result.history_best) <= 0)
    assert result.history_best[-1] == result.best_fitness
    assert result.iterations >= 1 and result.wall_time_s > 0
    with pytest.raises(ValueError):
        result.best_x[0] = 1.0  # read-only


@pytest.mark.parametrize("name", NAMES)
def test_same_seed_same_result_different_seeds_differ(name, problem):
    fitness, bounds = problem
    runs = [make_optimizer(name).minimize(fitness, bounds, rng=np.random.default_rng(s), budget=400) for s in (5, 5, 6)]
    np.testing.assert_array_equal(runs[0].best_x, runs[1].best_x)
    np.testing.assert_array_equal(runs[0].history_best, runs[1].history_best)
    assert not np.array_equal(runs[0].best_x, runs[2].best_x)


@pytest.mark.parametrize("name", NAMES)
def test_beats_random_search_at_equal_evaluations(name, problem):
    """Median best fitness over five fixed seeds below the median of uniform random search."""
    fitness, bounds = problem
    budget = 2500
    ours, random = [], []
    for seed in range(5):
        ours.append(make_optimizer(name).minimize(fitness, bounds, rng=np.random.default_rng(seed), budget=budget).best_fitness)
        random.append(fitness(bounds.uniform(np.random.default_rng(seed), budget)).min())
    assert np.median(ours) < np.median(random)


@pytest.mark.parametrize(
    "name, options, expected",
    [
        ("ipso", {"iterations": 3, "elite_reinit": False}, 50 + 3 * 50),
        ("cpso", {"iterations": 3}, 50 + 3 * 50),
        ("abc", {"cycles": 2, "limit": 1000}, 50 + 2 * 100),  # no scout with a huge limit
    ],
)
def test_paper_mode_runs_the_iteration_count(name, options, expected, problem):
    fitness, bounds = problem
    result = make_optimizer(name, options).minimize(fitness, bounds, rng=np.random.default_rng(0), budget=None)
    assert result.evaluations == expected
    assert result.iterations == options.get("iterations", options.get("cycles"))
    assert result.status == "completed"


def test_afsa_paper_mode_counts_every_behaviour(problem):
    fitness, bounds = problem
    recorder = Recorder(fitness)
    result = make_optimizer("afsa", {"iterations": 2}).minimize(recorder, bounds, rng=np.random.default_rng(0))
    assert result.iterations == 2
    assert result.evaluations == recorder.count
    assert result.evaluations > 50 + 2 * 50  # prey tries, swarm centres and moves are all counted


@pytest.mark.parametrize("name", NAMES)
def test_callback_sees_progress_and_can_stop(name, problem):
    fitness, bounds = problem
    seen = []

    def callback(progress):
        seen.append(progress)
        return progress.iteration >= 2

    result = make_optimizer(name).minimize(fitness, bounds, rng=np.random.default_rng(0), budget=None, callback=callback)
    assert result.status == "stopped" and result.iterations == 2
    assert [p.iteration for p in seen] == [1, 2]
    assert seen[-1].evaluations == result.evaluations


@pytest.mark.parametrize("name", NAMES)
def test_unknown_or_mistyped_setting_is_rejected(name):
    with pytest.raises(SettingsError, match="unknown key 'swarm_sise'"):
        make_optimizer(name, {"swarm_sise": 10})
    first_int = {"ipso": "swarm_size", "cpso": "swarm_size", "abc": "colony_size", "afsa": "population", "cmaes": "popsize"}[name]
    with pytest.raises(SettingsError, match=first_int):
        make_optimizer(name, {first_int: "fifty"})


# one option per planner that differs from its default, so that "the same options" is tested too
PLUGIN_FORM_OPTIONS = {"ipso": {"swarm_size": 12}, "cpso": {"swarm_size": 12}, "abc": {"colony_size": 12},
                       "afsa": {"population": 12}, "cmaes": {"popsize": 8}, "ompl": {"time_s": 1.0}}


def test_the_plugin_form_options_cover_every_registered_planner():
    assert set(PLUGIN_FORM_OPTIONS) == set(OPTIMIZERS)


@pytest.mark.parametrize("name", sorted(OPTIMIZERS))
def test_a_registered_name_and_its_plugin_reference_build_the_same_planner(name, problem):
    reference, options = OPTIMIZERS[name], PLUGIN_FORM_OPTIONS[name]
    assert reference.startswith("planners.") and ":" in reference
    by_name, by_reference = make_optimizer(name, options), make_optimizer(reference, options)
    assert type(by_name) is type(by_reference) and by_name.name == by_reference.name == name
    assert by_name.settings == by_reference.settings != type(by_name.settings)()  # the options reached both
    for built in (name, reference):  # and the settings engine checks both alike
        with pytest.raises(SettingsError, match="nonsense"):
            make_optimizer(built, {"nonsense": 1})
    if name in STATE_SPACE_PLANNERS:  # ompl plans in the aircraft's state space: tests/planners/test_ompl_dubins.py
        return
    fitness, bounds = problem
    runs = [built.minimize(fitness, bounds, rng=np.random.default_rng(4), budget=90) for built in (by_name, by_reference)]
    assert np.array_equal(runs[0].best_x, runs[1].best_x) and runs[0].best_fitness == runs[1].best_fitness
    assert np.array_equal(runs[0].history_best, runs[1].history_best)


def test_unknown_planner_name():
    with pytest.raises(SettingsError, match="unknown planner 'pso2'"):
        make_optimizer("pso2")
    with pytest.raises(SettingsError, match="cannot load"):
        make_optimizer("no_such_module_xyz:Thing")


class RandomSearch:
    """A user optimizer, loaded by its "package.module:Name" string in the test below."""

    name = "random-search"

    def __init__(self, options):
        self.batch = int(options.get("batch", 10))

    def minimize(self, fitness, bounds, *, rng, budget=None, callback=None):
        from planners.optimizer import RunLoop

        loop = RunLoop(self.name, fitness, budget or 100, callback)
        while not loop.exhausted:
            loop.evaluate(bounds.uniform(rng, self.batch))
            if not loop.next_iteration():
                break
        return loop.result()


def test_user_optimizer_by_module_string(problem):
    fitness, bounds = problem
    optimizer = make_optimizer(f"{__name__}:RandomSearch", {"batch": 7})
    result = optimizer.minimize(fitness, bounds, rng=np.random.default_rng(0), budget=50)
    assert result.evaluations == 50 and result.iterations == 8


def test_budgeted_fitness_evaluates_only_the_remaining_rows(problem):
    fitness, bounds = problem
    X = bounds.uniform(np.random.default_rng(0), 10)
    budgeted = BudgetedFitness(fitness, budget=7)
    out = budgeted(X)
    assert budgeted.evaluations == 7 and budgeted.exhausted
    np.testing.assert_allclose(out[:7], fitness(X[:7]))
    assert np.all(np.isinf(out[7:]))
    assert np.all(np.isinf(budgeted(X)))
    assert budgeted.evaluations == 7


def test_clips_are_np_clip():
    from planners.optimizer import Bounds, clip_in_place

    X = np.random.default_rng(2).normal(0.0, 2.0, (40, 6))
    X[3, 2], X[5, 0] = np.nan, np.inf
    bounds = Bounds(np.full(6, -1.0), np.full(6, 1.5))
    with np.errstate(invalid="ignore"):
        assert np.array_equal(bounds.clip(X), np.clip(X, -1.0, 1.5), equal_nan=True)
        assert np.array_equal(clip_in_place(X.copy(), -0.5, 0.5), np.clip(X, -0.5, 0.5), equal_nan=True)


@pytest.mark.parametrize("name, options, fragment", [
    ("ipso", {"swarm_size": 10**9}, "swarm_size must be in [2, 500]"),
    ("ipso", {"swarm_size": 500, "iterations": 10_000}, "evaluations, more than 1000000"),
    ("cpso", {"iterations": 10**9}, "iterations must be in [1, 10000]"),
    ("cpso", {"inertia": 1e308}, "inertia, c1 and c2 must be in [0, 10]"),
    ("abc", {"colony_size": 10**6}, "colony_size must be in [4, 500]"),
    ("afsa", {"population": 100, "iterations": 1000}, "population x iterations x 53"),
    ("afsa", {"visual": 1e308}, "visual and step must be in (0, 100]"),
])
def test_run_sizes_are_bounded(name, options, fragment):
    with pytest.raises(SettingsError) as caught:
        make_optimizer(name, options)
    assert fragment in str(caught.value)


def test_a_planner_whose_extra_is_missing_names_the_extra_and_exits_2(tmp_path):
    """``ompl`` without its wheel: the import fails (``sys.modules['ompl'] = None``) in a fresh interpreter;
    the planner's settings check and ``flightworthy plan`` say which extra to install, exit 2, no traceback."""
    import os
    import subprocess
    import sys

    script = (
        "import sys; sys.modules['ompl'] = None\n"
        "from planners.optimizer import SettingsError, make_optimizer\n"
        "try:\n    make_optimizer('ompl')\nexcept SettingsError as error:\n    print(error)\n"
        "from pipeline.cli.main import main\n"
        f"sys.exit(main(['plan', 'open_plains', '--planner', 'ompl', '--seed', '1', '--out', {str(tmp_path / 'p')!r}]))\n"
    )
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120, env=os.environ.copy())
    assert "pip install 'flightworthy[ompl]'" in run.stdout
    assert run.returncode == 2, run.stderr
    assert "pip install 'flightworthy[ompl]'" in run.stderr and "Traceback" not in run.stderr
    assert len(run.stderr.strip().splitlines()) == 1
