"""The packages import each other as a DAG (README, "Architecture"), checked by parsing every module's imports.

Between packages: planners and aircraft import no sibling; flight imports only aircraft; pipeline
may import all of them. Library packages may reach into pipeline only through the dependency-free
settings engine ``pipeline.config.settings``.

Inside pipeline: the foundation modules (errors, interrupt, io, inputs, seeds, progress, executors, registry) import no
sub-package; config imports only the foundation; flyability adds config; reproduce adds the
planning glue; plots (the only importer of matplotlib) adds flyability and reproduce; the glue
modules (planning, flying, reporting) add plots; batch everything but cli; cli is imported by nobody.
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
LEAF_FOR_LIBRARIES = "pipeline.config.settings"

FOUNDATION = {"errors", "interrupt", "io", "inputs", "seeds", "progress", "executors", "registry"}
GLUE = {"planning", "flying", "reporting"}
# pipeline unit (sub-package or top-level module) -> the units it may import
LAYERS = {
    **{name: FOUNDATION for name in FOUNDATION},
    "config": FOUNDATION,
    "flyability": FOUNDATION | {"config"},
    "reproduce": FOUNDATION | {"config", "flyability", "planning"},
    "plots": FOUNDATION | {"config", "flyability", "reproduce"},
    **{name: FOUNDATION | GLUE | {"config", "flyability", "plots"} for name in GLUE},
    "export": FOUNDATION | {"flyability"},
    "batch": FOUNDATION | GLUE | {"config", "flyability", "plots", "reproduce"},
    "cli": FOUNDATION | GLUE | {"config", "flyability", "plots", "reproduce", "batch", "export"},
}


def _is_leaf(module: str) -> bool:
    return module == LEAF_FOR_LIBRARIES or module.startswith(LEAF_FOR_LIBRARIES + ".")


def imported_modules(path: Path) -> set[str]:
    """Absolute dotted names imported anywhere in a module (also inside functions).

    ``from a.b import c`` gives ``a.b`` and ``a.b.c``, except that importing the settings leaf
    from its parent (``from pipeline.config import settings``) gives the leaf alone.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            names = {f"{node.module}.{alias.name}" for alias in node.names}
            found.update(names)
            if not all(_is_leaf(name) for name in names):
                found.add(node.module)
    return found


def relative_imports(path: Path) -> int:
    """How many relative imports a module has: the layer rules read absolute names, so none are allowed."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    return sum(isinstance(node, ast.ImportFrom) and node.level > 0 for node in ast.walk(tree))


def imported_packages(path: Path, package: str) -> set[str]:
    """Top-level project packages imported anywhere in a module, the library leaf excepted."""
    modules = {m for m in imported_modules(path) if not _is_leaf(m)}
    return ({m.split(".")[0] for m in modules} & set(PACKAGES)) - {package}


def _unit(path: Path) -> str:
    """The pipeline unit a module belongs to: its sub-package, or its own name at the top level."""
    parts = path.relative_to(ROOT / "pipeline").parts
    return parts[0] if len(parts) > 1 else path.stem


def _pipeline_units(path: Path) -> set[str]:
    units = set()
    for module in imported_modules(path):
        if _is_leaf(module):  # the dependency-free settings engine: every layer may use it
            continue
        parts = module.split(".")
        if parts[0] == "pipeline" and len(parts) > 1 and (ROOT / "pipeline" / parts[1]).exists() or (
            parts[0] == "pipeline" and len(parts) > 1 and (ROOT / "pipeline" / f"{parts[1]}.py").exists()
        ):
            units.add(parts[1])
    return units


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


def test_no_relative_imports():
    found = {str(p.relative_to(ROOT)): n for package in PACKAGES for p in _modules(package) if (n := relative_imports(p))}
    assert not found, f"relative imports (the layer rules need absolute ones): {found}"


def test_every_pipeline_unit_has_a_layer():
    units = {_unit(p) for p in _modules("pipeline") if p.name != "__init__.py" or p.parent != ROOT / "pipeline"}
    assert units <= set(LAYERS), f"pipeline units without a layer rule: {sorted(units - set(LAYERS))}"


def test_pipeline_layers():
    bad = {}
    for path in _modules("pipeline"):
        if path == ROOT / "pipeline" / "__init__.py":
            continue
        unit = _unit(path)
        extra = _pipeline_units(path) - LAYERS[unit] - {unit}
        if extra:
            bad[str(path.relative_to(ROOT))] = sorted(extra)
    assert not bad, f"pipeline imports against the layers: {bad}"


def test_only_plots_import_matplotlib():
    importers = sorted(
        str(p.relative_to(ROOT)) for package in PACKAGES for p in _modules(package)
        if any(m.split(".")[0] == "matplotlib" for m in imported_modules(p)) and _unit_or_none(p) != "plots"
    )
    assert not importers, f"matplotlib imported outside pipeline/plots: {importers}"


def _unit_or_none(path: Path) -> str | None:
    return _unit(path) if path.is_relative_to(ROOT / "pipeline") else None


def test_the_settings_leaf_imports_nothing_from_the_project():
    leaf = ROOT / "pipeline" / "config" / "settings.py"
    assert leaf.is_file()
    assert not imported_packages(leaf, "") & set(PACKAGES)
    assert not any(m.split(".")[0] in PACKAGES for m in imported_modules(leaf))
    # importing the leaf runs these two files first: they must stay empty
    for init in (ROOT / "pipeline" / "__init__.py", ROOT / "pipeline" / "config" / "__init__.py"):
        assert not init.read_text(encoding="utf-8").strip(), init


def test_the_checker_itself_sees_imports(tmp_path):
    # the parser must find plain, from- and function-local imports, else the tests above cannot fail
    module = tmp_path / "m.py"
    module.write_text("import numpy\nfrom pipeline.io import write_json_atomic\ndef f():\n    import aircraft.types\n"
                      "from pipeline.config.settings import Field\nfrom pipeline import batch\n")
    assert imported_packages(module, "planners") == {"pipeline", "aircraft"}
    pkg = ROOT / "pipeline" / "plots" / "m.py"  # a path inside pipeline/plots for _unit; never written
    assert _unit(pkg) == "plots"
    assert _pipeline_units(module) == {"io", "batch"}  # the settings leaf counts for no layer
    leaf_only = tmp_path / "leaf.py"
    leaf_only.write_text("from pipeline.config.settings import Field\nimport pipeline.config.settings\nfrom pipeline.config import settings\n")
    assert imported_packages(leaf_only, "planners") == set()
    bare = tmp_path / "bare.py"
    bare.write_text("import pipeline\nfrom pipeline.config import scenario\n")
    assert imported_packages(bare, "planners") == {"pipeline"}
    assert _pipeline_units(bare) == {"config"}
    relative = tmp_path / "rel.py"
    relative.write_text("from ..flyability import checker\nfrom . import x\n")
    assert relative_imports(relative) == 2
