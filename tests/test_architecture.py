"""The packages import each other as a DAG (README, "Architecture"), checked by parsing every module's imports.

The ground floor ``flightworthy`` (settings engine, geodesy, the wind triangle, read-only arrays, protocols) imports
nothing of the project, and every package may import it. Above it: planners and aircraft import no
sibling; flight imports only aircraft; pipeline may import all of them. Nothing reaches upwards.
The face, ``flightworthy.api`` and ``flightworthy.__main__`` (the public API and ``python -m
flightworthy``), sits on top: it may import anything and nothing imports it but
``flightworthy/__init__.py``, and that only when a name of the API is first used.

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
FLOOR = "flightworthy"
FACE = {"flightworthy/api.py": "flightworthy.api", "flightworthy/__main__.py": "flightworthy.__main__"}
PACKAGES = (FLOOR, "planners", "aircraft", "flight", "pipeline")
ALLOWED = {
    FLOOR: set(),
    "planners": {FLOOR},
    "aircraft": {FLOOR},
    "flight": {FLOOR, "aircraft"},
    "pipeline": {FLOOR, "planners", "aircraft", "flight"},
}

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
    "export": FOUNDATION | {"config", "flyability"},
    "batch": FOUNDATION | GLUE | {"config", "flyability", "plots", "reproduce"},
    "cli": FOUNDATION | GLUE | {"config", "flyability", "plots", "reproduce", "batch", "export"},
}


def imported_modules(path: Path) -> set[str]:
    """Absolute dotted names imported anywhere in a module (also inside functions).

    ``from a.b import c`` gives ``a.b`` and ``a.b.c``.
    """
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
            found.add(node.module)
    return found


def relative_imports(path: Path) -> int:
    """How many relative imports a module has: the layer rules read absolute names, so none are allowed."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    return sum(isinstance(node, ast.ImportFrom) and node.level > 0 for node in ast.walk(tree))


def imported_packages(path: Path, package: str) -> set[str]:
    """Top-level project packages imported anywhere in a module."""
    return ({m.split(".")[0] for m in imported_modules(path)} & set(PACKAGES)) - {package}


def _unit(path: Path) -> str:
    """The pipeline unit a module belongs to: its sub-package, or its own name at the top level."""
    parts = path.relative_to(ROOT / "pipeline").parts
    return parts[0] if len(parts) > 1 else path.stem


def _pipeline_units(path: Path) -> set[str]:
    units = set()
    for module in imported_modules(path):
        parts = module.split(".")
        if parts[0] == "pipeline" and len(parts) > 1 and (ROOT / "pipeline" / parts[1]).exists() or (
            parts[0] == "pipeline" and len(parts) > 1 and (ROOT / "pipeline" / f"{parts[1]}.py").exists()
        ):
            units.add(parts[1])
    return units


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def _is_face(path: Path) -> bool:
    return str(path.relative_to(ROOT)) in FACE


def _floor_modules() -> list[Path]:
    return [p for p in _modules(FLOOR) if not _is_face(p)]


def _top_level_imports(path: Path) -> set[str]:
    """The names imported by a module's own statements at import time (not inside a function or class)."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = set()
    for node in tree.body:
        for inner in ast.walk(node) if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) else ():
            if isinstance(inner, ast.Import):
                found.update(alias.name for alias in inner.names)
            elif isinstance(inner, ast.ImportFrom) and inner.module:
                found.add(inner.module)
    return found


def module_name(path: Path, root: Path = ROOT) -> str:
    """The dotted name of a project module (``pipeline/batch/__init__.py`` -> ``pipeline.batch``)."""
    parts = path.relative_to(root).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(paths: list[Path] | None = None, root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> the project modules it imports, anywhere in it (also inside functions).

    ``import a.b`` points at ``a.b``; ``from a import b`` at the module ``a.b`` when there is one,
    else at ``a`` (``b`` is a name defined in ``a``).
    """
    paths = paths if paths is not None else [p for package in PACKAGES for p in _modules(package)]
    modules = {module_name(p, root): p for p in paths}
    graph = {}
    for name, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        targets = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                targets.update(f"{node.module}.{a.name}" if f"{node.module}.{a.name}" in modules else node.module for a in node.names)
        graph[name] = {t for t in targets if t in modules} - {name}
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import cycles: every strongly connected component of more than one module (Tarjan), sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []
    for root in sorted(graph):
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = len(index)
        stack.append(root)
        on_stack.add(root)
        while work:
            node, successors = work[-1]
            child = next(successors, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = len(index)
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.get(child, ())))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                if len(component) > 1:
                    found.append(sorted(component))
    return sorted(found)


def test_every_package_exists_and_has_modules():
    for package in PACKAGES:
        assert (ROOT / package / "__init__.py").is_file(), package


@pytest.mark.parametrize("package", PACKAGES)
def test_imports_follow_the_dag(package):
    bad = {}
    for path in _modules(package):
        if _is_face(path):  # the public API: above every package (test_the_face_is_imported_by_nobody)
            continue
        extra = imported_packages(path, package) - ALLOWED[package]
        if extra:
            bad[str(path.relative_to(ROOT))] = sorted(extra)
    assert not bad, f"imports outside the DAG: {bad}"


def test_no_import_cycles_between_modules():
    graph = import_graph()
    assert len(graph) > 100 and graph["pipeline.flyability.verdict"] >= {"pipeline.flyability.checker", "pipeline.flyability.kinds"}
    found = cycles(graph)
    assert not found, "import cycles (each a set of modules that import each other, counting imports inside functions): " + "; ".join(
        " <-> ".join(cycle) for cycle in found)


def test_the_cycle_finder_finds_cycles(tmp_path):
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": set()}) == [["a", "b", "c"]]
    assert cycles({"a": {"b"}, "b": {"a"}, "c": {"d"}, "d": {"c"}}) == [["a", "b"], ["c", "d"]]
    assert cycles({"a": {"b"}, "b": set()}) == []
    package = tmp_path / "pkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "x.py").write_text("def f():\n    from pkg import y\n")  # a function-level import counts
    (package / "y.py").write_text("from pkg.x import f\nimport pkg\n")
    graph = import_graph(sorted(package.glob("*.py")), tmp_path)
    assert graph == {"pkg": set(), "pkg.x": {"pkg.y"}, "pkg.y": {"pkg.x", "pkg"}}
    assert cycles(graph) == [["pkg.x", "pkg.y"]]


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


def test_the_ground_floor_imports_nothing_from_the_project():
    modules = _floor_modules()
    assert {p.name for p in modules} >= {"__init__.py", "settings.py", "geodesy.py", "arrays.py", "protocols.py"}
    init = ROOT / FLOOR / "__init__.py"
    floor = {module_name(p) for p in modules}
    bad = {}
    for path in modules:
        # __init__ may name the face, lazily: its __getattr__ imports flightworthy.api on first use
        allowed = set(FACE.values()) if path == init else set()
        project = {m for m in imported_modules(path) if m.split(".")[0] in PACKAGES and not (  # floor modules may use each other
            m not in FACE.values() and (m in floor or m.rpartition(".")[0] in floor))} - allowed
        if project:
            bad[str(path.relative_to(ROOT))] = sorted(project)
    assert not bad, f"the ground floor imports the project: {bad}"
    assert not {m for m in _top_level_imports(init) if m.split(".")[0] in PACKAGES}, "flightworthy/__init__.py must import the API lazily"


def test_the_face_is_imported_by_nobody():
    face = set(FACE.values())
    importers = sorted(
        str(p.relative_to(ROOT)) for package in PACKAGES for p in _modules(package)
        if p != ROOT / FLOOR / "__init__.py" and not _is_face(p) and imported_modules(p) & face
    )
    assert not importers, f"project modules import the public API: {importers}"
    assert all((ROOT / path).is_file() for path in FACE)


def frozen_writes_outside_post_init(path: Path) -> list[int]:
    """Lines of ``object.__setattr__`` calls whose innermost enclosing function is not ``__post_init__``."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    lines = []

    def visit(node, function: str | None) -> None:
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                visit(child, child.name)
                continue
            if (isinstance(child, ast.Call) and isinstance(child.func, ast.Attribute) and child.func.attr == "__setattr__"
                    and isinstance(child.func.value, ast.Name) and child.func.value.id == "object" and function != "__post_init__"):
                lines.append(child.lineno)
            visit(child, function)

    visit(tree, None)
    return lines


def test_frozen_objects_are_written_only_in_post_init():
    # a frozen dataclass is built whole; a lazily computed member is a functools.cached_property
    found = {str(p.relative_to(ROOT)): n for package in PACKAGES for p in _modules(package) if (n := frozen_writes_outside_post_init(p))}
    assert not found, f"object.__setattr__ outside __post_init__: {found}"


def test_the_frozen_write_finder_finds_them(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("class A:\n    def __post_init__(self):\n        object.__setattr__(self, 'x', 1)\n"
                      "        def inner():\n            object.__setattr__(self, 'y', 2)\n"
                      "    def later(self):\n        object.__setattr__(self, 'z', 3)\n")
    assert frozen_writes_outside_post_init(module) == [5, 7]


def test_the_checker_itself_sees_imports(tmp_path):
    # the parser must find plain, from- and function-local imports, else the tests above cannot fail
    module = tmp_path / "m.py"
    module.write_text("import numpy\nfrom pipeline.io import write_json_atomic\ndef f():\n    import aircraft.types\n"
                      "from flightworthy.settings import Field\nfrom pipeline import batch\n")
    assert imported_packages(module, "planners") == {"pipeline", "aircraft", "flightworthy"}
    pkg = ROOT / "pipeline" / "plots" / "m.py"  # a path inside pipeline/plots for _unit; never written
    assert _unit(pkg) == "plots"
    assert _pipeline_units(module) == {"io", "batch"}  # the ground floor counts for no pipeline layer
    bare = tmp_path / "bare.py"
    bare.write_text("import pipeline\nfrom pipeline.config import scenario\n")
    assert imported_packages(bare, "planners") == {"pipeline"}
    assert _pipeline_units(bare) == {"config"}
    lazy = tmp_path / "lazy.py"
    lazy.write_text("import os\nfrom a import b\ndef f():\n    import pipeline.io\nclass C:\n    import planners\nif True:\n    import flight\n")
    assert _top_level_imports(lazy) == {"os", "a", "flight"}
    relative = tmp_path / "rel.py"
    relative.write_text("from ..flyability import checker\nfrom . import x\n")
    assert relative_imports(relative) == 2
