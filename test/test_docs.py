"""The manual's relative links resolve inside the repository, and the README stays one page.

Checked files: README.md, CHANGELOG.md, CONTRIBUTING.md and docs/*.md.  Every
relative link or image (inline ``[text](target)``, ``![alt](target)`` and
reference definitions ``[label]: target``) must name a file or folder inside
the repository; a ``#anchor`` on a markdown file (or on the page itself) must
match one of its headings, with the anchors GitHub generates.
"""

from __future__ import annotations

import re
import unicodedata
from pathlib import Path

import pytest

__all__: list[str] = []

ROOT = Path(__file__).resolve().parent.parent
PAGES = sorted(
    [ROOT / "README.md", ROOT / "CHANGELOG.md", ROOT / "CONTRIBUTING.md", *(ROOT / "docs").glob("*.md")]
)
README_MAX_LINES = 250

_FENCE = re.compile(r"^\s*(```|~~~)")
_INLINE = re.compile(r"!?\[(?:[^\[\]]|\[[^\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
_REFDEF = re.compile(r"^\s{0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s+.*)?$")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_CODE_SPAN = re.compile(r"`[^`]*`")
_EXTERNAL = re.compile(r"^[a-zA-Z][a-zA-Z0-9+.-]*:")  # http:, https:, mailto:, ...


def _prose_lines(text: str) -> list[tuple[int, str]]:
    """(line number, line) of the lines outside fenced code blocks."""
    out: list[tuple[int, str]] = []
    fenced = False
    for number, line in enumerate(text.splitlines(), start=1):
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            out.append((number, line))
    return out


def slug(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to '-'."""
    text = re.sub(r"<[^>]+>", "", heading)
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", text)  # a link in a heading keeps its text
    text = text.strip().lower()
    kept = []
    for ch in text:
        if ch in " -_" or unicodedata.category(ch)[0] in "LN":
            kept.append(ch)
    return "".join(kept).replace(" ", "-")


def anchors(path: Path) -> set[str]:
    """Every heading anchor of a markdown file (duplicates numbered -1, -2, ... as GitHub does)."""
    seen: dict[str, int] = {}
    result: set[str] = set()
    for _, line in _prose_lines(path.read_text(encoding="utf-8")):
        match = _HEADING.match(line)
        if not match:
            continue
        base = slug(match.group(2))
        count = seen.get(base, 0)
        seen[base] = count + 1
        result.add(base if count == 0 else f"{base}-{count}")
    return result


def links(path: Path) -> list[tuple[int, str]]:
    """(line number, target) of every link and image of a markdown file, code excluded."""
    found: list[tuple[int, str]] = []
    for number, line in _prose_lines(path.read_text(encoding="utf-8")):
        prose = _CODE_SPAN.sub("", line)
        found.extend((number, m.group(1)) for m in _INLINE.finditer(prose))
        ref = _REFDEF.match(prose)
        if ref:
            found.append((number, ref.group(1)))
    return found


def broken_links(path: Path, root: Path = ROOT) -> list[str]:
    """One line per link of ``path`` that does not resolve inside ``root``."""
    problems: list[str] = []
    root = root.resolve()
    for number, target in links(path):
        if _EXTERNAL.match(target) or target.startswith("//"):
            continue
        file_part, _, anchor = target.partition("#")
        dest = (path.parent / file_part).resolve() if file_part else path.resolve()
        where = f"{path.relative_to(root)}:{number}: {target}"
        if root != dest and root not in dest.parents:
            problems.append(f"{where}: points outside the repository")
        elif not dest.exists():
            problems.append(f"{where}: no such file")
        elif anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            problems.append(f"{where}: no heading with the anchor #{anchor} in {dest.name}")
    return problems


def test_the_manual_pages_exist() -> None:
    names = {p.relative_to(ROOT).as_posix() for p in PAGES}
    for required in (
        "README.md",
        "CHANGELOG.md",
        "CONTRIBUTING.md",
        "docs/MODEL.md",
        "docs/INTERFACE.md",
        "docs/estimator.md",
        "docs/controller.md",
        "docs/plant.md",
        "docs/bags-and-cli.md",
        "docs/benchmarks.md",
    ):
        assert required in names


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_every_relative_link_resolves(page: Path) -> None:
    assert broken_links(page) == []


def test_readme_is_one_page() -> None:
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= README_MAX_LINES, f"README.md has {len(lines)} lines (at most {README_MAX_LINES})"


def test_readme_shows_a_figure() -> None:
    images = [t for _, t in links(ROOT / "README.md") if t.endswith((".png", ".svg", ".jpg"))]
    assert images, "README.md shows no figure"


def test_the_checker_finds_broken_links(tmp_path: Path) -> None:
    (tmp_path / "img").mkdir()
    (tmp_path / "img" / "a.png").write_bytes(b"")
    (tmp_path / "other.md").write_text("# Other page\n\n## A `code` heading: with, punctuation\n")
    page = tmp_path / "page.md"
    page.write_text(
        "# Title\n\n"
        "[ok](other.md) [ok anchor](other.md#a-code-heading-with-punctuation) [self](#title)\n"
        "![ok image](img/a.png) [web](https://example.org/x) `[code](missing.md)`\n"
        "```\n[fenced](missing.md)\n```\n"
        "[missing](missing.md) ![missing image](img/b.png) [bad anchor](other.md#nope)\n"
        "[outside](../outside.md) [bad self](#nope)\n"
        "[ref]: gone.md\n"
    )
    problems = broken_links(page, root=tmp_path)
    assert [p.split(": ", 1)[1].split(":")[0] for p in problems] == [
        "missing.md",
        "img/b.png",
        "other.md#nope",
        "../outside.md",
        "#nope",
        "gone.md",
    ]


def test_slug_matches_github() -> None:
    assert slug("Batch: `thrust-estimator simulate`") == "batch-thrust-estimator-simulate"
    assert slug("Identification: `thrust-estimator identify friction | open-water`") == (
        "identification-thrust-estimator-identify-friction--open-water"
    )
    assert slug("Vehicle and axial flow (000 eq. 7–12, 25–39; reconstructed)") == (
        "vehicle-and-axial-flow-000-eq-712-2539-reconstructed"
    )
