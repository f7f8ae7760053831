"""The reproduction runner and the ``flightworthy reproduce`` command, on small budgets."""

import csv
import json

import pytest

from pipeline.reproduce import runner as reproduce
from pipeline.cli.main import main

SMALL_BUDGET = 200


def _strip_wall(rows):
    return [{k: v for k, v in row.items() if k != "wall_s"} for row in rows]


def test_serial_and_two_workers_give_identical_runs():
    specs = reproduce.make_specs(reproduce.comparison_arms(), 3, 11, SMALL_BUDGET)
    serial = reproduce.run_all(specs, "paper", workers=1)
    parallel = reproduce.run_all(specs, "paper", workers=2)
    assert _strip_wall([r.csv_row() for r in serial]) == _strip_wall([r.csv_row() for r in parallel])
    assert [(r.algorithm, r.run) for r in serial] == [(a, i) for a in reproduce.ALGORITHMS for i in range(3)]
    assert all(r.evaluations <= SMALL_BUDGET for r in serial)


def test_seeds_depend_only_on_root_algorithm_and_run():
    a = reproduce.make_specs(reproduce.comparison_arms(), 2, 5, None)
    b = reproduce.make_specs(reproduce.comparison_arms()[:1], 4, 5, None)
    assert [s.seed for s in a[:2]] == [s.seed for s in b[:2]]
    assert len({s.seed for s in a}) == len(a)
    ablation = reproduce.make_specs(reproduce.ablation_arms(), 2, 5, None)
    assert {s.seed for s in ablation} == {s.seed for s in a[:2]}  # variants share IPSO's seeds


def test_ablation_variants_switch_off_one_mechanism_each():
    from planners.ipso import IPSOSettings

    arms = reproduce.ablation_arms()
    assert [a.label for a in arms][0] == "full" and arms[0].settings() == {}
    for arm in arms[1:]:
        (key, value), = arm.settings().items()
        assert getattr(IPSOSettings(), key) is True and value is False


def test_cli_writes_every_file(tmp_path):
    out = tmp_path / "r"
    code = main([
        "reproduce", "--runs", "3", "--budget", "equal", "--evaluations", str(SMALL_BUDGET),
        "--init-study", "--compare", "--replicates", "5", "--out", str(out),
    ])
    assert code == 0
    for name in ("runs.csv", "table.md", "table.csv", "stats.json", "convergence.png", "boxplot.png", "paths.png"):
        assert (out / name).stat().st_size > 0, name
    with open(out / "runs.csv", newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 12 and set(rows[0]) == set(reproduce.CSV_COLUMNS)
    assert all(int(r["evaluations"]) == SMALL_BUDGET for r in rows)
    stats = json.loads((out / "stats.json").read_text())
    assert [t["other"] for t in stats["tests"]] == ["cpso", "abc", "afsa"]
    assert "160.41" in (out / "table.md").read_text()
    assert "permuted-halton-terrain" in (out / "init_study.md").read_text()
    assert len((out / "init_study.csv").read_text().splitlines()) == 6


def test_ablation_runs_every_variant_on_ipso_seeds():
    specs = reproduce.make_specs(reproduce.ablation_arms(), 1, 3, 120)
    records = reproduce.run_all(specs, "paper")
    assert [r.algorithm for r in records] == list(reproduce.ABLATION_VARIANTS)
    assert len({r.seed for r in records}) == 1
    assert all(r.evaluations <= 120 for r in records)


@pytest.mark.parametrize(
    "args",
    [
        ["--runs", "0"],
        ["--runs", "x"],
        ["--budget", "lavish"],
        ["--workers", "0"],
        ["--root-seed", "-1"],
        ["--scenario", "no-such-scenario"],
        ["--ablation", "--compare"],
    ],
)
def test_bad_arguments_exit_2(tmp_path, args, capsys):
    with pytest.raises(SystemExit) as exc:
        code = main(["reproduce", "--out", str(tmp_path / "x"), *args])
        raise SystemExit(code)
    assert exc.value.code == 2
    assert "Traceback" not in capsys.readouterr().err
