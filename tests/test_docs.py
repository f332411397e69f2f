"""The design of record is inside the repository, and every citation of it resolves."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DESIGN = ROOT / "docs" / "design.md"
SOURCES = [
    p
    for p in ROOT.rglob("*")
    if p.suffix in {".py", ".md", ".yaml", ".msg", ".action", ".toml"}
    and not {".venv", "build", ".git"} & set(p.relative_to(ROOT).parts)
]


def test_every_section_cited_in_the_code_exists():
    sections = set(re.findall(r"^## (\d+)\. ", DESIGN.read_text(), flags=re.M))
    cited = {
        (str(p.relative_to(ROOT)), n)
        for p in SOURCES
        for n in re.findall(r"docs/design\.md §(\d+)", p.read_text(errors="replace"))
    }
    assert cited, "nothing cites the design: the pattern is wrong"
    assert {n for _, n in cited} <= sections, sorted(c for c in cited if c[1] not in sections)


def test_nothing_points_outside_the_repository_for_its_design():
    outside = [
        str(p.relative_to(ROOT))
        for p in SOURCES
        if re.search(r"\bshared/(DESIGN|seeds)", p.read_text(errors="replace"))
        and p != Path(__file__).resolve()
    ]
    assert outside == []
