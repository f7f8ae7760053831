"""The one settings engine: every mapping (a TOML table, an ``options`` table) becomes frozen settings here.

One set of rules everywhere: a bool is not a number, a float is not an integer (``2.7`` and ``3.0``
are refused where an integer is expected), a string is not a boolean (``"false"`` is refused),
numbers are finite, unknown keys are refused with a did-you-mean, and a ``<name>_deg`` key is
accepted, in degrees, for every ``<name>_rad`` setting. Every problem of a mapping is collected and
reported at once, one line each in one style: ``[section] key: what was expected, got what``.

Two ways in:

* :class:`Reader` with :class:`Field` specs (scenario and batch files: units, ranges, choices,
  nested tables; cross-field checks after the tables);
* :func:`settings_from_mapping` for a frozen dataclass of settings (optimizer, NMPC and L1
  options): the fields' defaults and annotations give the types, the dataclass's own
  ``__post_init__`` checks the values.

Part of the ground floor (:mod:`flightworthy`): it imports only the standard library, so every
package may use it (``tests/test_architecture.py`` checks both).
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

REQUIRED = object()  # a Field default: the key must be given
INVALID = object()  # the value of a key that had a problem (later checks skip it)
KINDS = ("number", "integer", "boolean", "string", "strings", "vector", "integers", "table", "tables", "mapping")


@dataclass(frozen=True)
class Problem:
    """One problem of a settings mapping: where (section, key) and what was wrong."""

    section: str
    key: str | None
    message: str
    about: str | None = None  # the key a problem concerns when the text already names it (unknown keys)

    @property
    def dotted_key(self) -> str | None:
        return ".".join(p for p in (self.section, self.key or self.about) if p) or None

    @property
    def text(self) -> str:
        where = f"[{self.section}] " if self.section else ""
        what = f"{self.key}: " if self.key else ""
        return f"{where}{what}{self.message}"


class SettingsError(ValueError):
    """Bad settings: every :class:`Problem` found, one line each. ``key`` is the first problem's key."""

    def __init__(self, problems: list[Problem] | tuple[Problem, ...]):
        self.problems = tuple(problems)
        self.key = self.problems[0].key if self.problems else None
        super().__init__("\n".join(p.text for p in self.problems))


@dataclass(frozen=True)
class Field:
    """One key: its type and constraints, and the conversion to the internal value.

    ``kind``: ``number`` (int or float, finite), ``integer``, ``boolean``, ``string``, ``vector``
    (numbers, ``length`` of them, or any count >= ``min_length`` when ``length`` is None),
    ``integers`` (a list of integers), ``strings`` (a list of non-empty strings without duplicates,
    at least ``min_length``), ``table`` (validated by ``spec``), ``tables`` (array of
    tables, each validated by ``spec``) or ``mapping`` (a free-form table, checked by its
    consumer). ``low`` / ``high`` bound numbers (and each vector element); ``open_low`` makes
    ``low`` strict. ``nullable`` accepts ``None`` (from Python callers; TOML has no null).
    ``check`` returns an error text or ``None``. ``attr`` names the settings field when it
    differs from the key (``max_climb_deg`` -> ``max_climb_rad``); ``inward`` / ``outward``
    convert units between the file and the settings object.
    """

    kind: str
    default: Any = REQUIRED
    choices: tuple = ()
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    length: int | None = None
    min_length: int = 0
    max_length: int | None = None
    spec: Mapping[str, Field] | None = None
    check: Callable[[Any], str | None] | None = None
    attr: str | None = None
    inward: Callable[[Any], Any] | None = None
    outward: Callable[[Any], Any] | None = None
    nullable: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown field kind {self.kind!r}")


def degrees_in(value):
    """File degrees to internal radians (None stays None)."""
    return None if value is None else math.radians(value)


def degrees_out(value):
    return None if value is None else math.degrees(value)


def describe(value) -> str:
    """A value as messages show it: its TOML type and a short repr."""
    kind = {bool: "boolean", int: "integer", float: "number", str: "string", list: "array", tuple: "array",
            dict: "table"}.get(type(value), type(value).__name__)
    shown = repr(value)
    if len(shown) > 40:
        shown = shown[:37] + "..."
    return f"{kind} {shown}"


def quoted(names) -> str:
    return ", ".join(f"'{n}'" for n in names)


def did_you_mean(name: str, known) -> str:
    """``"did you mean 'x'? "`` for the closest of ``known`` (:mod:`difflib`), or an empty string."""
    close = difflib.get_close_matches(str(name), [str(k) for k in known], n=1, cutoff=0.6)
    return f"did you mean '{close[0]}'? " if close else ""


def suggestion(name: str, known) -> str:
    """`` (did you mean 'x'?)`` for the closest of ``known``, or an empty string: to end a message with."""
    hint = did_you_mean(name, known)
    return f" ({hint.strip()})" if hint else ""


def nesting_depth(value) -> int:
    """How deeply tables and arrays nest in ``value`` (a scalar: 0), without recursion."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        item, depth = stack.pop()
        children = item.values() if isinstance(item, Mapping) else item if isinstance(item, (list, tuple)) else None
        if children is None:
            continue
        deepest = max(deepest, depth)
        stack.extend((child, depth + 1) for child in children)
    return deepest


def is_number(value) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite(value) -> bool:
    """Finite as a float: an integer beyond float range (10**400, which TOML parsers return) is not."""
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


class Reader:
    """Reads tables against specs and collects every problem; :meth:`raise_if_any` raises them all."""

    def __init__(self) -> None:
        self.problems: list[Problem] = []

    def fail(self, section: str, key: str | None, message: str, *, about: str | None = None) -> object:
        """Record a problem; returns :data:`INVALID` for the value."""
        self.problems.append(Problem(section, key, message, about))
        return INVALID

    def raise_if_any(self) -> None:
        if self.problems:
            raise SettingsError(self.problems)

    def table(self, data, spec: Mapping[str, Field], section: str, *, name: str | None = None) -> dict[str, Any] | None:
        """Validate one table: unknown and missing keys, types, ranges, choices. None if not a table."""
        if not isinstance(data, dict):
            self.fail("", name or section, f"expected a table, got {describe(data)}")
            return None
        values = {}
        self.unknown_keys(data, spec, section)
        for key, fld in spec.items():
            if key not in data:
                values[key] = self.fail(section, None, f"missing required key '{key}'") if fld.default is REQUIRED else fld.default
            else:
                values[key] = self.value(data[key], fld, section, key)
        return values

    def unknown_keys(self, data: Mapping, known, section: str) -> None:
        for key in data:
            if key not in known:
                self.fail(section, None, f"unknown key '{key}' ({did_you_mean(key, known)}known: {', '.join(known)})", about=key)

    def value(self, value, fld: Field, section: str, key: str):
        """One value checked and converted; :data:`INVALID` (and a recorded problem) if bad."""
        if value is None and fld.nullable:
            return None
        problem = _type_problem(value, fld)
        if problem:
            return self.fail(section, key, problem)
        if fld.kind == "number":
            value = float(value)
        elif fld.kind == "vector":
            value = tuple(float(v) for v in value)
        elif fld.kind in ("integers", "strings"):
            value = tuple(value)
        elif fld.kind == "table":
            value = self.table(value, fld.spec, f"{section}.{key}" if section else key)
            if value is None or any(v is INVALID for v in value.values()):
                return INVALID
        elif fld.kind == "tables":
            items = [self.table(item, fld.spec, f"{section}.{key}[{i}]") for i, item in enumerate(value)]
            if any(item is None or any(v is INVALID for v in item.values()) for item in items):
                return INVALID
            value = tuple(items)
        problem = _range_problem(value, fld)
        if problem is None and fld.check is not None:
            problem = fld.check(value)
        return self.fail(section, key, problem) if problem else value


def _type_problem(value, fld: Field) -> str | None:
    kind = fld.kind
    if kind == "number":
        if not is_number(value) or not _finite(value):
            return f"expected a finite number, got {describe(value)}"
    elif kind == "integer":
        if not isinstance(value, int) or isinstance(value, bool):
            return f"expected an integer, got {describe(value)}"
    elif kind == "boolean":
        if not isinstance(value, bool):
            return f"expected true or false, got {describe(value)}"
    elif kind == "string":
        if not isinstance(value, str):
            return f"expected a string, got {describe(value)}"
        if fld.choices and value not in fld.choices:
            hint = did_you_mean(value, fld.choices)
            return f"expected one of {quoted(fld.choices)}, got '{value}'" + (f" ({hint.strip()})" if hint else "")
        if fld.max_length is not None and len(value) > fld.max_length:
            return f"expected at most {fld.max_length} characters, got {len(value)}"
    elif kind == "vector":
        count = f"{fld.length}" if fld.length is not None else f"at least {fld.min_length}"
        if (not isinstance(value, (list, tuple)) or (fld.length is not None and len(value) != fld.length)
                or len(value) < fld.min_length or not all(is_number(v) and _finite(v) for v in value)):
            return f"expected an array of {count} finite numbers, got {describe(value)}"
    elif kind == "integers":
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, int) and not isinstance(v, bool) for v in value):
            return f"expected an array of integers, got {describe(value)}"
    elif kind == "strings":
        if not isinstance(value, (list, tuple)) or not all(isinstance(v, str) and v for v in value):
            return f"expected an array of non-empty strings, got {describe(value)}"
        if len(value) < fld.min_length:
            return f"expected at least {fld.min_length} {'entry' if fld.min_length == 1 else 'entries'}, got {len(value)}"
        if len(set(value)) != len(value):
            return f"expected no duplicates, got {describe(value)}"
    elif kind == "tables":
        if not isinstance(value, (list, tuple)):
            return f"expected an array of tables, got {describe(value)}"
        if len(value) < fld.min_length:
            return f"expected at least {fld.min_length} tables, got {len(value)}"
        if fld.max_length is not None and len(value) > fld.max_length:
            return f"expected at most {fld.max_length} tables, got {len(value)}"
    elif kind in ("table", "mapping"):
        if not isinstance(value, Mapping):
            return f"expected a table, got {describe(value)}"
        if kind == "mapping":
            return _plain_problem(value)
    return None


def _range_problem(value, fld: Field) -> str | None:
    if fld.kind not in ("number", "integer", "vector", "integers"):
        return None
    for v in value if isinstance(value, tuple) else (value,):
        if fld.low is not None and (v <= fld.low if fld.open_low else v < fld.low):
            return f"expected a value {'>' if fld.open_low else '>='} {_number(fld.low)}, got {_number(v)}"
        if fld.high is not None and v > fld.high:
            return f"expected a value <= {_number(fld.high)}, got {_number(v)}"
    return None


def _number(value) -> str:
    """A bound or a value as a message shows it: integers exactly (1000001, not 1e+06), others short."""
    return str(value) if isinstance(value, int) else f"{value:g}"


def _plain_problem(value) -> str | None:
    """Options must survive JSON (provenance): strings, finite numbers, booleans, arrays and tables only."""
    stack = [value]
    while stack:
        item = stack.pop()
        if isinstance(item, Mapping):
            stack.extend(item.values())
        elif isinstance(item, (list, tuple)):
            stack.extend(item)
        elif not isinstance(item, (str, int, float, bool)) or (isinstance(item, (int, float)) and not _finite(item)):
            return f"option values must be strings, finite numbers, booleans, arrays or tables, got {describe(item)}"
    return None


def build(cls, values: Mapping[str, Any], spec: Mapping[str, Field]):
    """The settings object ``cls`` from validated ``values`` (units converted by ``inward``)."""
    kwargs = {}
    for key, fld in spec.items():
        value = values[key]
        kwargs[fld.attr or key] = fld.inward(value) if fld.inward else value
    return cls(**kwargs)


def to_mapping(obj, spec: Mapping[str, Field], thaw: Callable[[Any], Any] = lambda v: v) -> dict[str, Any]:
    """``build`` backwards: the file's keys and units."""
    out = {}
    for key, fld in spec.items():
        value = getattr(obj, fld.attr or key)
        out[key] = thaw(fld.outward(value) if fld.outward else value)
    return out


# ----------------------------------------------------------------------------------------------
# frozen dataclasses of settings


def dataclass_spec(cls) -> dict[str, Field]:
    """Field specs of a settings dataclass, from each field's default and annotation.

    bool -> boolean, int -> integer, float -> number (an int is accepted), str -> string,
    ``tuple[int, ...]`` -> integers; ``X | None`` makes the field nullable. For every angle field
    ``*_rad`` (not a weight ``*_per_rad``) a ``*_deg`` key is accepted too (converted to radians).
    """
    defaults = cls()
    spec: dict[str, Field] = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        default = getattr(defaults, f.name)
        annotation = f.type if isinstance(f.type, str) else getattr(f.type, "__name__", str(f.type))
        nullable = "None" in annotation
        kind = _kind_of(default, annotation, cls, f.name)
        spec[f.name] = Field(kind, default=default, nullable=nullable)
        if f.name.endswith("_rad") and not f.name.endswith("_per_rad") and kind == "number":  # an angle, not a weight
            spec[f.name[:-4] + "_deg"] = Field("number", default=None, nullable=True, attr=f.name, inward=degrees_in)
    return spec


def _kind_of(default, annotation: str, cls, name: str) -> str:
    if isinstance(default, bool) or annotation == "bool":
        return "boolean"
    if isinstance(default, int) or annotation == "int":
        return "integer"
    if isinstance(default, float) or annotation.startswith("float"):
        return "number"
    if isinstance(default, str) or annotation == "str":
        return "string"
    if isinstance(default, tuple) and "int" in annotation:
        return "integers"
    raise TypeError(f"{cls.__name__}.{name}: no settings kind for annotation {annotation!r}")


def settings_from_mapping(cls, options: Mapping[str, Any] | None, *, section: str):
    """The frozen settings dataclass ``cls`` from ``options``; :class:`SettingsError` lists every problem.

    Unknown keys, wrong types and the dataclass's own ``__post_init__`` checks (a ``ValueError``)
    are problems in ``[section]``. A ``*_deg`` key and its ``*_rad`` twin given together is a problem.
    """
    options = dict(options or {})
    spec = dataclass_spec(cls)
    reader = Reader()
    reader.unknown_keys(options, spec, section)
    values: dict[str, Any] = {}
    given: dict[str, str] = {}  # settings field -> the key that set it (a *_deg key sets its *_rad twin)
    for key, value in options.items():
        if key not in spec:
            continue
        fld = spec[key]
        target = fld.attr or key
        if target in given:
            reader.fail(section, key, f"give either '{given[target]}' or '{key}', not both")
            continue
        given[target] = key
        checked = reader.value(value, fld, section, key)
        if checked is not INVALID:
            values[target] = fld.inward(checked) if fld.inward else checked
    reader.raise_if_any()
    try:
        return dataclasses.replace(cls(), **values)
    except ValueError as error:
        raise SettingsError([Problem(section, None, str(error))]) from None
