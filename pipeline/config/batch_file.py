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
    winds = [ { name = "calm", speed_mps = 0.0, from_deg = 0.0, turbulence = "none" } ]  # optional

Everything is validated here, before any job starts: the batch file's keys and types, and every
scenario (loaded with :func:`pipeline.config.scenario.load_scenario`). Expansion gives a deterministic
list of :class:`JobSpec`; each job's seed comes from :func:`pipeline.seeds.derive_seed` over the
root seed and the job's own labels (DESIGN §5), so adding a scenario or a planner never changes the
seeds of the other jobs.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pipeline.errors import ConfigError

BATCH_KEYS = ("description", "root_seed", "scenarios", "planners", "seeds", "controllers", "aircraft", "winds")
WIND_KEYS = ("name", "speed_mps", "from_deg", "turbulence")
TURBULENCE_LEVELS = ("none", "light", "moderate", "severe")
DEFAULT_SUITE = Path(__file__).with_name("suites") / "default.toml"

_LABEL = re.compile(r"^[a-z0-9_]+$")
_PLUGIN = re.compile(r"^[A-Za-z_][\w.]*:[A-Za-z_]\w*$")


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

    def replace(self, **changes) -> "BatchConfig":
        return dataclasses.replace(self, **changes)


# ----------------------------------------------------------------------------------- loading


def load_batch(path: str | Path) -> BatchConfig:
    """Read and validate a batch file. Raises :class:`ConfigError` naming the file and key."""
    file = Path(path)
    source = str(file)
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError("batch file not found", file=source) from None
    except (OSError, UnicodeDecodeError) as error:
        raise ConfigError(f"cannot read the batch file: {error}", file=source) from None
    except tomllib.TOMLDecodeError as error:
        raise ConfigError(f"not valid TOML: {error}", file=source) from None
    unknown = sorted(set(data) - {"batch"})
    if unknown:
        raise ConfigError(f"unknown top-level key '{unknown[0]}' (a batch file has one [batch] table)", file=source, key=unknown[0])
    table = data.get("batch")
    if not isinstance(table, dict):
        raise ConfigError("missing [batch] table", file=source, key="batch")
    return parse_batch(table, source=source, base_dir=file.resolve().parent)


def is_batch_file(path: str | Path) -> bool:
    """True when ``path`` is a TOML file with a top-level ``[batch]`` table (else: a scenario)."""
    try:
        data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        return False
    return isinstance(data.get("batch"), dict)


def parse_batch(table: dict, *, source: str, base_dir: Path) -> BatchConfig:
    """Validate the ``[batch]`` table ``table`` of the file ``source``."""
    unknown = sorted(set(table) - set(BATCH_KEYS))
    if unknown:
        raise ConfigError(f"[batch] unknown key '{unknown[0]}' (allowed: {', '.join(BATCH_KEYS)})", file=source, key=f"batch.{unknown[0]}")
    if "scenarios" not in table:
        raise ConfigError("[batch] missing key 'scenarios' (a list of built-in names or files)", file=source, key="batch.scenarios")
    scenarios = _string_list(table, "scenarios", source, allow_empty=False)
    return BatchConfig(
        source=source,
        description=_string(table, "description", source, default=""),
        root_seed=_int(table, "root_seed", source, default=0, minimum=0),
        scenarios=tuple(resolve_scenario_ref(ref, base_dir) for ref in scenarios),
        planners=_optional_names(table, "planners", source, plugin_ok=True),
        seeds=_int(table, "seeds", source, default=1, minimum=1),
        controllers=_optional_names(table, "controllers", source, plugin_ok=True),
        aircraft=_optional_names(table, "aircraft", source, plugin_ok=False),
        winds=_winds(table, source),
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


# ------------------------------------------------------------------------------- field checks


def _type_error(source: str, key: str, expected: str, value) -> ConfigError:
    return ConfigError(f"[batch] key '{key}' must be {expected}, got {value!r}", file=source, key=f"batch.{key}")


def _string(table, key, source, *, default):
    value = table.get(key, default)
    if not isinstance(value, str):
        raise _type_error(source, key, "a string", value)
    return value


def _int(table, key, source, *, default, minimum):
    value = table.get(key, default)
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise _type_error(source, key, f"an integer >= {minimum}", value)
    return value


def _string_list(table, key, source, *, allow_empty):
    value = table[key]
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise _type_error(source, key, "a list of non-empty strings", value)
    if not value and not allow_empty:
        raise _type_error(source, key, "a non-empty list", value)
    if len(set(value)) != len(value):
        raise _type_error(source, key, "a list without duplicates", value)
    return value


def _optional_names(table, key, source, *, plugin_ok):
    if key not in table:
        return None
    names = _string_list(table, key, source, allow_empty=False)
    for name in names:
        if not (_LABEL.match(name) or (plugin_ok and _PLUGIN.match(name))):
            expected = "lower-case names [a-z0-9_]" + (" or 'package.module:Name'" if plugin_ok else "")
            raise ConfigError(f"[batch] key '{key}': bad name {name!r} (expected {expected})", file=source, key=f"batch.{key}")
    return tuple(names)


def _winds(table, source):
    if "winds" not in table:
        return None
    value = table["winds"]
    if not isinstance(value, list) or not value:
        raise _type_error(source, "winds", "a non-empty list of tables", value)
    cases = tuple(_wind_case(entry, i, source) for i, entry in enumerate(value))
    names = [case.name for case in cases]
    if len(set(names)) != len(names):
        raise ConfigError("[batch] winds: names must be unique", file=source, key="batch.winds")
    return cases


def _wind_case(entry, index, source) -> WindCase:
    key = f"batch.winds[{index}]"
    if not isinstance(entry, dict):
        raise ConfigError(f"[batch] {key[6:]} must be a table {{name, speed_mps, from_deg, turbulence}}", file=source, key=key)
    unknown = sorted(set(entry) - set(WIND_KEYS))
    if unknown:
        raise ConfigError(f"[batch] {key[6:]}: unknown key '{unknown[0]}' (allowed: {', '.join(WIND_KEYS)})", file=source, key=f"{key}.{unknown[0]}")
    name = entry.get("name")
    if not isinstance(name, str) or not _LABEL.match(name):
        raise ConfigError(f"[batch] {key[6:]}.name must be a name [a-z0-9_], got {name!r}", file=source, key=f"{key}.name")
    numbers = {}
    for field_name, default in (("speed_mps", 0.0), ("from_deg", 0.0)):
        number = entry.get(field_name, default)
        if isinstance(number, bool) or not isinstance(number, (int, float)) or not math.isfinite(number):
            raise ConfigError(f"[batch] {key[6:]}.{field_name} must be a number, got {number!r}", file=source, key=f"{key}.{field_name}")
        numbers[field_name] = float(number)
    if numbers["speed_mps"] < 0:
        raise ConfigError(f"[batch] {key[6:]}.speed_mps must be >= 0", file=source, key=f"{key}.speed_mps")
    turbulence = entry.get("turbulence", "none")
    if turbulence not in TURBULENCE_LEVELS:
        raise ConfigError(f"[batch] {key[6:]}.turbulence must be one of {', '.join(TURBULENCE_LEVELS)}, got {turbulence!r}", file=source, key=f"{key}.turbulence")
    return WindCase(name=name, speed_mps=numbers["speed_mps"], from_deg=numbers["from_deg"], turbulence=turbulence)
