"""The batch pages' dominant problem (pipeline/batch/report.py): counted over the jobs that are not FLYABLE only."""

from __future__ import annotations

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
