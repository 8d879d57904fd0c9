"""The design documents the code cites live in ``docs/`` and exist, sections included."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
CODE_DIRS = ("safety_filter", "platforms", "benchmarks", "tests", "examples")

#: ``docs/<page>.md`` optionally followed by a section number ("docs/model.md section 3").
CITATION = re.compile(r"docs/([A-Za-z0-9_-]+\.md)`*(?:\s*\(?section (\d+))?")
#: Design notes that used to be cited from outside the repository.
OUTSIDE = re.compile(
    r"(?<![\w/])(?:MODEL|FILTER|PROTOCOLS|BENCHMARKING|ARCHITECTURE|STYLE)\.md"
    r"|shared/(?:design|seeds)\b|shared/\S*\.md"
)
LINK = re.compile(r"\]\(([^)#\s]+\.md)(?:#[^)]*)?\)")


def _code_files() -> list[Path]:
    files = [path for name in CODE_DIRS for path in sorted((ROOT / name).rglob("*.py"))]
    return [path for path in files if path.resolve() != Path(__file__).resolve()]


def _sections(page: Path) -> set[str]:
    return set(re.findall(r"^##\s+(\d+)\.", page.read_text(encoding="utf-8"), flags=re.M))


def _citations() -> list[tuple[Path, int, str, str | None]]:
    found = []
    for path in _code_files() + sorted(ROOT.glob("*.md")):
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            for match in CITATION.finditer(line):
                found.append((path, number, match.group(1), match.group(2)))
    return found


def test_the_code_cites_the_docs():
    assert _citations(), "no docs/<page>.md citation found in the code"


def test_every_cited_page_and_section_exists():
    missing = []
    for path, number, page, section in _citations():
        where = f"{path.relative_to(ROOT)}:{number}"
        target = DOCS / page
        if not target.is_file():
            missing.append(f"{where}: docs/{page} does not exist")
        elif section is not None and section not in _sections(target):
            missing.append(f"{where}: docs/{page} has no section {section}")
    assert not missing, "\n".join(missing)


def test_no_code_cites_design_notes_outside_docs():
    offending = [
        f"{path.relative_to(ROOT)}:{number}: {line.strip()}"
        for path in _code_files()
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
        if OUTSIDE.search(line)
    ]
    assert not offending, "\n".join(offending)


@pytest.mark.parametrize("page", sorted(p.name for p in DOCS.glob("*.md")))
def test_links_between_pages_resolve(page):
    text = (DOCS / page).read_text(encoding="utf-8")
    broken = [link for link in LINK.findall(text) if not (DOCS / link).is_file()]
    assert not broken, f"docs/{page} links to missing pages: {broken}"


def test_the_index_lists_every_page():
    index = (DOCS / "README.md").read_text(encoding="utf-8")
    pages = {p.name for p in DOCS.glob("*.md")} - {"README.md"}
    assert {page for page in pages if f"({page})" not in index} == set()
