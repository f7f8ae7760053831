"""Every example in README.md and docs/*.md, run as written, and judged.

An example is a fenced block of shell (```` ```bash ````, ```` ```sh ````, ```` ```shell ````,
```` ```console ````), Python (```` ```python ````) or a file to paste (```` ```toml ````,
```` ```json ````). Any other fence (plain ```` ``` ````, ```` ```text ````) is prose: a diagram, an
output, a formula. The convention a doc follows (docs/performance.md, "Docs examples"):

* A block is an example unless the line before its fence (blank lines between allowed) is
  ``<!-- not an example: REASON -->``; the runner lists it as skipped with the reason.
* ``<!-- example: WORD, WORD ... -->`` before the fence says how to run it. Words:
  ``slow`` (more than about a minute: left out of ``--quick``), ``long`` (hours: run only with
  ``--long``), ``needs EXTRA`` (an optional extra of pyproject.toml, e.g. ``needs geo``: skipped
  when its packages are not installed), ``exit N`` (every command of the block exits N, e.g.
  ``exit 1`` for a NOT_FLYABLE verdict; default 0), ``timeout S`` (seconds per command),
  ``continues`` (runs in the folder of the example before it in the same document, after it, so it
  may use its files; skipped when that one did not pass), ``file NAME`` (a TOML or JSON block is
  written as NAME), ``load only`` (a scenario is loaded, not flown).
* Shell blocks: each command (a line, ``\\`` continues it) runs with ``bash -c`` in the block's
  folder, a fresh copy of the repository's files (what a clone has), with this Python's scripts
  first on ``PATH``. A command that runs ``pip install`` gets a fresh virtual environment of its
  own in that folder (the runner's own stays untouched), which the block's later commands, and
  the blocks that continue it, use. Each command runs on its own, so a ``cd`` lasts for its line
  only (``cd x && cmd``). Lines starting ``#`` are comments. In ``console`` blocks
  commands start with ``$ `` and the lines after a command are its expected output: each must
  appear in order in what the command printed (``...`` matches anything).
* Python blocks run as a script in the block's folder.
* TOML and JSON blocks are written to a file (``file NAME``, else ``<doc>-<line>.toml``) and read
  by the project's own loaders: a ``[batch]`` table by ``load_batch``, a ``[terrain]`` or
  ``[start]`` table by ``load_scenario``, and a scenario is then planned and flown,
  ``flightworthy fly FILE --seed 1 --report``, which must say FLYABLE (exit 0; ``exit 1`` if the
  doc says otherwise) unless ``load only``. Other TOML must parse; JSON must parse.
* A command passes when it exits as documented within its timeout (quick 120 s, slow 1800 s,
  long 6 h per command unless ``timeout S``) and prints no Python traceback.

Run: ``python -m bench.docs_examples`` (every example but the long ones; prints a table of
file, line, command, exit code, seconds and result, writes ``bench/results/docs_examples.json``);
``--quick`` the quick ones only (what ``tests/docs/test_docs_examples.py`` runs);
``--file DOC ...`` these documents only (``--file docs/*.md``: all but README); ``--long`` the
long ones too; ``--keep`` keeps the folders. Exit 0 when every example that ran passed, 1
otherwise. Every example runs with ``FLIGHTWORTHY_DOCS_EXAMPLE=1`` in its environment, so a test
suite an example runs (README's ``pytest``) skips the test that runs the docs' examples.
"""

from __future__ import annotations

import argparse
import functools
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from collections.abc import Callable, Iterable
from dataclasses import dataclass, replace
from importlib import metadata
from pathlib import Path

if __package__ in (None, ""):  # allow `python bench/docs_examples.py`
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "bench" / "results" / "docs_examples.json"
RUNNING = "FLIGHTWORTHY_DOCS_EXAMPLE"  # set in every example's environment: a test suite run by an example runs no examples itself

SHELL = frozenset({"bash", "sh", "shell", "console"})
RUNNABLE = SHELL | {"python", "toml", "json"}
TIMEOUT_S = {"quick": 120.0, "slow": 1800.0, "long": 6 * 3600.0}

FENCE = re.compile(r"^(?P<indent>[ \t]*)(?P<fence>`{3,}|~{3,})[ \t]*(?P<lang>[\w+-]*)")
DIRECTIVE = re.compile(r"^\s*<!--\s*(?P<kind>not an example|example)\s*:\s*(?P<words>.*?)\s*-->\s*$")
PIP_INSTALL = re.compile(r"(?:^|[;&|(]\s*)(?:python3? -m )?pip3? install\b")
TRACEBACK = "Traceback (most recent call last)"


# ------------------------------------------------------------------------------------------ reading docs


@dataclass(frozen=True)
class Directive:
    """What the comment before a fence says about the block (module docstring: the convention)."""

    example: bool = True
    reason: str = ""
    tier: str = "quick"  # quick | slow | long
    needs: tuple[str, ...] = ()
    exit_code: int = 0
    timeout_s: float | None = None
    continues: bool = False
    file: str | None = None
    load_only: bool = False
    problem: str | None = None  # a word the runner does not know: the block fails with it


def parse_directive(comment: str | None) -> Directive:
    """The :class:`Directive` of a line before a fence (``None`` or any other line: the defaults)."""
    match = DIRECTIVE.match(comment or "")
    if match is None:
        return Directive()
    if match["kind"] == "not an example":
        return Directive(example=False, reason=match["words"] or "not an example")
    values: dict = {}
    for word in filter(None, (w.strip() for w in match["words"].split(","))):
        head, _, rest = word.partition(" ")
        rest = rest.strip()
        if word in ("slow", "long"):
            values["tier"] = word
        elif word == "continues":
            values["continues"] = True
        elif word == "load only":
            values["load_only"] = True
        elif head == "needs" and rest in extras():
            values["needs"] = (*values.get("needs", ()), rest)
        elif head == "exit" and rest.isdigit():
            values["exit_code"] = int(rest)
        elif head == "timeout" and _is_number(rest):
            values["timeout_s"] = float(rest)
        elif head == "file" and rest and "/" not in rest:
            values["file"] = rest
        else:
            return Directive(problem=f"unknown word in <!-- example: ... -->: {word!r} (known: slow, long, needs EXTRA "
                             f"(one of {', '.join(extras())}), exit N, timeout S, continues, file NAME, load only)")
    return Directive(**values)


def _is_number(text: str) -> bool:
    try:
        return float(text) > 0
    except ValueError:
        return False


@dataclass(frozen=True)
class Block:
    """One fenced block of a document: where it is, its language, its text and its directive."""

    doc: str  # the document's path relative to the repository, e.g. "docs/batch.md"
    line: int  # the fence's line, 1-based
    lang: str
    text: str
    directive: Directive

    @property
    def runnable(self) -> bool:
        return self.lang in RUNNABLE


def read_blocks(path: Path, *, name: str | None = None) -> list[Block]:
    """Every fenced block of a Markdown file, in order (a fence inside a list item may be indented)."""
    lines = path.read_text(encoding="utf-8").splitlines()
    blocks, i = [], 0
    while i < len(lines):
        match = FENCE.match(lines[i])
        if match is None:
            i += 1
            continue
        fence, indent = match["fence"], len(match["indent"])
        body, j = [], i + 1
        while j < len(lines) and not (lines[j].strip().startswith(fence) and lines[j].strip().strip(fence[0]) == ""):
            body.append(lines[j][indent:] if lines[j][:indent].strip() == "" else lines[j])
            j += 1
        k = i - 1
        while k >= 0 and not lines[k].strip():
            k -= 1
        directive = parse_directive(lines[k] if k >= 0 else None)
        blocks.append(Block(name or path.name, i + 1, match["lang"].lower(), "\n".join(body) + "\n", directive))
        i = j + 1
    return blocks


@dataclass(frozen=True)
class Command:
    """One command of a shell block: its text (continuations joined), its line, its expected output."""

    text: str
    line: int
    expected: tuple[str, ...] = ()


def shell_commands(block: Block) -> list[Command]:
    """The commands of a shell block. ``console``: ``$ `` lines (``> `` continues them), then their output."""
    if block.lang == "console":
        return _console_commands(block)
    commands, pending, start = [], "", 0
    for offset, raw in enumerate(block.text.splitlines(), start=1):
        line = raw.rstrip()
        if not pending and (not line.strip() or line.lstrip().startswith("#")):
            continue
        if not pending:
            start = block.line + offset
        if line.endswith("\\"):
            pending += line[:-1].rstrip() + " "
            continue
        commands.append(Command(" ".join((pending + line.strip()).split()) if pending else line.strip(), start))
        pending = ""
    if pending:
        commands.append(Command(pending.strip(), start))
    return commands


def _console_commands(block: Block) -> list[Command]:
    commands: list[Command] = []
    for offset, raw in enumerate(block.text.splitlines(), start=1):
        line = raw.rstrip()
        if line.startswith("$ "):
            commands.append(Command(line[2:].strip(), block.line + offset))
        elif line.startswith("> ") and commands:
            last = commands[-1]
            commands[-1] = replace(last, text=f"{last.text.removesuffix(chr(92)).rstrip()} {line[2:].strip()}")
        elif commands and line.strip():
            last = commands[-1]
            commands[-1] = replace(last, expected=(*last.expected, line.strip()))
    return commands


def output_matches(expected: Iterable[str], output: str) -> str | None:
    """``None`` when each expected line appears, in order, among the output's lines (``...``: any lines);
    else the first expected line that does not."""
    lines = [" ".join(line.split()) for line in output.splitlines()]
    position = 0
    for want in expected:
        if want == "...":
            continue
        want = " ".join(want.split())
        found = next((i for i in range(position, len(lines)) if lines[i] == want), None)
        if found is None:
            return want
        position = found + 1
    return None


def doc_paths(root: Path = ROOT) -> list[Path]:
    """README.md and every docs/*.md."""
    return [root / "README.md", *sorted((root / "docs").glob("*.md"))]


# ------------------------------------------------------------------------------------------ running


@dataclass
class Row:
    """One line of the table: a command (or a file check) and how it went."""

    doc: str
    line: int
    command: str
    result: str  # pass | FAIL | skip
    exit_code: int | None = None
    seconds: float = 0.0
    detail: str = ""
    block_line: int = 0
    tier: str = "quick"

    def as_dict(self) -> dict:
        return {"file": self.doc, "line": self.line, "block_line": self.block_line, "command": self.command, "tier": self.tier,
                "exit_code": self.exit_code, "seconds": round(self.seconds, 3), "result": self.result, "detail": self.detail}


@dataclass
class Folder:
    """The folder a chain of blocks runs in, and the environment its commands see."""

    path: Path
    env: dict[str, str]
    venv: Path | None = None


def repository_files(root: Path = ROOT) -> list[str]:
    """The files a clone of the repository has, as the working tree holds them now (tracked and new, not ignored)."""
    listed = subprocess.run(["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"], cwd=root,
                            capture_output=True, check=True).stdout.decode()
    return [name for name in listed.split("\0") if name and (root / name).is_file()]


def fresh_folder(parent: Path, label: str, files: list[str], root: Path = ROOT) -> Folder:
    """A new folder under ``parent`` with a copy of the repository's files and the examples' environment."""
    path = Path(tempfile.mkdtemp(prefix=f"{label}-", dir=parent))
    for name in files:
        target = path / name
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(root / name, target)
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    env["PATH"] = os.pathsep.join([str(Path(sys.executable).parent), env.get("PATH", "")])
    env[RUNNING] = "1"
    return Folder(path, env)


def _fresh_venv(folder: Folder, timeout_s: float) -> str | None:
    """Give ``folder`` a virtual environment of its own (for ``pip install``); ``None`` or why it failed."""
    venv = folder.path / ".venv-example"
    done = subprocess.run([sys.executable, "-m", "venv", str(venv)], capture_output=True, text=True, timeout=timeout_s)
    if done.returncode != 0:
        return f"python -m venv failed: {done.stderr.strip()[-300:]}"
    folder.venv = venv
    folder.env["VIRTUAL_ENV"] = str(venv)
    folder.env["PATH"] = os.pathsep.join([str(venv / "bin"), folder.env["PATH"]])
    return None


def run_command(command: str, folder: Folder, timeout_s: float) -> tuple[int | None, str, float]:
    """Run one command with ``bash -c`` in the folder: (exit code or None on time-out, output, seconds).

    The command runs in a session of its own, so a time-out ends it and everything it started
    (its process group), and nothing else.
    """
    t0 = time.perf_counter()
    process = subprocess.Popen(["bash", "-c", command], cwd=folder.path, env=folder.env, stdin=subprocess.DEVNULL,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, errors="replace",
                               start_new_session=True)
    try:
        output, _ = process.communicate(timeout=timeout_s)
        code: int | None = process.returncode
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        output, _ = process.communicate()
        code = None
    return code, output, time.perf_counter() - t0


def _judge(code: int | None, output: str, expected_code: int, timeout_s: float, expected_lines=()) -> tuple[str, str]:
    if code is None:
        return "FAIL", f"timed out after {timeout_s:.0f} s (a longer example says <!-- example: slow --> or timeout S)"
    if TRACEBACK in output:
        return "FAIL", "printed a Python traceback: " + _tail(output)
    if code != expected_code:
        return "FAIL", f"exit {code}, the doc says {expected_code}: " + _tail(output)
    missing = output_matches(expected_lines, output)
    if missing is not None:
        return "FAIL", f"output lacks the documented line {missing!r}: " + _tail(output)
    return "pass", ""


def _tail(output: str, lines: int = 6) -> str:
    kept = [line for line in output.strip().splitlines() if line.strip()][-lines:]
    return " | ".join(kept)[-900:]


@functools.cache
def extras() -> dict[str, list[str]]:
    """pyproject.toml's optional extras: name -> requirements."""
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]


def extra_missing(extra: str) -> str | None:
    """Why an optional extra of pyproject.toml is not usable here (``None``: its packages are installed)."""
    for requirement in extras()[extra]:
        name = re.split(r"[<>=!~\[; ]", requirement, maxsplit=1)[0]
        try:
            metadata.version(name)
        except metadata.PackageNotFoundError:
            return f"needs the extra {extra!r}: {name} is not installed (pip install 'flightworthy[{extra}]')"
    return None


@dataclass(frozen=True)
class Options:
    """Which tiers run and what to keep."""

    tiers: frozenset[str] = frozenset({"quick", "slow"})
    keep: bool = False


def run_doc(blocks: list[Block], parent: Path, files: list[str], options: Options,
            on_row: Callable[[Row], None] = lambda row: None, root: Path = ROOT) -> list[Row]:
    """Run a document's examples in order; every block's rows (passes, failures and skips)."""
    rows: list[Row] = []
    folder: Folder | None = None
    previous_passed = False
    for block in blocks:
        if not block.runnable:
            continue
        d = block.directive
        label = f"{Path(block.doc).stem}-{block.line}"
        skip = _skip_reason(block, options, previous_passed)
        if skip is not None:
            rows.append(Row(block.doc, block.line, _summary(block), "skip", detail=skip, block_line=block.line, tier=d.tier))
            on_row(rows[-1])
            if d.example:
                previous_passed = False
            continue
        if not d.continues or folder is None:
            folder = fresh_folder(parent, label, files, root)
        block_rows = run_block(block, folder, on_row)
        rows += block_rows
        previous_passed = all(r.result == "pass" for r in block_rows)
    return rows


def _skip_reason(block: Block, options: Options, previous_passed: bool) -> str | None:
    d = block.directive
    if not d.example:
        return f"not an example: {d.reason}"
    if d.problem is None and d.tier not in options.tiers:
        return {"slow": "slow: runs without --quick", "long": "long: runs with --long"}[d.tier]
    for extra in d.needs:
        if (why := extra_missing(extra)) is not None:
            return why
    if d.continues and not previous_passed:
        return "continues the example before it, which did not run or did not pass"
    return None


def _summary(block: Block) -> str:
    if block.lang in SHELL:
        commands = shell_commands(block)
        return commands[0].text if len(commands) == 1 else f"{len(commands)} commands" + (f": {commands[0].text} ..." if commands else "")
    return f"{block.lang} block"


def run_block(block: Block, folder: Folder, on_row: Callable[[Row], None] = lambda row: None) -> list[Row]:
    """Run one example block in ``folder``; its rows. A shell block stops at its first failing command."""
    d = block.directive
    timeout_s = d.timeout_s or TIMEOUT_S[d.tier]
    rows: list[Row] = []

    def add(row: Row) -> Row:
        row.block_line, row.tier = block.line, d.tier
        rows.append(row)
        on_row(row)
        return row

    if d.problem is not None:
        add(Row(block.doc, block.line, _summary(block), "FAIL", detail=d.problem))
        return rows
    if block.lang in SHELL:
        commands = shell_commands(block)
        if not commands:
            add(Row(block.doc, block.line, "(no command)", "FAIL", detail="a shell example with no command"))
        for command in commands:
            if PIP_INSTALL.search(command.text) and folder.venv is None and (why := _fresh_venv(folder, timeout_s)):
                add(Row(block.doc, command.line, command.text, "FAIL", detail=why))
                break
            code, output, seconds = run_command(command.text, folder, timeout_s)
            result, detail = _judge(code, output, d.exit_code, timeout_s, command.expected)
            if add(Row(block.doc, command.line, command.text, result, code, seconds, detail)).result != "pass":
                break
        return rows
    if block.lang == "python":
        script = folder.path / f"{Path(block.doc).stem}-{block.line}.py"
        script.write_text(block.text)
        code, output, seconds = run_command(f"python {script.name}", folder, timeout_s)
        result, detail = _judge(code, output, d.exit_code, timeout_s)
        add(Row(block.doc, block.line + 1, f"python {script.name}", result, code, seconds, detail))
        return rows
    for row in check_file_block(block, folder, timeout_s):
        add(row)
    return rows


def check_file_block(block: Block, folder: Folder, timeout_s: float) -> list[Row]:
    """A TOML or JSON block: written to its file, read by the project's loader; a scenario also flown."""
    d = block.directive
    name = d.file or f"{Path(block.doc).stem}-{block.line}.{block.lang}"
    path = folder.path / name
    path.write_text(block.text, encoding="utf-8")
    t0 = time.perf_counter()
    kind, problem = load_file(path, block.lang)
    check = f"{kind}({name})"
    row = Row(block.doc, block.line + 1, check, "pass" if problem is None else "FAIL", None, time.perf_counter() - t0, problem or "")
    if problem is not None or kind != "load_scenario" or d.load_only:
        return [row]
    command = f"flightworthy fly {name} --seed 1 --report --out runs/{path.stem}"
    code, output, seconds = run_command(command, folder, timeout_s)
    result, detail = _judge(code, output, d.exit_code, timeout_s)
    if result != "pass" and code is not None:
        detail = f"{detail} ({'FLYABLE' if code == 0 else 'NOT_FLYABLE' if code == 1 else 'error'} as pasted)"
    return [row, Row(block.doc, block.line + 1, command, result, code, seconds, detail)]


def load_file(path: Path, lang: str) -> tuple[str, str | None]:
    """(the loader used, ``None`` or the problem it found) for a pasted file."""
    if lang == "json":
        try:
            json.loads(path.read_text(encoding="utf-8"))
        except ValueError as error:
            return "json.loads", str(error)
        return "json.loads", None
    try:
        table = tomllib.loads(path.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as error:
        return "tomllib.loads", f"not TOML: {error}"
    from pipeline.errors import ConfigError  # noqa: PLC0415 - the project is imported only when a file is checked

    if "batch" in table:
        from pipeline.config.batch_file import load_batch  # noqa: PLC0415 - as above

        loader: Callable = load_batch
    elif "terrain" in table or "start" in table:
        from pipeline.config.scenario import load_scenario  # noqa: PLC0415 - as above

        loader = load_scenario
    else:
        return "tomllib.loads", None
    try:
        loader(path)
    except ConfigError as error:
        return loader.__name__, str(error).replace("\n", " | ")
    return loader.__name__, None


# ------------------------------------------------------------------------------------------ the command


def run(docs: list[Path], options: Options, on_row: Callable[[Row], None] = lambda row: None,
        parent: Path | None = None, root: Path = ROOT, files: list[str] | None = None) -> list[Row]:
    """Every example of ``docs``, each chain of blocks in a folder of its own under ``parent`` (a temporary
    one by default) holding ``files`` of ``root`` (default: every file a clone has)."""
    files = repository_files(root) if files is None else files
    own = parent is None
    base = Path(tempfile.mkdtemp(prefix="docs-examples-")) if own else parent
    rows: list[Row] = []
    try:
        for doc in docs:
            name = str(doc.resolve().relative_to(root.resolve())) if doc.resolve().is_relative_to(root.resolve()) else str(doc)
            rows += run_doc(read_blocks(doc, name=name), base, files, options, on_row, root)
    finally:
        if own and not options.keep:
            shutil.rmtree(base, ignore_errors=True)
        elif own:
            print(f"kept: {base}", file=sys.stderr)
    return rows


def print_row(row: Row) -> None:
    code = "-" if row.exit_code is None else str(row.exit_code)
    command = row.command if len(row.command) <= 72 else row.command[:69] + "..."
    print(f"{row.doc:28s} {row.line:5d}  {command:72s} {code:>4s} {row.seconds:8.1f}  {row.result}"
          + (f"  {row.detail}" if row.detail and row.result != "pass" else ""), flush=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the quick examples only (no slow or long ones)")
    parser.add_argument("--long", action="store_true", help="the long examples too (hours)")
    parser.add_argument("--file", action="extend", nargs="+", type=Path, metavar="DOC", help="these documents only (e.g. docs/*.md)")
    parser.add_argument("--keep", action="store_true", help="keep the examples' folders (their path is printed)")
    parser.add_argument("--out", type=Path, default=RESULTS, help=f"JSON results (default {RESULTS.relative_to(ROOT)})")
    args = parser.parse_args(argv)
    if args.quick and args.long:
        parser.error("--quick and --long exclude each other")
    docs = [d if d.is_absolute() else Path.cwd() / d for d in args.file] if args.file else doc_paths()
    for doc in docs:
        if not doc.is_file():
            parser.error(f"--file {doc}: no such file")
    tiers = {"quick"} if args.quick else {"quick", "slow", "long"} if args.long else {"quick", "slow"}
    options = Options(frozenset(tiers), keep=args.keep)
    print(f"{'file':28s} {'line':>5s}  {'command':72s} {'exit':>4s} {'seconds':>8s}  result", flush=True)
    t0 = time.perf_counter()
    rows = run(docs, options, print_row)
    failed = [r for r in rows if r.result == "FAIL"]
    counts = {k: sum(r.result == k for r in rows) for k in ("pass", "FAIL", "skip")}
    wall_s = time.perf_counter() - t0
    print(f"{counts['pass']} passed, {counts['FAIL']} failed, {counts['skip']} skipped in {wall_s:.0f} s "
          f"({', '.join(sorted(tiers))}; load average {os.getloadavg()[0]:.1f})")
    from pipeline.io import write_json_atomic  # noqa: PLC0415 - only when there is something to write

    write_json_atomic(args.out, {"tiers": sorted(tiers), "docs": [str(d) for d in docs], "wall_s": wall_s, "counts": counts,
                                 "rows": [r.as_dict() for r in rows]})
    print(args.out)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
