"""End to end with the real chain (plan -> check -> fly in JSBSim -> check) on a small fixed-seed batch.

* the CLI with 2 worker processes and a serial run give identical reports (timings aside);
* verdicts and key numbers match tests/golden/batch_small.json within a tolerance;
* summary.csv, index.html and the scenario report are written and link the job reports.

Regenerate the golden file after an intended change of results with
``FW_UPDATE_GOLDEN=1 python -m pytest tests/e2e/test_batch_golden.py``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re

import pytest

from pipeline.batch.jobs import expand_jobs
from pipeline.batch.runner import run_batch
from pipeline.cli.main import main
from pipeline.config.batch_file import load_batch
from pipeline.progress import Progress
from tests.helpers import GOLDEN_DIR

pytestmark = [pytest.mark.jsbsim, pytest.mark.slow]

BATCH = GOLDEN_DIR / "batch_small.toml"
GOLDEN = GOLDEN_DIR / "batch_small.json"
NUMBERS = ("fitness", "path_length_m", "cross_track_rms_m", "cross_track_max_m", "min_clearance_m")
# reports are compared without their run-to-run timings: the report_set fixture (tests/conftest.py)


def golden_rows(summaries) -> list[dict]:
    rows = []
    for s in summaries:
        m = s.metrics
        rows.append({"job": s.rel_dir, "seed": s.seed, "verdict": m.verdict, "termination": m.termination,
                     "violations": dict(m.violations), **{k: getattr(m, k) for k in NUMBERS}})
    return rows


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("golden")
    code = main(["batch", str(BATCH), "--out", str(root / "process"), "--executor", "process", "--workers", "2"])
    jobs = expand_jobs(load_batch(BATCH))
    serial = run_batch(jobs, root / "serial", executor="serial", progress=Progress(len(jobs), stream=io.StringIO(), tty=False))
    return {"root": root, "code": code, "jobs": jobs, "serial": serial}


def test_process_and_serial_runs_give_identical_reports(runs, report_set):
    root = runs["root"]
    process, serial = report_set(root / "process"), report_set(root / "serial")
    assert sorted(process) == sorted(j.rel_dir for j in runs["jobs"])
    assert process == serial
    assert runs["code"] == runs["serial"].exit_code


def test_matches_the_golden_file(runs):
    rows = golden_rows(runs["serial"].summaries)
    if os.environ.get("FW_UPDATE_GOLDEN"):
        GOLDEN.write_text(json.dumps({"batch": BATCH.name, "jobs": rows}, indent=2) + "\n")
    golden = json.loads(GOLDEN.read_text())["jobs"]
    assert [r["job"] for r in rows] == [g["job"] for g in golden]
    for row, expected in zip(rows, golden):
        assert (row["seed"], row["verdict"], row["termination"]) == (expected["seed"], expected["verdict"], expected["termination"]), row["job"]
        assert row["violations"] == expected["violations"], row["job"]
        for key in NUMBERS:
            if expected[key] is None:
                assert row[key] is None, (row["job"], key)
            else:
                assert row[key] == pytest.approx(expected[key], rel=0.02, abs=0.05), (row["job"], key)


def test_job_files_summary_and_html_pages(runs):
    out = runs["root"] / "process"
    for job in runs["jobs"]:
        folder = out / job.rel_dir
        for name in ("path.json", "flight.csv", "tracking.json", "report.json", "report.html", "job.log"):
            assert (folder / name).is_file(), f"{job.rel_dir}/{name}"
        report = json.loads((folder / "report.json").read_text())
        assert report["batch"]["settings_key"] == job.settings_key and report["seed"] == job.seed
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["verdict"] for r in rows] == [s.verdict for s in runs["serial"].summaries]
    index = (out / "index.html").read_text()
    scenario = runs["jobs"][0].scenario
    assert f"{scenario}/report.html" in index and runs["jobs"][0].rel_dir + "/report.html" in index
    page = (out / scenario / "report.html").read_text()
    assert "data:image/png;base64," in page and "Flyable rate per planner" in page
    data = json.loads((out / scenario / "report.json").read_text())
    assert [j["metrics"]["verdict"] for j in data["jobs"]] == [r["verdict"] for r in rows]


def test_pages_link_each_other_relatively_and_stay_small(runs):
    """job -> its scenario and the index, scenario -> index and jobs; every link relative; a job page
    with its four figures under 400 kB (docs/performance.md, "Jobs and reports")."""
    out = runs["root"] / "process"
    scenario = runs["jobs"][0].scenario
    assert "href='../index.html'" in (out / scenario / "report.html").read_text()
    for job in runs["jobs"]:
        page = (out / job.rel_dir / "report.html").read_text()
        assert "<a href='../../report.html'>" in page and "<a href='../../../index.html'>" in page
        assert (out / job.rel_dir / "../../report.html").resolve() == (out / scenario / "report.html").resolve()
        assert not re.search(r"href=['\"](/|https?:|file:)", page)
        assert page.count("data:image/png;base64,") == 4 and len(page.encode()) <= 400_000
