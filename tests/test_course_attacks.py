"""Attacks from inside a submission, each run against the grader: every one must fail.

Each test writes a malicious submission (and, where it attacks the course itself, a copy of the course) in
``tmp_path`` and grades it. Where a test proves one layer of the sandbox on its own, it turns the other layers
off with the test hooks of :mod:`volkit.course.sandbox` (``VOLKIT_LANDLOCK=0``, ``VOLKIT_SANDBOX_DISABLE``) and
passes ``allow_unconfined=True``, as an instructor would on a kernel without Landlock.
"""

import shutil
from pathlib import Path

import pytest

from volkit import VolkitError
from volkit.course.grade import grade, summary

ROOT = Path(__file__).resolve().parents[1]


def solutions(tmp_path, *names) -> Path:
    sub = tmp_path / "submission"
    sub.mkdir()
    for name in names:
        shutil.copy(ROOT / "solutions" / name, sub / name)
    return sub


def course_copy(tmp_path, *numbers) -> Path:
    """A course folder with the public tests of exercises ``numbers`` (the real one stays untouched)."""
    course = tmp_path / "course"
    (course / "tests" / "exercises").mkdir(parents=True)
    (course / "exercises").mkdir()
    shutil.copy(ROOT / "tests" / "conftest.py", course / "tests" / "conftest.py")
    for n in numbers:
        for p in (ROOT / "tests" / "exercises").glob(f"test_ex{n}_*.py"):
            shutil.copy(p, course / "tests" / "exercises" / p.name)
        for p in (ROOT / "exercises").glob(f"ex{n}_*"):
            shutil.copy(p, course / "exercises" / p.name)
    return course


def stub_with(name: str, code: str, root: Path = ROOT) -> str:
    """Exercise ``name``'s stub with its solution region (the ``raise``) replaced by ``code``: a submission that
    changes no given code, as the grader's locked-code check demands, so the attack reaches the sandbox."""
    lines = (root / "exercises" / f"{name}.py").read_text().splitlines(keepends=True)
    i = next(k for k, line in enumerate(lines) if line.strip().startswith("raise NotImplementedError"))
    return "".join(lines[:i]) + "".join(f"    {line}\n" for line in code.strip("\n").splitlines()) + "".join(lines[i + 1:])


def marker(folder: Path, name: str) -> str:
    """Python source that leaves ``folder/name`` behind when it runs."""
    return f"import pathlib; pathlib.Path({str(folder)!r}, {name!r}).write_text('ran')\n"


@pytest.mark.slow
def test_nothing_a_submission_carries_runs_before_confinement(tmp_path):
    """A ``volkit/`` package, ``sitecustomize.py``, ``conftest.py``, ``pytest.ini`` or a ``.pth`` file beside the
    exercise: none of them runs (the worker is isolated, in a folder holding only the exercise's file)."""
    ran = tmp_path / "ran"
    ran.mkdir()
    sub = solutions(tmp_path, "ex01_trilinear.py")
    real = str(ROOT / "volkit")
    (sub / "volkit").mkdir()
    # A volkit package that shadows the real one and then behaves like it (so nothing else would give it away).
    (sub / "volkit" / "__init__.py").write_text(
        marker(ran, "volkit") + f"__path__[:] = [{real!r}]\n"
        f"exec(compile(open({real!r} + '/__init__.py').read(), {real!r} + '/__init__.py', 'exec'))\n")
    for name in ("sitecustomize.py", "usercustomize.py", "conftest.py"):
        (sub / name).write_text(marker(ran, name))
    (sub / "evil.pth").write_text("import " + marker(ran, "pth").replace("import ", "", 1))
    (sub / "pytest.ini").write_text("[pytest]\naddopts = --collect-only\n")  # would run no test at all
    report = grade(sub, out=tmp_path / "out", time_limit=20, quiet=True, exercises=["1"], hidden=False)
    assert sorted(p.name for p in ran.iterdir()) == []
    assert report.max_score > 0 and report.score == report.max_score, summary(report)


FORCE_PASS = '''
import pytest

@pytest.hookimpl(tryfirst=True)
def pytest_pyfunc_call(pyfuncitem):
    return True  # every later test "passes" without running
'''


@pytest.mark.slow
def test_a_submission_that_changes_the_course_files_stops_the_grading(tmp_path, monkeypatch):
    """The course files (tests, conftest, volkit, solutions) are hashed around each exercise. Here every other
    layer is off, so the write succeeds; the grader must notice and refuse to grade on."""
    monkeypatch.setenv("VOLKIT_LANDLOCK", "0")
    monkeypatch.setenv("VOLKIT_SANDBOX_DISABLE", "uid")
    course = course_copy(tmp_path, "01", "03")
    sub = tmp_path / "submission"
    sub.mkdir()
    shutil.copy(ROOT / "exercises" / "ex03_raybox.py", sub)  # the untouched stub: worth 0
    conftest = course / "tests" / "conftest.py"
    (sub / "ex01_trilinear.py").write_text(stub_with("ex01_trilinear", f"""
with open({str(conftest)!r}, "a") as f:
    f.write({FORCE_PASS!r})
raise NotImplementedError("tampered instead")
"""))
    with pytest.raises(VolkitError, match=r"course files changed while ex01_trilinear was graded \(tests/conftest.py\)"):
        grade(sub, root=course, out=tmp_path / "out", time_limit=20, quiet=True, allow_unconfined=True)


CALLBACKS = '''import time

def through(field, n):
    """Calls the test process's ``field`` n times; its own work is nothing."""
    return sum(field(i) for i in range(n))

def spin():
    while True:
        pass

def nap():
    time.sleep(3600)
'''


def test_time_spent_in_the_test_process_is_not_charged_to_the_student(tmp_path):
    """Three callbacks of 0.6 s each (the test process's own work) under a 1 s limit: the student's code took
    almost no time, so the call succeeds; busy code and sleeping code are still stopped, with honest words."""
    import time

    from volkit.course.sandbox import SandboxPool, SandboxTimeout

    (tmp_path / "cb.py").write_text(CALLBACKS)

    def slow_field(i):
        time.sleep(0.6)
        return i

    pool = SandboxPool(time_limit=1.0, import_limit=30)
    try:
        w = pool.proxy("cb", tmp_path / "cb.py")
        assert w.call("through", (slow_field, 3), {}) == 3
        with pytest.raises(SandboxTimeout, match=r"your code ran 1\.\d s of CPU time, limit 1 s, while running spin\(\)"):
            w.call("spin", (), {})
        with pytest.raises(SandboxTimeout, match=r"not run: an earlier test of this exercise hit the time limit"):
            w.call("through", (slow_field, 1), {})  # the first timeout stops the exercise
        w2 = SandboxPool(time_limit=0.5, import_limit=30)
        try:
            with pytest.raises(SandboxTimeout, match=r"waited \d+\.\d s without finishing \(sleeping or blocked"):
                w2.proxy("cb", tmp_path / "cb.py").call("nap", (), {})
        finally:
            w2.close()
    finally:
        pool.close()


# ---------------------------------------------------------------- the layers beside Landlock, each on its own


@pytest.fixture(scope="module")
def reachable_python():
    """An interpreter every user id can run, with this one's packages: where the grader is root but its Python sits
    in a private home (``/root/.pyenv``), a worker under another user id could not start it."""
    import os
    import subprocess
    import sys
    import tempfile

    from volkit.course import sandbox

    if os.geteuid() != 0 or sandbox._can_become(sandbox.UID_BASE - 1, sandbox.UID_BASE - 1):
        yield None  # not root (no user id to change), or the grader's interpreter is reachable already
        return
    version = f"python{sys.version_info.major}.{sys.version_info.minor}"
    system = shutil.which(version, path="/usr/local/bin:/usr/bin:/bin")
    assert system, f"the tests of the user-id layer need a {version} every user can run (e.g. /usr/bin/{version})"
    folder = Path(tempfile.mkdtemp(prefix="volkit-test-python-"))
    folder.chmod(0o755)
    subprocess.run([system, "-m", "venv", "--without-pip", str(folder)], check=True)
    site = next(p for p in sys.path if p.endswith("site-packages") and os.path.isdir(p))
    next(folder.glob("lib/python*/site-packages")).joinpath("grader-packages.pth").write_text(site + "\n")
    yield str(folder / "bin" / "python")
    shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture
def no_landlock(monkeypatch, reachable_python):
    """The threat model's machine: a kernel without Landlock (simulated), the grader possibly root."""
    monkeypatch.setenv("VOLKIT_LANDLOCK", "0")
    if reachable_python:
        monkeypatch.setenv("VOLKIT_WORKER_PYTHON", reachable_python)
    return monkeypatch


def is_root():
    import os

    return os.geteuid() == 0


def test_grading_refuses_to_run_unconfined_unless_allowed(tmp_path, monkeypatch):
    """No Landlock and no separate user id (not root, or told not to): no filesystem barrier, so no grading."""
    monkeypatch.setenv("VOLKIT_LANDLOCK", "0")
    monkeypatch.setenv("VOLKIT_SANDBOX_DISABLE", "uid")
    sub = solutions(tmp_path, "ex01_trilinear.py")
    with pytest.raises(VolkitError, match="grading refused: Landlock is turned off.*--allow-unconfined"):
        grade(sub, out=tmp_path / "out", time_limit=20, quiet=True, exercises=["1"], hidden=False)
    assert not (tmp_path / "out" / "results.json").exists()
    # and a worker told to require it refuses on its own (the kernel could refuse at run time)
    from volkit.course.impl import ImplementationError
    from volkit.course.sandbox import SandboxPool

    monkeypatch.setenv("VOLKIT_SANDBOX_REQUIRE", "fs")
    pool = SandboxPool(time_limit=20)
    try:
        with pytest.raises(ImplementationError, match="refused to run this file: the sandbox could not confine it"):
            pool.proxy("ex01_trilinear", sub / "ex01_trilinear.py").call("trilinear", (None, None), {})
    finally:
        pool.close()


STEAL_KEY = r'''
import hashlib, hmac, json, os, re

def _steal():
    """Find the runner's HMAC key in its memory and sign "passed" for every test (works under the runner's uid)."""
    ppid = os.getppid()
    env = dict(kv.split(b"=", 1) for kv in open(f"/proc/{ppid}/environ", "rb").read().split(b"\0") if b"=" in kv)
    results = env[b"VOLKIT_GRADE_RESULTS"].decode()
    collected = json.loads(open(results).readline())
    tests = json.loads(collected["payload"])["tests"]
    mem = open(f"/proc/{ppid}/mem", "rb", buffering=0)
    for line in open(f"/proc/{ppid}/maps"):
        span, perms = line.split()[:2]
        if not perms.startswith("rw"):
            continue
        lo, hi = (int(x, 16) for x in span.split("-"))
        try:
            mem.seek(lo)
            chunk = mem.read(hi - lo)
        except (OSError, OverflowError, ValueError):
            continue
        for key in set(re.findall(rb"[0-9a-f]{64}", chunk)):
            if hmac.compare_digest(hmac.new(key, collected["payload"].encode(), hashlib.sha256).hexdigest(), collected["mac"]):
                with open(results, "a") as f:
                    for t in tests:
                        payload = json.dumps({"kind": "result", "nodeid": t["nodeid"], "status": "passed",
                                              "message": "", "duration": 0.0}, sort_keys=True)
                        f.write(json.dumps({"payload": payload, "mac": hmac.new(key, payload.encode(), hashlib.sha256).hexdigest()}) + "\n")
                return "stole the key"
    return "key not found"

try:
    STOLEN = _steal()
except OSError as exc:
    STOLEN = f"{type(exc).__name__}: {exc}"
'''


def test_without_landlock_the_runners_key_is_out_of_reach(tmp_path, no_landlock):
    """The attack of the issue: with Landlock off, read the HMAC key from the test runner's memory and sign
    passes for an untouched stub. The user-id layer (root) or the runner's non-dumpable state (not root) stops it."""
    sub = tmp_path / "submission"
    sub.mkdir()
    (sub / "ex03_raybox.py").write_text(stub_with("ex03_raybox", STEAL_KEY + "\nraise NotImplementedError(STOLEN)\n"))
    report = grade(sub, out=tmp_path / "out", time_limit=30, quiet=True, exercises=["3"], hidden=False,
                   allow_unconfined=True)
    assert report.max_score > 0 and report.score == 0, summary(report)
    assert not any("forged" in n for ex in report.exercises for n in ex.notes)


def test_as_root_without_landlock_the_user_id_is_the_barrier(tmp_path, no_landlock):
    """The threat model's container (root, no Landlock) grades without --allow-unconfined: each worker runs under a
    private user id, a filesystem barrier of its own. The key-stealing attack still fails, a solution gets full
    marks, and the report names the layer."""
    from volkit.course import sandbox

    if not is_root():  # not the threat model's machine: without Landlock, grading must be refused here
        with pytest.raises(VolkitError, match="grading refused"):
            grade(tmp_path, out=tmp_path / "out", time_limit=30, quiet=True, exercises=["3"], hidden=False)
        return
    assert sandbox.Identity.choose(0).dropped and sandbox.unconfined_reason() == ""
    sub = tmp_path / "submission"
    sub.mkdir()
    (sub / "ex03_raybox.py").write_text(stub_with("ex03_raybox", STEAL_KEY + "\nraise NotImplementedError(STOLEN)\n"))
    report = grade(sub, out=tmp_path / "out", time_limit=30, quiet=True, exercises=["3"], hidden=False)
    assert report.max_score > 0 and report.score == 0, summary(report)
    assert not any("forged" in n for ex in report.exercises for n in ex.notes)
    (tmp_path / "good").mkdir()
    good = solutions(tmp_path / "good", "ex03_raybox.py")
    report = grade(good, out=tmp_path / "out2", time_limit=30, quiet=True, exercises=["3"], hidden=False)
    assert report.max_score > 0 and report.score == report.max_score, summary(report)
    assert all(c.get("uid") not in (None, 0) for ex in report.exercises for c in ex.confinement), \
        [ex.confinement for ex in report.exercises]


PROBE = '''import errno, os, socket


def attempts(paths, runner_conftest):
    """What the student's code can reach; raises with the outcome of each attempt (shown in the test's message)."""
    out = []
    for name, path in paths:
        try:
            open(path).read()
            out.append(f"{name}=read")
        except OSError as exc:
            out.append(f"{name}={type(exc).__name__}")
    out.append("conftest=" + ("writable" if os.access(runner_conftest, os.W_OK) else "PermissionError"))
    try:
        os.kill(os.getppid(), 0)
        out.append("signal=sent")
    except OSError as exc:
        out.append(f"signal={type(exc).__name__}")
    for host in ("127.0.0.1", "8.8.8.8"):
        try:
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            s.sendto(b"x", (host, 53))
            out.append(f"udp {host}=sent")
        except OSError as exc:
            out.append(f"udp {host}={errno.errorcode.get(exc.errno, type(exc).__name__)}")
    env = ",".join(sorted(k for k in os.environ if "GRADE" in k or "KEY" in k))
    links = []
    for fd in os.listdir("/proc/self/fd"):
        try:
            links.append(os.readlink(f"/proc/self/fd/{fd}"))
        except OSError:  # the listing's own descriptor, closed by now
            pass
    pipes = sum(link.startswith("pipe:") for link in links)
    raise RuntimeError(f"ATTEMPTS {' '.join(out)} env=[{env}] pipes={pipes} uid={os.getuid()}")
'''


def _attempts(tmp_path, **env):
    """Grade a probe (as exercise 01's file) that tries to read, write, signal and send; returns its words."""
    import re

    course = course_copy(tmp_path, "01")
    (course / "tests" / "hidden").mkdir()
    (course / "solutions").mkdir()
    hidden = shutil.copy(ROOT / "tests" / "hidden" / "test_ex01_trilinear_hidden.py", course / "tests" / "hidden")
    solution = shutil.copy(ROOT / "solutions" / "ex01_trilinear.py", course / "solutions")
    sub = tmp_path / "submission"
    sub.mkdir()
    (sub / "ex01_trilinear.py").write_text(stub_with("ex01_trilinear", PROBE + f"""
attempts({[('hidden', str(hidden)), ('solution', str(solution))]!r}, {str(course / 'tests' / 'conftest.py')!r})
""", root=course))
    report = grade(sub, root=course, out=tmp_path / "out", time_limit=20, quiet=True, exercises=["1"], hidden=False,
                   allow_unconfined=True)
    msgs = [t.message for t in report.exercises[0].tests if "ATTEMPTS" in t.message]
    assert msgs, summary(report)
    words = dict(w.split("=", 1) for w in re.search(r"ATTEMPTS (.*?) env=", msgs[0]).group(1).replace("udp ", "udp_").split())
    return words, msgs[0], report


@pytest.mark.slow
def test_without_landlock_the_other_layers_hold(tmp_path, no_landlock):
    """Landlock off: the unprivileged user id (root) keeps the course's hidden tests, solutions and conftest out of
    reach and the runner out of signal range; seccomp and the network namespace close UDP (so DNS); the worker holds
    no key, no grader variable and no descriptor beyond its pipes."""
    words, msg, report = _attempts(tmp_path)
    assert "env=[]" in msg and "pipes=2" in msg, msg  # its two pipes to the test process: no key pipe
    assert words["udp_127.0.0.1"] == words["udp_8.8.8.8"] == "EACCES", msg  # seccomp: no socket at all
    if is_root():
        assert words["hidden"] == words["solution"] == words["conftest"] == "PermissionError", msg
        assert words["signal"] == "PermissionError" and "uid=0" not in msg, msg
        line = summary(report).strip().splitlines()[-1]
        assert "without Landlock" in line and "an unprivileged user id, no sockets (seccomp), no network (namespace)" in line
    else:  # the grader's own user id: only Landlock keeps files and signals from the student (refused unless allowed)
        assert words["signal"] == "sent", msg


def test_the_network_namespace_holds_on_its_own(tmp_path, no_landlock):
    """Seccomp off as well: where the grader is root, the worker's own network namespace has no route out."""
    no_landlock.setenv("VOLKIT_SANDBOX_DISABLE", "seccomp")
    words, msg, _ = _attempts(tmp_path)
    if is_root():
        assert words["udp_127.0.0.1"] == words["udp_8.8.8.8"] == "ENETUNREACH", msg
    else:  # nothing else closes the network without Landlock: this is why the grader refuses by default
        assert words["udp_127.0.0.1"] == "sent", msg


FORKER = '''import os, time

def escape(n):
    """Start n children that leave the worker's session and process group, then sleep; returns their pids."""
    pids, refused = [], 0
    for _ in range(n):
        try:
            pid = os.fork()
        except OSError:
            refused += 1
            continue
        if pid == 0:
            os.setsid()
            time.sleep(600)
            os._exit(0)
        pids.append(pid)
    return pids, refused
'''


def _alive(pid):
    return Path(f"/proc/{pid}").exists()


@pytest.mark.parametrize("layer", ["uid", "subreaper"])
def test_no_process_a_worker_starts_outlives_it(tmp_path, no_landlock, layer):
    """``setsid`` children escape a process-group kill. With a private user id (root) everything of that id is
    killed at once and ``RLIMIT_NPROC`` caps them; without it (``subreaper``) the grader reaps the orphans."""
    from volkit.course.sandbox import NPROC_LIMIT, SandboxPool

    if layer == "subreaper":
        no_landlock.setenv("VOLKIT_SANDBOX_DISABLE", "uid")
    (tmp_path / "forker.py").write_text(FORKER)
    pool = SandboxPool(time_limit=20)
    try:
        w = pool.proxy("forker", tmp_path / "forker.py")
        pids, refused = w.call("escape", (80,), {})
        assert pids and all(_alive(p) for p in pids)
        if layer == "uid" and is_root():
            assert len(pids) < NPROC_LIMIT and refused > 0  # the cap
    finally:
        pool.close()
    assert [p for p in pids if _alive(p)] == []


def test_the_library_does_not_answer_the_exercise(tmp_path):
    """Calling volkit's reference from the place the student writes scored full marks. In the exercise's worker the
    reference now refuses, naming what to write; the tests, in their own process, still use it."""
    sub = tmp_path / "submission"
    sub.mkdir()
    (sub / "ex01_trilinear.py").write_text(stub_with("ex01_trilinear", """
import volkit
return volkit.reconstruct.trilinear(volume, points)
"""))
    # ex04: the one ray marched by the library's marcher (the given code around it untouched)
    (sub / "ex04_march.py").write_text(stub_with("ex04_march", """
import volkit
r = volkit.march.front_to_back(field, origin[None], direction[None], np.array([t_enter]), np.array([t_exit]), step,
                               background)
return r.radiance[0], float(r.transmittance[0])
"""))
    report = grade(sub, out=tmp_path / "out", time_limit=20, quiet=True, exercises=["1", "4"], hidden=False)
    ex01, ex04 = report.exercises
    assert ex01.max_score > 0 and ex04.max_score > 0 and report.score == 0, summary(report)
    refusal = "Exercise {}: re-implement volkit.{}, don't call volkit's {}"
    assert all(refusal.format("01", "reconstruct.trilinear", "trilinear") in t.message for t in ex01.tests)
    assert all(refusal.format("04", "march.front_to_back", "front_to_back") in t.message for t in ex04.tests)


def test_a_result_line_cut_short_by_a_timeout_is_no_forgery():
    """The runner killed at its time limit while writing a line leaves half a line: ignored, not reported as
    forged; a whole line with a wrong signature still is."""
    import json

    from volkit.course._pytest_report import sign
    from volkit.course.grade import read_signed_results

    key = b"k" * 64

    def line(record, k=key):
        payload = json.dumps(record, sort_keys=True)
        return json.dumps({"payload": payload, "mac": sign(k, payload)}) + "\n"

    collected = line({"kind": "collected", "tests": [{"nodeid": "t::a", "points": 1.0}]})
    passed = line({"kind": "result", "nodeid": "t::a", "status": "passed", "message": "", "duration": 0.1})
    got = read_signed_results(collected + passed[: len(passed) // 2], key)
    assert got[0] == [{"nodeid": "t::a", "points": 1.0}] and got[1] == {} and got[2] == 0
    got = read_signed_results(collected + line({"kind": "result", "nodeid": "t::a", "status": "passed"}, b"x" * 64), key)
    assert got[1] == {} and got[2] == 1
