"""``--monte-carlo N`` and ``--min-p-flyable P`` of ``fly`` and ``batch`` (pipeline/cli/monte_carlo.py): a plan flown N
times on the point-mass plant, bad values refused with exit 2 naming the option before any work."""

from __future__ import annotations

import json

import pytest

from pipeline.cli.main import main
from pipeline.errors import EXIT_USAGE
from pipeline.flyability.probability import wilson_interval
from pipeline.flyability.verdict import FLYABLE
from pipeline.seeds import turbulence_seeds
from tests.helpers import GOLDEN_DIR

SCENARIO = str(GOLDEN_DIR / "batch_small_scenario.toml")


@pytest.mark.slow
def test_fly_monte_carlo_flies_one_plan_n_times_and_reports_p_flyable(tmp_path, capsys):
    out = tmp_path / "out"
    code = main(["fly", SCENARIO, "--plant", "point-mass", "--seed", "11", "--monte-carlo", "3", "--out", str(out)])
    report = json.loads((out / "report.json").read_text())
    record = report["monte_carlo"]
    assert code == (0 if report["verdict"] == FLYABLE else 1)
    assert record["flights"] == 3 and [f["seed"] for f in record["seeds"]] == list(turbulence_seeds(11, 3))
    assert (record["interval"]["low"], record["interval"]["high"]) == wilson_interval(record["flyable"], 3)
    csvs = []
    for k in range(3):
        flight = out / f"flights/seed-{k}"
        assert json.loads((flight / "report.json").read_text())["seed"] == turbulence_seeds(11, 3)[k]
        assert (flight / "tracking.json").is_file() and (flight / "report.html").is_file()
        csvs.append([line.split(",")[:10] for line in (flight / "flight.csv").read_text().splitlines()])
    assert csvs[0] == csvs[1] == csvs[2]  # the point-mass model has no turbulence: three times the same flight
    assert record["flyable"] in (0, 3) and (out / "path.json").is_file() and not (out / "flight.csv").exists()
    captured = capsys.readouterr()
    assert "note: the point-mass plant has no turbulence: the 3 flights are one flight 3 times" in captured.err
    printed = captured.out
    assert "flight 3/3 (turbulence seed" in printed and f"verdict {report['verdict']}" in printed and "P(FLYABLE) = " in printed


@pytest.mark.slow
def test_fly_monte_carlo_1_is_fly(tmp_path):
    for name, extra in (("plain", []), ("one", ["--monte-carlo", "1"])):
        assert main(["fly", SCENARIO, "--plant", "point-mass", "--out", str(tmp_path / name), *extra]) == 0
    assert sorted(p.name for p in (tmp_path / "one").iterdir()) == sorted(p.name for p in (tmp_path / "plain").iterdir())
    assert not (tmp_path / "one" / "flights").exists()


@pytest.mark.parametrize(
    ("argv", "option", "words"),
    [
        (["fly", SCENARIO, "--monte-carlo", "0"], "--monte-carlo", "expected a value >= 1, got 0"),
        (["fly", SCENARIO, "--monte-carlo", "1001"], "--monte-carlo", "expected a value <= 1000, got 1001"),
        (["fly", SCENARIO, "--monte-carlo", "5", "--min-p-flyable", "0"], "--min-p-flyable", "expected a value > 0, got 0"),
        (["fly", SCENARIO, "--monte-carlo", "5", "--min-p-flyable", "nan"], "--min-p-flyable", "finite"),
        (["fly", SCENARIO, "--monte-carlo", "5", "--export", "kml"], "--export", "--monte-carlo N > 1"),
        (["fly", SCENARIO, "--min-p-flyable", "0.9"], "--min-p-flyable", "give --monte-carlo N too"),
        (["batch", SCENARIO, "--monte-carlo", "-3"], "--monte-carlo", "expected a value >= 1, got -3"),
        (["batch", SCENARIO, "--monte-carlo", "100000"], "--monte-carlo", "expected a value <= 1000"),
        (["batch", SCENARIO, "--min-p-flyable", "1.01"], "--min-p-flyable", "expected a value <= 1, got 1.01"),
    ],
)
def test_a_bad_n_or_p_is_refused_with_exit_2_naming_the_option(tmp_path, capsys, argv, option, words):
    out = tmp_path / "out"
    assert main([*argv, "--out", str(out)]) == EXIT_USAGE
    error = capsys.readouterr().err
    assert option in error and words in error and "Traceback" not in error
    assert not out.exists() or not any(out.iterdir())  # refused before any work


@pytest.mark.parametrize("command", ["fly", "batch"])
def test_a_monte_carlo_that_is_no_integer_is_refused_by_the_parser(tmp_path, capsys, command):
    with pytest.raises(SystemExit) as caught:
        main([command, SCENARIO, "--monte-carlo", "2.5", "--out", str(tmp_path)])
    assert caught.value.code == EXIT_USAGE and "--monte-carlo" in capsys.readouterr().err
