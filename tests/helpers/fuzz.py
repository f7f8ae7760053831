"""Generated inputs for the fuzz tests and ``tests/fuzz/run.py``: mutated scenario, batch, flight-log and path.json files.

Every generator takes a :class:`numpy.random.Generator` (the hypothesis tests draw its seed, the
script counts through seeds) and starts from a valid file, then applies one to three mutations: a
value replaced by one of :data:`NASTY_VALUES` (extremes, wrong types, names that are not names), a
key deleted or added, a list emptied or multiplied, or the text itself cut, spliced or garbled.
"""

from __future__ import annotations

import copy
import json
import math
import tomllib
from pathlib import Path

import numpy as np

from pipeline.config.scenario import builtin_names

SCENARIO_DIR = Path(__file__).resolve().parents[2] / "pipeline" / "config" / "scenarios"

NASTY_VALUES = (
    0, 1, -1, 3, 2**63 - 1, -(2**63), 2**64, 10**400, -(10**400), 10**9, 10**6, 100_000_000, 20_000,
    0.0, -0.0, 1e308, -1e308, 1e-300, 5e-324, 1e18, 1e6, -1e6, 0.5, 99.999, math.nan, math.inf, -math.inf,
    True, False, "", " ", "x" * 300, "a" * 5000, "os:system", "json:JSONDecoder", "math:pi", "no_such_mod:Thing",
    "../../etc/passwd", "package:jacksboro", "package:nowhere", "dem.asc", "ipso", "nmpc", "c172p", "severe",
    "\u0661\u0662", "null\x00byte", "é", [], [0.0], [1.0, 2.0], [1e308, 1e308], [1.0, 2.0, 3.0, 4.0], [[[]]], ["a", "a"],
    {}, {"x": 1}, {"swarm_size": 10**9}, {"iterations": 10**9}, {"a": [[[[[[[[1]]]]]]]]},
)


def nasty(rng: np.random.Generator):
    # A copy: a mutation that puts the shared ``{}`` into a document and later adds to it would grow the
    # module's own value across examples, until a document contained itself.
    return copy.deepcopy(NASTY_VALUES[int(rng.integers(len(NASTY_VALUES)))])


# ------------------------------------------------------------------------------------------ TOML


def _toml_key(key: str) -> str:
    bare = key and all(c.isalnum() or c in "-_" for c in key) and key.isascii()
    return key if bare else json.dumps(key)


def toml_value(value) -> str:
    """A value as TOML (inline tables and arrays); nan and inf as TOML writes them."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)  # JSON's escapes are TOML basic-string escapes
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{ " + ", ".join(f"{_toml_key(k)} = {toml_value(v)}" for k, v in value.items()) + " }"
    raise TypeError(type(value))


def toml_text(data: dict) -> str:
    """A document: top-level scalars first, then one ``[table]`` per top-level table."""
    lines = [f"{_toml_key(k)} = {toml_value(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for key, table in data.items():
        if isinstance(table, dict):
            lines.append(f"[{_toml_key(key)}]")
            lines.extend(f"{_toml_key(k)} = {toml_value(v)}" for k, v in table.items())
    return "\n".join(lines) + "\n"


# ------------------------------------------------------------------------------------------ mutations


def _containers(data, path=()):
    """Every (path, container) of a nested dict/list document."""
    yield path, data
    items = data.items() if isinstance(data, dict) else enumerate(data) if isinstance(data, list) else ()
    for key, value in items:
        if isinstance(value, (dict, list)):
            yield from _containers(value, (*path, key))


def mutate_document(data, rng: np.random.Generator, value=None):
    """One structural mutation of a parsed document (in place); ``value`` replaces a random one if given."""
    value = copy.deepcopy(value)  # never the same list twice (a list appended to itself)
    containers = list(_containers(data))
    _, container = containers[int(rng.integers(len(containers)))]
    keys = list(container) if isinstance(container, dict) else list(range(len(container)))
    action = int(rng.integers(6))
    if not keys or action == 0:  # add a key or an item
        if isinstance(container, dict):
            container[("extra", "swarm_sise", "ceiling", "size_m")[int(rng.integers(4))]] = nasty(rng) if value is None else value
        else:
            container.append(nasty(rng) if value is None else value)
        return data
    key = keys[int(rng.integers(len(keys)))]
    number = isinstance(container[key], (int, float)) and not isinstance(container[key], bool)
    if number and value is None and rng.random() < 0.6:  # a mild change, often still valid
        tenths = int(rng.choice([5, 9, 11, 20, 100]))  # x 0.5 ... x 10; integers exactly (a huge int overflows a float)
        container[key] = max(container[key] * tenths // 10, 0) if isinstance(container[key], int) else container[key] * tenths / 10
        return data
    if action == 1:
        del container[key]
    elif action == 2 and isinstance(container[key], list):  # a list multiplied (many peaks, long vectors)
        container[key] = container[key] * int(rng.choice([0, 2, 300, 20_000]))
    elif action == 3 and isinstance(container[key], (int, float)) and not isinstance(container[key], bool):
        container[key] = container[key] * float(rng.choice([-1.0, 1e-300, 1e300, 10.0, 0.0]))
    else:
        container[key] = nasty(rng) if value is None else value
    return data


def mutate_text(text: str, rng: np.random.Generator) -> str:
    """A text mutation: cut, spliced, a line repeated, garbage inserted, or deeply nested brackets."""
    n = max(len(text), 1)
    a, b = sorted(int(v) for v in rng.integers(0, n, size=2))
    action = int(rng.integers(5))
    if action == 0:
        return text[:a]
    if action == 1:
        return text[:a] + text[b:]
    if action == 2:
        lines = text.split("\n")
        i = int(rng.integers(len(lines)))
        return "\n".join(lines[: i + 1] + lines[i:])
    if action == 3:
        junk = "".join(rng.choice(list("[]{}=,\"'#\n\\.0123456789e+-_ x\u0661\u00e9\t"), size=int(rng.integers(1, 12))))
        if rng.random() < 0.2:  # a number of 400 or 5000 digits (beyond float range; beyond int()'s own limit)
            junk = "9" * int(rng.choice([400, 5000]))
        return text[:a] + junk + text[a:]
    depth = int(rng.choice([20, 500, 5000]))
    return text + f"\ndeep = {'[' * depth}{']' * depth}\n"


def builtin_documents() -> dict[str, dict]:
    return {name: tomllib.loads((SCENARIO_DIR / f"{name}.toml").read_text()) for name in builtin_names()}


def scenario_text(rng: np.random.Generator, documents: dict[str, dict], value=None) -> str:
    """A built-in scenario with one to three mutations (document or text)."""
    names = sorted(documents)
    data = json.loads(json.dumps(documents[names[int(rng.integers(len(names)))]]))
    for _ in range(int(rng.choice([1, 1, 1, 2, 3]))):
        data = mutate_document(data, rng, value)
    try:
        text = toml_text(data)
    except TypeError:  # a mutation made a top-level value unprintable by this writer: keep the text route
        text = toml_text(documents[names[0]])
    return mutate_text(text, rng) if rng.random() < 0.15 else text


# ------------------------------------------------------------------------------------------ batch files


BATCH = {"batch": {"description": "fuzz", "root_seed": 1, "scenarios": ["paper"], "planners": ["cpso"], "seeds": 1,
                   "controllers": ["l1"], "aircraft": ["aerosonde"],
                   "winds": [{"name": "calm", "speed_mps": 0.0, "from_deg": 270.0, "turbulence": "none"}]}}


def batch_text(rng: np.random.Generator, value=None) -> str:
    data = json.loads(json.dumps(BATCH))
    for _ in range(int(rng.integers(1, 4))):
        data = mutate_document(data, rng, value)
    try:
        text = toml_text(data)
    except TypeError:
        text = toml_text(BATCH)
    return mutate_text(text, rng) if rng.random() < 0.25 else text


# ------------------------------------------------------------------------------------------ flight logs

LOG_COLUMNS = ("t_s", "x_m", "y_m", "z_m", "vx_mps", "vy_mps", "vz_mps", "terrain_m", "cross_track_m")
LOG_TOKENS = ("1_000", "\u0661\u0662", "\uff11", "nan", "inf", "-inf", "1e400", "1e308", "-1e308", "5e-324", "0x1p3", "", " ",
              "1e", "1.2.3", "+-1", '"', '"1"', "abc", "1e7", "1e300", "-0", "1,2", "\x00")


def flight_log_rows(terrain, n: int = 60) -> np.ndarray:
    """A straight level flight at 20 m/s, 20 Hz, over ``terrain`` (the log's terrain_m is the terrain's)."""
    t = 0.05 * np.arange(n)
    x, y, z = 150.0 + 20.0 * t, 200.0 + 0.0 * t, 150.0 + 0.0 * t
    return np.column_stack([t, x, y, z, 20.0 + 0 * t, 0 * t, 0 * t, terrain.height(x, y), 0 * t])


def flight_log_text(rng: np.random.Generator, rows: np.ndarray, token: str | None = None) -> str:
    """A valid log (``rows`` of :data:`LOG_COLUMNS`) with one to three mutations of cells, rows, columns or text."""
    header = list(LOG_COLUMNS)
    cells = [[f"{v:.10g}" for v in row] for row in rows]
    for _ in range(int(rng.integers(1, 4))):
        action = int(rng.integers(10))
        r, c = int(rng.integers(len(cells))) if cells else 0, int(rng.integers(len(header)))
        if action == 9 and cells and c < len(cells[r]):  # a mild change of a cell, often still valid
            try:
                cells[r][c] = f"{float(cells[r][c]) * (1.0 + 0.01 * float(rng.standard_normal())) + 0.001:.10g}"
            except ValueError:
                pass
        elif action <= 1 and cells:  # a cell replaced by a token
            cells[r][c % len(cells[r])] = token if token is not None else LOG_TOKENS[int(rng.integers(len(LOG_TOKENS)))]
        elif action == 2 and cells:  # a spike or a time jump
            cells[r][c % len(cells[r])] = f"{float(rng.choice([1e3, 1e7, -5e3, 1e300, 1e-9])):.10g}"
        elif action == 3:  # rows cut
            cells = cells[: int(rng.choice([0, 1, 2, 3]))]
        elif action == 4 and len(header) > 1:  # a column repeated (its copy differs) or dropped
            if rng.random() < 0.5:
                header.append(header[c])
                for row in cells:
                    row.append("7.5")
            else:
                del header[c]
                for row in cells:
                    if c < len(row):
                        del row[c]
        elif action == 5 and cells:  # rows shuffled
            order = rng.permutation(len(cells))
            cells = [cells[i] for i in order]
        elif action == 6 and cells:  # a short or long row
            cells[r] = cells[r][: int(rng.integers(len(cells[r]) + 1))] if rng.random() < 0.5 else cells[r] + ["1"]
        elif action == 7 and cells:  # times in another unit (ms)
            for row in cells:
                if row and row[0].replace(".", "").isdigit():
                    row[0] = f"{float(row[0]) * 1000:.10g}"
        else:  # comments and blank lines
            cells.insert(r, ["# a comment"])
    text = ",".join(header) + "\n" + "\n".join(",".join(row) for row in cells) + "\n"
    return mutate_text(text, rng) if rng.random() < 0.15 else text


# ------------------------------------------------------------------------------------------ path.json


def path_payload(samples: np.ndarray) -> dict:
    return {"schema_version": 1, "scenario": "uav_hills", "planner": "cpso", "seed": 0, "evaluations": 10,
            "fitness": {"total": 1.0, "length": 1.0, "curvature": 0.0, "climb": 0.0, "collision": 0.0},
            "waypoints_m": samples[[0, len(samples) // 2, -1]].tolist(), "samples_m": samples.tolist(),
            "history": {"evaluations": [10], "best": [1.0]}}


def path_json_text(rng: np.random.Generator, payload: dict, value=None) -> str:
    data = json.loads(json.dumps(payload))
    for _ in range(int(rng.integers(1, 4))):
        data = mutate_document(data, rng, value)
    text = json.dumps(data)  # nan and inf as JSON's NaN / Infinity, which Python's json accepts
    return mutate_text(text, rng) if rng.random() < 0.2 else text
