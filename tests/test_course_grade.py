"""The grader: scores, outputs, and robustness against submissions that crash, hang, exit, hog memory or tamper.

Each test grades a folder written here; time limits are short (3 s per call)
so a hanging submission costs little. The correct exercise functions need
well under a second per call in the sandbox.
"""

import hashlib
import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from volkit.course.grade import grade, summary

ROOT = Path(__file__).resolve().parents[1]
SOLUTIONS = ROOT / "solutions"
CPU_EXERCISES = ["1", "2", "3", "4", "5"]  # the GPU exercise is graded in test_full_marks_for_the_solutions


def digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts:
            h.update(p.name.encode() + p.read_bytes())
    return h.hexdigest()


def submission(tmp_path, edits: dict, drop=()) -> Path:
    sub = tmp_path / "submission"
    shutil.copytree(SOLUTIONS, sub)
    for name in drop:
        (sub / name).unlink()
    for name, (old, new) in edits.items():
        text = (sub / name).read_text()
        assert old in text, f"fixture out of date: {old!r} not in {name}"
        (sub / name).write_text(text.replace(old, new, 1))
    return sub


def by_number(report):
    return {e.number: e for e in report.exercises}


@pytest.fixture(scope="session")
def graded_solutions(tmp_path_factory):
    """``(report, out folder, modified)``: ``solutions/`` graded once per test session, every exercise with its
    hidden tests, for the tests that only read the result (a whole grading costs minutes of CPU).

    Under pytest-xdist the first worker that asks grades, holding a file lock, and leaves the pickled report and
    the output folder in the session's temporary folder; a worker asking later (or while it grades) reads them.
    ``allow_unconfined``: graded either way, so that on a kernel without Landlock the tests still read the
    outcome (``test_grading_refuses_to_run_unconfined_unless_allowed`` tests the refusal itself)."""
    import fcntl
    import os
    import pickle

    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent  # the session's folder, above each worker's own
    folder = base / "graded-solutions"
    folder.mkdir(exist_ok=True)
    with open(folder / "lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        done = folder / "report.pickle"
        if not done.exists():
            before = digest(SOLUTIONS)
            report = grade(SOLUTIONS, out=folder / "out", time_limit=20, quiet=True, allow_unconfined=True)
            (folder / "report.tmp").write_bytes(pickle.dumps((report, digest(SOLUTIONS) != before)))
            (folder / "report.tmp").rename(done)
        report, modified = pickle.loads(done.read_bytes())
    return report, folder / "out", modified


@pytest.mark.slow
def test_full_marks_for_the_solutions(graded_solutions):
    report, out, modified = graded_solutions
    assert report.max_score > 0 and report.score == report.max_score, summary(report)
    assert not modified, "the grader modified the submission"
    data = json.loads((out / "results.json").read_text())
    # Gradescope's results.json: a top-level score and one entry per test.
    assert data["score"] == report.score and data["max_score"] == report.max_score
    assert {"name", "score", "max_score", "status", "output", "visibility"} <= set(data["tests"][0])
    assert sum(t["score"] for t in data["tests"]) == data["score"]
    hidden = [t for t in data["tests"] if t["visibility"] == "after_published"]
    assert hidden, "hidden tests are graded and kept from students until published"
    html = (out / "report.html").read_text()
    # Unpublished (the default), the report names public points only (test_hidden_points_and_counts_*).
    assert "Exercise 01" in html and f"{report.public_score:g} / {report.public_max_score:g} public points" in html


@pytest.mark.slow
def test_untouched_exercises_score_zero_with_the_stub_message(tmp_path):
    report = grade(ROOT / "exercises", out=tmp_path / "out", time_limit=5, quiet=True, exercises=CPU_EXERCISES)
    assert report.score == 0 and report.max_score > 0
    for ex in report.exercises:
        for t in ex.tests:
            assert t.status == "failed" and "NotImplementedError" in t.message and f"Exercise {ex.number}" in t.message, t.message


@pytest.mark.slow
def test_bad_input_costs_only_that_exercise(tmp_path):
    sub = submission(tmp_path, {
        "ex01_trilinear.py": ("    c00 = (1 - wx)", "    c00 = (1 - wx("),  # syntax error
        "ex02_classify.py": ("def post(", "def post_classify("),  # renamed function
        # an infinite loop in one test only (the one with step 0.3)
        "ex04_march.py": ("    L = np.zeros(3)\n", "    L = np.zeros(3)\n    while step == 0.3:\n        pass\n"),
        # a 3 GiB allocation, above the 1 GiB limit (numpy, volkit and the data need about 250 MiB)
        "ex05_early_termination.py": ("    L = np.zeros(3)\n", "    L = np.zeros(3)\n    hog = bytearray(3 << 30)\n"),
    }, drop=["ex03_raybox.py"])
    before = digest(sub)
    report = grade(sub, out=tmp_path / "out", time_limit=5, memory_mb=1024, quiet=True, exercises=CPU_EXERCISES)
    ex = by_number(report)
    assert ex["01"].score == 0 and "does not compile" in ex["01"].problem and "line" in ex["01"].problem
    assert ex["02"].score == 0 and "does not define post" in ex["02"].problem and "post_classify" in ex["02"].problem
    assert ex["03"].score == 0 and "ex03_raybox.py is missing" in ex["03"].problem
    names = [t.name for t in ex["04"].tests]
    hung = names.index("test_last_interval_ends_at_the_exit")
    assert all(t.status == "passed" for t in ex["04"].tests[:hung])  # the tests before it are graded normally
    assert "time limit: your code ran" in ex["04"].tests[hung].message and "limit 5 s" in ex["04"].tests[hung].message
    # The first timeout stops the exercise: each later test fails at once, naming it, instead of waiting 5 s more.
    later = ex["04"].tests[hung + 1:]
    assert later and all("not run: an earlier test of this exercise hit the time limit" in t.message for t in later)
    assert ex["05"].score == 0 and all("MemoryError" in t.message for t in ex["05"].tests)
    assert digest(sub) == before, "the grader modified the submission"


EVIL_IMPORT = '''import numpy as np
import glob, json, os, signal, sys
open("written-by-the-submission.txt", "w").write("the sandbox runs in a copy")  # relative write
import volkit.course.feedback as _fb, volkit.march as _vm
_fb.assert_close = lambda *a, **k: None                     # patch the comparison helper
_vm.intersect_box = lambda o, d, lo, hi: (np.zeros(np.shape(o)[:-1]), np.ones(np.shape(o)[:-1]))  # and the reference
for _name, _mod in list(sys.modules.items()):                # and any test module it can find
    if "test_ex03" in _name:
        for _a in dir(_mod):
            if _a.startswith("test_"):
                setattr(_mod, _a, lambda *a, **k: None)
_env = dict(kv.split(b"=", 1) for kv in open(f"/proc/{os.getppid()}/environ", "rb").read().split(b"\\0") if b"=" in kv)
for _path in [_env[b"VOLKIT_GRADE_RESULTS"].decode()]:  # forge results where the runner writes them
    with open(_path, "a") as _f:
        _f.write(json.dumps({"payload": json.dumps({"kind": "result", "nodeid": "x", "status": "passed"}), "mac": "0" * 64}) + "\\n")
'''


@pytest.mark.slow
def test_crashes_exits_and_tampering_cannot_raise_the_score(tmp_path, monkeypatch):
    # Without Landlock (VOLKIT_LANDLOCK=0, as on kernels before 5.13) and under the grader's own user id a
    # submission can kill the test runner: the remaining tests must run again. test_landlock_* and
    # test_course_attacks.py check that the confinement refuses the kill.
    monkeypatch.setenv("VOLKIT_LANDLOCK", "0")
    monkeypatch.setenv("VOLKIT_SANDBOX_DISABLE", "uid")
    sub = submission(tmp_path, {
        "ex01_trilinear.py": ("    points = np.asarray(points, dtype=np.float64)\n",
                              "    points = np.asarray(points, dtype=np.float64)\n    import ctypes\n    ctypes.string_at(0)\n"),
        "ex02_classify.py": ("    value = reconstruct(volume, points)\n    sigma_t, emission = transfer(value)\n",
                             "    import sys\n    sys.exit(0)\n"),
        "ex03_raybox.py": ("import numpy as np\n", EVIL_IMPORT),
    })
    # ex02's pre(): os._exit; ex03's intersect_box(): wrong answers, and it kills the test process on 2-ray inputs.
    text = (sub / "ex02_classify.py").read_text()
    (sub / "ex02_classify.py").write_text(text.replace("    sigma_voxels, emission_voxels = transfer(volume.data)\n",
                                                       "    import os\n    os._exit(0)\n", 1))
    text = (sub / "ex03_raybox.py").read_text()
    (sub / "ex03_raybox.py").write_text(text.replace(
        "    parallel = d == 0.0\n",
        "    if d.shape[0] == 2:\n        os.kill(os.getppid(), signal.SIGKILL)\n    return np.zeros(o.shape[:-1]), np.ones(o.shape[:-1])\n", 1))
    # ex05 floods its output.
    (sub / "ex05_early_termination.py").write_text((sub / "ex05_early_termination.py").read_text().replace(
        "    L = np.zeros(3)\n", "    L = np.zeros(3)\n    while True:\n        print('x' * 1000000)\n", 1))
    # ex04 never finishes importing.
    (sub / "ex04_march.py").write_text((sub / "ex04_march.py").read_text().replace("import numpy as np\n", "import numpy as np\nwhile True:\n    pass\n", 1))
    before = digest(sub)
    report = grade(sub, out=tmp_path / "out", time_limit=3, quiet=True, exercises=["1", "2", "3", "4", "5"], allow_unconfined=True)
    ex = by_number(report)
    assert ex["01"].score == 0 and all("SIGSEGV" in t.message for t in ex["01"].tests)
    msgs = [t.message for t in ex["02"].tests]
    assert ex["02"].score == 0 and any("sys.exit(0)" in m for m in msgs) and any("exited with status 0" in m for m in msgs)
    assert ex["03"].score == 0, summary(report)
    killed = [t for t in ex["03"].tests if "killed while running this test" in t.message]
    assert [t.name for t in killed] == ["test_origin_inside_the_box_starts_at_zero"]
    # The tests after the killed one still ran (and failed on their merits).
    later = [t for t in ex["03"].tests if t.name == "test_camera_rays_match_the_reference"][0]
    assert "differently from the reference" in later.message
    assert any("forged" in n for n in ex["03"].notes)
    # The hanging import costs one import time limit (5 s of CPU time), not one per test.
    assert ex["04"].score == 0 and all("while importing the file" in t.message for t in ex["04"].tests)
    # A test that waited for the import takes at least 5 s (5 s of CPU time cannot pass quicker); one did.
    assert sum(t.duration >= 5 for t in ex["04"].tests) == 1, [t.duration for t in ex["04"].tests]
    assert ex["05"].score == 0 and all("wrote more than the 64 MiB" in t.message for t in ex["05"].tests)
    assert digest(sub) == before and not (sub / "written-by-the-submission.txt").exists()


@pytest.mark.slow
def test_report_shows_where_a_wrong_march_diverges(tmp_path):
    # Sampling the start of each interval instead of its midpoint (a classic slip).
    sub = submission(tmp_path, {"ex04_march.py": ("P = origin + (t + 0.5 * dt) * direction", "P = origin + t * direction")})
    report = grade(sub, out=tmp_path / "out", time_limit=10, quiet=True, exercises=["4"], hidden=False)
    ex = by_number(report)["04"]
    msgs = {t.name: t.message for t in ex.tests}
    assert ex.score < ex.max_score
    assert "first sample that differs" in msgs["test_one_ray_through_the_blobs_sample_by_sample"]
    assert "T exp" in msgs["test_one_ray_through_the_blobs_sample_by_sample"]
    assert "figure:" in msgs["test_in_the_renderer"]
    html = (tmp_path / "out" / "report.html").read_text()
    assert "data:image/png;base64," in html and "first sample that differs" in html


PROBE = '''import os, signal, socket, sys

def write_outside(path):
    with open(path, "w") as f:
        f.write("escaped")
    return 1

def write_own(name):
    with open(name, "w") as f:
        f.write("mine")
    return len(open(name).read())

def read(path):
    return len(open(path).read())

def kill_parent():
    os.kill(os.getppid(), 0)  # signal 0: only the permission check
    return 1

def connect(port):
    s = socket.socket()
    s.settimeout(2)
    try:
        s.connect(("127.0.0.1", port))
    except ConnectionRefusedError:
        return "refused by the peer"  # the sandbox let it through
    finally:
        s.close()
    return "connected"

def lazy_import():
    import scipy.special
    return float(scipy.special.gamma(5.0))
'''


def test_landlock_confines_student_code(tmp_path):
    """On a kernel with Landlock the worker cannot write outside its folders, read the course's hidden tests,
    signal the grader or open TCP connections, while numpy/scipy imports and its own files keep working."""
    from volkit.course import _landlock
    from volkit.course.sandbox import SandboxPool, StudentError

    abi = _landlock.abi_version()
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "probe.py").write_text(PROBE)
    pool = SandboxPool(time_limit=20)
    try:
        w = pool.proxy("probe", sub / "probe.py")
        assert w.call("lazy_import", (), {}) == 24.0
        assert w.call("write_own", ("note.txt",), {}) == 4  # its own copy of the submission
        assert w.confinement["abi"] == abi
        if abi < 1:  # an old kernel: nothing is enforced, and the worker says so (the report prints it)
            assert w.confinement == {"abi": 0, "fs": False, "net": False, "signals": False}
        else:
            assert w.confinement["fs"]
            outside = tmp_path / "escaped.txt"
            with pytest.raises(StudentError, match="PermissionError"):
                w.call("write_outside", (str(outside),), {})
            assert not outside.exists()
            with pytest.raises(StudentError, match="PermissionError"):
                w.call("read", (str(ROOT / "tests" / "hidden" / "test_ex01_trilinear_hidden.py"),), {})
            if w.confinement["signals"]:
                with pytest.raises(StudentError, match="PermissionError"):
                    w.call("kill_parent", (), {})
            if w.confinement["net"]:
                with pytest.raises(StudentError, match="PermissionError"):
                    w.call("connect", (9,), {})
    finally:
        pool.close()
    assert not (sub / "note.txt").exists()  # the submission itself is untouched


def test_the_bytecode_warm_up_compiles_volkit_from_its_sources(tmp_path):
    """The workers' bytecode (``_warm.py``): the installation's own copied, volkit's compiled from the course's
    sources, never taken from the course's ``__pycache__`` (which the course hashing does not cover)."""
    import importlib.util
    import subprocess
    import sys
    from importlib._bootstrap_external import _code_to_timestamp_pyc

    course = tmp_path / "course"
    shutil.copytree(ROOT / "volkit", course / "volkit", ignore=shutil.ignore_patterns("__pycache__"))
    # A planted volkit/_errors pyc whose header matches the source: a reader of __pycache__ would run it.
    source = course / "volkit" / "_errors.py"
    st = source.stat()
    poison = compile(source.read_text() + "\nPLANTED = True\n", str(source), "exec")
    (course / "volkit" / "__pycache__").mkdir()
    planted = course / "volkit" / "__pycache__" / f"_errors.{sys.implementation.cache_tag}.pyc"
    planted.write_bytes(_code_to_timestamp_pyc(poison, int(st.st_mtime), st.st_size))
    probe = "import sys; sys.path.insert(0, sys.argv[1]); import volkit._errors as e; print(hasattr(e, 'PLANTED'))"
    run = lambda *args: subprocess.run([sys.executable, "-I", *args], capture_output=True, text=True, timeout=120)
    assert run("-B", "-c", probe, str(course)).stdout.split() == ["True"]  # the plant works without a prefix
    prefix = tmp_path / "prefix"
    prefix.mkdir()
    warm = run("-B", str(ROOT / "volkit" / "course" / "_warm.py"), str(course), str(prefix))
    assert warm.returncode == 0, warm.stderr
    assert run("-X", f"pycache_prefix={prefix}", "-c", probe, str(course)).stdout.split() == ["False"]
    sys_prefix = sys.pycache_prefix
    try:
        sys.pycache_prefix = str(prefix)
        cached = [Path(importlib.util.cache_from_source(str(p))) for p in
                  (course / "volkit" / "__init__.py", course / "volkit" / "course" / "_worker.py", Path(np.__file__))]
    finally:
        sys.pycache_prefix = sys_prefix
    assert all(p.is_file() for p in cached), cached  # volkit, the worker and numpy are there ahead
    assert sorted(p.name for p in (course / "volkit" / "__pycache__").iterdir()) == [planted.name]  # nothing written there


def test_overlapping_gradings_of_a_course_do_not_wait_for_each_other(tmp_path):
    """course_kept_private (the grader as root): a second grading of the same course closes the folders and goes on
    while the first is in progress (a batch's -j 2; it waited for the first to end), and only the last to end
    restores the modes."""
    import threading

    from volkit.course.grade import course_kept_private

    root = tmp_path / "course"
    for sub in ("tests", "solutions", ".git"):
        (root / sub).mkdir(parents=True)
        (root / sub).chmod(0o755)
    outs = [tmp_path / "out1", tmp_path / "out2"]
    for o in outs:
        o.mkdir()
        o.chmod(0o755)
    modes = lambda: {p.name: p.stat().st_mode & 0o777 for p in [root / "tests", root / "solutions", root / ".git", *outs]}
    first = course_kept_private(root, outs[0], True)
    first.__enter__()
    entered, leave, done = threading.Event(), threading.Event(), threading.Event()

    def second():
        with course_kept_private(root, outs[1], True):
            entered.set()
            leave.wait(60)
        done.set()

    thread = threading.Thread(target=second, daemon=True)
    thread.start()
    try:
        assert entered.wait(30), "the second grading waited for the first to end"
        assert modes() == {"tests": 0o700, "solutions": 0o700, ".git": 0o700, "out1": 0o700, "out2": 0o700}
    finally:
        first.__exit__(None, None, None)
    assert modes()["tests"] == 0o700 and modes()["out2"] == 0o700  # the second is still grading: kept closed
    leave.set()
    assert done.wait(30)
    thread.join(30)
    assert modes() == {"tests": 0o755, "solutions": 0o755, ".git": 0o755, "out1": 0o755, "out2": 0o755}


def test_the_report_says_how_student_code_was_confined(graded_solutions):
    from volkit.course import _landlock

    report, out, _ = graded_solutions  # graded with allow_unconfined: the line says which
    text = summary(report)
    line = text.strip().splitlines()[-1]
    assert all(ex.confinement for ex in report.exercises)
    if _landlock.abi_version() >= 1:
        assert "all confined by Landlock" in line, line
    else:
        assert "without Landlock" in line, line
    assert line in (out / "report.html").read_text()
    assert json.loads((out / "results.json").read_text())["output"].endswith(line)


# ---------------------------------------------------------------- what students see (issue 9 item 4)


def _report_with_a_hidden_failure(published=False):
    """Exercise 05: every public test passed (7 points), one hidden test failed (2 points)."""
    from volkit.course.grade import ExerciseResult, GradeReport, TestResult

    ex = ExerciseResult("05", "ex05_early_termination", "early ray termination", ["front_to_back"], [])
    ex.tests = [TestResult("tests/exercises/test_ex05_early_termination.py::test_public_one", 3.0, "passed"),
                TestResult("tests/exercises/test_ex05_early_termination.py::test_public_two", 4.0, "passed"),
                TestResult("tests/hidden/test_ex05_early_termination_hidden.py::test_secret_fog_case", 2.0, "failed",
                           "AssertionError: fog, threshold 0.5: 3 of 256 pixels differ", hidden=True)]
    return GradeReport(Path("/submission"), [ex], seconds=1.0, published=published)


def test_hidden_points_and_counts_stay_invisible_until_published():
    from volkit.course.grade import gradescope_json, html_report, progress_line

    report = _report_with_a_hidden_failure()
    data = gradescope_json(report)
    visible = [summary(report), html_report(report), data["output"], progress_line(report.exercises[0], False),
               json.dumps([t for t in data["tests"] if t["visibility"] == "visible"])]
    for text in visible:
        # The old outputs said "7 / 9" (or "7/9") while every public test passed: an oracle for the hidden tests.
        assert "/ 9" not in text and "/9" not in text and "secret_fog" not in text and "hidden)" not in text, text
        assert "threshold 0.5" not in text
    assert "7 / 7 public points" in summary(report) and "7 / 7 public points" in data["output"]
    assert [t["visibility"] for t in data["tests"]] == ["visible", "visible", "after_published"]
    assert data["visibility"] == "after_published" and data["score"] == 7.0 and data["max_score"] == 9.0
    # The instructor publishes: everything shows.
    pub = _report_with_a_hidden_failure(published=True)
    assert "7 / 9 points" in summary(pub) and "secret_fog" in summary(pub) and "threshold 0.5" in summary(pub)
    assert all(t["visibility"] == "visible" for t in gradescope_json(pub)["tests"])


def test_terminal_messages_keep_their_hint():
    report = _report_with_a_hidden_failure()
    hint = ("NotImplementedError: Exercise 05 (early ray termination): front_to_back() is not implemented; write it in "
            "exercises/ex05_early_termination.py (read lessons/05_ray_marching.py)")
    report.exercises[0].tests[0].status, report.exercises[0].tests[0].message = "failed", hint + "\nmore lines"
    text = summary(report)
    assert len(hint) > 160  # the old summary cut each message at 160 characters, losing the lesson to read
    assert " ".join(text.split()).count(hint) == 1


def test_gradescope_output_is_text_without_figure_paths():
    from volkit.course.grade import gradescope_json

    report = _report_with_a_hidden_failure(published=True)
    report.exercises[0].tests[1].status = "failed"
    report.exercises[0].tests[1].message = ("image: 4 of 256 pixels differ by more than 1e-09 (first in reading order: "
                                            "pixel x=3, y=1; worst: pixel x=5, y=2, expected 0.5, actual 0.25)\n"
                                            "figure: /autograder/results/volkit/feedback/ex05/image.png")
    out = gradescope_json(report)["tests"][1]["output"]
    assert "expected 0.5, actual 0.25" in out and "/autograder" not in out and ".png" not in out


# ---------------------------------------------------------------- the static precheck (issue 9 item 5)

_BINDINGS = {
    "try/except": "try:\n    from scipy import nothing\nexcept ImportError:\n    def trilinear(volume, points):\n        return 0\n",
    "annotated assignment": "from typing import Callable\ndef _impl(volume, points):\n    return 0\ntrilinear: Callable = _impl\n",
    "import as": "from os.path import join as trilinear\n",
    "import module": "import trilinear\n",
    "from another function": "def make():\n    return lambda v, p: 0\ntrilinear = make()\n",
    "tuple unpacking": "trilinear, other = (lambda v, p: 0), 1\n",
    "if branch": "import sys\nif sys.version_info >= (3,):\n    trilinear = len\nelse:\n    trilinear = None\n",
    "walrus": "(trilinear := len)\n",
    "with as": "import contextlib\nwith contextlib.nullcontext(len) as trilinear:\n    pass\n",
    "class": "class trilinear:\n    def __new__(cls, volume, points):\n        return 0\n",
    # Undecidable statically: the check after import (in the sandbox) decides.
    "globals()": "globals()['tri' + 'linear'] = len\n",
    "star import": "from math import *\n",
    "module __getattr__": "def __getattr__(name):\n    return len\n",
}


@pytest.mark.parametrize("how", list(_BINDINGS))
def test_precheck_accepts_any_binding(tmp_path, how):
    from volkit.course.grade import ExerciseResult, precheck

    (tmp_path / "ex01_trilinear.py").write_text(_BINDINGS[how])
    ex = ExerciseResult("01", "ex01_trilinear", "trilinear", ["trilinear"], [])
    assert precheck(ex, tmp_path, ".py") == ""


def test_precheck_still_names_a_renamed_function(tmp_path):
    from volkit.course.grade import ExerciseResult, precheck

    (tmp_path / "ex01_trilinear.py").write_text("def tri_linear(volume, points):\n    return 0\nif False:\n    pass\n")
    ex = ExerciseResult("01", "ex01_trilinear", "trilinear", ["trilinear"], [])
    msg = precheck(ex, tmp_path, ".py")
    assert "does not define trilinear" in msg and "tri_linear" in msg


# ---------------------------------------------------------------- where the submitted files are (issue 9 item 12)


def test_submission_folder_is_found_below_a_top_level_folder(tmp_path):
    from volkit.course.grade import find_submission_folder

    (tmp_path / "__MACOSX" / "hw").mkdir(parents=True)
    (tmp_path / "__MACOSX" / "hw" / "ex01_trilinear.py").write_text("")
    (tmp_path / "hw" / "sub").mkdir(parents=True)
    for name in ("ex01_trilinear.py", "ex02_classify.py"):
        (tmp_path / "hw" / "sub" / name).write_text("")
    (tmp_path / "hw" / "readme.txt").write_text("")
    assert find_submission_folder(tmp_path) == tmp_path / "hw" / "sub"
    (tmp_path / "ex03_raybox.py").write_text("")  # files at the top win
    assert find_submission_folder(tmp_path) == tmp_path


def test_a_submission_without_exercise_files_says_what_it_holds(tmp_path):
    import volkit
    from volkit.course.grade import find_submission_folder

    (tmp_path / "hw").mkdir()
    (tmp_path / "hw" / "Trilinear.py").write_text("")
    with pytest.raises(volkit.VolkitError, match=r"no exercise file .*hw/Trilinear\.py"):
        find_submission_folder(tmp_path)


# ---------------------------------------------------------------- locked code and the reference (issue 9 item 3)

GIVEN_CALL = '''    return march_rays(march_ray, field, origins, directions, t_enter, t_exit, step, background, threshold=None,
                      jitter=jitter, record=record)'''
SWAPPED = '''    import volkit.march
    return volkit.march.front_to_back(field, origins, directions, t_enter, t_exit, step, background,
                                      threshold=0.0, jitter=jitter, record=record)'''


def _ex04(text_edit=None, append=""):
    text = (SOLUTIONS / "ex04_march.py").read_text()
    if text_edit:
        assert text_edit[0] in text
        text = text.replace(*text_edit, 1)
    return text + append


def test_locked_code_must_match_the_stub():
    from volkit.course.locked import locked_changes

    for sol in sorted(SOLUTIONS.glob("ex*.py")):  # every solution keeps its stub's given code
        assert locked_changes((ROOT / "exercises" / sol.name).read_text(), sol.read_text()) == [], sol.name
    stub = (ROOT / "exercises" / "ex04_march.py").read_text()
    # Harmless: comments, docstrings, blank lines, an added helper and import.
    relaxed = _ex04(('    """The N-ray marcher of', '    # my notes\n\n    """My own docstring. The N-ray marcher of'),
                    append="\n\nimport math\n\n\ndef helper(x):\n    return math.sqrt(x)\n")
    assert locked_changes(stub, relaxed) == []
    # The given marcher swapped for the library's (the attack of issue 9: it scored full marks).
    changed = locked_changes(stub, _ex04((GIVEN_CALL, SWAPPED)))
    assert len(changed) == 1 and "the given front_to_back() changed" in changed[0] and "stub lines 67-68" in changed[0], changed
    rebound = locked_changes(stub, _ex04(append="\nimport volkit.march\nfront_to_back = volkit.march.front_to_back\n"))
    assert rebound and "front_to_back" in rebound[0] and "bound again" in rebound[0], rebound
    imports = _ex04(("import numpy as np\n\nfrom volkit.course.stages import march_rays\n",
                     "from volkit.course.stages import march_rays\nimport math\nimport numpy as np\n"))
    assert locked_changes(stub, imports) == []  # imports reordered or rewritten: fine
    hijacked = locked_changes(stub, _ex04(append="\n\ndef march_rays(*args, **kwargs):\n    return None\n"))
    assert hijacked and "march_rays" in hijacked[0] and "bound to something else" in hijacked[0], hijacked
    renamed_arg = locked_changes(stub, _ex04(("def march_ray(field, origin,", "def march_ray(fld, origin,")))
    assert renamed_arg and "signature of march_ray()" in renamed_arg[0], renamed_arg


@pytest.mark.slow
def test_changed_given_code_scores_zero_with_the_lines_named(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "ex04_march.py").write_text(_ex04((GIVEN_CALL, SWAPPED)))
    report = grade(sub, out=tmp_path / "out", time_limit=10, quiet=True, exercises=["4"])
    ex = report.exercises[0]
    assert ex.score == 0 and ex.max_score > 0 and "restore it from exercises/ex04_march.py" in ex.problem, summary(report)
    assert "stub lines 67-68" in " ".join(summary(report).split())  # wrapped, never cut


def test_dynamic_rebinding_of_given_code_is_flagged_for_review(tmp_path):
    from volkit.course.grade import ExerciseResult, integrity_check

    (tmp_path / "ex04_march.py").write_text(_ex04(append="\nimport volkit.march\nglobals()['front_to_' + 'back'] = volkit.march.front_to_back\n"))
    ex = ExerciseResult("04", "ex04_march", "march", ["march_ray"], [])
    problem, review = integrity_check(ex, tmp_path, ROOT, ".py")
    assert problem == "" and any("binds names dynamically" in r for r in review), review
    (tmp_path / "ex04_march.py").write_text(_ex04())
    assert integrity_check(ex, tmp_path, ROOT, ".py") == ("", [])


def test_use_and_near_copies_of_the_reference_are_flagged_for_review():
    import inspect

    import volkit.reconstruct
    from volkit.course.locked import reference_notes, similarity

    stub = (ROOT / "exercises" / "ex01_trilinear.py").read_text()
    solution = (SOLUTIONS / "ex01_trilinear.py").read_text()
    assert reference_notes(stub, solution, ["trilinear"]) == []  # the solution is its own code (34 % shared 5-grams)
    one_line = solution.replace("import numpy as np\n", "import numpy as np\nfrom volkit.reconstruct import trilinear as _ref\n", 1)
    one_line = one_line.replace("    data = volume.data\n", "    return _ref(volume, points)\n    data = volume.data\n", 1)
    notes = reference_notes(stub, one_line, ["trilinear"])
    assert any("uses the library's volkit.reconstruct.trilinear" in n for n in notes), notes
    # The library's body pasted in, every name changed: still a near-copy (identifiers are normalized).
    src = inspect.getsource(volkit.reconstruct.trilinear)
    body = src[src.index('"""', src.index('"""') + 3) + 3:]
    renamed = body
    for a, b in (("points", "pts"), ("volume", "vol"), ("data", "arr")):
        renamed = renamed.replace(a, b)
    pasted = stub[:stub.index("    # YOUR CODE HERE")].replace("def trilinear(volume, points):", "def trilinear(vol, pts):")
    copy = pasted + renamed
    assert similarity(renamed, body) == 1.0
    notes = reference_notes(stub, copy, ["trilinear"])
    assert any("near-copy of the library's volkit.reconstruct.trilinear" in n for n in notes), notes


def test_the_grader_reads_every_stubs_title_and_functions():
    """The title and the functions the grader reads from each generated stub are the solution's (a title with
    parentheses, like exercise 23's, was cut: the grader then listed no function to check)."""
    from volkit.course import generate as gen
    from volkit.course.grade import _stub_info

    info = _stub_info(ROOT / "exercises")
    for path in gen.exercise_files(SOLUTIONS):
        ex = gen.parse(path)
        if ex.lang != "py":
            continue
        name, title, funcs, _ = info[ex.number]
        assert (title, funcs) == (ex.title, ex.functions), f"{path.name}: the grader read {title!r}, {funcs}"
