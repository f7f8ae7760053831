"""A batch whose plans are flown N times in turbulence (``turbulence_seeds``; pipeline/batch/monte_carlo.py), end to
end in JSBSim: each flight's files and its own check, P(FLYABLE) and its interval from the flights, the worst flight,
summary.csv and the pages, resume, one flight exactly as a job that flies once, bad N refused naming the key."""

from __future__ import annotations

import csv
import json
import shutil

import pytest

from pipeline.batch.jobs import expand_jobs
from pipeline.batch.runner import summary_columns
from pipeline.cli.main import main
from pipeline.config.batch_file import load_batch
from pipeline.flyability.probability import FlightOutcome, wilson_interval, worst_key
from pipeline.flyability.verdict import FLYABLE, NOT_FLYABLE
from pipeline.seeds import turbulence_seeds
from tests.helpers import GOLDEN_DIR

FLIGHTS = 5
FLIGHT_FILES = ("flight.csv", "tracking.json", "report.html", "report.json")
# The golden batch's hill (0.7 km for the UAV) in 10 m/s from the west with severe turbulence and a 5 m corridor: the
# gusts put some flights out of the corridor for more than a second and not others (2 of 8 flights FLYABLE, 2026-12-24).
WINDY = {'mode = "aircraft"': 'mode = "aircraft"\nmax_lateral_deviation_m = 5.0',
         "[controller]": '[wind]\nspeed_mps = 10.0\nfrom_deg = 270.0\nturbulence = "severe"\n\n[controller]'}
BATCH = '[batch]\nroot_seed = 424242\nscenarios = ["windy_hill.toml"]\nplanners = ["cpso"]\n'


def _write_inputs(folder):
    text = (GOLDEN_DIR / "batch_small_scenario.toml").read_text()
    for old, new in WINDY.items():
        assert old in text
        text = text.replace(old, new)
    (folder / "windy_hill.toml").write_text(text)
    (folder / "once.toml").write_text(BATCH)
    (folder / "once_explicit.toml").write_text(BATCH + "turbulence_seeds = 1\n")
    (folder / "monte_carlo.toml").write_text(BATCH + f"turbulence_seeds = {FLIGHTS}\n")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("monte_carlo")
    _write_inputs(root)
    codes = {name: main(["batch", str(root / f"{name}.toml"), "--out", str(root / name), "--executor", "serial", "--quiet"])
             for name in ("monte_carlo", "once")}
    job = expand_jobs(load_batch(root / "monte_carlo.toml"))[0]
    return {"root": root, "codes": codes, "job": job, "folder": root / "monte_carlo" / job.rel_dir}


def _json(path):
    return json.loads(path.read_text(encoding="utf-8"))


def _flight_reports(folder) -> list[dict]:
    return [_json(folder / f"flights/seed-{k}/report.json") for k in range(FLIGHTS)]


pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]


def test_each_flight_has_its_files_its_turbulence_seed_and_its_own_check(runs):
    folder, job = runs["folder"], runs["job"]
    seeds = turbulence_seeds(job.seed, FLIGHTS)
    for k, report in enumerate(_flight_reports(folder)):
        assert all((folder / f"flights/seed-{k}" / name).is_file() for name in FLIGHT_FILES)
        assert report["seed"] == seeds[k] == _json(folder / f"flights/seed-{k}/tracking.json")["seed"]
        assert report["verdict"] in (FLYABLE, NOT_FLYABLE) and "batch" not in report
        page = (folder / f"flights/seed-{k}/report.html").read_text()
        assert "href='../../report.html'" in page and "href='../../../../../index.html'" in page  # its plan, the index
    assert sorted(p.name for p in folder.iterdir()) == ["flights", "job.log", "path.json", "report.html", "report.json"]
    assert len({(folder / f"flights/seed-{k}/flight.csv").read_text() for k in range(FLIGHTS)}) == FLIGHTS  # other gusts


def test_p_flyable_its_interval_the_verdict_and_the_worst_flight_come_from_the_flights(runs):
    folder = runs["folder"]
    flights = _flight_reports(folder)
    report = _json(folder / "report.json")
    record = report["monte_carlo"]
    flyable = sum(r["verdict"] == FLYABLE for r in flights)
    assert (record["flights"], record["flyable"], record["p_flyable"]) == (FLIGHTS, flyable, flyable / FLIGHTS)
    assert (record["interval"]["low"], record["interval"]["high"]) == wilson_interval(flyable, FLIGHTS)
    assert report["verdict"] == record["verdict"] == (FLYABLE if flyable == FLIGHTS else NOT_FLYABLE)  # every flight, by default
    assert report["seed"] == runs["job"].seed and report["batch"]["settings_key"] == runs["job"].settings_key

    outcomes = [FlightOutcome(index=k, seed=r["seed"], verdict=r["verdict"], termination=r["termination"],
                              sustained_violation_s=sum(v["duration_s"] for v in r["violations"]["flown"]
                                                        if v["sustained"] or v["terrain_strike"]),
                              cross_track_max_m=r["tracking"]["cross_track_max_m"]) for k, r in enumerate(flights)]
    worst = min(outcomes, key=worst_key)
    assert record["worst"]["index"] == worst.index and record["worst"]["folder"] == f"flights/seed-{worst.index}"
    shown = flights[worst.index]
    assert report["violations"] == shown["violations"] and report["termination"] == shown["termination"]
    assert report["reasons"][0].startswith(f"P(FLYABLE) = {flyable / FLIGHTS:.2f} ({flyable} of {FLIGHTS} flights)")
    assert report["reasons"][1:] == [f"worst flight (seed-{worst.index}, seed {worst.seed}): {r}" for r in shown["reasons"]]
    page = (folder / "report.html").read_text()
    assert f"{FLIGHTS} flights of this plan in turbulence" in page and page.count("data:image/png;base64,") == 5
    assert runs["codes"]["monte_carlo"] == (0 if report["verdict"] == FLYABLE else 1)


def test_summary_csv_and_the_pages_show_p_flyable_and_its_interval(runs):
    out, job = runs["root"] / "monte_carlo", runs["job"]
    record = _json(runs["folder"] / "report.json")["monte_carlo"]
    low, high = wilson_interval(record["flyable"], FLIGHTS)
    (row,) = list(csv.DictReader((out / "summary.csv").open()))
    assert list(row) == list(summary_columns(monte_carlo=True))
    assert (row["turbulence_seeds"], row["flyable_flights"]) == (str(FLIGHTS), str(record["flyable"]))
    assert float(row["p_flyable_low"]) == pytest.approx(low, rel=1e-5) and float(row["p_flyable_high"]) == pytest.approx(high, rel=1e-5)
    assert row["worst_flight"] == record["worst"]["folder"] and row["verdict"] == record["verdict"]
    scenario = _json(out / job.scenario / "report.json")
    (planner,) = scenario["per_planner"]
    assert (planner["flights"], planner["flyable_flights"], planner["p_flyable_low"]) == (FLIGHTS, record["flyable"], low)
    text = f"{record['flyable'] / FLIGHTS:.2f} ({record['flyable']} of {FLIGHTS} flights; 95 % Wilson interval {low:.2f}–{high:.2f})"
    for page in (out / job.scenario / "report.html", out / "index.html"):
        assert "P(FLYABLE) over the flights" in page.read_text() and text in page.read_text()


def test_one_flight_is_the_flight_of_a_job_that_flies_once(runs, strip_timings):
    """``turbulence_seeds = 1`` is no setting at all (same key, same files, no Monte Carlo entry anywhere), and flight 0
    of N is that one flight: the job's own seed, the same report."""
    root, job = runs["root"], runs["job"]
    once, explicit = (expand_jobs(load_batch(root / f"{name}.toml"))[0] for name in ("once", "once_explicit"))
    assert once == explicit and once.monte_carlo is None and once.settings_key != job.settings_key
    folder = root / "once" / once.rel_dir
    assert sorted(p.name for p in folder.iterdir()) == ["flight.csv", "job.log", "path.json", "report.html", "report.json",
                                                        "tracking.json"]
    report = _json(folder / "report.json")
    assert "monte_carlo" not in report and "monte_carlo" not in report["batch"]["job"]
    assert "monte_carlo" not in report["batch"]["summary"]["metrics"]
    assert next(csv.reader((root / "once" / "summary.csv").open())) == list(summary_columns())
    assert "P(FLYABLE)" not in (root / "once" / "index.html").read_text()
    first = _json(runs["folder"] / "flights/seed-0/report.json")
    assert strip_timings({k: v for k, v in report.items() if k != "batch"}) == strip_timings(first)
    assert strip_timings(_json(folder / "path.json")) == strip_timings(_json(runs["folder"] / "path.json"))  # the same plan


def test_resume_skips_a_finished_plan_and_reruns_one_with_other_flights(runs, tmp_path, capsys, report_set):
    out = tmp_path / "out"
    shutil.copytree(runs["root"] / "monte_carlo", out)
    before = {p.relative_to(out): p.read_bytes() for p in out.rglob("flights/*/report.json")}
    args = ["batch", str(runs["root"] / "monte_carlo.toml"), "--out", str(out), "--executor", "serial", "--resume"]
    assert main(args) == runs["codes"]["monte_carlo"]
    assert "1 jobs were already complete" in capsys.readouterr().err
    assert {p.relative_to(out): p.read_bytes() for p in out.rglob("flights/*/report.json")} == before
    assert main([*args, "--monte-carlo", "3", "--quiet"]) in (0, 1)  # other settings: the job runs again, with 3 flights
    rerun = _json(out / runs["job"].rel_dir / "report.json")
    assert rerun["monte_carlo"]["flights"] == 3 and not (out / runs["job"].rel_dir / "flights/seed-3").exists()
    first_five = _json(runs["folder"] / "report.json")["monte_carlo"]["seeds"]
    assert rerun["monte_carlo"]["seeds"] == first_five[:3]  # the first three flights of five, again
    assert main([*args, "--monte-carlo", "3", "--min-p-flyable", "0.5", "--quiet"]) in (0, 1)
    again = _json(out / runs["job"].rel_dir / "report.json")["monte_carlo"]
    assert again["min_p_flyable"] == 0.5 and again["verdict"] == (FLYABLE if again["flyable"] >= 2 else NOT_FLYABLE)


def test_a_flight_that_fails_makes_the_job_error_and_keeps_the_flights_before_it(runs, tmp_path, monkeypatch):
    """An exception in flight 2 of 3 (injected: the real flight raising, as a bug would) is the job's ERROR, exit 3,
    with flight 1's files kept for inspection; --resume runs the job again whole."""
    import pipeline.flying
    from pipeline.batch.runner import run_batch

    real, calls = pipeline.flying.fly_scenario, []

    def second_fails(*args, **kwargs):
        calls.append(kwargs["seed"])
        if len(calls) == 2:
            raise RuntimeError("the plant broke")
        return real(*args, **kwargs)

    (job,) = expand_jobs(load_batch(runs["root"] / "monte_carlo.toml").replace(turbulence_seeds=3))
    monkeypatch.setattr(pipeline.flying, "fly_scenario", second_fails)
    result = run_batch([job], tmp_path, executor="serial", scenario_reports=False)
    assert result.exit_code == 3 and result.summaries[0].verdict == "ERROR"
    folder = tmp_path / job.rel_dir
    report = _json(folder / "report.json")
    assert "RuntimeError: the plant broke" in report["error"]["message"]
    assert all((folder / "flights/seed-0" / name).is_file() for name in FLIGHT_FILES)
    assert not (folder / "flights/seed-1/report.json").exists()
    assert "flight 2 of 3: turbulence seed" in (folder / "job.log").read_text()
    monkeypatch.setattr(pipeline.flying, "fly_scenario", real)
    again = run_batch([job], tmp_path, executor="serial", resume=True, scenario_reports=False)
    assert again.skipped == 0 and _json(folder / "report.json")["monte_carlo"]["flights"] == 3


def test_one_flight_of_the_n_is_flown_again_alone_from_its_plan_and_seed(runs, tmp_path, strip_timings):
    """``fly --path <job>/path.json --seed <its turbulence seed> --report`` (docs/batch.md) is flight k again, with figures."""
    folder, k = runs["folder"], 2
    seed = _json(folder / f"flights/seed-{k}/report.json")["seed"]
    out = tmp_path / "alone"
    main(["fly", str(runs["root"] / "windy_hill.toml"), "--path", str(folder / "path.json"), "--seed", str(seed), "--report",
          "--out", str(out)])
    alone, flown = _json(out / "report.json"), _json(folder / f"flights/seed-{k}/report.json")
    assert (alone["verdict"], alone["reasons"], alone["seed"]) == (flown["verdict"], flown["reasons"], seed)
    assert strip_timings(alone["tracking"]) == strip_timings(flown["tracking"])
    # the batch checks the flight.csv it wrote (9 significant digits), fly --report the flight in memory
    for mine, theirs in zip(alone["violations"]["flown"], flown["violations"]["flown"], strict=True):
        assert (mine["kind"], mine["sustained"]) == (theirs["kind"], theirs["sustained"])
        assert [mine[key] for key in ("t_start_s", "t_end_s", "worst")] == pytest.approx(
            [theirs[key] for key in ("t_start_s", "t_end_s", "worst")], rel=1e-6, abs=1e-6)
