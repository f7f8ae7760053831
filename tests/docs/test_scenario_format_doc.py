"""docs/scenario-format.md lists every built-in scenario and every registered planner in its tables."""

from __future__ import annotations

import re
from pathlib import Path

from pipeline.config.scenario import builtin_names
from pipeline.registry import planner_names

DOC = Path(__file__).resolve().parents[2] / "docs" / "scenario-format.md"


def _first_column(heading: str) -> set[str]:
    """The backticked names in the first column of the table under ``## heading``."""
    section = DOC.read_text(encoding="utf-8").split(f"\n## {heading}\n", 1)[1].split("\n## ", 1)[0]
    return set(re.findall(r"^\| `([\w-]+)` \|", section, flags=re.M))


def test_every_builtin_scenario_is_listed():
    assert len(builtin_names()) >= 20
    assert _first_column("Built-in scenarios") == set(builtin_names())


def test_every_planner_is_listed():
    assert _first_column("Planners") == set(planner_names())
