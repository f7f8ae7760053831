"""Every code comment or docstring (of the .py files, and the comments of the .toml files) that cites a
README or docs section, ``README, "Heading"`` or ``docs/x.md, "Heading"``, cites a heading that exists
(the heading itself, or its part before a colon)."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SOURCES = ("flightworthy", "planners", "aircraft", "flight", "pipeline", "bench", "tests")
# README or docs/<name>.md, an optional comma, then the quoted heading (straight or curly quotes)
CITATION = re.compile(r'(README(?:\.md)?|docs/[\w-]+\.md),?[ \t]+["“]([^"”\n]+)["”]')
OPEN_CITATION = re.compile(r'(README(?:\.md)?|docs/[\w-]+\.md),?[ \t]+["“][^"”\n]*$')  # its heading goes on on the next line


def citations(text: str) -> list[tuple[str, str, int]]:
    """(document, heading, line) of each citation in ``text``; a quote that wraps onto the next line is joined."""
    lines = text.splitlines()
    found = []
    for number, line in enumerate(lines, start=1):
        joined = line
        if number < len(lines) and OPEN_CITATION.search(line):
            joined = f"{line} {lines[number].strip().lstrip('#').strip()}"
        found += [(m.group(1), " ".join(m.group(2).split()), number) for m in CITATION.finditer(joined) if m.start() < len(line)]
    return found


def headings(document: Path) -> set[str]:
    """Every heading of a Markdown file, as written (backticks dropped), and its part before a colon."""
    found = set()
    in_code = False
    for line in document.read_text(encoding="utf-8").splitlines():
        if line.startswith("```"):
            in_code = not in_code
        elif not in_code and (match := re.match(r"#+\s+(.*\S)", line)):
            text = match.group(1).replace("`", "")
            found.update({text, text.split(":", 1)[0]})
    return found


def _document(name: str) -> Path:
    return ROOT / ("README.md" if name.startswith("README") else name)


def test_every_cited_section_exists():
    missing = []
    count = 0
    for folder in SOURCES:
        for path in sorted(p for suffix in ("*.py", "*.toml") for p in (ROOT / folder).rglob(suffix)):
            if path == Path(__file__).resolve():  # its own examples
                continue
            for document, heading, line in citations(path.read_text(encoding="utf-8")):
                count += 1
                target = _document(document)
                if not target.is_file() or heading.replace("`", "") not in headings(target):
                    missing.append(f"{path.relative_to(ROOT)}:{line}: {document}, \"{heading}\"")
    assert count > 15  # the scan sees the code's citations
    assert not missing, "citations of sections that do not exist:\n" + "\n".join(missing)


def test_the_scan_finds_citations_and_their_lines():
    text = 'x = 1\n# the rule (README, "Flyability")\n"""see docs/batch.md "No orphans" and\ndocs/geo.md, "Registration:\n  one convention"."""\n'
    assert citations(text) == [("README", "Flyability", 2), ("docs/batch.md", "No orphans", 3),
                               ("docs/geo.md", "Registration: one convention", 4)]
    assert citations('open(ROOT / "README.md").read_text()') == []


def test_headings_are_read_outside_code_blocks(tmp_path):
    document = tmp_path / "d.md"
    document.write_text("# Title\n\n## Registration: one convention\n\n```toml\n# not a heading\n```\n### `check` itself\n")
    assert headings(document) == {"Title", "Registration: one convention", "Registration", "check itself"}
