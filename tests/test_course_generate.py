"""solutions/ -> exercises/: the generator, and the committed exercises are current."""

import ast
import re
from pathlib import Path

import pytest

from volkit.course import generate as gen

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "solutions"
EXERCISES = ROOT / "exercises"
SOLUTION_FILES = gen.exercise_files(SOLUTIONS)


def test_there_are_exercises():
    numbers = [gen.parse(p).number for p in SOLUTION_FILES]
    assert {"01", "02", "03", "04", "05", "06"} <= set(numbers)
    assert any(p.suffix == ".glsl" for p in SOLUTION_FILES), "at least one GLSL exercise"


def test_committed_exercises_are_current():
    problems = gen.check(SOLUTIONS, EXERCISES)
    assert not problems, "exercises/ is stale; run `volkit exercises` and commit:\n" + "\n".join(problems)


@pytest.mark.parametrize("path", SOLUTION_FILES, ids=lambda p: p.name)
def test_round_trip(path):
    ex = gen.parse(path)
    stub = gen.stub_text(ex)
    assert "BEGIN SOLUTION" not in stub and "END SOLUTION" not in stub
    src = path.read_text().splitlines(keepends=True)
    # Outside the regions the stub is the solution, line for line (after the one-line header).
    kept, pos = [], 0
    for r in ex.regions:
        kept.extend(src[pos:r.start])
        pos = r.end + 1
    kept.extend(src[pos:])
    stub_lines = stub.splitlines(keepends=True)[1:]
    marker = "raise NotImplementedError(" if ex.lang == "py" else "#error "
    is_stub = lambda ln: ln.lstrip().startswith(marker)
    remaining = [ln for ln in stub_lines if not is_stub(ln) and "YOUR CODE HERE" not in ln]
    assert remaining == kept
    # One stub per region, each naming the exercise, the function, the file and the lesson.
    stubs = [ln for ln in stub_lines if is_stub(ln)]
    assert len(stubs) == len(ex.regions)
    for r, line in zip(ex.regions, stubs):
        assert f"Exercise {ex.number}" in line and f"{r.function}()" in line
        assert f"exercises/{path.name}" in line and ex.lesson in line
    if ex.lang == "py":
        tree = ast.parse(stub)
        assert any(isinstance(n, ast.Assign) and n.targets[0].id == "LESSON" for n in tree.body if isinstance(n, ast.Assign))


def test_python_stub_raises_the_message(tmp_path):
    (tmp_path / "ex42_demo.py").write_text(
        '"""Exercise 42: a demo"""\nLESSON = "lessons/42_demo.py"\n\n\ndef f(x):\n    y = x + 1\n'
        "    # BEGIN SOLUTION\n    return y * 2\n    # END SOLUTION\n")
    gen.generate(tmp_path, tmp_path / "out")
    ns = {}
    exec(compile((tmp_path / "out" / "ex42_demo.py").read_text(), "ex42", "exec"), ns)
    with pytest.raises(NotImplementedError, match=re.escape("Exercise 42 (a demo): f() is not implemented; "
                                                            "write it in exercises/ex42_demo.py (read lessons/42_demo.py)")):
        ns["f"](1)
    assert gen.check(tmp_path, tmp_path / "out") == []
    (tmp_path / "ex42_demo.py").write_text((tmp_path / "ex42_demo.py").read_text().replace("y * 2", "y * 3"))
    assert gen.check(tmp_path, tmp_path / "out") == []  # the region changed, the stub did not
    (tmp_path / "ex42_demo.py").write_text((tmp_path / "ex42_demo.py").read_text().replace("x + 1", "x + 2"))
    assert any("stale" in p for p in gen.check(tmp_path, tmp_path / "out"))


@pytest.mark.parametrize("text, message", [
    ('"""Exercise 42: t"""\nLESSON = "l"\ndef f():\n    # BEGIN SOLUTION\n    pass\n', "never closed"),
    ('"""Exercise 42: t"""\nLESSON = "l"\ndef f():\n    # END SOLUTION\n    pass\n', "without a BEGIN"),
    ('"""Exercise 42: t"""\nLESSON = "l"\ndef f():\n    # BEGIN SOLUTION\n    # BEGIN SOLUTION\n    pass\n', "inside the region"),
    ('"""Exercise 42: t"""\nLESSON = "l"\n# BEGIN SOLUTION\nx = 1\n# END SOLUTION\n', "inside a function"),
    ('"""Exercise 42: t"""\ndef f():\n    # BEGIN SOLUTION\n    pass\n    # END SOLUTION\n', "LESSON"),
    ('"""A title"""\nLESSON = "l"\ndef f():\n    # BEGIN SOLUTION\n    pass\n    # END SOLUTION\n', "Exercise 42: <title>"),
    ('"""Exercise 42: t"""\nLESSON = "l"\ndef f():\n    pass\n', "no '# BEGIN SOLUTION'"),
    ('"""Exercise 42: t"""\nLESSON = "l"\ndef f(:\n', "line"),
])
def test_malformed_solutions_are_reported(tmp_path, text, message):
    p = tmp_path / "ex42_bad.py"
    p.write_text(text)
    with pytest.raises(gen.GenerateError, match=re.escape(message)):
        gen.parse(p)


def test_glsl_stub_is_detected_by_the_loader(tmp_path):
    from volkit.course.impl import load

    gen.generate(SOLUTIONS, tmp_path)
    impl = load("ex06_composite", str(tmp_path))
    with pytest.raises(NotImplementedError, match="Exercise 06 .*composite\\(\\) is not implemented"):
        impl.glsl
    assert "exp(-sigma_t * dt)" in load("ex06_composite", str(SOLUTIONS)).glsl


@pytest.mark.parametrize("path", SOLUTION_FILES, ids=lambda p: p.name)
def test_lesson_named_by_the_exercise_exists_once_written(path):
    """LESSON must name the lesson file itself; checked as soon as a lesson with that number exists."""
    lesson = gen.parse(path).lesson
    number = Path(lesson).name[:2]
    present = sorted((ROOT / "lessons").glob(f"{number}_*.py"))
    if present:
        assert (ROOT / lesson) in present, f"{path.name} points to {lesson}, but lesson {number} is {present[0].relative_to(ROOT)}"


def test_course_map_lists_every_exercise():
    text = (ROOT / "docs" / "course_map.md").read_text()
    for p in SOLUTION_FILES:
        assert f"ex{p.name[2:4]} " in text, f"docs/course_map.md does not mention exercise {p.name[2:4]}"
