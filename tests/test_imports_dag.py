"""The packages import each other as a DAG (DESIGN §2), checked by parsing every module's imports.

planners and aircraft import no sibling package; flight imports only aircraft among the siblings;
pipeline may import all of them.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("planners", "aircraft", "flight", "pipeline")
ALLOWED = {
    "planners": set(),
    "aircraft": set(),
    "flight": {"aircraft"},
    "pipeline": {"planners", "aircraft", "flight"},
}


def imported_packages(path: Path, package: str) -> set[str]:
    """Top-level project packages imported anywhere in a module (also inside functions)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:  # relative: cannot reach above its own top-level package
                continue
            if node.module:
                found.add(node.module.split(".")[0])
    return (found & set(PACKAGES)) - {package}


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def test_every_package_exists_and_has_modules():
    for package in PACKAGES:
        assert (ROOT / package / "__init__.py").is_file(), package


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_follow_the_dag(package):
    bad = {}
    for path in _modules(package):
        extra = imported_packages(path, package) - ALLOWED[package]
        if extra:
            bad[str(path.relative_to(ROOT))] = sorted(extra)
    assert not bad, f"imports outside the DAG: {bad}"


def test_the_checker_itself_sees_imports(tmp_path):
    # the parser must find plain, from- and function-local imports, else the test above cannot fail
    module = tmp_path / "m.py"
    module.write_text("import numpy\nfrom pipeline.io import write_json_atomic\ndef f():\n    import aircraft.types\n")
    assert imported_packages(module, "planners") == {"pipeline", "aircraft"}
