"""References into docs/physics.md and docs/variables.md resolve, and the variables page matches the code.

Code, tests, benchmarks, scripts and examples cite the physics as
``docs/physics.md §N`` or ``§N.M`` (ranges ``§N.M–N.K`` too); every cited section
must be a numbered heading of docs/physics.md. References to documents that are
not in the repository are refused.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from chassisopt.registry import build_builtin

ROOT = Path(__file__).resolve().parents[1]
PHYSICS_DOC = ROOT / "docs" / "physics.md"
VARIABLES_DOC = ROOT / "docs" / "variables.md"
SCANNED = ("src", "tests", "benchmarks", "scripts", "examples")
TEXT_SUFFIXES = {".py", ".md", ".toml", ".json", ".csv", ".tir", ".txt", ".c", ".h", ".cfg", ".ini", ".yaml", ".yml"}

SECTION = r"\d+(?:\.\d+)?"
#: ``docs/physics.md §2.7``, ``docs/physics.md §2.6–2.7`` (en dash or hyphen)
REFERENCE = re.compile(rf"docs/physics\.md §({SECTION})(?:[–-]({SECTION}))?")
HEADING = re.compile(rf"^#{{1,6}}\s+({SECTION})\s+\S", re.MULTILINE)
ANCHOR = re.compile(r'<a id="(s\d+(?:-\d+)?)"></a>\s*\n#{1,6}\s+(\d+(?:\.\d+)?)\s')
# The old document names, spelled in pieces so that this file does not match itself.
_OLD = "PHYS" + "ICS"
BARE = re.compile(rf"\b{_OLD}(?:\.md\b|\s*§|\s+\d|'|\s*\[|\s*\)|:|\s+suggests)|BODY_{'VARIABLES'}\.md")


def sections(text: str) -> set[str]:
    """Numbers of the numbered headings of a Markdown text (``## 2`` -> ``"2"``, ``### 2.7`` -> ``"2.7"``)."""
    return set(HEADING.findall(text))


def unresolved(text: str, known: set[str]) -> list[str]:
    """References of *text* into docs/physics.md whose section (or range end) is not in *known*."""
    bad = []
    for match in REFERENCE.finditer(text):
        for number in match.groups():
            if number is not None and number not in known:
                bad.append(match.group(0))
                break
    return bad


def scanned_files() -> list[Path]:
    this = Path(__file__).resolve()
    out = []
    for top in SCANNED:
        for path in sorted((ROOT / top).rglob("*")):
            if path.is_file() and path.suffix in TEXT_SUFFIXES and path.resolve() != this and "__pycache__" not in path.parts:
                out.append(path)
    return out


@pytest.fixture(scope="module")
def physics_sections() -> set[str]:
    return sections(PHYSICS_DOC.read_text(encoding="utf-8"))


def test_the_checks_catch_what_they_are_for(physics_sections) -> None:
    # a reference to a missing section, a range ending in one, and the old names are caught
    text = "see docs/physics.md §2.7 and docs/physics.md §9.9; docs/physics.md §2.6–9.1; docs/physics.md §4"
    assert unresolved(text, physics_sections) == ["docs/physics.md §9.9", "docs/physics.md §2.6–9.1"]
    for old in (f"{_OLD} §1.1", f"{_OLD}.md 4.7", f"{_OLD} 2.6", f"({_OLD} suggests", "BODY_" + "VARIABLES.md"):
        assert BARE.search(old), old
    # names that merely contain the word are not references
    for name in (f"SPACING_{_OLD} = 0.1", f"{_OLD} = HERE / 'x.h'", f"zf.write({_OLD}, name)", "BODY_" + "VARIABLES = ["):
        assert not BARE.search(name), name


def test_physics_doc_has_numbered_sections_with_stable_anchors(physics_sections) -> None:
    text = PHYSICS_DOC.read_text(encoding="utf-8")
    assert {"1", "2", "3", "4", "5", "6"} <= physics_sections
    assert len(physics_sections) >= 30
    anchored = {number: anchor for anchor, number in ANCHOR.findall(text)}
    assert set(anchored) == physics_sections, sorted(physics_sections - set(anchored))
    for number, anchor in anchored.items():
        assert anchor == "s" + number.replace(".", "-"), (number, anchor)


def test_every_physics_reference_resolves(physics_sections) -> None:
    files = scanned_files()
    assert len(files) > 100
    bad = {}
    count = 0
    for path in files:
        text = path.read_text(encoding="utf-8", errors="replace")
        count += len(REFERENCE.findall(text))
        missing = unresolved(text, physics_sections)
        if missing:
            bad[str(path.relative_to(ROOT))] = missing
    assert not bad, bad
    assert count > 100  # the code does cite the page


def test_no_reference_to_documents_outside_the_repository() -> None:
    bad = []
    for path in scanned_files():
        for number, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if BARE.search(line):
                bad.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()}")
    assert not bad, "\n".join(bad)


def _variable_rows(text: str) -> dict[str, list[tuple[str, float, float, float, str]]]:
    """Variable rows of each ``## `` / ``### `` section of docs/variables.md: (name, lower, reference, upper, unit)."""
    rows: dict[str, list] = {}
    section = ""
    for line in text.splitlines():
        if line.startswith("#"):
            section = line
            continue
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 6 and cells[0].startswith("`"):
            name = cells[0].strip("`")
            rows.setdefault(section, []).append((name, float(cells[1]), float(cells[2]), float(cells[3]), cells[4]))
    return rows


@pytest.mark.parametrize(("model", "heading"), [
    ("full_car_ride", "## 1 Body suspension"),
    ("handling", "## 1 Body suspension"),
    ("quarter_car", "## 2 Quarter car"),
    ("engine_three_mounts", "### 3.1 "),
    ("engine_two_mounts_rod", "### 3.2 "),
    ("engine_three_mounts_rod", "### 3.3 "),
])
def test_variables_page_matches_the_design_spaces(model: str, heading: str) -> None:
    rows = _variable_rows(VARIABLES_DOC.read_text(encoding="utf-8"))
    (section,) = [s for s in rows if s.startswith(heading)]
    space = build_builtin(model).space
    expected = [(v.name, v.lower, v.reference, v.upper, v.unit) for v in space]
    got = rows[section]
    assert [r[0] for r in got] == [e[0] for e in expected]
    for row, want in zip(got, expected):
        assert row[4] == want[4], row
        assert row[1:4] == pytest.approx(want[1:4], rel=1e-9), row
