"""Batch files: a set of scenarios and a matrix of planners, controllers, aircraft, winds and seeds.

A batch file is TOML with one ``[batch]`` table::

    [batch]
    description = "what this batch is for"   # optional
    root_seed = 2026                          # optional, default 0
    scenarios = ["open_plains", "my_ridge.toml"]  # built-in names or files relative to this file
    planners = ["ipso", "cpso", "abc", "afsa"]     # optional; default: each scenario's own
    seeds = 2                                 # repetitions per combination, default 1
    controllers = ["nmpc", "l1"]              # optional; default: each scenario's own
    aircraft = ["aerosonde"]                  # optional; default: each scenario's own
    winds = [ { name = "calm", speed_mps = 0.0, from_deg = 270.0, turbulence = "none" } ]  # optional

The table is read by the one settings engine (:mod:`pipeline.config.settings`): every problem of
the file at once, the same coercion rules as scenario files, and the same defaults (a wind's
``from_deg`` is 270 in both). Names are checked against :mod:`pipeline.registry` and every
scenario is loaded when the jobs are expanded (:mod:`pipeline.batch.jobs`), before any job starts.
"""

from __future__ import annotations

import dataclasses
import os
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pipeline import registry
from pipeline.config import bounds
from pipeline.config.scenario import DEFAULT_WIND_FROM_DEG, config_error, read_toml
from pipeline.config.settings import Field, Reader
from pipeline.errors import ConfigError
from pipeline.inputs import read_regular_bytes

DEFAULT_SUITE = Path(__file__).with_name("suites") / "default.toml"

_LABEL = re.compile(r"^[a-z0-9_]+$")


@dataclass(frozen=True)
class WindCase:
    """A steady wind and a turbulence level, named for output folders (``from_deg``: meteorological)."""

    name: str
    speed_mps: float
    from_deg: float
    turbulence: str

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class BatchConfig:
    """A validated batch: scenario references and the matrix. ``None`` = each scenario's own value."""

    source: str
    description: str
    root_seed: int
    scenarios: tuple[str, ...]  # absolute file paths or built-in names
    planners: tuple[str, ...] | None
    seeds: int
    controllers: tuple[str, ...] | None
    aircraft: tuple[str, ...] | None
    winds: tuple[WindCase, ...] | None
    refine: str | None = None  # "nlp" | "none" for every job; None: each scenario's [planner] refine

    def replace(self, **changes) -> BatchConfig:
        return dataclasses.replace(self, **changes)


# ----------------------------------------------------------------------------------- loading


def load_batch(path: str | Path) -> BatchConfig:
    """Read and validate a batch file. Raises :class:`ConfigError` naming the file and key."""
    file = Path(path)
    source = str(file)
    if not os.path.exists(file):  # False for a name too long (Path.exists raised)
        raise ConfigError("batch file not found", file=source)
    data = read_toml(file, label=source)
    unknown = sorted(set(data) - {"batch"})
    if unknown:
        raise ConfigError(f"unknown top-level key '{unknown[0]}' (a batch file has one [batch] table)", file=source, key=unknown[0])
    table = data.get("batch")
    if not isinstance(table, dict):
        raise ConfigError("missing [batch] table", file=source, key="batch")
    return parse_batch(table, source=source, base_dir=file.resolve().parent)


def is_batch_file(path: str | Path) -> bool:
    """True when ``path`` is a TOML file with a top-level ``[batch]`` table (else: a scenario)."""
    try:  # a FIFO, a device or a file too large is not a batch file: loading it as a scenario then says why
        data = tomllib.loads(read_regular_bytes(path, max_bytes=bounds.MAX_FILE_BYTES).decode("utf-8"))
    except (ConfigError, ValueError, RecursionError, MemoryError):  # ValueError: not UTF-8, not TOML, a 5000-digit integer
        return False
    return isinstance(data.get("batch"), dict)


def _names_check(plugins: bool):
    """Batch names are labels [a-z0-9_] (they name folders), or plug-in references where allowed."""
    expected = "lower-case names [a-z0-9_]" + (" or 'package.module:Name'" if plugins else "")

    def check(names) -> str | None:
        bad = [n for n in names if not (_label_problem(n) is None or (plugins and registry.is_plugin(n) and len(n) <= bounds.MAX_PLUGIN_CHARS))]
        return f"bad name {_shown(bad[0])} (expected {expected}, at most {bounds.MAX_NAME_CHARS} characters)" if bad else None

    return check


def _shown(name: str) -> str:
    return repr(name if len(name) <= 40 else name[:37] + "...")


def _label_problem(name: str) -> str | None:
    """None for a folder-safe label of at most :data:`bounds.MAX_NAME_CHARS` characters."""
    if _LABEL.match(name) and len(name) <= bounds.MAX_NAME_CHARS:
        return None
    return f"expected a name [a-z0-9_] of at most {bounds.MAX_NAME_CHARS} characters, got {_shown(name)}"


def _unique_wind_names(winds) -> str | None:
    names = [w["name"] for w in winds]
    return None if len(set(names)) == len(names) else "names must be unique"


def _scenario_refs(refs) -> str | None:
    if len(refs) > bounds.MAX_BATCH_SCENARIOS:
        return f"expected at most {bounds.MAX_BATCH_SCENARIOS} scenarios, got {len(refs)}"
    long = [r for r in refs if len(r) > 4096]  # PATH_MAX
    return f"a scenario reference of {len(long[0])} characters is no file name" if long else None


WIND_SPEC = {
    "name": Field("string", check=_label_problem),
    "speed_mps": Field("number", default=0.0, low=0.0, high=bounds.MAX_WIND_MPS),
    "from_deg": Field("number", default=DEFAULT_WIND_FROM_DEG, low=-360.0, high=360.0),  # the scenario files' default too
    "turbulence": Field("string", default="none", check=lambda v: registry.check_name("turbulence", v)),
}
BATCH_SPEC = {
    "description": Field("string", default="", max_length=bounds.MAX_DESCRIPTION_CHARS),
    "root_seed": Field("integer", default=0, low=0, high=bounds.MAX_SEED),
    "scenarios": Field("strings", min_length=1, check=_scenario_refs),
    "planners": Field("strings", default=None, min_length=1, check=_names_check(plugins=True)),
    "seeds": Field("integer", default=1, low=1, high=bounds.MAX_SEEDS),
    "controllers": Field("strings", default=None, min_length=1, check=_names_check(plugins=True)),
    "aircraft": Field("strings", default=None, min_length=1, check=_names_check(plugins=False)),
    "winds": Field("tables", default=None, min_length=1, spec=WIND_SPEC, check=_unique_wind_names),
    "refine": Field("string", default=None, choices=registry.REFINEMENTS),
}


def parse_batch(table: dict, *, source: str, base_dir: Path) -> BatchConfig:
    """Validate the ``[batch]`` table ``table`` of the file ``source``; every problem at once."""
    reader = Reader()
    values = reader.table(table, BATCH_SPEC, "batch")
    if reader.problems:
        raise config_error(source, reader.problems)
    winds = values["winds"]
    return BatchConfig(
        source=source,
        description=values["description"],
        root_seed=values["root_seed"],
        scenarios=tuple(resolve_scenario_ref(ref, base_dir) for ref in values["scenarios"]),
        planners=values["planners"],
        seeds=values["seeds"],
        controllers=values["controllers"],
        aircraft=values["aircraft"],
        winds=None if winds is None else tuple(WindCase(**w) for w in winds),
        refine=values["refine"],
    )


def scenario_batch(refs: list[str], *, source: str = "command line", root_seed: int = 0) -> BatchConfig:
    """A batch of the given scenario files or built-in names with each scenario's own settings."""
    if not refs:
        raise ConfigError("no scenario given", file=source)
    return BatchConfig(
        source=source,
        description="",
        root_seed=root_seed,
        scenarios=tuple(resolve_scenario_ref(ref, Path.cwd()) for ref in refs),
        planners=None,
        seeds=1,
        controllers=None,
        aircraft=None,
        winds=None,
    )


def default_suite() -> BatchConfig:
    """The built-in suite (``pipeline/config/suites/default.toml``): what ``flightworthy batch`` runs by default."""
    return load_batch(DEFAULT_SUITE)


def resolve_scenario_ref(ref: str, base_dir: Path) -> str:
    """A file reference (ends in .toml or has a path separator) becomes absolute; else a built-in name."""
    if ref.endswith(".toml") or "/" in ref or "\\" in ref:
        path = Path(ref)
        return str(path if path.is_absolute() else (base_dir / path).resolve())
    return ref
