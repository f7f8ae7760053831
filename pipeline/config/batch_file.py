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
    turbulence_seeds = 10                     # optional, default 1: flights of each plan in turbulence
    min_p_flyable = 0.9                       # optional, default 1: the P(FLYABLE) a plan needs to be FLYABLE

The table is read by the one settings engine (:mod:`flightworthy.settings`): every problem of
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

from flightworthy.plugins import is_plugin
from flightworthy.settings import Field, Reader, did_you_mean
from pipeline import registry
from pipeline.config import bounds
from pipeline.config.scenario import DEFAULT_WIND_FROM_DEG, config_error, read_toml
from pipeline.errors import ConfigError
from pipeline.inputs import read_regular_bytes

SUITES_DIR = Path(__file__).with_name("suites")
DEFAULT_SUITE = SUITES_DIR / "default.toml"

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
class MonteCarlo:
    """Each plan flown ``flights`` times with independent turbulence seeds, FLYABLE when at least
    ``min_p_flyable`` of them are (docs/batch.md, "Flyability as a probability")."""

    flights: int
    min_p_flyable: float = 1.0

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
    turbulence_seeds: int = 1  # flights of each plan; 1: one flight, as always
    min_p_flyable: float = 1.0

    @property
    def monte_carlo(self) -> MonteCarlo | None:
        """The jobs' Monte Carlo flights, or None for one flight per plan."""
        return monte_carlo_of(self.turbulence_seeds, self.min_p_flyable)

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
        bad = [n for n in names if not (_label_problem(n) is None or (plugins and is_plugin(n) and len(n) <= bounds.MAX_PLUGIN_CHARS))]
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
    "turbulence_seeds": Field("integer", default=1, low=1, high=bounds.MAX_TURBULENCE_SEEDS),
    "min_p_flyable": Field("number", default=1.0, low=0.0, open_low=True, high=1.0),
}
# the command-line options that set these keys (``fly`` and ``batch``), read through the same fields
MONTE_CARLO_OPTIONS = {"turbulence_seeds": "--monte-carlo", "min_p_flyable": "--min-p-flyable"}


def monte_carlo_of(turbulence_seeds: int, min_p_flyable: float) -> MonteCarlo | None:
    """The Monte Carlo flights of N seeds, None for one (a plan flown once is judged as it always was)."""
    return None if turbulence_seeds == 1 else MonteCarlo(turbulence_seeds, min_p_flyable)


def monte_carlo_options(turbulence_seeds, min_p_flyable) -> dict[str, Any]:
    """``--monte-carlo N`` and ``--min-p-flyable P`` (None: not given) through the ``[batch]`` keys' own
    fields: ``{key: value}`` of those given; a ConfigError naming the option otherwise (exit 2)."""
    reader, values, problems = Reader(), {}, []
    for key, given in (("turbulence_seeds", turbulence_seeds), ("min_p_flyable", min_p_flyable)):
        if given is None:
            continue
        seen = len(reader.problems)
        value = reader.value(given, BATCH_SPEC[key], "", key)
        if len(reader.problems) == seen:
            values[key] = value
        else:
            problems += [(MONTE_CARLO_OPTIONS[key], f"{MONTE_CARLO_OPTIONS[key]}: {p.message}") for p in reader.problems[seen:]]
    if problems:
        raise ConfigError(problems[0][1], key=problems[0][0].lstrip("-"), problems=[text for _, text in problems])
    return values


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
        turbulence_seeds=values["turbulence_seeds"],
        min_p_flyable=float(values["min_p_flyable"]),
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


def suite_names() -> list[str]:
    """The built-in suites (``pipeline/config/suites/<name>.toml``): ``default``, ``hard``."""
    return sorted(path.stem for path in SUITES_DIR.glob("*.toml"))


def load_suite(name: str) -> tuple[BatchConfig, tuple[str, ...]]:
    """A built-in suite by name, without the planners whose optional extra is not installed.

    Returns the batch and the planners left out (a suite names every planner, the OMPL reference
    included; a user's batch file that names a missing extra is an error instead)."""
    names = suite_names()
    if name not in names:
        raise ConfigError(f"--suite: unknown suite {name!r} ({did_you_mean(name, names)}built-in: {', '.join(names)})", key="suite")
    config = load_batch(SUITES_DIR / f"{name}.toml")
    if config.planners is None:
        return config, ()
    missing = tuple(p for p in config.planners if not registry.planner_available(p))
    kept = tuple(p for p in config.planners if p not in missing)
    return config.replace(planners=kept), missing


def resolve_scenario_ref(ref: str, base_dir: Path) -> str:
    """A file reference (ends in .toml or has a path separator) becomes absolute; else a built-in name."""
    if ref.endswith(".toml") or "/" in ref or "\\" in ref:
        path = Path(ref)
        return str(path if path.is_absolute() else (base_dir / path).resolve())
    return ref
