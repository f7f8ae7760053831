"""The public API of ``flightworthy``: light to import, documented, and the docs' example runs as written."""

from __future__ import annotations

import re
import subprocess
import sys

import pytest

import flightworthy
from tests.helpers import TESTS_DIR

ROOT = TESTS_DIR.parent

NUMERICAL = ("numpy", "scipy", "casadi", "jsbsim", "matplotlib", "cma")


def _python(code: str, *, timeout_s: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout_s, cwd=ROOT)


def test_importing_flightworthy_loads_no_numerical_library_and_nothing_of_the_project():
    done = _python("import sys, flightworthy, flightworthy.settings, flightworthy.geodesy, flightworthy.protocols\n"
                   "print(sorted(m for m in sys.modules if m.split('.')[0] in "
                   f"{NUMERICAL + ('pipeline', 'planners', 'flight', 'aircraft')!r}))")
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]"


def test_the_api_names_are_the_documented_functions():
    assert sorted(flightworthy.__all__) == ["check", "fly", "load_scenario", "plan", "run_batch"]
    for name in flightworthy.__all__:
        function = getattr(flightworthy, name)
        assert callable(function) and function.__doc__, name
    with pytest.raises(AttributeError, match="no attribute 'nonsense'"):
        flightworthy.nonsense  # noqa: B018 (the lookup is the test)


def test_help_shows_the_public_api():
    done = _python("import flightworthy; help(flightworthy)")
    assert done.returncode == 0, done.stderr
    for name in flightworthy.__all__:
        assert re.search(rf"^    {name}\(", done.stdout, re.MULTILINE), name


def test_python_dash_m_flightworthy_is_the_command_line():
    done = subprocess.run([sys.executable, "-m", "flightworthy", "--help"], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: flightworthy") and "batch" in done.stdout


def _docs_example() -> str:
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, re.DOTALL)
    assert blocks, "docs/api.md has no python example"
    return blocks[0]


def test_the_docs_example_has_five_lines():
    assert len(_docs_example().strip().splitlines()) == 5


@pytest.mark.jsbsim
@pytest.mark.slow
def test_the_docs_example_runs_as_written():
    done = _python(_docs_example())
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "FLYABLE"


def test_load_scenario_takes_a_name_a_file_or_a_scenario():
    scenario = flightworthy.load_scenario("open_plains")
    assert flightworthy.load_scenario(scenario) is scenario
    file = ROOT / "pipeline" / "config" / "scenarios" / "open_plains.toml"
    from_file = flightworthy.load_scenario(file)
    assert from_file.source == str(file)
    assert {**from_file.to_dict(), "source": None} == {**scenario.to_dict(), "source": None}


def test_check_needs_a_plan_or_a_flight():
    with pytest.raises(ValueError, match="needs a plan, a flight or both"):
        flightworthy.check("open_plains")


def test_plan_and_check_on_the_point_mass_plant():
    scenario = flightworthy.load_scenario("open_plains")
    planned = flightworthy.plan(scenario, seed=3, budget=200)
    assert planned.planner == scenario.planner.name and planned.result.evaluations == 200
    flown = flightworthy.fly(scenario, planned, seed=3, plant="point-mass")
    made = flightworthy.check(scenario, planned, flown)
    assert made.verdict.verdict in ("FLYABLE", "NOT_FLYABLE") and made.report["verdict"] == made.verdict.verdict
    assert made.report["basis"] == "flown"
