"""A figure has one home (docs/performance.md for speed, docs/results.md for outcomes); where another page
still quotes one, it must be the home's."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
NUMBER = re.compile(r"(?<![\w.])\d+\.\d+(?:–\d+\.\d+)?")


def _paragraph(text: str, opening: str) -> str:
    start = text.index(opening)
    end = text.find("\n\n", start)
    return text[start:end if end > 0 else None]


def test_the_readme_s_speed_figures_are_performance_md_s():
    quoted = _paragraph((ROOT / "README.md").read_text(), "Against `bef1828`")
    home = (ROOT / "docs" / "performance.md").read_text()
    numbers = NUMBER.findall(quoted)
    assert len(numbers) >= 6, quoted
    missing = [n for n in numbers if n not in home]
    assert not missing, f"README quotes {missing}, which docs/performance.md does not have"


def test_no_page_but_performance_md_holds_a_table_of_speed_figures():
    for page in (ROOT / "docs").glob("*.md"):
        if page.name in ("performance.md", "cli.md"):
            continue
        for n, line in enumerate(page.read_text().splitlines(), 1):
            if line.startswith("|") and re.search(r"`(planner|eye|sim|system|arbiter|mapper)\.[a-z_0-9]+_(ms|ratio)`",
                                                  line) and re.search(r"\d+\.\d+ ms", line):
                raise AssertionError(f"{page.name}:{n} quotes a speed figure in a table: link performance.md")
