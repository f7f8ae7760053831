"""Fixtures shared by the whole suite, and the one copy of each helper that test files used to repeat.

Layout: ``tests/<package>/...`` mirrors the code (``planners``, ``aircraft``, ``flight``, ``pipeline`` and its
sub-packages), ``tests/e2e`` holds the real chain end to end (the golden batch, flyability of a built-in
scenario), ``tests/test_architecture.py`` the import DAG. Every test folder is a package (``__init__.py``), so
test modules are ``tests.<folder>.test_<name>`` and importable helpers are ``tests.helpers.<module>``.

Markers (registered in pyproject.toml, ``--strict-markers``):

* ``jsbsim``: needs the JSBSim plant: builds a JSBSim FDM or flies with ``plant="jsbsim"``, directly or
  through the CLI or a batch;
* ``slow``: takes more than about a second here; ``python -m pytest -m "not slow"`` is the quick run.

Fixtures:

* ``strip_timings`` / ``report_set``: reports without their run-to-run timings, for comparing runs;
* ``tiny_scenario``: writes the small valid scenario file the config, planning and CLI tests start from;
* ``write_batch``: writes that scenario and a batch file next to it;
* ``read_report``: a command's report.json, checked against the report.html next to it;
* ``airframe_or_skip``: loads an airframe, or skips the test while its file is not in aircraft/airframes.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tests.helpers.tiny_scenario import TINY_BODY

# ------------------------------------------------------------------------------------------ timings

# Run-to-run timings are not results: wall clock, CPU time, solver times, real-time factors, creation time.
TIMING_WORDS = ("wall", "solve_time", "real_time", "cpu_", "created_utc")


def is_timing_key(key: str) -> bool:
    """Whether a report key (or a CSV column) holds a timing.

    The copies this replaces differed: the batch-executor tests dropped exactly ``wall_s``, ``cpu_s`` and
    ``created_utc``, the reproduce tests ``wall_s`` only, the golden-batch test every key containing one of
    :data:`TIMING_WORDS`. This is the last, the strictest about keeping timings out of a comparison (it also
    drops ``solve_time_median_s``, ``real_time_factor``, ``plant_cpu_share``, ``wall_time_s``, ...), and it
    drops everything the other two did. On the toy batch reports and the reproduce rows it drops the same
    keys as their old copies did: they have no other key containing a timing word.
    """
    return any(word in key for word in TIMING_WORDS)


def _strip_timings(value):
    """``value`` (a report, a list of rows, ...) with every timing key removed from every mapping in it."""
    if isinstance(value, dict):
        return {k: _strip_timings(v) for k, v in value.items() if not is_timing_key(k)}
    if isinstance(value, list):
        return [_strip_timings(v) for v in value]
    return value


def _report_set(out: Path) -> dict[str, dict]:
    """Every job report of a batch folder, timings stripped, keyed by the job's folder relative to ``out``."""
    return {
        str(p.parent.relative_to(out)): _strip_timings(json.loads(p.read_text()))
        for p in sorted(Path(out).glob("*/*/seed-*/report.json"))
    }


@pytest.fixture
def strip_timings():
    """:func:`_strip_timings`: a value without its timing keys (rule: :func:`is_timing_key`)."""
    return _strip_timings


@pytest.fixture
def report_set():
    """:func:`_report_set`: ``{job folder: report without timings}`` of a batch output folder."""
    return _report_set


# ------------------------------------------------------------------------------------------ scenarios

# A small valid scenario with every section the tests need (batch jobs label themselves by its aircraft and
# wind). It replaces a 100 m copy of the same idea in the fitness-reading and planner-option tests, which
# only needed some valid scenario to add one table to.
TINY_SCENARIO = "\n" + TINY_BODY + """[wind]
speed_mps = 3.0
from_deg = 90.0
turbulence = "light"
"""


def write_tiny_scenario(folder: Path, extra: str = "", *, name: str = "tiny", replace: dict[str, str] | None = None) -> Path:
    """Write ``folder/<name>.toml``: :data:`TINY_SCENARIO` named ``name``, edited by ``replace``, then ``extra``."""
    text = f'\nname = "{name}"' + TINY_SCENARIO
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    path = Path(folder) / f"{name}.toml"
    path.write_text(text + extra)
    return path


@pytest.fixture
def tiny_scenario(tmp_path):
    """``tiny_scenario(extra="", *, name="tiny", replace=None, folder=tmp_path)`` writes and returns a scenario file."""

    def write(extra: str = "", *, name: str = "tiny", replace: dict[str, str] | None = None, folder: Path | None = None) -> Path:
        return write_tiny_scenario(tmp_path if folder is None else folder, extra, name=name, replace=replace)

    return write


@pytest.fixture
def write_batch(tmp_path):
    """``write_batch(body, name="batch.toml")``: ``tiny.toml`` and a batch file of ``body`` in ``tmp_path``."""

    def write(body: str, name: str = "batch.toml") -> Path:
        write_tiny_scenario(tmp_path)
        path = tmp_path / name
        path.write_text(body)
        return path

    return write


# ------------------------------------------------------------------------------------------ reports


def _read_report(folder: Path) -> dict:
    """report.json of a ``plan --report`` / ``fly --report`` folder; its report.html shows the verdict and figures."""
    report = json.loads((Path(folder) / "report.json").read_text())
    html = (Path(folder) / "report.html").read_text()
    assert report["verdict"] in html and "<img" in html
    return report


@pytest.fixture
def read_report():
    """:func:`_read_report`: the report a command wrote in a folder, after checking its HTML page."""
    return _read_report


# ------------------------------------------------------------------------------------------ airframes


@pytest.fixture
def airframe_or_skip():
    """``airframe_or_skip(name)``: the airframe, or a skip while aircraft/airframes/<name>.toml does not exist."""
    from aircraft.airframe import airframe_names, load_airframe

    def load(name: str):
        if name not in airframe_names():
            pytest.skip(f"aircraft/airframes/{name}.toml does not exist yet")
        return load_airframe(name)

    return load
