"""The text of the lessons, read from the files (nothing is executed): each opens with what you will learn and the
slides it covers (the course site's index shows both), and says what to look for in each figure it saves."""

import re
from pathlib import Path

import pytest

from volkit.course.lessons import find_lessons
from volkit.course.site import LessonHeader, lesson_header

ROOT = Path(__file__).resolve().parents[1]
LESSONS = find_lessons(ROOT)
SLIDES = 44  # the lecture (Slusallek, Computer Graphics: Volume Rendering) has slides 1 to 44


def course_map_slides() -> dict[str, set]:
    """Lesson number -> the slides docs/course_map.md's table lists for it (a row may name several lessons)."""
    out: dict[str, set] = {}
    for line in (ROOT / "docs" / "course_map.md").read_text().splitlines():
        cols = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cols) < 3 or not re.match(r"^\d", cols[0]):
            continue
        numbers = set(LessonHeader("", slides=cols[0]).slide_numbers)
        for lesson in re.findall(r"\b(\d\d) [A-Za-z]", cols[2]):
            out.setdefault(lesson, set()).update(numbers)
    return out


MAP = course_map_slides()


def cells(path: Path):
    """``(kind, source)`` of each cell of a percent-format file, ``kind`` "markdown" or "code"."""
    out, kind, lines = [], None, []
    for ln in path.read_text().splitlines():
        if ln.startswith("# %%"):
            if kind:
                out.append((kind, "\n".join(lines)))
            kind, lines = ("markdown" if "[markdown]" in ln else "code"), []
        elif kind:
            lines.append(ln)
    if kind:
        out.append((kind, "\n".join(lines)))
    return out


def test_the_course_map_is_read():
    assert len(MAP) == len(LESSONS) and MAP["05"] >= {30, 31, 34, 35, 36, 42}


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_a_lesson_opens_with_what_you_will_learn_and_its_slides(path):
    header = lesson_header(path)
    number = path.name[:2]
    assert header.title.startswith(f"Lesson {int(number)}:"), header.title
    assert len(header.learn) >= 2, f"{path.name}: the first markdown cell needs a **What you will learn** list"
    assert header.slides, f"{path.name}: the first markdown cell needs a '**Slides:** ...' line"
    slides = set(header.slide_numbers)
    assert slides <= set(range(1, SLIDES + 1)), f"{path.name}: slides {sorted(slides)} outside 1-{SLIDES}"
    missing = MAP.get(number, set()) - slides
    assert not missing, f"{path.name}: docs/course_map.md gives it slides {sorted(missing)}, its Slides line does not"


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_each_figure_says_what_to_look_for(path):
    """Every code cell that saves a figure has a markdown cell next to it (before or after) saying what to look
    for in it."""
    cs = cells(path)
    silent = []
    for i, (kind, source) in enumerate(cs):
        if kind == "code" and "lesson.save(" in source:
            near = [cs[j][1] for j in (i - 1, i + 1) if 0 <= j < len(cs) and cs[j][0] == "markdown"]
            if not any("look for" in text.lower() for text in near):
                first = next(ln for ln in source.splitlines() if ln.strip())
                silent.append(f"code cell {sum(k == 'code' for k, _ in cs[:i + 1])} ({first.strip()[:50]!r}) saves "
                              + ", ".join(re.findall(r"lesson\.save\([^,]+,\s*([^)]+)\)", source)))
    assert not silent, f"{path.name}: no markdown next to these figures says what to look for:\n" + "\n".join(silent)
