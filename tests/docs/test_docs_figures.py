"""Every image README.md and docs/*.md show is made by ``python -m bench.docs_figures`` (docs/performance.md,
"Docs figures"), and every figure that command makes is shown somewhere."""

from __future__ import annotations

import re
from pathlib import Path

from bench.docs_figures import FIGURES

ROOT = Path(__file__).resolve().parents[2]
IMAGE = re.compile(r"!\[[^\]]*\]\(([^)\s]+)\)")


def shown_images() -> set[str]:
    """The files in docs/img that README.md and docs/*.md show (Markdown image links)."""
    found = set()
    for doc in (ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))):
        for target in IMAGE.findall(doc.read_text(encoding="utf-8")):
            path = (doc.parent / target).resolve()
            assert path.is_file(), f"{doc.name} shows {target}, which does not exist"
            found.add(str(path.relative_to(ROOT)))
    return found


def test_every_image_shown_is_regenerated_by_docs_figures():
    listed = {f"docs/img/{figure.name}" for figure in FIGURES}
    shown = shown_images()
    assert shown, "the scan finds the docs' images"
    assert shown == listed


def test_the_image_scan_reads_markdown_image_links():
    assert IMAGE.findall("text ![a KML](docs/img/x.png) and [a link](y.md) ![](img/z.png)") == ["docs/img/x.png", "img/z.png"]
