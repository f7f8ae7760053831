"""Where a batch's pages sit relative to each other: the links at the top of a job's page.

``OUT/index.html`` (the batch index), ``OUT/<scenario>/report.html`` (a scenario's page) and
``OUT/<scenario>/<job folders>/report.html`` (a job's page, :mod:`pipeline.batch.job`); links are
relative so that the folder can be moved or served anywhere.
"""

from __future__ import annotations


def job_page_links(rel_dir: str) -> tuple[tuple[str, str], ...]:
    """The links at the top of a job's page (``OUT/<scenario>/.../report.html``): its scenario's page
    and the batch index, relative so that the folder can be moved or served anywhere."""
    up = "../" * rel_dir.count("/")
    scenario = rel_dir.split("/", 1)[0]
    return ((f"scenario {scenario}", f"{up}report.html"), ("all scenarios (batch index)", f"{up}../index.html"))
