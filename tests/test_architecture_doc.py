"""docs/architecture.md says what the code is: its import tables are the rules tests/test_architecture.py
checks, every file and folder it names exists, and every ``path``'s ``NAME`` it points to is defined there."""

from __future__ import annotations

import ast
import importlib
import re

from tests.test_architecture import ALLOWED, FOUNDATION, LAYERS, PACKAGES, ROOT

DOC = ROOT / "docs" / "architecture.md"
TEXT = DOC.read_text(encoding="utf-8")


def _table(heading: str) -> list[list[str]]:
    """The rows (cells) of the first table whose header's first cell is ``heading``."""
    lines = TEXT.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith(f"| {heading} |"))
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append([cell.strip() for cell in line.strip("|").split("|")])
    return rows


def _names(cell: str) -> set[str]:
    return {name.strip("/") for name in re.findall(r"`([^`]+)`", cell)}


def test_the_package_table_is_the_import_rule():
    rows = {next(iter(_names(cells[0]))): cells[-1] for cells in _table("package")}
    assert set(rows) == set(PACKAGES)
    for package, cell in rows.items():
        expected = set() if cell == "nothing of the project" else _names(cell)
        assert expected == ALLOWED[package], package


def test_the_pipeline_table_is_the_layer_rule():
    seen = set()
    for cells in _table("unit"):
        units = FOUNDATION if cells[0] == "foundation" else _names(cells[0])
        allowed = set() if cells[-1] == "nothing" else _names(cells[-1])
        for unit in units:  # a unit may always import itself: the table lists it only for the glue modules' row
            assert allowed - {unit} == LAYERS[unit] - FOUNDATION - {unit}, unit
            seen.add(unit)
    assert seen == set(LAYERS)


def _paths() -> set[str]:
    tokens = set(re.findall(r"`([^`\s]+)`", TEXT))
    return {t for t in tokens if not t.startswith(('"', "[")) and ":" not in t
            and ("/" in t or re.search(r"\.(py|toml|md|xml)$", t))}


def test_every_file_and_folder_the_page_names_exists():
    paths = _paths()
    assert len(paths) > 40  # the scan sees the page's paths
    missing = []
    for token in sorted(paths):
        parts = token.split("/")
        fixed = "/".join(parts[:next((i for i, part in enumerate(parts) if "<" in part), len(parts))])
        if not (ROOT / fixed).exists():  # a template, planners/<name>.py: its folder exists
            missing.append(token)
    assert not missing, f"docs/architecture.md names what is not in the tree: {missing}"


def _defined_names(path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, (ast.Assign, ast.AnnAssign)):
            targets = node.targets if isinstance(node, ast.Assign) else [node.target]
            names.update(t.id for t in targets if isinstance(t, ast.Name))
    return names


def test_every_name_the_page_points_into_a_file_is_defined_there():
    pointers = re.findall(r"`([\w/]+\.py)`'s `(\w+)`", TEXT)
    assert len(pointers) >= 8
    missing = [f"{path}'s {name}" for path, name in pointers if name not in _defined_names(ROOT / path)]
    assert not missing, missing


def test_every_dotted_project_name_the_page_mentions_exists():
    dotted = {t for t in re.findall(r"`([\w.]+)`", TEXT) if t.count(".") >= 1 and t.split(".")[0] in PACKAGES
              and not re.search(r"\.(py|toml|md)$", t)}
    assert dotted  # e.g. pipeline.flyability.limits.judging_limits
    missing = []
    for name in sorted(dotted):
        parts = name.split(".")
        for cut in range(len(parts), 0, -1):  # the longest importable prefix, then attributes
            try:
                value = importlib.import_module(".".join(parts[:cut]))
            except ImportError:
                continue
            try:
                for attribute in parts[cut:]:
                    value = getattr(value, attribute)
            except AttributeError:
                missing.append(name)
            break
        else:
            missing.append(name)
    assert not missing, missing
