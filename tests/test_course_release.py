"""`volkit release`: the student pack has what students need and nothing of the solutions."""

import re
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


def _fake_venv(folder: Path) -> Path:
    """A stand-in for the virtual environment setup.sh creates: bin/python runs this interpreter."""
    (folder / "bin").mkdir(parents=True)
    (folder / "bin" / "python").write_text(f"#!/bin/sh\nexec {sys.executable} \"$@\"\n")
    (folder / "bin" / "python").chmod(0o755)
    return folder


@pytest.mark.slow
def test_autograder_zip_grades_a_submission_in_a_top_level_folder(tmp_path):
    """The zip as Gradescope uses it: unpacked into /autograder/source, run_autograder run for a submission."""
    import json
    import os
    import zipfile

    from volkit.course.release import autograder

    path = autograder(tmp_path / "autograder", root=ROOT)
    assert path.name == "autograder.zip"
    ag = tmp_path / "ag"  # stands for /autograder
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        z.extractall(ag / "source")
    # Gradescope wants setup.sh and run_autograder at the zip's root, beside what they use.
    assert {"setup.sh", "run_autograder", "pyproject.toml", "volkit/__init__.py"} <= names
    assert any(n.startswith("tests/hidden/") for n in names) and not any(n.startswith("solutions/") for n in names)
    for name in ("setup.sh", "run_autograder"):
        (ag / "source" / name).chmod(0o755)  # zipfile.extractall drops the mode bits Gradescope keeps
    _fake_venv(ag / "venv")
    # A student who zipped the folder holding their files: hw/exNN_*.py.
    shutil.copytree(ROOT / "solutions", ag / "submission" / "hw")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VOLKIT_IMPL")}
    proc = subprocess.run(["bash", str(ag / "source" / "run_autograder"), "--exercise", "3"], env={**env, "AUTOGRADER": str(ag)},
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    data = json.loads((ag / "results" / "results.json").read_text())
    assert data["score"] == data["max_score"] > 0, data["output"]
    assert any(t["visibility"] == "after_published" for t in data["tests"]), "hidden tests of exercise 3 ran"
    # Gradescope kills an autograder after 10 minutes by default: the grader's own budget ends first and still
    # leaves time to write results.json (grade's --budget stops starting tests before it runs out).
    import re

    budget = re.search(r'--budget "\$\{VOLKIT_BUDGET:-(\d+)\}"', (ag / "source" / "run_autograder").read_text())
    assert budget and 0 < int(budget.group(1)) < 600


def test_autograder_setup_fails_loudly(tmp_path):
    import os

    from volkit.course.release import SETUP_SH

    assert "set -euo pipefail" in SETUP_SH and "|| true" not in SETUP_SH and "-m venv" in SETUP_SH
    fake = tmp_path / "bin"
    fake.mkdir()
    (fake / "apt-get").write_text("#!/bin/sh\necho 'E: Could not open lock file' >&2\nexit 100\n")
    (fake / "apt-get").chmod(0o755)
    (tmp_path / "setup.sh").write_text(SETUP_SH)
    proc = subprocess.run(["bash", str(tmp_path / "setup.sh")], capture_output=True, text=True, timeout=60,
                          env={**os.environ, "PATH": f"{fake}:{os.environ['PATH']}", "AUTOGRADER": str(tmp_path / "ag")})
    # The old script ended apt-get with `|| true` and went on to a system-wide pip install (refused under PEP 668).
    assert proc.returncode == 100 and "Could not open lock file" in proc.stderr
    assert not (tmp_path / "ag" / "venv").exists()


def test_run_autograder_reports_a_grader_failure_in_results_json(tmp_path):
    import json
    import os

    from volkit.course.release import RUN_AUTOGRADER

    ag = tmp_path / "ag"
    (ag / "source").mkdir(parents=True)
    (ag / "submission").mkdir()
    (ag / "submission" / "notes.txt").write_text("no exercises here")
    (ag / "source" / "run_autograder").write_text(RUN_AUTOGRADER)
    _fake_venv(ag / "venv")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH",)}
    env["PYTHONPATH"] = str(ROOT)  # the course files the zip would hold: here the library of this checkout
    proc = subprocess.run(["bash", str(ag / "source" / "run_autograder")], env={**env, "AUTOGRADER": str(ag)},
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    data = json.loads((ag / "results" / "results.json").read_text())
    assert data["score"] == 0 and "notes.txt" in data["output"] and "no exercise file" in data["output"]


# ---------------------------------------------------------------- the pack as a student meets it (issue 14 item 11)

_COURSE_ITEMS = ["solutions", "exercises", "lessons", "docs", "tests/conftest.py", "tests/exercises", "tests/hidden", "volkit",
                 "pyproject.toml", "Makefile", "README.md"]


def test_the_pack_holds_tracked_files_only(tmp_path):
    """A lecturer's working copy holds notebooks and lesson outputs git ignores; none of them reach the pack."""
    course = tmp_path / "course"
    for item in _COURSE_ITEMS:
        src, dst = ROOT / item, course / item
        dst.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            shutil.copytree(src, dst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        else:
            shutil.copy2(src, dst)
    git = lambda *a: subprocess.run(["git", "-C", str(course), *a], check=True, capture_output=True)
    git("init", "-q")
    git("add", "-A")
    # Untracked after the index was built: a converted notebook, a lesson's figure folder, a stray cache.
    (course / "lessons" / "05_ray_marching.ipynb").write_text("{}")
    (course / "lessons" / "out").mkdir()
    (course / "lessons" / "out" / "figure.png").write_bytes(b"\x89PNG")
    (course / "volkit" / "scratch.py").write_text("x = 1\n")
    pack = release(tmp_path / "pack", root=course)
    shipped = {p.relative_to(pack).as_posix() for p in pack.rglob("*") if p.is_file()}
    assert not {"lessons/05_ray_marching.ipynb", "lessons/out/figure.png", "volkit/scratch.py"} & shipped
    tracked = set(subprocess.run(["git", "-C", str(course), "ls-files"], capture_output=True, text=True).stdout.split())
    assert shipped - tracked == {"STUDENT.md"}, shipped - tracked  # README.md and Makefile are tracked (rewritten)


def test_the_pack_readme_is_the_students(pack):
    text = (pack / "README.md").read_text()
    assert text == (pack / "STUDENT.md").read_text()
    # The developers' README names solutions/ and tests/hidden; the student's says the grade uses unseen tests.
    assert "solutions/" not in text and "tests/hidden" not in text and "tests you do not see" in text


def test_one_test_command_for_students(pack):
    from volkit.course.generate import TEST_COMMAND

    found = set()
    for name in ("STUDENT.md", "exercises/README.md"):
        found |= set(re.findall(r"python -m pytest tests/exercises[^`\n]*?(?=\s{2,}|`|$)", (pack / name).read_text(), re.M))
    # The per-file example adds a file and -x; the folder-wide command is the same everywhere.
    assert {c for c in found if c.startswith(TEST_COMMAND.split(" --")[0] + " ")} == {TEST_COMMAND}, found


def test_make_exercises_works_in_the_pack(pack, tmp_path):
    """`make exercises` in the course checks exercises/ against solutions/; the pack has none, so it runs the tests."""
    venv = tmp_path / "venv"
    (venv / "bin").mkdir(parents=True)
    (venv / "bin" / "python").write_text(f"#!/bin/sh\nexec {sys.executable} \"$@\"\n")
    (venv / "bin" / "python").chmod(0o755)
    (venv / ".installed").touch()
    (venv / ".installed-test").touch()
    work = tmp_path / "pack"
    shutil.copytree(pack, work)
    for t in (work / "tests" / "exercises").glob("test_*.py"):
        if t.name != "test_ex03_raybox.py":
            t.unlink()  # keep it short: one exercise's tests
    proc = subprocess.run(["make", "exercises", f"VENV={venv}"], cwd=work, capture_output=True, text=True, timeout=300)
    out = proc.stdout + proc.stderr
    # The stubs are untouched: the tests run and fail with the stub's message (not "no solutions/ folder").
    assert proc.returncode != 0 and "NotImplementedError" in out and "Exercise 03" in out, out[-2000:]
    assert "solutions" not in out
