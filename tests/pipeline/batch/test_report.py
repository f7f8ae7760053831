"""The batch pages (pipeline/batch/report.py): the dominant problem, counted over the jobs that are not FLYABLE only; P(FLYABLE)
of plans flown N times, pooled per group, and summary.csv's columns for them."""

from __future__ import annotations

import dataclasses

from pipeline.batch.job import JobMetrics, JobSummary
from pipeline.batch.report import dominant_problem, rates
from pipeline.flyability.verdict import ERROR, FLYABLE, NOT_FLYABLE


def job(verdict: str, violations: dict[str, int] | None = None, termination: str = "goal_reached", k: int = 0) -> JobSummary:
    metrics = JobMetrics(verdict=verdict, violations=tuple(sorted((violations or {}).items())), termination=termination,
                         error="boom" if verdict == ERROR else None)
    return JobSummary(scenario="hills", planner="ipso", controller="nmpc", aircraft="aerosonde", wind="calm",
                      repetition=k, seed=k, rel_dir=f"hills/ipso-nmpc-aerosonde-calm/seed-{k}", metrics=metrics, wall_s=1.0)


def test_flyable_jobs_do_not_make_their_planned_noise_the_dominant_problem():
    jobs = [job(FLYABLE, {"planned_curvature": 2}, k=k) for k in range(3)]  # plans the flights coped with
    jobs += [job(NOT_FLYABLE, {"flown_climb": 1, "planned_climb": 1}, k=3),
             job(NOT_FLYABLE, {"flown_climb": 2}, k=4)]
    assert dominant_problem(jobs) == "flown_climb (2 of 5 jobs)"


def test_an_all_flyable_group_has_no_dominant_problem():
    assert dominant_problem([job(FLYABLE, {"planned_curvature": 3, "planned_descent": 1}, k=k) for k in range(4)]) == ""
    assert rates([job(FLYABLE, {"planned_curvature": 1})], "planner")[0]["dominant_problem"] == ""


def test_terminations_errors_and_the_corridor_count_among_the_not_flyable():
    jobs = [job(NOT_FLYABLE, termination="timeout", k=0), job(NOT_FLYABLE, termination="timeout", k=1),
            job(NOT_FLYABLE, {"flown_lateral_deviation": 1}, k=2), job(ERROR, termination=None, k=3),
            job(FLYABLE, {"planned_clearance": 1}, k=4)]
    assert dominant_problem(jobs) == "termination:timeout (2 of 5 jobs)"
    assert dominant_problem(jobs[2:]) == "flown_lateral_deviation (1 of 3 jobs)"  # ties: the table's order first


def test_job_pages_link_their_scenario_and_the_index_relatively():
    from pipeline.batch.links import job_page_links

    assert job_page_links("ridge/ipso-nmpc-c172p-calm/seed-3") == (
        ("scenario ridge", "../../report.html"), ("all scenarios (batch index)", "../../../index.html"))


def _flown(verdict: str, flyable: int, flights: int = 5, k: int = 0, planner: str = "ipso") -> JobSummary:
    from pipeline.batch.job import MonteCarloMetrics

    summary = job(verdict, k=k)
    metrics = dataclasses.replace(summary.metrics, monte_carlo=MonteCarloMetrics(flights, flyable, worst_index=2, worst_seed=77))
    return dataclasses.replace(summary, planner=planner, metrics=metrics)


def test_p_flyable_of_a_group_pools_its_plans_flights_and_leaves_errors_out():
    from pipeline.batch.report import flight_counts, has_monte_carlo
    from pipeline.flyability.probability import wilson_interval

    jobs = [_flown(NOT_FLYABLE, 4, k=0), _flown(FLYABLE, 5, k=1), job(ERROR, termination=None, k=2)]
    assert has_monte_carlo(jobs) and not has_monte_carlo([job(FLYABLE)])
    counts = flight_counts(jobs)
    assert (counts["flights"], counts["flyable_flights"], counts["p_flyable"]) == (10, 9, 0.9)
    assert (counts["p_flyable_low"], counts["p_flyable_high"]) == wilson_interval(9, 10)
    (row,) = rates(jobs, "planner", monte_carlo=True)
    assert row["flights"] == 10 and row["jobs"] == 3 and row["errors"] == 1
    assert "flights" not in rates(jobs, "planner")[0]  # one flight per plan: the rows as they always were
    assert flight_counts([job(ERROR, termination=None)])["p_flyable"] is None


def test_summary_csv_has_the_monte_carlo_columns_only_when_plans_were_flown_n_times():
    import csv
    import io

    from pipeline.batch.job import MONTE_CARLO_COLUMNS
    from pipeline.batch.runner import summary_columns, summary_csv

    once = list(csv.DictReader(io.StringIO(summary_csv([job(FLYABLE)]))))
    assert list(once[0]) == list(summary_columns()) and not set(MONTE_CARLO_COLUMNS) & set(once[0])
    rows = list(csv.DictReader(io.StringIO(summary_csv([_flown(NOT_FLYABLE, 4), job(ERROR, termination=None, k=1)]))))
    assert list(rows[0]) == list(summary_columns(monte_carlo=True))
    assert [rows[0][c] for c in MONTE_CARLO_COLUMNS] == ["5", "4", "0.8", "0.375535", "0.963776", "flights/seed-2"]
    assert [rows[1][c] for c in MONTE_CARLO_COLUMNS] == [""] * len(MONTE_CARLO_COLUMNS)  # an ERROR job flew nothing


def test_a_summary_of_a_plan_flown_n_times_survives_its_report_json():
    flown = _flown(NOT_FLYABLE, 3)
    assert JobSummary.from_dict(flown.to_dict()) == flown
    assert "monte_carlo" not in job(FLYABLE).to_dict()["metrics"]  # one flight: written as it always was
    assert JobSummary.from_dict(job(FLYABLE).to_dict()) == job(FLYABLE)
