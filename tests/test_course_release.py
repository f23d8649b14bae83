"""`volkit release`: the student pack has what students need and nothing of the solutions."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import volkit
from volkit.course import generate as gen
from volkit.course.release import leaks, release

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def pack(tmp_path_factory):
    return release(tmp_path_factory.mktemp("release") / "pack", root=ROOT)


def test_pack_contents(pack):
    for item in ("exercises", "lessons", "tests/conftest.py", "tests/exercises", "volkit/__init__.py", "pyproject.toml", "STUDENT.md"):
        assert (pack / item).exists(), f"{item} missing from the pack"
    assert not (pack / "solutions").exists() and not (pack / "tests" / "hidden").exists()
    shipped = {p.name for p in gen.exercise_files(pack / "exercises")}
    assert shipped == {p.name for p in gen.exercise_files(ROOT / "solutions")}
    assert not list((pack / "tests").glob("test_*.py")), "the library's own tests read solutions/ and stay out"


def test_nothing_of_the_solutions_leaked(pack):
    assert leaks(pack, ROOT) == []
    # Independently of leaks(): no solution file's region body appears in any student-facing pack file.
    texts = [p.read_text(errors="replace") for d in ("exercises", "lessons", "tests") for p in (pack / d).rglob("*") if p.is_file()]
    for sol in gen.exercise_files(ROOT / "solutions"):
        for region in gen.parse(sol).regions:
            body = "".join(region.lines)
            assert not any(body in t for t in texts), f"a solution region of {sol.name} is in the pack"
    hidden_files = [p.name for p in (ROOT / "tests" / "hidden").glob("*.py")]
    assert hidden_files and not any(list(pack.rglob(name)) for name in hidden_files)


def test_the_leak_check_finds_planted_leaks(pack, tmp_path):
    bad = tmp_path / "bad"
    shutil.copytree(pack, bad)
    region = gen.parse(ROOT / "solutions" / "ex04_march.py").regions[0]
    lesson = next((bad / "lessons").glob("*.py"))
    lesson.write_text(lesson.read_text() + "\n# " + "".join(region.lines).replace("\n", "\n# ") + "\n")
    shutil.copy(ROOT / "tests" / "hidden" / "test_ex01_trilinear_hidden.py", bad / "tests" / "exercises" / "test_x.py")
    found = leaks(bad, ROOT)
    assert any(lesson.name in f and "solution" in f for f in found), found
    assert any("hidden test" in f for f in found), found


def test_exercise_tests_in_the_pack_default_to_the_stubs(pack):
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                           "tests/exercises/test_ex01_trilinear.py"], cwd=pack, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "NotImplementedError" in proc.stdout and "passed" not in proc.stdout.splitlines()[-1], proc.stdout[-2000:]


def test_release_refuses_a_non_empty_folder(tmp_path):
    (tmp_path / "x").mkdir()
    (tmp_path / "x" / "keep.txt").write_text("mine")
    with pytest.raises(volkit.VolkitError, match="not empty"):
        release(tmp_path / "x", root=ROOT)
    assert (tmp_path / "x" / "keep.txt").read_text() == "mine"


def test_autograder_bundle_grades_and_holds_no_solutions(tmp_path):
    from volkit.course.release import autograder

    out = autograder(tmp_path / "ag", root=ROOT)
    assert (out / "setup.sh").is_file() and (out / "run_autograder").stat().st_mode & 0o111
    src = out / "source"
    assert (src / "tests" / "hidden").is_dir() and (src / "tests" / "exercises").is_dir()
    assert not (src / "solutions").exists()
    assert "volkit.cli grade /autograder/submission" in (out / "run_autograder").read_text()
    # The bundle grades a submission on its own (here: a student who uploaded the whole pack folder).
    sub = tmp_path / "upload" / "exercises"
    shutil.copytree(ROOT / "solutions", sub)
    proc = subprocess.run([sys.executable, "-m", "volkit.cli", "grade", str(sub.parent), "--exercise", "3", "--quiet",
                           "--out", str(tmp_path / "res")], cwd=src, capture_output=True, text=True, timeout=180)
    assert proc.returncode == 0, proc.stderr[-2000:]
    import json

    data = json.loads((tmp_path / "res" / "results.json").read_text())
    assert data["score"] == data["max_score"] > 0
    assert any(t["visibility"] == "after_published" for t in data["tests"]), "hidden tests of exercise 3 ran"
