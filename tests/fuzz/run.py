"""Run generated and hostile inputs through the real commands and count how they end (docs/hardening.md, "Fuzz tests").

    python tests/fuzz/run.py [--scenarios 1000] [--logs 900] [--paths 300] [--bigint 150] [--nesting 100]
                             [--encoding 200] [--fifo 110] [--side-file 160] [--output 90] [--input-name 70] [--bound 160]
                             [--closed-pipe 21] [--concurrent 10] [--seed 0] [--limit-s 60]

Mutated files (tests/helpers/fuzz.py: built-in scenarios, flight logs and path.json files) go
through ``flightworthy`` in this process (``pipeline.cli.main.main``, so exit codes are the
commands' own): scenarios through ``plan FILE --seed 0 --budget 60 --quiet``, flight logs through
``check LOG --scenario uav_hills --no-figures``, path.json files through ``check`` of a valid log
with ``--path``; for them any exit but an internal error is right (a mutation may keep a file valid).
The hostile classes (tests/fuzz/hostile.py: integers beyond 64 bits, deep nesting, encodings,
FIFOs, side files, outputs that cannot be written, inputs that are no readable file, command-line
bounds, closed pipes, two batches on one folder) each state what is right (``Case.expect`` and ``Case.check``).

Prints per class the exits by code, then the internal errors (exit 4: a traceback with
``--debug``), exceptions that escaped ``main``, hangs (a case that took longer than ``--limit-s``)
and accepted-bad cases (an outcome its case says is wrong), with the first messages of each.
Exits 1 unless all four are 0.
"""

from __future__ import annotations

import argparse
import collections
import contextlib
import io
import signal
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from pipeline.cli.main import main
from pipeline.config.scenario import load_scenario
from tests.fuzz.hostile import IN_PROCESS, NO_CRASH, SUBPROCESS, Case, make_base
from tests.helpers.fuzz import (
    LOG_COLUMNS,
    builtin_documents,
    flight_log_rows,
    flight_log_text,
    path_json_text,
    path_payload,
    scenario_text,
)

BAD = ("exit 4", "escaped", "hang", "accepted-bad")
DEFAULT_COUNTS = {"scenario": 1000, "log": 900, "path": 300, "bigint": 150, "nesting": 100, "encoding": 200, "fifo": 110,
                  "side-file": 160, "output": 90, "input-name": 70, "bound": 160, "closed-pipe": 21, "concurrent": 10}


class Hang(BaseException):
    """Raised by the per-case alarm; a BaseException so that main's catch-all does not turn it into exit 4."""


def _alarm(signum, frame):
    raise Hang


def run_one(argv: list[str], limit_s: float) -> tuple[str, str, str]:
    """('exit N' | 'escaped' | 'hang', stdout, the first line of stderr or of the exception)."""
    out, err = io.StringIO(), io.StringIO()
    signal.setitimer(signal.ITIMER_REAL, limit_s)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
            try:
                code = main([str(a) for a in argv])
            except SystemExit as stop:  # argparse's usage errors
                code = stop.code if isinstance(stop.code, int) else 2
        outcome = f"exit {code}"
        message = err.getvalue().strip()
    except Hang:
        outcome, message = "hang", " ".join(map(str, argv))
    except BaseException as error:  # noqa: BLE001 (counting what escaped is the point)
        outcome, message = "escaped", f"{type(error).__name__}: {error}"
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
    return outcome, out.getvalue(), message


def judge(case: Case, outcome: str, out: str, err: str) -> tuple[str, str]:
    """The outcome to count (an exit the case allows, or ``accepted-bad``) and the message to show."""
    if not outcome.startswith("exit ") or outcome == "exit 4":
        return outcome, err.splitlines()[0][:300] if err else ""
    code = int(outcome.split()[1])
    if code not in case.expect:
        return "accepted-bad", f"{case.what}: exit {code}; {(err.splitlines() or [''])[0][:200]}"
    problem = case.check(code, out, err) if case.check is not None else None
    if problem:
        return "accepted-bad", f"{case.what}: {problem}"
    return outcome, ""


def _write(folder: Path, name: str, text: str) -> Path:
    path = folder / name
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    return path


def run_class(kind: str, count: int, make, folder: Path, limit_s: float, tally: dict, examples: dict) -> None:
    """``make(i, case_folder) -> Case``: each case run, judged and counted."""
    for i in range(count):
        case_folder = folder / f"{kind}_{i}"
        case_folder.mkdir()
        try:
            case = make(i, case_folder)
        except Exception as error:  # noqa: BLE001 (a generator bug is counted apart, never blamed on the commands)
            tally[kind]["generator error"] += 1
            examples["generator error"].append(f"{kind} {i}: {type(error).__name__}: {error}")
            continue
        if case.run is not None:
            try:
                code, out, err = case.run()
                outcome = f"exit {code}"
            except Exception as error:  # noqa: BLE001 (a timeout of the subprocess: a hang)
                outcome, out, err = ("hang" if "Timeout" in type(error).__name__ else "escaped"), "", f"{type(error).__name__}: {error}"
        else:
            outcome, out, err = run_one(case.argv, limit_s)
        counted, message = judge(case, outcome, out, err)
        tally[kind][counted] += 1
        if counted in BAD and len(examples[counted]) < 5:
            examples[counted].append(f"{kind} {i}: {message}")


def main_script(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    for kind, count in DEFAULT_COUNTS.items():
        parser.add_argument(f"--{kind}" if kind not in ("scenario", "log", "path") else f"--{kind}s", type=int, default=count,
                            dest=kind.replace("-", "_"))
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--limit-s", type=float, default=60.0, help="per-case time limit (a hang beyond it)")
    args = parser.parse_args(argv)
    signal.signal(signal.SIGALRM, _alarm)
    documents = builtin_documents()
    scenario = load_scenario("uav_hills")
    rows = flight_log_rows(scenario.terrain)
    samples = np.linspace(scenario.start_m, scenario.goal_m, 20)
    tally = collections.defaultdict(collections.Counter)
    examples = collections.defaultdict(list)
    tic = time.perf_counter()
    kinds = list(DEFAULT_COUNTS)
    with tempfile.TemporaryDirectory(prefix="fuzz_inputs_") as tmp:
        folder = Path(tmp)
        base = make_base(folder / "base")
        good_log = _write(folder, "good.csv", ",".join(LOG_COLUMNS) + "\n" + "\n".join(",".join(f"{v:.10g}" for v in r) for r in rows) + "\n")

        def rng(kind: str, i: int) -> np.random.Generator:
            return np.random.default_rng([args.seed, kinds.index(kind), i])

        def mutated(kind: str, name: str, text_of, argv_of):
            return lambda i, case: Case(argv_of(_write(case, name, text_of(rng(kind, i))), case), NO_CRASH, "no internal error")

        run_class("scenario", args.scenario, mutated("scenario", "fuzz.toml", lambda r: scenario_text(r, documents),
                                                     lambda p, c: ["plan", p, "--seed", "0", "--budget", "60", "--quiet", "--out", c / "out"]),
                  folder, args.limit_s, tally, examples)
        run_class("log", args.log, mutated("log", "flight.csv", lambda r: flight_log_text(r, rows),
                                           lambda p, c: ["check", p, "--scenario", "uav_hills", "--no-figures", "--out", c / "out"]),
                  folder, args.limit_s, tally, examples)
        run_class("path", args.path, mutated("path", "path.json", lambda r: path_json_text(r, path_payload(samples)),
                                             lambda p, c: ["check", good_log, "--scenario", "uav_hills", "--path", p, "--no-figures",
                                                           "--out", c / "out"]),
                  folder, args.limit_s, tally, examples)
        for kind, make in {**IN_PROCESS, **SUBPROCESS}.items():
            run_class(kind, getattr(args, kind.replace("-", "_")), lambda i, case, make=make, kind=kind: make(i, rng(kind, i), case, base),
                      folder, args.limit_s, tally, examples)
    total = sum(sum(c.values()) for c in tally.values())
    print(f"{total} cases in {time.perf_counter() - tic:.0f} s (seed {args.seed}, limit {args.limit_s:g} s per case)")
    for kind, counts in tally.items():
        print(f"  {kind:12s} {sum(counts.values()):5d}: " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items())))
    bad = {k: sum(c[k] for c in tally.values()) for k in BAD}
    print(f"internal errors (exit 4, a traceback with --debug): {bad['exit 4']}; escaped exceptions: {bad['escaped']}; "
          f"hangs: {bad['hang']}; accepted-bad: {bad['accepted-bad']}")
    for outcome, lines in examples.items():
        for line in lines:
            print(f"  {outcome}: {line}")
    return 1 if any(bad.values()) or sum(c["generator error"] for c in tally.values()) else 0


if __name__ == "__main__":
    sys.exit(main_script())
