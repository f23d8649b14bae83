"""Batch grading (``volkit grade --batch DIR -j N``): a class's submissions, a gradebook and the near-copies.

The class is small and the course tiny (exercise 03 with one test of 2 points) so the batch stays cheap: each
student's grading is a real ``volkit grade`` process (runner and sandboxed worker), about 6 s of CPU each here.
"""

import csv
import io
import os
import re
import shutil
import zipfile
from pathlib import Path

import pytest

from volkit import VolkitError
from volkit.cli import main
from volkit.course.batch import list_submissions, similar_pairs, unpack

ROOT = Path(__file__).resolve().parents[1]
STUB = (ROOT / "exercises" / "ex03_raybox.py").read_text()
SOLUTION = (ROOT / "solutions" / "ex03_raybox.py").read_text()
_REGION = re.compile(r"    raise NotImplementedError\(.*\)\n")

TINY_TEST = '''import numpy as np
import pytest


@pytest.mark.points(2)
def test_axis_aligned_rays(load_impl):
    mod = load_impl("ex03_raybox")
    o, d = np.array([[-3.0, 0, 1], [0, 2.0, 1]]), np.array([[1.0, 0, 0], [0, -1.0, 0]])
    te, tx = mod.intersect_box(o, d, np.array([-1.0, -0.5, 0.0]), np.array([1.0, 0.5, 2.0]))
    assert np.allclose(te, [2.0, 1.5]) and np.allclose(tx, [4.0, 2.5]), (te, tx)
'''

# An independent, correct implementation (a loop over the slabs, not the reference's vectorized form) ...
OWN = _REGION.sub('''    t_enter = np.zeros(o.shape[:-1])
    t_exit = np.full(o.shape[:-1], np.inf)
    for axis in range(3):
        oa, da = o[..., axis], d[..., axis]
        flat = da == 0.0
        safe = np.where(flat, 1.0, da)
        first, second = (lower[axis] - oa) / safe, (upper[axis] - oa) / safe
        outside = (oa < lower[axis]) | (oa > upper[axis])
        t_enter = np.maximum(t_enter, np.where(flat, 0.0, np.minimum(first, second)))
        t_exit = np.minimum(t_exit, np.where(flat, np.where(outside, -np.inf, np.inf), np.maximum(first, second)))
    return t_enter, t_exit
''', STUB)


def renamed_copy(source: str) -> str:
    """What a copier does: rename the variables, add a comment and a blank line."""
    for old, new in (("oa", "orig"), ("da", "dirn"), ("flat", "parallel_axis"), ("first", "t_lo"), ("second", "t_hi"),
                     ("outside", "off"), ("t_a", "near_t"), ("t_b", "far_t"), ("between", "inside"), ("near", "entry"),
                     ("far", "leave")):
        source = re.sub(rf"\b{old}\b", new, source)
    return source.replace("    # BEGIN SOLUTION\n", "    # mine\n\n")


def crashing(source: str) -> str:
    return _REGION.sub("    import ctypes\n    ctypes.string_at(0)  # a segmentation fault in the worker\n", source)


def write_zip(path: Path, files: dict):
    with zipfile.ZipFile(path, "w") as z:
        for name, text in files.items():
            z.writestr(name, text)


@pytest.fixture
def course(tmp_path):
    root = tmp_path / "course"
    (root / "tests" / "exercises").mkdir(parents=True)
    (root / "exercises").mkdir()
    shutil.copy2(ROOT / "tests" / "conftest.py", root / "tests" / "conftest.py")
    (root / "exercises" / "ex03_raybox.py").write_text(STUB)
    (root / "tests" / "exercises" / "test_ex03_raybox.py").write_text(TINY_TEST)
    return root


@pytest.mark.slow  # four real gradings (a runner and a sandboxed worker each)
def test_a_class_graded_in_one_batch(tmp_path, course, capsys):
    subs = tmp_path / "class"
    for sid, text in (("alice", SOLUTION), ("bob", STUB), ("carol", crashing(STUB))):
        (subs / sid).mkdir(parents=True)
        (subs / sid / "ex03_raybox.py").write_text(text)
    write_zip(subs / "erin.zip", {"hw3/ex03_raybox.py": renamed_copy(SOLUTION)})  # a copy of alice's, zipped in a folder
    (subs / "frank").mkdir()
    (subs / "frank" / "notes.txt").write_text("nothing to grade")
    out = tmp_path / "out"
    assert main(["grade", "--batch", str(subs), "-j", "2", "--root", str(course), "--out", str(out), "--time-limit", "10"]) == 0
    captured = capsys.readouterr()
    rows = list(csv.reader(io.StringIO((out / "gradebook.csv").read_text())))
    # The solution and its copy pass the 2-point test; the stub and the crash score 0; frank is not graded (empty
    # cells: an import leaves his grade alone rather than record a 0 the grader never gave).
    assert rows == [["Student", "SIS Login ID", "ex03_raybox", "Total"], ["alice", "alice", "2", "2"],
                    ["bob", "bob", "0", "0"], ["carol", "carol", "0", "0"], ["erin", "erin", "2", "2"],
                    ["frank", "frank", "", ""]]
    summary = (out / "summary.txt").read_text()
    assert re.search(r"frank\s+NOT GRADED: no exercise file .* notes\.txt", summary), summary
    flagged = re.findall(r"^  (\w+) ~ (\w+): exercise (\d\d), (\d+)% similar$", summary, re.M)
    assert [(a, b, n) for a, b, n, _ in flagged] == [("alice", "erin", "03")], summary  # exactly the copied pair
    assert int(flagged[0][3]) >= 80
    # One report per student, the crash named in the student's own; progress on stderr, one line per student.
    for sid in ("alice", "bob", "carol", "erin"):
        assert {"summary.txt", "report.html", "results.json"} <= {p.name for p in (out / "students" / sid).iterdir()}
    assert "SIGSEGV" in (out / "students" / "carol" / "summary.txt").read_text()
    assert len(re.findall(r"^  \[\d/5\] \w+: ", captured.err, re.M)) == 5, captured.err
    assert "alice ~ erin" in captured.out and "wrote " + str(out / "gradebook.csv") in captured.out


def test_similarity_flags_the_copy_not_an_independent_solution(tmp_path):
    folders = {}
    for sid, text in (("alice", SOLUTION), ("bob", STUB), ("dave", OWN), ("erin", renamed_copy(OWN)),
                      ("gina", "def intersect_box(:\n")):  # does not compile: left to the grading
        folders[sid] = tmp_path / sid
        folders[sid].mkdir()
        (folders[sid] / "ex03_raybox.py").write_text(text)
    pairs = similar_pairs(folders, ROOT, [("03", "ex03_raybox")])
    # dave wrote his own loop (about a third of his 5-grams are in the reference's vectorized form); erin renamed it.
    assert [(a, b, n) for a, b, n, _ in pairs] == [("dave", "erin", "03")], pairs


def test_a_zip_that_climbs_out_is_refused(tmp_path):
    write_zip(tmp_path / "mallory.zip", {"../../escaped.py": "x = 1\n"})
    with pytest.raises(VolkitError, match="unsafe entry"):
        unpack(tmp_path / "mallory.zip", tmp_path / "dest")
    assert not (tmp_path.parent / "escaped.py").exists()


def test_a_batch_folder_needs_one_entry_per_student(tmp_path):
    (tmp_path / "alice").mkdir()
    write_zip(tmp_path / "alice.zip", {"ex03_raybox.py": SOLUTION})
    with pytest.raises(VolkitError, match="two submissions for student 'alice'"):
        list_submissions(tmp_path)
    with pytest.raises(VolkitError, match="holds no student folder"):
        list_submissions(tmp_path / "alice")


def test_a_grading_that_runs_too_long_is_stopped_and_the_batch_goes_on(tmp_path, course):
    from volkit.course.batch import BatchReport, _grade_one, batch_summary, gradebook_csv

    (tmp_path / "hank").mkdir()
    (tmp_path / "hank" / "ex03_raybox.py").write_text(_REGION.sub("    while True:\n        pass\n", STUB))
    # The per-call time limit (30 s) is longer than the student's whole allowance (2 s): --student-timeout stops it
    # (one student's grading, as the batch runs it, without the batch's one-time bytecode warm-up).
    hank = _grade_one("hank", tmp_path / "hank", tmp_path / "out", tmp_path, ["--root", str(course), "--time-limit", "30"], 2)
    assert hank.status == "failed" and "did not finish within 2 s" in hank.problem
    report = BatchReport(tmp_path, tmp_path / "out", [("03", "ex03_raybox")], [hank])
    assert "hank  NOT GRADED: the grading did not finish within 2 s" in batch_summary(report)
    assert list(csv.reader(io.StringIO(gradebook_csv(report))))[1] == ["hank", "hank", "", ""]


def test_stopping_a_grading_stops_the_sessions_it_started(tmp_path):
    """A grading's test runner and worker run in sessions of their own: killing the grading's process group alone
    leaves them running; stop_tree follows the process tree."""
    import subprocess
    import sys
    import time

    from volkit.course.batch import _descendants, stop_tree

    inner = "import subprocess, sys, time; subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'], start_new_session=True); time.sleep(60)"
    outer = subprocess.Popen([sys.executable, "-c", inner], start_new_session=True)
    deadline = time.monotonic() + 30
    while len(_descendants(outer.pid)) < 1 and time.monotonic() < deadline:
        time.sleep(0.05)
    (runner,) = _descendants(outer.pid)
    assert os.getpgid(runner) != os.getpgid(outer.pid)  # a session of its own, out of reach of killpg(outer)
    stop_tree(outer.pid)
    outer.wait(timeout=10)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        try:
            with open(f"/proc/{runner}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] == "Z":
                    break  # killed, waiting for init to reap it
        except FileNotFoundError:
            break
        time.sleep(0.05)
    else:
        pytest.fail("the runner outlived its grading")
