"""Hostile inputs with an oracle: each case says what the command must do (docs/hardening.md, "Fuzz tests").

A class is a function ``make(i, rng, folder, base) -> Case`` that writes case ``i``'s files into
``folder`` and returns the command line and what is right: the exit codes allowed and, where more is
known, a check of the outcome (files written, the holder named, a note on the console). ``base``
holds what the classes start from (:func:`make_base`: a flight of uav_hills on the point mass with
its path.json and tracking.json, a second flight with another seed, a DEM scenario, a tiny scenario).

In-process classes (:data:`IN_PROCESS`) run through ``pipeline.cli.main.main``; the closed-pipe and
concurrent-batch classes (:data:`SUBPROCESS`) start processes and decide their outcome themselves
(``Case.run``). Used by ``tests/fuzz/run.py`` and, a few cases each, by ``tests/fuzz/test_hostile.py``.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from tests.helpers.fuzz import builtin_documents, toml_text
from tests.helpers.tiny_scenario import TINY_BODY

REFUSED = frozenset({2})
JUDGED = frozenset({0, 1})
NO_CRASH = frozenset({0, 1, 2})
PROGRAM = [sys.executable, "-c", "import sys; from pipeline.cli.main import main; sys.exit(main())"]
REPOSITORY = Path(__file__).resolve().parents[2]


@dataclass
class Case:
    """One hostile input: the command line, the exit codes that are right, what that means, and an
    optional ``check(code, stdout, stderr) -> problem or None``; ``run`` (subprocess classes) runs the
    case itself and returns ``(code, stdout, stderr)``."""

    argv: list[str]
    expect: frozenset[int]
    what: str
    check: Callable[[int, str, str], str | None] | None = None
    run: Callable[[], tuple[int, str, str]] | None = None
    tags: dict = field(default_factory=dict)


@dataclass
class Base:
    folder: Path
    flight: Path  # flight.csv, tracking.json, path.json of uav_hills (point mass, cpso, seed 0)
    other: Path  # the same with seed 1: another run
    tiny: Path  # a small scenario file
    dem_scenario: Path  # an .asc DEM with a .prj, in a scenario
    verdict_alone: int  # the exit code of `check` of the flight's log alone


def _main_quiet(argv: list[str]) -> int:
    import contextlib
    import io

    from pipeline.cli.main import main

    with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
        return main([str(a) for a in argv])


TINY = 'name = "tiny"\n' + TINY_BODY
ASC = "ncols 20\nnrows 20\nxllcorner 500000\nyllcorner 4000000\ncellsize 50\nNODATA_value -9999\n" + \
      "\n".join(" ".join(str(10 + r + c) for c in range(20)) for r in range(20)) + "\n"
DEM_SCENARIO = ('name = "grid"\n[terrain]\nkind = "dem"\nfile = "grid.asc"\nceiling_m = 600.0\n[start]\nposition_m = [100.0, 100.0, 200.0]\n'
                '[goal]\nposition_m = [850.0, 850.0, 200.0]\n[aircraft]\nname = "aerosonde"\n')


def make_base(folder: Path) -> Base:
    folder.mkdir(parents=True, exist_ok=True)
    flights = {}
    for seed in (0, 1):
        out = folder / f"flight_seed{seed}"
        if not (out / "tracking.json").is_file():
            code = _main_quiet(["fly", "uav_hills", "--planner", "cpso", "--plant", "point-mass", "--seed", str(seed), "--out", out])
            assert code in (0, 1), code
        flights[seed] = out
    tiny = folder / "tiny.toml"
    tiny.write_text(TINY)
    (folder / "grid.asc").write_text(ASC)
    (folder / "grid.prj").write_text("EPSG:32616")
    dem_scenario = folder / "grid.toml"
    dem_scenario.write_text(DEM_SCENARIO)
    alone = folder / "alone"
    alone.mkdir(exist_ok=True)
    (alone / "flight.csv").write_bytes((flights[0] / "flight.csv").read_bytes())
    verdict = _main_quiet(["check", alone / "flight.csv", "--scenario", "uav_hills", "--no-figures", "--out", folder / "alone_out"])
    return Base(folder, flights[0], flights[1], tiny, dem_scenario, verdict)


# ------------------------------------------------------------------------------------------ helpers


def _numeric_leaves(document, path=()):
    """(container, key) of every number in a parsed JSON/TOML document."""
    items = document.items() if isinstance(document, dict) else enumerate(document) if isinstance(document, list) else ()
    for key, value in items:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            yield document, key
        elif isinstance(value, (dict, list)):
            yield from _numeric_leaves(value, (*path, key))


def _path_json(base: Base) -> dict:
    return json.loads((base.flight / "path.json").read_text())


def _path_commands(path: Path, base: Base, folder: Path, rng) -> list[str]:
    """A command that reads ``path`` as a path.json: fly, check or export."""
    choice = int(rng.integers(3))
    if choice == 0:
        return ["fly", "uav_hills", "--path", path, "--plant", "point-mass", "--controller", "l1", "--out", folder / "out"]
    if choice == 1:
        return ["check", base.flight / "flight.csv", "--scenario", "uav_hills", "--path", path, "--no-figures", "--out", folder / "out"]
    return ["export", path, "--scenario", "uav_hills", "--format", "kml", "--out", folder / "out.kml"]


def _check_log(log: Path, folder: Path, *extra) -> list[str]:
    return ["check", log, "--scenario", "uav_hills", "--no-figures", "--out", folder / "out", *extra]


def _copy_log(base: Base, folder: Path) -> Path:
    log = folder / "flight.csv"
    log.write_bytes((base.flight / "flight.csv").read_bytes())
    return log


def _big_number(rng) -> str:
    digits = int(rng.choice([20, 64, 309, 400, 5000]))
    return ("-" if rng.random() < 0.3 else "") + "9" * digits


def _one_scenario(rng) -> tuple[str, dict]:
    documents = builtin_documents()
    name = sorted(documents)[int(rng.integers(len(documents)))]
    return name, json.loads(json.dumps(documents[name]))


# ------------------------------------------------------------------------------------------ classes


def bigint(i: int, rng, folder: Path, base: Base) -> Case:
    """An integer beyond 64 bits (20 to 5000 digits) in path.json, tracking.json or a scenario: refused."""
    number = _big_number(rng)
    target = i % 3
    if target == 0:
        data = _path_json(base)
        leaves = list(_numeric_leaves(data))
        container, key = leaves[int(rng.integers(len(leaves)))]
        container[key] = "__BIG__"
        text = json.dumps(data).replace('"__BIG__"', number)
        path = folder / "path.json"
        path.write_text(text)
        return Case(_path_commands(path, base, folder, rng), REFUSED, "refused: a path.json integer beyond 64 bits")
    if target == 1:
        data = json.loads((base.flight / "tracking.json").read_text())
        leaves = list(_numeric_leaves(data))
        container, key = leaves[int(rng.integers(len(leaves)))]
        container[key] = "__BIG__"
        tracking = folder / "tracking.json"
        tracking.write_text(json.dumps(data).replace('"__BIG__"', number))
        return Case(_check_log(base.flight / "flight.csv", folder, "--tracking", tracking), REFUSED,
                    "refused: a --tracking integer beyond 64 bits")
    name, data = _one_scenario(rng)
    leaves = list(_numeric_leaves(data))
    container, key = leaves[int(rng.integers(len(leaves)))]
    container[key] = "__BIG__"
    path = folder / f"{name}.toml"
    path.write_text(toml_text(data).replace('"__BIG__"', number))
    return Case(["plan", path, "--seed", "0", "--budget", "30", "--quiet", "--out", folder / "out"], REFUSED,
                "refused: a scenario integer beyond 64 bits")


def nesting(i: int, rng, folder: Path, base: Base) -> Case:
    """JSON or TOML nested 17 to 100 000 levels deep: refused."""
    depth = int(rng.choice([17, 33, 200, 5000, 100_000]))
    target = i % 3
    if target == 0:
        data = _path_json(base)
        data["history"] = {"deep": "__DEEP__"}
        path = folder / "path.json"
        path.write_text(json.dumps(data).replace('"__DEEP__"', "[" * depth + "]" * depth))
        expect = REFUSED if depth > 30 else NO_CRASH  # 17 levels: JSON's bound is 32
        return Case(_path_commands(path, base, folder, rng), expect, f"refused: path.json nested {depth} deep")
    if target == 1:
        tracking = folder / "tracking.json"
        tracking.write_text("[" * depth + "]" * depth if depth > 30 else '{"a":' * 40 + "1" + "}" * 40)
        return Case(_check_log(base.flight / "flight.csv", folder, "--tracking", tracking), REFUSED,
                    "refused: --tracking nested too deep")
    path = folder / "deep.toml"
    path.write_text(TINY + f'[planner]\noptions = {{ a = {"[" * depth}{"]" * depth} }}\n')
    return Case(["plan", path, "--seed", "0", "--budget", "30", "--quiet", "--out", folder / "out"], REFUSED,
                f"refused: a scenario nested {depth} deep")


def encodings(i: int, rng, folder: Path, base: Base) -> Case:
    """Files in UTF-16/32, with a BOM, with Latin-1 or NUL bytes: refused, or judged when the text is
    valid UTF-8 (a BOM before a CSV)."""
    variant = ["utf-16", "utf-32", "bom", "latin-1", "invalid"][i % 5]
    target = (i // 5) % 3

    def encode(text: str) -> bytes:
        if variant in ("utf-16", "utf-32"):
            return text.encode(variant)
        if variant == "bom":
            return b"\xef\xbb\xbf" + text.encode()
        if variant == "latin-1":  # an é before the first comma of the first line that is not a comment
            lines = text.split("\n")
            first = next(k for k, line in enumerate(lines) if "," in line and not line.startswith("#"))
            lines[first] = lines[first].replace(",", "\u00e9,", 1)
            return "\n".join(lines).encode("latin-1", "replace")
        raw = bytearray(text.encode())
        at = int(rng.integers(len(raw)))
        raw[at:at] = bytes([int(rng.choice([0x00, 0x80, 0xC3, 0xFF, 0xE9]))])
        return bytes(raw)

    if target == 0:
        log = folder / "flight.csv"
        log.write_bytes(encode((base.flight / "flight.csv").read_text()))
        expect = {"bom": JUDGED, "invalid": NO_CRASH}.get(variant, REFUSED)
        return Case(_check_log(log, folder), expect, f"flight.csv in {variant}: {sorted(expect)}")
    if target == 1:
        path = folder / "path.json"
        path.write_bytes(encode((base.flight / "path.json").read_text()))
        expect = NO_CRASH if variant in ("bom", "invalid") else REFUSED
        return Case(_path_commands(path, base, folder, rng), expect, f"path.json in {variant}: {sorted(expect)}")
    path = folder / "s.toml"
    path.write_bytes(encode(TINY.replace('name = "tiny"', 'name = "tiny"\ndescription = "x, y"')))
    expect = NO_CRASH if variant in ("bom", "invalid") else REFUSED
    return Case(["plan", path, "--seed", "0", "--budget", "30", "--quiet", "--out", folder / "out"], expect,
                f"a scenario in {variant}: {sorted(expect)}")


def fifos(i: int, rng, folder: Path, base: Base) -> Case:
    """A FIFO (nobody writes it) where a file is read: refused at once, never a hang."""
    kinds = ["log", "ulog", "path", "tracking", "scenario", "batch", "npz", "asc", "prj", "aux", "sidecar"]
    kind = kinds[i % len(kinds)]
    fifo = folder / {"log": "flight.csv", "ulog": "flight.ulg", "path": "path.json", "tracking": "t.json", "scenario": "s.toml",
                     "batch": "b.toml", "npz": "dem.npz", "asc": "grid.asc", "prj": "grid.prj", "aux": "grid.asc.aux.xml",
                     "sidecar": "tracking.json"}[kind]
    os.mkfifo(fifo)
    if kind in ("log", "ulog"):
        return Case(_check_log(fifo, folder), REFUSED, f"refused: a FIFO {kind}")
    if kind == "path":
        return Case(_path_commands(fifo, base, folder, rng), REFUSED, "refused: a FIFO path.json")
    if kind == "tracking":
        return Case(_check_log(base.flight / "flight.csv", folder, "--tracking", fifo), REFUSED, "refused: a FIFO --tracking")
    if kind in ("scenario", "batch"):
        command = ["plan", fifo, "--seed", "0", "--out", folder / "out"] if kind == "scenario" else \
            ["batch", fifo, "--executor", "serial", "--quiet", "--out", folder / "out"]
        return Case(command, REFUSED, f"refused: a FIFO {kind} file")
    if kind == "npz":
        scenario = folder / "s.toml"
        scenario.write_text(DEM_SCENARIO.replace("grid.asc", "dem.npz"))
        return Case(["plan", scenario, "--seed", "0", "--out", folder / "out"], REFUSED, "refused: a FIFO DEM")
    if kind in ("asc", "prj", "aux"):
        for name, text in (("grid.asc", ASC), ("grid.prj", "EPSG:32616")):
            if not (folder / name).exists():
                (folder / name).write_text(text)
        scenario = folder / "s.toml"
        scenario.write_text(DEM_SCENARIO)
        return Case(["plan", scenario, "--seed", "0", "--out", folder / "out"], REFUSED, f"refused: a FIFO {kind} (the DEM or beside it)")
    log = _copy_log(base, folder)  # a FIFO tracking.json beside the log: not the log's, judged from the log
    return Case(_check_log(log, folder), JUDGED, "judged from the log: a FIFO tracking.json beside it is not used",
                check=lambda code, out, err: None if "not used" in out else "no note that tracking.json was not used")


def side_files(i: int, rng, folder: Path, base: Base) -> Case:
    """What lies beside a log: never a verdict from a summary that is not the log's."""
    kind = i % 4
    log = _copy_log(base, folder)
    if kind == 0:  # the log cut short, the whole flight's tracking.json beside it
        lines = log.read_text().splitlines(keepends=True)
        keep = max(20, int(float(rng.uniform(0.001, 0.999)) * (len(lines) - 2)))  # 20 rows: a flight, not a parked vehicle
        log.write_text("".join(lines[:2 + keep]))
        (folder / "tracking.json").write_bytes((base.flight / "tracking.json").read_bytes())
        from pipeline.config.scenario import load_scenario
        from pipeline.flyability.termination import read_log_record
        from pipeline.flyability.trajectory import read_flight_csv

        radius = read_log_record(log).goal_radius_m
        short = math.dist(read_flight_csv(log).position_m[-1], load_scenario("uav_hills").goal_m) > radius
        expect = frozenset({1}) if short else JUDGED
        return Case(_check_log(log, folder), expect, "NOT_FLYABLE: a log cut short beside its whole flight's tracking.json",
                    check=lambda code, out, err: None if "not used" in out else "the stale tracking.json was used")
    if kind == 1:  # another run's tracking.json
        (folder / "tracking.json").write_bytes((base.other / "tracking.json").read_bytes())
        return Case(_check_log(log, folder), frozenset({base.verdict_alone}), "the log's own verdict: another run's tracking.json",
                    check=lambda code, out, err: None if "not used" in out else "another run's tracking.json was used")
    if kind == 2:  # garbage beside
        garbage = bytes(rng.integers(0, 256, size=int(rng.integers(1, 300)), dtype=np.uint8))
        (folder / "tracking.json").write_bytes(garbage if rng.random() < 0.5 else (base.flight / "tracking.json").read_bytes()[:100])
        return Case(_check_log(log, folder), frozenset({base.verdict_alone}), "the log's own verdict: a broken tracking.json beside it")
    (folder / "tracking.json").write_bytes((base.flight / "tracking.json").read_bytes())  # the log's first line edited
    text = log.read_text()
    log.write_text(text.replace("rows=", "rows=1", 1))
    return Case(_check_log(log, folder), frozenset({base.verdict_alone}), "a log whose record disagrees with its rows: judged alone",
                check=lambda code, out, err: None if "cut short or edited" in out else "no note on the log's record")


OUTPUT_KINDS = ("below a file", "dangling symlink", "below a dangling symlink", "300-byte name", "device", "symlink to /dev/full",
                "FIFO", "/proc", "/sys")


def outputs(i: int, rng, folder: Path, base: Base) -> Case:
    """An output that cannot be written: refused before any work, nothing touched."""
    kind = OUTPUT_KINDS[i % len(OUTPUT_KINDS)]
    (folder / "a_file").write_text("x")
    os.symlink(folder / "nowhere", folder / "dangling")
    os.symlink("/dev/full", folder / "to_full")
    os.mkfifo(folder / "fifo")
    out = {"below a file": folder / "a_file" / "sub", "dangling symlink": folder / "dangling",
           "below a dangling symlink": folder / "dangling" / "sub", "300-byte name": folder / ("x" * 300),
           "device": Path("/dev/null"), "symlink to /dev/full": folder / "to_full", "FIFO": folder / "fifo",
           "/proc": Path("/proc/flightworthy-fuzz"), "/sys": Path("/sys/flightworthy-fuzz")}[kind]
    command = int(rng.integers(4))
    argv = [["plan", base.tiny, "--seed", "0", "--budget", "30", "--quiet", "--out", out],
            ["check", base.flight / "flight.csv", "--scenario", "uav_hills", "--no-figures", "--out", out],
            ["export", base.flight / "path.json", "--scenario", "uav_hills", "--format", "qgc-plan", "--out", out],
            ["batch", base.tiny, "--executor", "serial", "--quiet", "--out", out]][command]

    def untouched(code, out_text, err):
        intact = ((folder / "a_file").read_text() == "x" and os.readlink(folder / "to_full") == "/dev/full"
                  and os.path.islink(folder / "dangling") and not os.path.isfile("/dev/null") and not os.path.exists("/proc/flightworthy-fuzz"))
        return None if intact else "a file or link was replaced"

    return Case(argv, REFUSED, f"refused before any work: --out {kind}", check=untouched)


INPUT_KINDS = ("300-byte name", "folder", "dangling symlink", "/dev/zero", "/dev/null", "/proc/self/status", "below a file")


def input_names(i: int, rng, folder: Path, base: Base) -> Case:
    """An input named by something that is not a readable file of its kind: refused, never a hang or exit 4."""
    kind = INPUT_KINDS[i % len(INPUT_KINDS)]
    (folder / "a_file").write_text("x")
    os.symlink(folder / "nowhere", folder / "dangling")
    (folder / "a_folder").mkdir()
    name = {"300-byte name": folder / ("x" * 300), "folder": folder / "a_folder", "dangling symlink": folder / "dangling",
            "/dev/zero": Path("/dev/zero"), "/dev/null": Path("/dev/null"), "/proc/self/status": Path("/proc/self/status"),
            "below a file": folder / "a_file" / "x"}[kind]
    command = int(rng.integers(6))
    out = folder / "out"
    argv = [["check", name, "--scenario", "uav_hills", "--no-figures", "--out", out],
            ["check", base.flight / "flight.csv", "--scenario", "uav_hills", "--path", name, "--no-figures", "--out", out],
            ["plan", name, "--seed", "0", "--budget", "30", "--quiet", "--out", out],
            ["fly", "uav_hills", "--path", name, "--plant", "point-mass", "--out", out],
            ["export", name, "--scenario", "uav_hills", "--format", "kml", "--out", folder / "m.kml"],
            ["batch", name, "--executor", "serial", "--quiet", "--out", out]][command]
    return Case(argv, REFUSED, f"refused: {argv[0]} of {kind}")


BAD_OPTIONS = (
    ("batch", "--seeds", ["0", "1001", "1000000", "-5"]), ("batch", "--root-seed", ["-1", str(2**63), str(2**64), "1" + "0" * 30]),
    ("batch", "--workers", ["0", "1025", "1000000000"]), ("batch", "--dask-address", ["not an address", "tcp://:1", "foo://x:1", ""]),
    ("batch", "--planners", ["ipos", "abcd", "Planner"]),
    ("plan", "--budget", ["0", "1000001", "1000000000000", "-3"]), ("plan", "--seed", ["-1", str(2**63)]),
    ("export", "--tolerance-m", ["0", "-1", "inf", "nan", "1e-300", "1e9"]),
    ("fly", "--wind", ["-5@270", "101@0", "5@360", "inf@0", "nan@0", "5"]),
    ("check", "--min-duration-s", ["-1", "1e9", "nan"]), ("check", "--tolerance", ["-0.1", "11", "nan"]),
    ("check", "--speed-mps", ["0", "-5", "441", "inf"]), ("check", "--termination", ["goal", "reached", ""]),
    ("reproduce", "--runs", ["0", "1001"]), ("reproduce", "--evaluations", ["0", "1000001"]), ("reproduce", "--workers", ["0", "5000"]),
)


def bounds(i: int, rng, folder: Path, base: Base) -> Case:
    """A command-line value beyond the bounds: refused before any work, naming the option."""
    command, option, values = BAD_OPTIONS[i % len(BAD_OPTIONS)]
    value = values[int(rng.integers(len(values)))]
    out = folder / "out"
    argv = {
        "batch": ["batch", base.tiny, "--executor", "dask" if option == "--dask-address" else "serial", "--quiet", "--out", out],
        "plan": ["plan", base.tiny, "--quiet", "--out", out] + ([] if option == "--seed" else ["--seed", "0"]),
        "export": ["export", base.flight / "path.json", "--scenario", "uav_hills", "--format", "qgc-plan", "--out", folder / "m.plan"],
        "fly": ["fly", base.tiny, "--plant", "point-mass", "--out", out],
        "check": ["check", base.flight / "flight.csv", "--scenario", "uav_hills", "--no-figures", "--out", out],
        "reproduce": ["reproduce", "--out", out],
    }[command] + [f"{option}={value}"]
    return Case(argv, REFUSED, f"refused: {command} {option} {value!r}",
                check=lambda code, out_text, err: None if option in err else f"the message does not name {option}")


# ------------------------------------------------------------------------------------------ subprocess classes


def _files(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*") if p.is_file() and not p.name.startswith("."))


def closed_pipes(i: int, rng, folder: Path, base: Base) -> Case:
    """stdout closed before the command writes (``| true``): the same files and exit code as with a console."""
    command = i % 3
    argv = [["plan", base.tiny, "--seed", str(i), "--budget", "60", "--quiet", "--report"],
            ["check", base.flight / "flight.csv", "--scenario", "uav_hills", "--no-figures"],
            ["export", base.flight / "path.json", "--scenario", "uav_hills", "--format", "kml"]][command]

    def with_out(name: str) -> list[str]:
        return [str(a) for a in argv] + (["--out", str(folder / f"{name}.kml")] if command == 2 else ["--out", str(folder / name)])

    def run() -> tuple[int, str, str]:
        console = subprocess.run([*PROGRAM, *with_out("console")], capture_output=True, text=True, timeout=300, cwd=REPOSITORY)
        env = {**os.environ, "PYTHONUNBUFFERED": "1" if i % 2 else ""}
        process = subprocess.Popen([*PROGRAM, *with_out("closed")], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env,
                                   cwd=REPOSITORY)
        process.stdout.close()
        _, err = process.communicate(timeout=300)
        err_text = err.decode("utf-8", "replace")
        if process.returncode != console.returncode:
            return process.returncode, "", f"exit {process.returncode} with stdout closed, {console.returncode} with a console\n{err_text}"
        if command == 2:
            expected, found = [(folder / "console.kml").is_file()], [(folder / "closed.kml").is_file()]
        else:
            expected, found = _files(folder / "console"), _files(folder / "closed")
        if found != expected:
            return process.returncode, "", f"files {found} with stdout closed, {expected} with a console"
        return process.returncode, "", err_text

    return Case(argv, NO_CRASH, "the files and exit code of a console, with stdout closed", run=run,
                check=lambda code, out, err: err.splitlines()[0] if err.startswith(("exit ", "files ")) else None)


def concurrent(i: int, rng, folder: Path, base: Base) -> Case:
    """Two batches started together on one folder: one runs, the other exits 2 naming the holder."""
    script = REPOSITORY / "tests" / "helpers" / "batch_testkit.py"
    out = folder / "shared"

    def run() -> tuple[int, str, str]:
        env = {**os.environ, "FW_TESTKIT_SLOW_S": "0.2"}  # long enough for the second to meet the first
        both = [subprocess.Popen([sys.executable, str(script), str(out), "--workers", "2", "--executor", "serial" if i % 2 else "process"],
                                 env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True) for _ in range(2)]
        ends = [(p.wait(timeout=300), p.stderr.read()) for p in both]
        codes = sorted(code for code, _ in ends)
        refused = [err for code, err in ends if code == 2]
        if codes != [0, 2] or not refused or "in use by batch pid" not in refused[0]:
            return 2, "", f"exits {codes}: expected one batch to run and one to be refused naming the holder\n" + "\n".join(e for _, e in ends)
        return 2, "", ""

    return Case([], REFUSED, "one batch runs, the other exits 2 naming the holder", run=run,
                check=lambda code, out_text, err: err.splitlines()[0] if err else None)


IN_PROCESS = {"bigint": bigint, "nesting": nesting, "encoding": encodings, "fifo": fifos, "side-file": side_files,
              "output": outputs, "input-name": input_names, "bound": bounds}
SUBPROCESS = {"closed-pipe": closed_pipes, "concurrent": concurrent}
