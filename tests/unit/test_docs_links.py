"""Every relative link in README.md and docs/ leads somewhere: a file that exists, a heading in it.

Links are read as GitHub reads them, outside code blocks and code spans; an anchor
is GitHub's slug of a heading (lower case, punctuation dropped, spaces to dashes,
`-1`, `-2` for repeats).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

_FENCE = re.compile(r"^(```|~~~)")
_CODE_SPAN = re.compile(r"(`+)(?:[^`\n]|\n(?!\n))+?\1")  # within a paragraph
_LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")


def _prose_lines(text: str) -> list[str]:
    """The lines outside fenced code blocks."""
    lines, fenced = [], False
    for line in text.splitlines():
        if _FENCE.match(line.lstrip()):
            fenced = not fenced
        elif not fenced:
            lines.append(line)
    return lines


def anchors(text: str) -> set[str]:
    """The `#anchors` GitHub gives the headings of a Markdown page."""
    seen: dict[str, int] = {}
    found = set()
    for line in _prose_lines(text):
        match = _HEADING.match(line)
        if not match:
            continue
        slug = re.sub(r"[^\w\- ]", "", match.group(2).strip().lower()).replace(" ", "-")
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        found.add(slug if count == 0 else f"{slug}-{count}")
    return found


def links(text: str) -> list[str]:
    """The targets of the inline links and images in the prose of a page (a link may wrap)."""
    return _LINK.findall(_CODE_SPAN.sub("", "\n".join(_prose_lines(text))))


def broken_links(page: Path) -> list[str]:
    """Each relative link of `page` that leads to no file, or to no heading of it."""
    problems = []
    for target in links(page.read_text(encoding="utf-8")):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # https:, mailto:: not ours to check
            continue
        path_part, _, anchor = target.partition("#")
        dest = (page.parent / path_part).resolve() if path_part else page
        if not dest.exists():
            problems.append(f"{target}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest.read_text()):
            problems.append(f"{target}: no heading #{anchor} in {dest.name}")
    return problems


@pytest.mark.parametrize("page", PAGES, ids=lambda page: str(page.relative_to(ROOT)))
def test_every_relative_link_resolves(page: Path) -> None:
    assert broken_links(page) == []


def test_the_readme_links_every_docs_page() -> None:
    readme = links((ROOT / "README.md").read_text())
    linked = {(ROOT / target.partition("#")[0]).resolve() for target in readme}
    topics = {page.resolve() for page in (ROOT / "docs").glob("*.md")}
    assert sorted(str(p.relative_to(ROOT)) for p in topics - linked) == []


def test_a_missing_file_and_a_missing_heading_are_found(tmp_path: Path) -> None:
    (tmp_path / "other.md").write_text("# Other page\n\n## `asimov tail telemetry`\n\n## Keys\n")
    page = tmp_path / "page.md"
    page.write_text(
        "# Page\n\n## Keys\n\n"
        "[ok](other.md#other-page) [ok](other.md#asimov-tail-telemetry) [ok](#keys)\n"
        "[gone](missing.md) [no heading](other.md#nope) [a link that\nwraps](#keys-1)\n"
        "![image](gone.svg) [web](https://example.com/x) `[code](nowhere.md)`\n"
        "```\n[fenced](nowhere.md)\n```\n"
    )
    assert broken_links(page) == [
        "missing.md: no such file",
        "other.md#nope: no heading #nope in other.md",
        "#keys-1: no heading #keys-1 in page.md",
        "gone.svg: no such file",
    ]


def test_repeated_headings_get_numbered_anchors() -> None:
    assert anchors("# Keys\n## Keys\n### `--record`, *x*\n") == {"keys", "keys-1", "--record-x"}
