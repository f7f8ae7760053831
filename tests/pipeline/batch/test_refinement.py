"""Raw plans against refined flights per planner (pipeline/batch/refinement.py), with the OMPL reference column."""

from __future__ import annotations

import html

from pipeline.batch.job import JobMetrics, JobSummary
from pipeline.batch.refinement import refinement_rates, refinement_table


def _job(scenario: str, planner: str, *, flown_m: float, raw_m: float, raw_ok: bool, verdict: str = "FLYABLE",
         refinement: str = "converged") -> JobSummary:
    metrics = JobMetrics(verdict=verdict, path_length_m=flown_m, raw_plan_flyable=raw_ok, refinement=refinement,
                         raw_length_m=raw_m, straight_m=1000.0)
    return JobSummary(scenario=scenario, planner=planner, controller="nmpc", aircraft="aerosonde", wind="calm",
                      repetition=0, seed=1, rel_dir=f"{scenario}/{planner}", metrics=metrics, wall_s=1.0)


def test_rates_and_length_ratios_per_planner():
    rows = refinement_rates([_job("a", "ipso", flown_m=1010.0, raw_m=2600.0, raw_ok=False),
                             _job("b", "ipso", flown_m=1030.0, raw_m=2400.0, raw_ok=True, verdict="NOT_FLYABLE")])
    (row,) = rows
    assert (row["jobs"], row["raw_plan_flyable"], row["flown_flyable"], row["refined"]) == (2, 1, 1, 2)
    assert row["raw_length_ratio"] == 2.5 and row["flown_length_ratio"] == 1.02
    assert row["reference_length_ratio"] is None
    assert "ompl" not in refinement_table(rows)  # no reference ran: no empty column


def test_a_raw_path_kept_is_counted_beside_the_converged_ones():
    rows = refinement_rates([_job("a", "cmaes", flown_m=1000.0, raw_m=1000.0, raw_ok=True, refinement="kept_raw"),
                             _job("b", "cmaes", flown_m=1010.0, raw_m=2600.0, raw_ok=False),
                             _job("c", "cmaes", flown_m=2600.0, raw_m=2600.0, raw_ok=False, refinement="not_converged")])
    (row,) = rows
    assert (row["refined"], row["raw_kept"]) == (1, 1)
    assert "<td>2 of 3 (67 %), 1 kept</td>" in refinement_table(rows)


def test_the_reference_column_compares_with_ompl_in_the_same_scenario_only():
    rows = {r["planner"]: r for r in refinement_rates([
        _job("a", "ompl", flown_m=990.0, raw_m=1000.0, raw_ok=True),  # OMPL's own path: 1000 m, refined to 990 m
        _job("a", "ipso", flown_m=1050.0, raw_m=2600.0, raw_ok=False),
        _job("b", "ipso", flown_m=5000.0, raw_m=9000.0, raw_ok=False),  # no reference in scenario b
    ])}
    assert rows["ipso"]["reference_length_ratio"] == 1.05 and rows["ompl"]["reference_length_ratio"] == 0.99
    assert "flown length / ompl's own path (median)" in html.unescape(refinement_table(list(rows.values())))
