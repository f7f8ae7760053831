"""The docs-examples runner (``bench/docs_examples.py``): how it reads a document's blocks and their
directives, how it runs and judges them, and every quick example of README.md and docs/*.md run
as written.

The convention is the runner's docstring and docs/performance.md, "Docs examples".
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from bench import docs_examples as de

ROOT = Path(__file__).resolve().parents[2]


def _blocks(tmp_path: Path, text: str) -> list[de.Block]:
    doc = tmp_path / "doc.md"
    doc.write_text(text, encoding="utf-8")
    return de.read_blocks(doc)


# ------------------------------------------------------------------------------------------ directives


def test_a_block_without_a_directive_is_a_quick_example():
    d = de.parse_directive("Some prose before the fence.")
    assert d == de.Directive() and d.example and d.tier == "quick" and d.exit_code == 0


def test_every_directive_word_is_read():
    d = de.parse_directive("<!-- example: slow, needs geo, exit 1, continues, file my.toml, load only, timeout 30 -->")
    assert (d.tier, d.needs, d.exit_code, d.continues, d.file, d.load_only, d.timeout_s) == (
        "slow", ("geo",), 1, True, "my.toml", True, 30.0)
    assert d.problem is None
    assert de.parse_directive("<!--example:long-->").tier == "long"


def test_not_an_example_keeps_its_reason():
    d = de.parse_directive("<!-- not an example: the output of the command above -->")
    assert not d.example and d.reason == "the output of the command above"


@pytest.mark.parametrize("words", ["slwo", "exit one", "needs goe", "file ../x.toml", "timeout -3"])
def test_an_unknown_or_malformed_word_is_a_problem_naming_it(words):
    d = de.parse_directive(f"<!-- example: {words} -->")
    assert d.problem is not None and repr(words.split(",")[0]) in d.problem


# ------------------------------------------------------------------------------------------ blocks


def test_blocks_their_lines_languages_and_directives(tmp_path):
    blocks = _blocks(tmp_path, "# T\n\n<!-- example: slow -->\n\n```sh\necho a\n```\n\ntext\n```toml\nx = 1\n```\n"
                               "<!-- not an example: output -->\n```\nplain\n```\n")
    assert [(b.line, b.lang, b.runnable, b.directive.tier, b.directive.example) for b in blocks] == [
        (5, "sh", True, "slow", True), (10, "toml", True, "quick", True), (14, "", False, "quick", False)]
    assert blocks[0].text == "echo a\n"


def test_an_indented_fence_in_a_list_and_a_longer_fence_holding_a_shorter_one(tmp_path):
    blocks = _blocks(tmp_path, "- item\n\n   ```bash\n   echo in list\n   ```\n\n````markdown\n```sh\nnot a block\n```\n````\n")
    assert [(b.lang, b.text) for b in blocks] == [("bash", "echo in list\n"), ("markdown", "```sh\nnot a block\n```\n")]


def test_shell_commands_join_continuations_and_skip_comments(tmp_path):
    (block,) = _blocks(tmp_path, "```sh\n# a comment\nflightworthy batch \\\n    --out runs/x   # why\n\necho b\n```\n")
    assert de.shell_commands(block) == [de.Command("flightworthy batch --out runs/x # why", 3), de.Command("echo b", 6)]


def test_console_commands_carry_their_expected_output(tmp_path):
    (block,) = _blocks(tmp_path, "```console\n$ echo one \\\n> two\none two\n$ true\n$ printf 'a\\nb\\n'\na\n...\n```\n")
    assert de.shell_commands(block) == [de.Command("echo one two", 2, ("one two",)), de.Command("true", 5),
                                        de.Command("printf 'a\\nb\\n'", 6, ("a", "..."))]


def test_expected_lines_must_appear_in_order():
    output = "start\n  verdict   FLYABLE\nend\n"
    assert de.output_matches(["verdict FLYABLE", "...", "end"], output) is None
    assert de.output_matches(["end", "start"], output) == "start"
    assert de.output_matches(["FLYABLE"], output) == "FLYABLE"  # a whole line, not a part of one


# ------------------------------------------------------------------------------------------ running


def _run(tmp_path: Path, text: str, tiers=("quick",)) -> list[de.Row]:
    doc = tmp_path / "doc.md"
    doc.write_text(text, encoding="utf-8")
    return de.run([doc], de.Options(frozenset(tiers)), parent=tmp_path, files=[])


def test_a_shell_example_passes_fails_on_its_exit_code_and_stops_there(tmp_path):
    rows = _run(tmp_path, "```sh\ntrue\nfalse\necho never\n```\n<!-- example: exit 3 -->\n```sh\nexit 3\n```\n")
    assert [(r.command, r.result, r.exit_code) for r in rows] == [
        ("true", "pass", 0), ("false", "FAIL", 1), ("exit 3", "pass", 3)]
    assert "the doc says 0" in rows[1].detail


def test_a_continuing_block_runs_in_the_folder_before_it_and_is_skipped_after_a_failure(tmp_path):
    rows = _run(tmp_path, "```sh\necho hi > f.txt\n```\n<!-- example: continues -->\n```sh\ntest -f f.txt\n```\n"
                          "```sh\nfalse\n```\n<!-- example: continues -->\n```sh\ntrue\n```\n"
                          "```sh\ntest -f f.txt\n```\n")
    assert [r.result for r in rows] == ["pass", "pass", "FAIL", "skip", "FAIL"]  # a new block: a new folder
    assert "did not pass" in rows[3].detail


def test_console_output_and_tracebacks_are_judged(tmp_path):
    rows = _run(tmp_path, "```console\n$ echo yes\nyes\n$ echo no\nyes\n```\n```python\nraise SystemExit(0) if False else 1/0\n```\n")
    assert [r.result for r in rows] == ["pass", "FAIL", "FAIL"]
    assert "lacks the documented line 'yes'" in rows[1].detail and "traceback" in rows[2].detail


def test_tiers_skips_and_problems(tmp_path):
    rows = _run(tmp_path, "<!-- example: slow -->\n```sh\ntrue\n```\n<!-- not an example: a synopsis -->\n```sh\nx|y\n```\n"
                          "<!-- example: quikc -->\n```sh\ntrue\n```\n```text\nnot run\n```\n")
    assert [(r.result, r.detail.split(":")[0]) for r in rows] == [
        ("skip", "slow"), ("skip", "not an example"), ("FAIL", "unknown word in <!-- example")]


def test_a_command_that_runs_too_long_is_ended(tmp_path):
    rows = _run(tmp_path, "<!-- example: timeout 0.5 -->\n```sh\nsleep 30\n```\n")
    assert rows[0].result == "FAIL" and rows[0].exit_code is None and rows[0].seconds < 10


def test_file_blocks_are_read_by_the_project_loaders(tmp_path):
    rows = _run(tmp_path, "```json\n{\"a\": 1}\n```\n```toml\nx = [1,\n```\n"
                          "<!-- example: load only, file s.toml -->\n```toml\nname = \"s\"\n[terrain]\nkind = \"gaussian\"\n```\n")
    assert [(r.command, r.result) for r in rows] == [("json.loads(doc-1.json)", "pass"), ("tomllib.loads(doc-4.toml)", "FAIL"),
                                                    ("load_scenario(s.toml)", "FAIL")]
    assert "s.toml" in rows[2].detail  # the loader's own message, naming the file


# ------------------------------------------------------------------------------------------ the docs


def _documents() -> list[Path]:
    return [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]


def test_the_docs_follow_the_convention():
    """No directive word a reader cannot act on, and every non-example says why."""
    problems = [f"{b.doc}:{b.line}: {b.directive.problem or 'no reason'}" for path in _documents()
                for b in de.read_blocks(path, name=str(path.relative_to(ROOT)))
                if b.directive.problem or (not b.directive.example and not b.directive.reason)]
    assert not problems


@pytest.mark.slow
@pytest.mark.jsbsim
@pytest.mark.skipif(os.environ.get(de.RUNNING) == "1", reason="run by a docs example itself: no examples inside examples")
def test_every_quick_example_of_the_docs_runs_as_written(tmp_path):
    rows = de.run(_documents(), de.Options(frozenset({"quick"})), parent=tmp_path)
    ran = [r for r in rows if r.result != "skip"]
    assert len(ran) >= 13  # the quick examples: README.md's, api.md, batch.md, geo.md, reference-planners.md, scenario-format.md
    failed = [f"{r.doc}:{r.line}: {r.command}: {r.detail}" for r in ran if r.result != "pass"]
    assert not failed, "docs examples that do not run as written (python -m bench.docs_examples --quick --file DOC):\n" + "\n".join(failed)
