"""The command line's parser and the argument types shared by the commands: checked while
parsing, so a bad value stops before any work.

* :class:`CommandParser`: argparse with a did-you-mean for options, commands and choices
  (the registry's one matcher), and values that start with ``-`` and a digit read as values
  (``--wind -5@270`` reaches its type, which says what is wrong, instead of "expected one argument");
* :func:`output_dir`, :func:`output_file`, :func:`parse_wind`: types; :func:`check_names`: registry names;
* :func:`writes_one_set`: a command's files written as one set (:func:`pipeline.io.file_set`).
"""

from __future__ import annotations

import argparse
import contextlib
import functools
import math
import os
import re
import stat
import sys
import tempfile
from pathlib import Path

from pipeline.config.bounds import MAX_SEED, MAX_WIND_MPS
from pipeline.errors import EXIT_USAGE, ConfigError

_UNRECOGNIZED = "unrecognized arguments: "
NMPC = "nmpc"  # the registered controller whose QP data and step are compiled (flight.nmpc_rti)
_INVALID_CHOICE = re.compile(r"invalid choice: '(?P<value>[^']*)' \(choose from (?P<choices>.*)\)")
_WIND = re.compile(r"^\s*(?P<speed>[+-]?[0-9]*\.?[0-9]+)\s*@\s*(?P<from>[+-]?[0-9]*\.?[0-9]+)\s*$")


def _suggest(name: str, known) -> str:
    from pipeline.registry import did_you_mean

    return did_you_mean(name, known)


class CommandParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose errors suggest the closest option, command or choice."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        # a token like "-5@270" or "-3" is a value, not an option: no option of ours starts with a digit
        self._negative_number_matcher = re.compile(r"^-\d")

    def parse_known_args(self, args=None, namespace=None):
        self._given = list(sys.argv[1:] if args is None else args)  # for the hints of error()
        return super().parse_known_args(args, namespace)

    def error(self, message: str):  # argparse exits 2 already; keep its message short, add a hint
        self.print_usage(sys.stderr)
        self.exit(EXIT_USAGE, f"{self.prog}: error: {self._with_hint(message)}\n")

    def _with_hint(self, message: str) -> str:
        known = self._all_option_strings()
        if message.startswith(_UNRECOGNIZED):
            hints = [f"{token}{_suggest(token, known)}" for token in message[len(_UNRECOGNIZED):].split()
                     if token.startswith("--")]
            if hints and any("did you mean" in hint for hint in hints):
                return _UNRECOGNIZED + " ".join(hints)
            return message
        match = _INVALID_CHOICE.search(message)
        if match:
            choices = re.findall(r"'([^']*)'", match.group("choices"))
            return message + _suggest(match.group("value"), choices)
        unknown = self._unknown_options(known)
        if message.startswith("the following arguments are required") and unknown:
            # "--scenaro x" leaves --scenario missing: the typo is the more useful news
            return message + "; unrecognized " + ", ".join(f"{token}{_suggest(token, known)}" for token in unknown)
        return message

    def _unknown_options(self, known: list[str]) -> list[str]:
        """The ``--options`` given that are neither known nor an abbreviation of a known one."""
        names = [token.split("=", 1)[0] for token in getattr(self, "_given", ()) if token.startswith("--") and token != "--"]
        return [name for name in dict.fromkeys(names) if not any(option.startswith(name) for option in known)]

    def _all_option_strings(self) -> list[str]:
        """This parser's long options and those of its sub-commands (only the selected command has any)."""
        found = [o for o in self._option_string_actions if o.startswith("--")]
        for action in self._actions:
            if isinstance(action, argparse._SubParsersAction):  # noqa: SLF001 (the sub-commands' parsers)
                for parser in action.choices.values():
                    found += [o for o in parser._option_string_actions if o.startswith("--")]  # noqa: SLF001
        return sorted(set(found))


def writes_one_set(run):
    """Decorate a command's ``run(args)``: every file it writes is part of one set (all appear, or
    none replaces its earlier copy; ``report.json`` is renamed last)."""

    @functools.wraps(run)
    def wrapper(args: argparse.Namespace) -> int:
        from pipeline.io import file_set

        with file_set():
            return run(args)

    return wrapper


def parse_wind(text: str) -> tuple[float, float]:
    """``"SPEED_MPS@FROM_DEG"`` -> ``(speed_mps, from_rad)``; e.g. ``8@270`` is 8 m/s from the west.

    The speed is in [0, 100] m/s, the direction (where the wind blows FROM, clockwise from north) in [0, 360).
    """
    match = _WIND.match(text)
    if not match:
        raise argparse.ArgumentTypeError(f"expected SPEED_MPS@FROM_DEG (e.g. 8@270: 8 m/s from the west), got {text!r}")
    speed, from_deg = float(match.group("speed")), float(match.group("from"))
    if speed < 0.0:
        raise argparse.ArgumentTypeError(
            f"wind speed must be >= 0 m/s, got {speed:g} in {text!r}; the direction says where it blows from "
            f"(a wind towards {from_deg % 360.0:g} deg is {-speed:g}@{(from_deg + 180.0) % 360.0:g})")
    if not math.isfinite(speed) or speed > MAX_WIND_MPS:
        raise argparse.ArgumentTypeError(f"wind speed must be between 0 and {MAX_WIND_MPS:g} m/s, got {speed:g}")
    if not 0.0 <= from_deg < 360.0:
        raise argparse.ArgumentTypeError(f"wind direction must be in [0, 360) degrees (where it blows from), got {from_deg:g}")
    return speed, math.radians(from_deg)


MAX_NAME_BYTES = 255  # a file or folder name on every common file system (ext4, XFS, APFS, NTFS)
MAX_PATH_BYTES = 4096  # Linux's PATH_MAX


def _kind_of(path: Path) -> str:
    mode = os.stat(path).st_mode
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "a file"


def _name_problem(text: str) -> str | None:
    if not text.strip():
        return "an empty name"
    if "\x00" in text:
        return "a name with a NUL byte"
    encoded = os.fsencode(text)
    if len(encoded) > MAX_PATH_BYTES:
        return f"a path of {len(encoded)} bytes (at most {MAX_PATH_BYTES})"
    long = next((part for part in Path(text).parts if len(os.fsencode(part)) > MAX_NAME_BYTES), None)
    if long is not None:
        return f"a name of {len(os.fsencode(long))} bytes ({long[:24]}...; at most {MAX_NAME_BYTES} per name)"
    return None


def _first_existing(path: Path) -> Path:
    """``path`` or its nearest ancestor that exists (a dangling symlink counts as existing)."""
    existing = path
    while not os.path.lexists(existing) and existing.parent != existing:
        existing = existing.parent
    return existing


def _folder_problem(path: Path, shown: str, *, below: bool = False) -> str | None:
    """Why files cannot be written into the folder ``path`` (made if missing), or None; ``shown``
    names what was given (``path`` itself, or a file in it when ``below``).

    Below a file, a dangling symlink, a device, a FIFO: refused by looking; the rest (a read-only
    or special file system such as /proc, permissions that bind even for root) by trying: the missing
    folders are made, a file is created in the last one, then all of it is removed again."""
    existing = _first_existing(path)
    itself = existing == path and not below
    if os.path.islink(existing) and not os.path.exists(existing):
        if itself:
            return f"{shown} is a symlink to {os.readlink(existing)}, which does not exist"
        return f"{shown} is below the symlink {existing} to {os.readlink(existing)}, which does not exist"
    if os.path.exists(existing) and not os.path.isdir(existing):
        if itself:
            return f"{shown} is {_kind_of(existing)}, expected a folder"
        return f"{shown} is below the file {existing}, expected a folder"
    made: list[Path] = []
    try:
        for folder in reversed([path, *path.parents]):
            if not os.path.lexists(folder):
                folder.mkdir()
                made.append(folder)
        fd, probe = tempfile.mkstemp(prefix=".flightworthy-probe-", dir=path)
        os.close(fd)
        os.unlink(probe)
    except OSError as error:
        return f"cannot write into {error.filename or shown} ({error.strerror or error})"
    finally:
        for folder in reversed(made):
            with contextlib.suppress(OSError):
                folder.rmdir()
    return None


def output_dir(text: str) -> Path:
    """``--out DIR``: a folder that exists or can be created, and can be written.

    Refused (exit 2, before any work): an empty or overlong name, an existing file, device or FIFO,
    a path below a file or a dangling symlink, and a folder that cannot be made or written (a
    read-only or special file system such as /proc or /sys, permissions): :func:`_folder_problem`.
    """
    problem = _name_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(f"expected a folder, got {problem}")
    path = Path(text)
    problem = _folder_problem(path, text)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return path


def output_file(text: str) -> Path:
    """``--out FILE`` of ``export`` (and ``--map-png``): a regular file (or none yet) in a folder that
    can be written. Refused before any work: a folder, a device (``/dev/null``, a symlink to
    ``/dev/full``), a FIFO, a dangling symlink, an overlong name, and what :func:`output_dir` refuses
    for its folder. A symlink to a regular file is written through (the link stays)."""
    problem = _name_problem(text)
    if problem:
        raise argparse.ArgumentTypeError(f"expected a file, got {problem}")
    path = Path(text)
    if os.path.islink(path) and not os.path.exists(path):
        raise argparse.ArgumentTypeError(f"{text} is a symlink to {os.readlink(path)}, which does not exist")
    if os.path.exists(path):
        if os.path.isdir(path):
            raise argparse.ArgumentTypeError(f"{text} is a folder, expected a file")
        if not os.path.isfile(path):
            raise argparse.ArgumentTypeError(f"{text} is {_kind_of(path)}, expected a regular file (nothing would be written)")
        path = Path(os.path.realpath(path))  # the file a symlink names: the atomic rename replaces it, not the link
    problem = _folder_problem(path.parent, text, below=True)
    if problem:
        raise argparse.ArgumentTypeError(problem)
    return path


def check_names(**names: str | None) -> None:
    """Names given on the command line (``planner=``, ``aircraft=``, ``controller=``) checked against
    the registry before any work; every problem at once, each naming its option."""
    from pipeline import registry

    problems = []
    for kind, name in names.items():
        problem = registry.check_name(kind, name) if name is not None else None
        if problem:
            problems.append(f"--{kind}: {problem}")
    if problems:
        raise ConfigError(problems[0], problems=problems)



def seed(text: str) -> int:
    """An argparse type: a seed is an integer in [0, 2^63 - 1] (``--seed -1`` stopped numpy later, exit 4)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer seed, got {text!r}") from None
    if not 0 <= value <= MAX_SEED:
        raise argparse.ArgumentTypeError(f"expected a seed in [0, 2^63 - 1], got {value}")
    return value


def overrides(args: argparse.Namespace, spec, options: dict[str, str]) -> dict:
    """Command-line overrides read by the same :class:`flightworthy.settings.Field` as the files
    (one bounds table: ``--seeds 1001`` is refused as ``seeds = 1001`` in a batch file is):
    ``{key: value}`` of the options given (``options``: argparse ``dest`` -> key of ``spec``); every
    problem at once, each naming its option, not a file."""
    from flightworthy.settings import INVALID, Reader

    reader, values, problems = Reader(), {}, []
    for dest, key in options.items():
        given = getattr(args, dest, None)
        if given is None:
            continue
        seen = len(reader.problems)
        value = reader.value(list(given) if isinstance(given, (list, tuple)) else given, spec[key], "", key)
        if value is INVALID:
            problems += [f"--{dest.replace('_', '-')}: {p.message}" for p in reader.problems[seen:]]
        else:
            values[key] = value
    if problems:
        raise ConfigError(problems[0], key=problems[0].split(":", 1)[0].lstrip("-"), problems=problems)
    return values


def say_terrain_notes(scenario, *, report: bool = False) -> None:
    """What the scenario's DEM file lacked (heights filled in, feet converted), one ``note:`` line each on
    stderr; not with ``report`` (its verdict lines and page say it: :func:`pipeline.flyability.report.map_warnings`)."""
    if report:
        return
    from pipeline.flyability.report import terrain_warnings

    for text in terrain_warnings(scenario.to_dict().get("terrain") or {}):
        print(f"note: {text}", file=sys.stderr)


def say_no_compiler(*controllers: str) -> None:
    """One ``note:`` line on stderr when an NMPC flies and no C compiler is found (its Python step then
    runs: the same numbers, slower; :data:`pipeline.progress.NO_COMPILER_NOTE`)."""
    from flight.codegen import c_compiler
    from pipeline.progress import NO_COMPILER_NOTE

    if NMPC in controllers and c_compiler() is None:
        print(f"note: {NO_COMPILER_NOTE}", file=sys.stderr)
