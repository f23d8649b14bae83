"""``volkit grade [SUBMISSION]``: grade a student's folder of exercises.

For every exercise with tests (``tests/exercises/test_exNN_*.py`` and, where
present, the hidden ``tests/hidden/test_exNN_*_hidden.py``) the grader

1. checks the submission without running it: the file exists, it compiles,
   it defines the functions the exercise asks for (a clear message and zero
   for that exercise only otherwise; grading goes on with the rest);
2. runs the tests in a separate pytest process (trusted: the tests and the
   reference implementations) with ``--impl SUBMISSION --sandbox``, so the
   student's functions run in a third, resource-limited process
   (:mod:`volkit.course.sandbox`);
3. reads the signed results (:mod:`volkit.course._pytest_report`), and
   computes the score itself from the points it collected before any student
   code ran.

Outputs: a terminal summary, ``report.html`` (messages with tables and
difference pictures), and ``results.json`` in the format of Gradescope's
autograder (``score``, ``max_score``, ``tests`` with ``name``, ``score``,
``max_score``, ``status``, ``output``, ``visibility``; hidden tests are
``after_published``). The submission folder is never modified.

Until the instructor publishes (``grade(publish=True)``, ``volkit grade --publish``), every output a student can
see names public points only: no hidden test, hidden point or hidden count, so resubmitting is no oracle for the
hidden tests. A failure message reaches the terminal whole (wrapped, never cut) and Gradescope as text (figure
paths on the grading machine dropped; the tables of expected against actual values stay).
"""

from __future__ import annotations

import ast
import base64
import contextlib
import hashlib
import html
import hmac
import json
import os
import re
import secrets
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

from .._errors import VolkitError
from .impl import repo_root

__all__ = ["grade", "GradeReport", "ExerciseResult", "TestResult", "discover"]

_TEST = re.compile(r"^test_ex(\d\d)_([a-z0-9_]+?)(_hidden)?\.py$")
_STUB = re.compile(r"Exercise (\d\d) \((.*?)\): (\w+)\(\) is not implemented")  # the title may hold ( )


@dataclass
class TestResult:
    nodeid: str
    points: float
    status: str = "not run"  # passed, failed, skipped, not run
    message: str = ""
    duration: float = 0.0
    hidden: bool = False

    @property
    def score(self) -> float:
        return self.points if self.status == "passed" else 0.0

    @property
    def name(self) -> str:
        return self.nodeid.split("::", 1)[-1]


@dataclass
class ExerciseResult:
    number: str
    name: str  # "ex04_march"
    title: str
    functions: list
    test_files: list
    problem: str = ""  # the pre-check's message (missing file, syntax error, renamed function)
    notes: list = field(default_factory=list)  # what the grader noticed (forged results, a changed submission)
    tests: list = field(default_factory=list)
    seconds: float = 0.0
    confinement: list = field(default_factory=list)  # the Landlock status of each worker that ran student code
    review: list = field(default_factory=list)  # for the instructor only: use or near-copies of the library's reference

    @property
    def score(self) -> float:
        return sum(t.score for t in self.tests)

    @property
    def max_score(self) -> float:
        return sum(t.points for t in self.tests)

    @property
    def public_score(self) -> float:
        return sum(t.score for t in self.tests if not t.hidden)

    @property
    def public_max_score(self) -> float:
        return sum(t.points for t in self.tests if not t.hidden)

    @property
    def has_hidden(self) -> bool:
        return any(t.hidden for t in self.tests)


@dataclass
class GradeReport:
    submission: Path
    exercises: list
    seconds: float = 0.0
    paths: dict = field(default_factory=dict)
    published: bool = False  # hidden results shown in the student-visible outputs (the instructor's choice)

    @property
    def score(self) -> float:
        return sum(e.score for e in self.exercises)

    @property
    def max_score(self) -> float:
        return sum(e.max_score for e in self.exercises)

    @property
    def public_score(self) -> float:
        return sum(e.public_score for e in self.exercises)

    @property
    def public_max_score(self) -> float:
        return sum(e.public_max_score for e in self.exercises)


# ---------------------------------------------------------------- discovery


def _stub_info(exercises_dir: Path):
    """number -> (name, title, functions) from the generated stubs."""
    info = {}
    if not exercises_dir.is_dir():
        return info
    for p in sorted(exercises_dir.glob("ex[0-9][0-9]_*")):
        if p.suffix not in (".py", ".glsl"):
            continue
        text = p.read_text()
        found = _STUB.findall(text)
        funcs = list(dict.fromkeys(f for _, _, f in found))
        title = found[0][1] if found else p.stem
        info[p.name[2:4]] = (p.stem, title, funcs, p.suffix)
    return info


def discover(root: Path, hidden: bool = True) -> list[ExerciseResult]:
    """The exercises that have tests under ``root/tests``, in order.

    Parameters
    ----------
    root : Path
        The course folder (``tests/exercises``, ``tests/hidden``, ``exercises/`` for the titles and functions).
    hidden : bool
        Include the hidden tests (default True).

    Returns
    -------
    list of ExerciseResult
        One per exercise number with test files, sorted by number, not graded yet.
    """
    stubs = _stub_info(root / "exercises")
    files: dict[str, list[Path]] = {}
    for sub in ("exercises", "hidden") if hidden else ("exercises",):
        d = root / "tests" / sub
        if d.is_dir():
            for p in sorted(d.iterdir()):
                m = _TEST.match(p.name)
                if m:
                    files.setdefault(m.group(1), []).append(p)
    out = []
    for number in sorted(files):
        name, title, funcs, _ = stubs.get(number, (None, "", [], ".py"))
        if name is None:
            m = _TEST.match(files[number][0].name)
            name = f"ex{number}_{m.group(2)}"
        out.append(ExerciseResult(number, name, title, funcs, files[number]))
    return out


_EXFILE = re.compile(r"^ex\d\d_[a-z0-9_]+\.(py|glsl)$")


def find_submission_folder(submission: Path, depth: int = 3) -> Path:
    """The folder of ``submission`` that holds the ``exNN_*`` files.

    Gradescope unpacks a zip as it was made: with a top-level folder (``hw/ex01_trilinear.py``), or a whole pack
    (``exercises/ex01_...``). The folder with the most exercise files, at most ``depth`` levels down, is graded
    (the shallowest among equals); ``__MACOSX`` and hidden folders are skipped. With no exercise file anywhere, a
    :class:`VolkitError` says what the upload holds.

    Parameters
    ----------
    submission : the uploaded folder
    depth : how many folder levels to search

    Returns
    -------
    Path
    """
    def count(folder):
        return sum(1 for p in folder.iterdir() if p.is_file() and _EXFILE.match(p.name))

    best, best_n, level = submission, count(submission), [submission]
    for _ in range(depth):
        if best_n:
            break  # files at this level win over deeper ones
        nxt = [c for d in level for c in sorted(d.iterdir())
               if c.is_dir() and not c.is_symlink() and c.name != "__MACOSX" and not c.name.startswith(".")]
        for d in nxt:
            n = count(d)
            if n > best_n:
                best, best_n = d, n
        level = nxt
    if best_n == 0:
        seen = sorted(p.relative_to(submission).as_posix() for p in submission.rglob("*")
                      if p.is_file() and "__MACOSX" not in p.parts)
        listing = ", ".join(seen[:12]) + (f" and {len(seen) - 12} more" if len(seen) > 12 else "")
        raise VolkitError(f"no exercise file (exNN_<topic>.py or .glsl) in {submission} or {depth} folder levels below "
                          f"it; the upload holds: {listing or 'nothing'}. Upload your exNN_*.py files (zip them "
                          f"directly, or the folder that holds them)")
    return best


def precheck(ex: ExerciseResult, submission: Path, suffix: str) -> str:
    """A message when the submission's file for ``ex`` cannot be graded, else ''. Never runs student code.

    Parameters
    ----------
    ex : ExerciseResult
        The exercise (its name and the functions the student writes).
    submission : Path
        The folder of the student's files.
    suffix : str
        ``".py"`` or ``".glsl"``, the exercise's file type.

    Returns
    -------
    str
        Why the file cannot be graded (missing, not compiling, a function missing or renamed), or ``""``.
    """
    path = submission / f"{ex.name}{suffix}"
    if not path.is_file():
        present = sorted(p.name for p in submission.glob(f"ex{ex.number}*"))
        hint = f" (found {', '.join(present)}: rename it to {path.name})" if present else ""
        return f"{path.name} is missing from the submission{hint}"
    if suffix != ".py":
        return ""
    try:
        source = path.read_bytes()
        tree = ast.parse(source, filename=path.name)
    except SyntaxError as exc:
        return f"{path.name} does not compile: {exc.msg} (line {exc.lineno}): {(exc.text or '').strip()}"
    except (OSError, ValueError) as exc:
        return f"{path.name} cannot be read: {exc}"
    defined, dynamic = bound_names(tree)
    missing = [f for f in ex.functions if f not in defined]
    if missing and not dynamic:
        return (f"{path.name} does not define {', '.join(missing)} (renamed? keep the names and signatures of the "
                f"exercise; top-level functions found: {', '.join(sorted(n for n in defined if not n.isupper())) or 'none'})")
    # A name bound in a way this reading cannot follow (a star import, globals(), exec, a module __getattr__)
    # is checked after import, in the sandbox: a missing function then fails each test with its own message.
    return ""


_COMPOUND = (ast.If, ast.Try, ast.With, ast.AsyncWith, ast.For, ast.AsyncFor, ast.While) + (
    (ast.TryStar,) if hasattr(ast, "TryStar") else ())
_DYNAMIC_CALLS = {"globals", "exec", "setattr", "vars", "locals", "eval", "__import__"}


def _target_names(target) -> set[str]:
    if isinstance(target, ast.Name):
        return {target.id}
    if isinstance(target, (ast.Tuple, ast.List)):
        return set().union(*(_target_names(e) for e in target.elts)) if target.elts else set()
    if isinstance(target, ast.Starred):
        return _target_names(target.value)
    return set()


def bound_names(tree: ast.Module) -> tuple[set[str], bool]:
    """The names a module binds at its top level, and whether some binding cannot be read statically.

    Follows every statement that runs at import: definitions, (annotated, augmented, tuple) assignments,
    imports with or without ``as``, ``:=``, ``for`` targets, ``with ... as``, ``except ... as``, the bodies of
    ``if``/``try``/``with``/loops (any branch counts). A star import, ``globals()``, ``exec``,
    ``setattr``, ``sys.modules`` or a module ``__getattr__`` make it undecidable (second value True).

    Parameters
    ----------
    tree : the parsed module

    Returns
    -------
    names : set of str
    dynamic : bool
    """
    names: set[str] = set()
    dynamic = False
    todo = list(tree.body)
    while todo:
        node = todo.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            names.add(node.name)
            dynamic |= node.name == "__getattr__"
            continue  # a body runs later (if at all); only the name is bound now
        if isinstance(node, ast.Assign):
            for t in node.targets:
                names |= _target_names(t)
        elif isinstance(node, (ast.AnnAssign, ast.AugAssign)) and (getattr(node, "value", None) is not None
                                                                    or isinstance(node, ast.AugAssign)):
            names |= _target_names(node.target)
        elif isinstance(node, ast.Import):
            names |= {a.asname or a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            dynamic |= any(a.name == "*" for a in node.names)
            names |= {a.asname or a.name for a in node.names if a.name != "*"}
        elif isinstance(node, (ast.For, ast.AsyncFor)):
            names |= _target_names(node.target)
        elif isinstance(node, (ast.With, ast.AsyncWith)):
            for item in node.items:
                if item.optional_vars is not None:
                    names |= _target_names(item.optional_vars)
        elif isinstance(node, ast.ExceptHandler) and node.name:
            names.add(node.name)
        if isinstance(node, _COMPOUND):
            for fld in ("body", "orelse", "finalbody"):
                todo.extend(getattr(node, fld, []) or [])
            todo.extend(getattr(node, "handlers", []) or [])
            for h in getattr(node, "handlers", []) or []:
                todo.extend(h.body)
        # Expressions that run at import: walrus bindings and dynamic namespace writes.
        exprs = [node] if not isinstance(node, _COMPOUND + (ast.ExceptHandler,)) else [
            getattr(node, a) for a in ("test", "iter") if getattr(node, a, None) is not None] + [
            i.context_expr for i in getattr(node, "items", [])]
        for e in exprs:
            for sub in ast.walk(e):
                if isinstance(sub, ast.NamedExpr):
                    names |= _target_names(sub.target)
                elif isinstance(sub, ast.Call) and isinstance(sub.func, ast.Name) and sub.func.id in _DYNAMIC_CALLS:
                    dynamic = True
                elif isinstance(sub, ast.Attribute) and sub.attr in ("modules", "__dict__"):
                    dynamic = True
    return names, dynamic


def integrity_check(ex: ExerciseResult, submission: Path, root: Path, suffix: str) -> tuple[str, list]:
    """Locked code and the shipped reference (:mod:`volkit.course.locked`); never runs student code.

    Parameters
    ----------
    ex : ExerciseResult
        The exercise.
    submission : Path
        The folder of the student's files.
    root : Path
        The course folder (the stub in ``exercises/`` is the locked code's reference).
    suffix : str
        The exercise's file type; only ``".py"`` files are checked.

    Returns
    -------
    problem : str
        Given code (outside the solution regions) that the submission changed: the exercise scores zero
        with this message, which names the stub's lines to restore ('' when none)
    review : list of str
        Notes for the instructor: imports or calls of the reference the exercise re-implements, and
        exercise functions that are near-copies of it (token 5-gram similarity)
    """
    from . import locked

    stub_path = root / "exercises" / f"{ex.name}{suffix}"
    if suffix != ".py" or not stub_path.is_file():
        return "", []
    stub, mine = stub_path.read_text(), (submission / f"{ex.name}{suffix}").read_text(errors="replace")
    try:
        changes = locked.locked_changes(stub, mine)
        review = locked.reference_notes(stub, mine, ex.functions)
    except (SyntaxError, ValueError, RecursionError):  # the precheck compiled it: a stub that does not parse, or
        return "", []  # code nested too deep to compare, is left to the tests
    if bound_names(ast.parse(mine))[1]:  # globals(), setattr, exec, a star import: the lock cannot see those bindings
        review.append("binds names dynamically (globals(), setattr, exec, a star import or a module __getattr__): "
                      "check that the given code is not replaced that way")
    problem = ""
    if changes:
        problem = (f"{ex.name}{suffix} changes the given code outside the places you write (restore it from "
                   f"exercises/{ex.name}{suffix}): " + "; ".join(changes))
    return problem, review


# ---------------------------------------------------------------- running


@dataclass
class _Grading:
    """The runner side of one grading: its private folders (nothing shared with a grading beside it)."""

    folder: Path  # mkdtemp: mode 0700, one per grading
    runner_pycache: Path  # the test runners' bytecode (PYTHONPYCACHEPREFIX): never the course's __pycache__
    worker_pycache: Path  # filled ahead by a trusted import; the workers only read it
    policy: dict  # the runner's environment that sets the sandbox's policy

    @classmethod
    def start(cls, policy: dict) -> "_Grading":
        folder = Path(tempfile.mkdtemp(prefix="volkit-grading-"))
        shared = shared_pycache()
        if shared is not None:  # a batch: the bytecode of one grading serves the next (compiled by trusted code only)
            g = cls(folder, shared / "runner", shared / "worker", policy)
            if not (shared / "worker" / ".warm").is_file():
                _warm_pycache(g.worker_pycache)
            return g
        g = cls(folder, folder / "runner-pycache", folder / "worker-pycache", policy)
        g.worker_pycache.mkdir(mode=0o755)
        _warm_pycache(g.worker_pycache)
        _seed_runner_pycache(g.worker_pycache, g.runner_pycache)
        return g

    def close(self):
        import shutil

        shutil.rmtree(self.folder, ignore_errors=True)


SHARED_PYCACHE = "VOLKIT_GRADE_PYCACHE"


def make_shared_pycache(folder: Path) -> Path:
    """Prepare ``folder`` as the bytecode cache of a batch of gradings (``grade --batch``): compiled once, read by all.

    ``runner/`` (mode 0700: the trusted test runners write it) and ``worker/`` (0755, filled here by a trusted
    import before any student code runs; the workers only read it, as each grading's own cache). Set
    :data:`SHARED_PYCACHE` to it in the environment of the gradings.

    Parameters
    ----------
    folder : a new folder, private to the grader

    Returns
    -------
    Path : ``folder``
    """
    folder.mkdir(mode=0o700)
    (folder / "runner").mkdir(mode=0o700)
    (folder / "worker").mkdir(mode=0o755)
    _warm_pycache(folder / "worker")
    _seed_runner_pycache(folder / "worker", folder / "runner")
    (folder / "worker" / ".warm").touch()
    return folder


def shared_pycache():
    """The batch's bytecode cache named by :data:`SHARED_PYCACHE`, or None (each grading compiles its own).

    Used only when it is the grader's own: owned by this user, not writable by others, as
    :func:`make_shared_pycache` leaves it; anything else is ignored.

    Returns
    -------
    Path or None
    """
    path = os.environ.get(SHARED_PYCACHE)
    if not path:
        return None
    p = Path(path)
    try:
        ok = all(os.stat(q, follow_symlinks=False).st_uid == os.geteuid() and not os.stat(q).st_mode & 0o022
                 and q.is_dir() and not q.is_symlink() for q in (p, p / "runner", p / "worker"))
    except OSError:
        return None
    return p if ok else None


def _warm_pycache(folder: Path):
    """Fill ``folder`` with the bytecode every worker imports, once per grading, before any student code runs
    (:mod:`volkit.course._warm`: the installation's own bytecode copied, volkit compiled from its sources)."""
    from .sandbox import volkit_parent, worker_python

    try:
        subprocess.run([worker_python(), "-I", "-B", str(Path(__file__).with_name("_warm.py")), volkit_parent(), str(folder)],
                       stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=300)
    except (OSError, subprocess.TimeoutExpired):  # only slower: each worker then compiles for itself
        pass


def _seed_runner_pycache(worker: Path, runner: Path):
    """Start the runners' cache (mode 0700) as a copy of the workers' one, just compiled by the trusted warm-up.

    Both are this grading's own and no student code has run yet: the first runner then compiles only what the
    workers do not import (pytest, the tests), not the standard library, numpy and volkit a second time.
    """
    import shutil

    runner.mkdir(mode=0o700, exist_ok=True)
    runner.chmod(0o700)
    try:
        shutil.copytree(worker, runner, dirs_exist_ok=True)
    except (OSError, shutil.Error):  # only slower: the first runner compiles what is missing
        pass


def course_files(root: Path) -> list:
    """What a grading trusts: the exercise tests and their conftest files, pytest's configuration, the solutions
    and the volkit package the runner imports.

    Parameters
    ----------
    root : Path
        The course folder.

    Returns
    -------
    list of Path
        Files and folders (some may not exist), hashed by :func:`course_digest`.
    """
    return [root / "tests" / "exercises", root / "tests" / "hidden", root / "tests" / "conftest.py", root / "conftest.py",
            *(root / n for n in ("pyproject.toml", "pytest.ini", "setup.cfg", "tox.ini")), root / "solutions",
            Path(__file__).resolve().parents[1]]


def course_digest(root: Path) -> dict:
    """``{path: sha256}`` of every course file (bytecode caches aside: no grading process reads them).

    Parameters
    ----------
    root : Path
        The course folder (:func:`course_files`).

    Returns
    -------
    dict of str to str
        The hex digest of each file, or ``"unreadable: ..."``.
    """
    digest = {}
    for top in course_files(root):
        paths = [top] if top.is_file() else sorted(top.rglob("*")) if top.is_dir() else []
        for p in paths:
            if "__pycache__" in p.parts or p.is_dir():
                continue
            try:
                digest[str(p)] = hashlib.sha256(p.read_bytes()).hexdigest()
            except OSError as exc:
                digest[str(p)] = f"unreadable: {exc.strerror}"
    return digest


def check_course(before: dict, root: Path, ex) -> dict:
    """Refuse to go on when the course files changed while ``ex`` was graded; returns the digest after.

    Parameters
    ----------
    before : dict
        :func:`course_digest` before the exercise.
    root : Path
        The course folder.
    ex : ExerciseResult
        The exercise just graded (named in the error).

    Returns
    -------
    dict
        The digest now (the next exercise's ``before``).

    Raises
    ------
    volkit.VolkitError
        When any course file changed, naming up to five of them.
    """
    after = course_digest(root)
    changed = sorted(p for p in before.keys() | after.keys() if before.get(p) != after.get(p))
    if changed:
        shown = ", ".join(os.path.relpath(p, root) for p in changed[:5]) + (f" and {len(changed) - 5} more" if len(changed) > 5 else "")
        raise VolkitError(f"grading refused: the course files changed while {ex.name} was graded ({shown}); the "
                          "submission may have tampered with them. Restore the course folder (git checkout, or a fresh "
                          "copy of the autograder) and grade again")
    return after


def read_signed_results(text: str, key: bytes):
    """``(collected, outcomes, forged, confinement)`` from the runner's result lines; unsigned lines are counted.

    Only whole lines count: the last one is cut short when the runner is stopped while writing it (a timeout),
    which is no forgery.

    Parameters
    ----------
    text : str
        The runner's results file: one JSON line ``{"payload": ..., "mac": ...}`` per record.
    key : bytes
        The grading's HMAC-SHA256 key, known to the runner only.

    Returns
    -------
    collected : list of dict or None
        The collected tests (node id, points), from the first signed ``collected`` record.
    outcomes : dict
        Node id -> the first signed ``result`` record of that test.
    forged : int
        Whole lines whose signature does not verify.
    confinement : list of dict
        What each worker reported about its confinement.
    """
    collected, outcomes, forged, workers = None, {}, 0, []
    for line in text.split("\n")[:-1]:
        try:
            rec = json.loads(line)
            payload, mac = rec["payload"], rec["mac"]
            ok = hmac.compare_digest(str(mac), hmac.new(key, str(payload).encode(), hashlib.sha256).hexdigest())
        except (ValueError, KeyError, TypeError):
            ok = False
        if not ok:
            forged += 1
            continue
        data = json.loads(payload)
        if data["kind"] == "collected" and collected is None:
            collected = data["tests"]
        elif data["kind"] == "result" and data["nodeid"] not in outcomes:
            outcomes[data["nodeid"]] = data
        elif data["kind"] == "confinement":
            workers.extend(info for _, info in data["workers"])
    return collected, outcomes, forged, workers


@contextlib.contextmanager
def course_kept_private(root: Path, out: Path, active: bool):
    """While grading, the hidden tests, solutions, history and outputs are closed to other users (``go-rwx``).

    Active when the workers run under another user id (the grader is root): the worker then cannot read them
    even without Landlock. The modes are restored by the last of the gradings of this course that overlap
    (a shared lock in the system temp folder counts them).

    Parameters
    ----------
    root : Path
        The course folder (``tests``, ``solutions`` and ``.git`` are closed).
    out : Path
        The grading's output folder (closed too).
    active : bool
        Close them at all (the workers change user id).

    Yields
    ------
    list of Path
        The folders closed (empty when not active).
    """
    import fcntl

    folders = [p for p in (root / "tests", root / "solutions", root / ".git", out) if p.is_dir()]
    if not active or not folders:
        yield []
        return
    tag = hashlib.sha256(str(root).encode()).hexdigest()[:16]

    def lock_file(suffix):
        fd = os.open(os.path.join(tempfile.gettempdir(), f"volkit-course-{tag}.{suffix}"),
                     os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW, 0o600)
        if os.fstat(fd).st_uid != os.geteuid():
            os.close(fd)
            raise VolkitError(f"the lock file of this course in {tempfile.gettempdir()} belongs to another user; remove it")
        return fd

    # Two locks: ``.lock`` (exclusive, held only while the saved modes are read and written) and ``.count`` (shared,
    # held by every grading in progress). One lock for both made a grading wait for the exclusive lock until every
    # overlapping grading of the course had ended: gradings of one course (a batch's -j N) ran one at a time.
    fd = lock_file("lock")
    try:
        count = lock_file("count")
    except BaseException:
        os.close(fd)
        raise
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        try:
            saved = json.loads(os.pread(fd, 1 << 20, 0) or b"{}")  # the modes before the first overlapping grading
            for p in folders:
                saved.setdefault(str(p), os.stat(p).st_mode & 0o7777)
                p.chmod(os.stat(p).st_mode & 0o7700)
            os.ftruncate(fd, 0)
            os.pwrite(fd, json.dumps(saved).encode(), 0)
            fcntl.flock(count, fcntl.LOCK_SH)  # never waits: the exclusive holder of .count holds .lock too
        finally:
            fcntl.flock(fd, fcntl.LOCK_UN)
        try:
            yield folders
        finally:
            fcntl.flock(fd, fcntl.LOCK_EX)
            try:
                fcntl.flock(count, fcntl.LOCK_UN)
                try:
                    fcntl.flock(count, fcntl.LOCK_EX | fcntl.LOCK_NB)  # only when no other grading is in progress
                except BlockingIOError:
                    pass
                else:
                    for path, mode in json.loads(os.pread(fd, 1 << 20, 0) or b"{}").items():
                        try:
                            os.chmod(path, mode)
                        except OSError:
                            pass
                    os.ftruncate(fd, 0)
                    fcntl.flock(count, fcntl.LOCK_UN)
            finally:
                fcntl.flock(fd, fcntl.LOCK_UN)
    finally:
        os.close(count)
        os.close(fd)


def _run_runner(ex, submission, root, out, time_limit, memory_mb, runner_limit, collect_only, targets, grading):
    """One test-runner process; returns (collected, outcomes, forged, problem)."""
    key = secrets.token_hex(32).encode()
    private = Path(tempfile.mkdtemp(prefix="runner-", dir=grading.folder))
    try:
        results = private / "results.jsonl"
        results.touch(mode=0o600)  # private folders may be passable (mode 0711) for a worker under another uid
        r, w = os.pipe()
        os.write(w, key)
        os.close(w)
        env = dict(os.environ)
        # PYTHONDONTWRITEBYTECODE: the runner's bytecode cache is the grading's own private folder, written by trusted
        # runners only; not writing it made every exercise's runner compile the standard library, pytest, numpy and
        # volkit again (about 4 s of CPU each).
        for k in ("VOLKIT_IMPL", "VOLKIT_SANDBOX", "VOLKIT_SANDBOX_REQUIRE", "PYTHONDONTWRITEBYTECODE"):
            env.pop(k, None)
        env.update(grading.policy)
        # Only the plugins named on the command line run in the trusted runner, none of the environment's own
        # (pytest-xdist, anyio, ...): nothing the course's tests use, and their imports cost each exercise.
        env["PYTEST_DISABLE_PLUGIN_AUTOLOAD"] = "1"
        env.update(VOLKIT_GRADE_KEY_FD=str(r), VOLKIT_GRADE_RESULTS=str(results), VOLKIT_COURSE_ROOT=str(root),
                   VOLKIT_FEEDBACK_DIR=str(out / "feedback" / ex.name), MPLBACKEND="Agg", TMPDIR=str(private),
                   PYTHONPYCACHEPREFIX=str(grading.runner_pycache), VOLKIT_SANDBOX_PYCACHE=str(grading.worker_pycache),
                   PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[2]), env.get("PYTHONPATH", "")]).rstrip(os.pathsep))
        cmd = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", "-p", "volkit.course._pytest_report",
               "-o", "addopts=", f"--rootdir={root}", f"--impl={submission}", "--sandbox", f"--time-limit={time_limit}",
               f"--memory-limit={memory_mb}", *(["--collect-only"] if collect_only else []), *targets]
        log = private / "pytest.log"
        with os.fdopen(os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600), "wb") as logf:
            proc = subprocess.Popen(cmd, cwd=root, env=env, stdout=logf, stderr=subprocess.STDOUT, pass_fds=(r,),
                                    stdin=subprocess.DEVNULL, start_new_session=True)
            os.close(r)
            try:
                proc.wait(timeout=runner_limit)
                problem = ""
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                problem = f"the tests of {ex.name} did not finish within {runner_limit:g} s in total"
        collected, outcomes, forged, workers = read_signed_results(results.read_text(errors="replace"), key)
        ex.confinement.extend(workers)
        if collected is None:
            tail = log.read_text(errors="replace")[-3000:]
            raise VolkitError(f"grading {ex.name}: the test runner did not start (exit status {proc.returncode}):\n{tail}")
        return collected, outcomes, forged, problem
    finally:
        import shutil

        shutil.rmtree(private, ignore_errors=True)


def _run_exercise(ex: ExerciseResult, submission: Path, root: Path, out: Path, time_limit: float, memory_mb: int,
                  runner_limit: float, collect_only: bool, grading: _Grading):
    """Run the tests of ``ex``; if the runner dies (a submission may kill it), run the remaining tests again."""
    t0 = time.monotonic()
    targets = [str(p) for p in ex.test_files]
    collected, outcomes, forged, problem = _run_runner(ex, submission, root, out, time_limit, memory_mb, runner_limit,
                                                       collect_only, targets, grading)
    order = [t["nodeid"] for t in collected]
    for _ in range(len(order)):  # each retry finishes at least the test that was running
        missing = [n for n in order if n not in outcomes]
        left = runner_limit - (time.monotonic() - t0)  # the retries share the exercise's time
        if collect_only or problem or not missing:
            break
        if left < 5.0:
            problem = f"the tests of {ex.name} did not finish within {runner_limit:g} s in total"
            break
        culprit = missing[0]
        outcomes[culprit] = {"status": "failed", "duration": 0.0,
                             "message": "the test process was killed while running this test (did your code kill or "
                                        "signal its parent process?)"}
        if len(missing) == 1:
            break
        _, more, f, problem = _run_runner(ex, submission, root, out, time_limit, memory_mb, left, False,
                                          [str(root / n) for n in missing[1:]], grading)
        forged += f
        for n, o in more.items():
            outcomes.setdefault(n, o)
    ex.seconds = time.monotonic() - t0
    for t in collected:
        res = TestResult(t["nodeid"], float(t["points"]), hidden="/hidden/" in "/" + t["nodeid"])
        o = outcomes.get(t["nodeid"])
        if o is not None:
            res.status, res.message, res.duration = o["status"], o["message"], o["duration"]
        elif collect_only:
            res.status, res.message = "failed", f"not run: {ex.problem}"
        else:
            res.message = problem or "not run: the test process ended before this test"
        ex.tests.append(res)
    if forged:
        ex.notes.append(f"{forged} unsigned (forged?) result line(s) were ignored")


def _tree_digest(folder: Path) -> str:
    h = hashlib.sha256()
    for p in sorted(folder.rglob("*")):
        if p.is_file() and "__pycache__" not in p.parts:
            h.update(str(p.relative_to(folder)).encode())
            h.update(p.read_bytes())
    return h.hexdigest()


def refuse_unconfined(allow_unconfined: bool) -> str:
    """Fail closed: raise VolkitError when the workers cannot be confined, unless the instructor allows it.

    Parameters
    ----------
    allow_unconfined : bool
        Grade anyway when no filesystem barrier exists (``--allow-unconfined``).

    Returns
    -------
    str
        The reason grading goes on unconfined (``''`` when confined); the report prints it.
    """
    from .sandbox import unconfined_reason

    reason = unconfined_reason()
    if reason and not allow_unconfined:
        raise VolkitError(f"grading refused: {reason}, so student code cannot be confined. Grade on a kernel with "
                          "Landlock or as root, or pass --allow-unconfined (allow_unconfined=True) to grade with the other "
                          "layers only (a separate user id where root, no network, process limits); the report "
                          "will say so")
    return reason


def _runner_policy(allow_unconfined: bool) -> dict:
    """The runner's environment that sets the sandbox's policy (read by :class:`volkit.course.sandbox.SandboxPool`)."""
    return {} if allow_unconfined else {"VOLKIT_SANDBOX_REQUIRE": "fs"}


COLLECT_SECONDS = 10.0  # what the grader keeps, per exercise still to come, to list its tests when time runs out
WRITE_SECONDS = 10.0  # and to write results.json and the report


def exercise_limit(runner_limit: float, deadline, after: int) -> float:
    """Seconds the next exercise may take: its own limit, cut so that the ``after`` exercises that follow can at
    least list their tests and the outputs can be written before the grading's ``deadline`` (None: no budget).

    Parameters
    ----------
    runner_limit : float
        The exercise's own limit in seconds.
    deadline : float or None
        ``time.monotonic()`` by which the grading must have written its outputs.
    after : int
        Exercises still to come after this one.

    Returns
    -------
    float
        Seconds for this exercise (may be small or negative when the budget is spent).
    """
    if deadline is None:
        return runner_limit
    return min(runner_limit, deadline - time.monotonic() - COLLECT_SECONDS * after - WRITE_SECONDS)


def _workers_change_uid() -> bool:
    from .sandbox import disabled_layers

    return os.name == "posix" and os.geteuid() == 0 and "uid" not in disabled_layers()


def _check_refused(ex):
    """A worker that refused to run unconfined stops the grading (the kernel changed its mind, or a policy did)."""
    refused = [c for c in ex.confinement if c.get("refused")]
    if refused:
        raise VolkitError(f"grading refused: a worker of {ex.name} could not be confined "
                          f"({refused[0].get('error') or 'no Landlock'}); pass --allow-unconfined to grade anyway")


def grade(submission="exercises", *, root=None, hidden=True, out="out/grade", time_limit=30.0, memory_mb=2048,
          runner_limit=None, quiet=False, exercises=None, publish=False, allow_unconfined=False,
          budget=None) -> GradeReport:
    """Grade ``submission`` (a folder of ``exNN_<topic>.py|.glsl`` files); see the module notes.

    Parameters
    ----------
    submission : folder
    root : the course folder with ``tests/`` and ``exercises/`` (default: found from here)
    hidden : include ``tests/hidden`` when present
    out : folder for ``results.json``, ``report.html`` and feedback figures
    time_limit : seconds per call into the student's code
    memory_mb : address-space limit of the student's process
    runner_limit : seconds for all tests of one exercise (default ``60 + 4 * time_limit * n_tests``)
    exercises : only these exercise numbers or names (default: all)
    publish : show the hidden tests' results (points, counts, messages) in the summary, report and
        results.json; until then those show public points only (the instructor publishes)
    allow_unconfined : grade even where Landlock cannot confine the student code (refused by default)
    budget : seconds for the whole grading (Gradescope stops an autograder after 10 minutes by default): an exercise
        that cannot start in time scores zero with a note, and the outputs are always written within it

    Returns
    -------
    GradeReport
        Per exercise its tests' outcomes, points and messages, problems and review notes; ``paths`` names the
        ``results.json``, ``report.html`` and ``summary.txt`` written to ``out``.
    """
    t0 = time.monotonic()
    submission = Path(submission).expanduser().resolve()
    if not submission.is_dir():
        raise VolkitError(f"submission {str(submission)!r} is not a folder; pass the folder holding your exNN_*.py files")
    submission = find_submission_folder(submission)  # a zip with a top-level folder, a whole pack uploaded
    root = Path(root).resolve() if root else repo_root()
    if not (root / "tests").is_dir():
        raise VolkitError(f"no tests/ folder in {root}; run volkit grade from the course folder or pass --root")
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    refuse_unconfined(allow_unconfined)
    before = _tree_digest(submission)
    stubs = _stub_info(root / "exercises")
    report = GradeReport(submission, discover(root, hidden=hidden), published=publish)
    if exercises:
        wanted = {str(e) for e in exercises}
        report.exercises = [e for e in report.exercises if e.number in wanted or e.name in wanted or e.number.lstrip("0") in wanted]
    grading = _Grading.start(_runner_policy(allow_unconfined))
    private = course_kept_private(root, out, _workers_change_uid())
    private.__enter__()
    try:
        course = course_digest(root)
        deadline = None if budget is None else t0 + float(budget)
        for i, ex in enumerate(report.exercises):
            suffix = stubs.get(ex.number, (None, None, None, ".py"))[3]
            ex.problem = precheck(ex, submission, suffix)
            if not ex.problem:
                ex.problem, ex.review = integrity_check(ex, submission, root, suffix)
            limit = exercise_limit(runner_limit or 60.0 + 4.0 * time_limit * 10, deadline, len(report.exercises) - i - 1)
            if limit < 2 * COLLECT_SECONDS:  # too little time left to run its tests: list them (for the points) only
                ex.problem = ex.problem or f"not graded: the grading's time budget ({budget:g} s) ran out before this exercise"
                limit = COLLECT_SECONDS
            # A file that is missing, does not compile or lacks a function scores zero for this exercise
            # only; its tests are collected (for the points) but not run.
            _run_exercise(ex, submission, root, out, time_limit, memory_mb, limit, bool(ex.problem), grading)
            course = check_course(course, root, ex)
            _check_refused(ex)
            if not quiet:
                print(progress_line(ex, publish), file=sys.stderr)
    finally:
        private.__exit__(None, None, None)
        grading.close()
    report.seconds = time.monotonic() - t0
    if _tree_digest(submission) != before:  # the grader never writes there; a submission that does is flagged
        for ex in report.exercises:
            ex.notes.append("the submission folder changed while it was graded")
    report.paths = write_outputs(report, out)
    return report


# ---------------------------------------------------------------- outputs


def _layers(infos) -> list:
    """The layers beside Landlock that every worker had, in words."""
    words = []
    if all(c.get("uid") not in (None, 0) for c in infos):
        words.append("an unprivileged user id")
    if all(c.get("seccomp") for c in infos):
        words.append("no sockets (seccomp)")
    if all(c.get("netns") for c in infos):
        words.append("no network (namespace)")
    if all(c.get("nproc") for c in infos):
        words.append(f"at most {max(c['nproc'] for c in infos)} processes")
    return words


def confinement_line(report: GradeReport) -> str:
    """One line on how the student code was confined (see :mod:`volkit.course.sandbox`).

    Parameters
    ----------
    report : GradeReport
        A finished grading (:func:`grade`).

    Returns
    -------
    str
        Whether every worker was confined by Landlock, and the other layers all of them had.
    """
    infos = [c for ex in report.exercises for c in ex.confinement]
    if not infos:
        return "Student code: no sandboxed worker ran (nothing imported)."
    full = [c for c in infos if c.get("fs")]
    others = _layers(infos)
    if len(full) == len(infos):
        abi = min(c["abi"] for c in infos)
        extra = [w for w, key in (("network", "net"), ("signals", "signals")) if all(c.get(key) for c in infos)]
        return (f"Student code: {len(infos)} worker(s), all confined by Landlock ABI {abi} (files"
                + "".join(f", {w}" for w in extra) + ")" + "".join(f"; {w}" for w in others) + ".")
    why = next((c.get("error") for c in infos if c.get("error")), None) or "this kernel has no Landlock, or VOLKIT_LANDLOCK=0"
    return (f"Student code: {len(infos) - len(full)} of {len(infos)} worker(s) ran without Landlock confinement ({why}; "
            f"allowed by --allow-unconfined); other layers: {', '.join(others) or 'none'}. Grade untrusted code in a container.")


HIDDEN_NOTE = "Hidden tests were run too; their results appear once the instructor publishes them."


def _shown_tests(ex: ExerciseResult, published: bool) -> list:
    """The tests of ``ex`` a student-visible output lists: the public ones, and the hidden ones once published."""
    return [t for t in ex.tests if published or not t.hidden]


def exercise_line(ex: ExerciseResult, published: bool) -> str:
    """``01 (title): 7 / 7 points``: all points once published, else the public points only (no hidden count).

    Parameters
    ----------
    ex : ExerciseResult
        One exercise of a grading.
    published : bool
        Whether the hidden tests' results are shown (the instructor published them).

    Returns
    -------
    str
        The exercise's line of the summary and of Gradescope's output.
    """
    if published or not ex.has_hidden:
        return f"{ex.score:g} / {ex.max_score:g} points"
    return f"{ex.public_score:g} / {ex.public_max_score:g} public points"


def total_line(report: GradeReport) -> str:
    """The total of a student-visible output: all points once published, else the public ones.

    Parameters
    ----------
    report : GradeReport
        A finished grading (:func:`grade`).

    Returns
    -------
    str
        ``"score / max points"`` or ``"score / max public points"``.
    """
    if report.published or not any(e.has_hidden for e in report.exercises):
        return f"{report.score:g} / {report.max_score:g} points"
    return f"{report.public_score:g} / {report.public_max_score:g} public points"


def progress_line(ex: ExerciseResult, published: bool) -> str:
    """The line printed as each exercise finishes (public points only until published).

    Parameters
    ----------
    ex : ExerciseResult
        One exercise of a grading.
    published : bool
        Whether the hidden tests' results are shown (the instructor published them).

    Returns
    -------
    str
        One line: the exercise's points and its problem, if any.
    """
    return f"  {ex.name:28s} {exercise_line(ex, published)}" + (f"  ({ex.seconds:.1f} s)" if published or not ex.has_hidden else "")


def _wrap(text: str, indent: str, width: int = 110) -> list[str]:
    import textwrap

    return textwrap.wrap(text, width=width, initial_indent=indent, subsequent_indent=indent + "  ",
                         break_long_words=False, break_on_hyphens=False) or [indent]


def message_lead(message: str) -> str:
    """The first line of a failure message, whole (the hint at its end included).

    Parameters
    ----------
    message : str
        A test's failure message.

    Returns
    -------
    str
        The first line of the stripped message (``""`` for an empty one).
    """
    text = message.strip()
    return text.splitlines()[0] if text else ""


def summary(report: GradeReport) -> str:
    """The terminal summary: per exercise and test, the failure's first line in full (wrapped, never cut).

    Until ``report.published``, hidden tests, their points and their count are left out (public totals only).

    Parameters
    ----------
    report : GradeReport
        A finished grading (:func:`grade`).

    Returns
    -------
    str
        Lines per exercise and test, the total with the grading's time, and the confinement line.
    """
    pub = report.published
    lines = [f"volkit grade: {report.submission}", ""]
    for ex in report.exercises:
        secs = f" ({ex.seconds:.1f} s)" if pub or not ex.has_hidden else ""
        lines.append(f"Exercise {ex.number} ({ex.title or ex.name}): {exercise_line(ex, pub)}{secs}")
        if ex.problem:
            lines += _wrap(f"! {ex.problem}", "    ")
        lines += [f"    note: {n}" for n in ex.notes]
        lines += [f"    review: {n}" for n in (ex.review if pub else [])]
        for t in _shown_tests(ex, pub):
            mark = {"passed": "PASS", "failed": "FAIL", "skipped": "SKIP"}.get(t.status, "----")
            lines.append(f"    {mark}  {t.score:g}/{t.points:g}  {t.name}{'  (hidden)' if t.hidden else ''}")
            if t.status != "passed" and t.message and not ex.problem:
                lines += _wrap(message_lead(t.message), "          ")
    hidden = any(e.has_hidden for e in report.exercises)
    lines += ["", f"Total: {total_line(report)} in {report.seconds:.1f} s", *([HIDDEN_NOTE] if hidden and not pub else []),
              confinement_line(report)]
    return "\n".join(lines)


def text_feedback(message: str, limit: int = 8000) -> str:
    """A failure message as the student sees it on Gradescope: text only.

    ``figure: PATH`` lines name files on the grading machine the student cannot open; they become a note that
    the difference picture is in the HTML report. The tables (first diverging sample, worst entries, pixels
    with expected and actual values) are text already and stay.

    Parameters
    ----------
    message : str
        A test's failure message.
    limit : int
        Most characters kept (default 8000); a longer message is shortened with a note.

    Returns
    -------
    str
        The message for Gradescope's test output.
    """
    from .feedback import FIGURE_LINE

    text = FIGURE_LINE.sub("(a difference picture of this failure is in the HTML report)", message)
    if len(text) > limit:
        text = text[: limit - 40].rstrip() + "\n... (message shortened)"
    return text


def gradescope_json(report: GradeReport) -> dict:
    """Gradescope's ``results.json``.

    Hidden tests carry ``visibility: after_published`` (Gradescope shows them when the assignment's grades are
    published); the top-level ``output`` (always visible) names public points only, and the top-level default
    visibility is ``after_published`` too while hidden results are unpublished, so no hidden score or count
    reaches the student early. ``score`` is the full score: it is the grade Gradescope records.

    Parameters
    ----------
    report : GradeReport
        A finished grading (:func:`grade`).

    Returns
    -------
    dict
        ``score``, ``max_score``, ``execution_time``, ``output``, ``visibility``, ``stdout_visibility`` and
        ``tests`` (one entry per test, and a hidden 0-point review entry per exercise with notes).
    """
    pub = report.published
    tests = []
    for ex in report.exercises:
        for i, t in enumerate(ex.tests, 1):
            tests.append({
                "name": f"Exercise {ex.number}: {t.name}",
                "number": f"{int(ex.number)}.{i}",
                "score": t.score,
                "max_score": t.points,
                "status": "passed" if t.status == "passed" else "failed",
                "output": text_feedback(t.message) if t.status != "passed" else "",
                "visibility": "after_published" if t.hidden and not pub else "visible",
            })
    for ex in report.exercises:
        if ex.review:  # for the instructor: a 0-point entry students never see
            tests.append({"name": f"Exercise {ex.number}: review (instructor only)", "number": f"{int(ex.number)}.99",
                          "score": 0.0, "max_score": 0.0, "status": "passed", "output": "\n".join(ex.review),
                          "visibility": "hidden"})
    hidden = any(e.has_hidden for e in report.exercises)
    lines = [f"Exercise {e.number}: {exercise_line(e, pub)}" + "".join(f" -- {m}" for m in [e.problem, *e.notes] if m)
             for e in report.exercises]
    lines += [f"Total: {total_line(report)}", *([HIDDEN_NOTE] if hidden and not pub else []), confinement_line(report)]
    return {
        "score": report.score,
        "max_score": report.max_score,
        "execution_time": round(report.seconds, 2),
        "output": "\n".join(lines),
        "visibility": "after_published" if hidden and not pub else "visible",
        "stdout_visibility": "hidden",
        "tests": tests,
    }


def _embed_figures(message: str) -> str:
    from .feedback import FIGURE_LINE

    parts, pos = [], 0
    for m in FIGURE_LINE.finditer(message):
        parts.append(f"<pre>{html.escape(message[pos:m.start()])}</pre>")
        p = Path(m.group(1))
        if p.is_file():
            data = base64.b64encode(p.read_bytes()).decode()
            parts.append(f'<img alt="{html.escape(p.name)}" src="data:image/png;base64,{data}">')
        pos = m.end()
    parts.append(f"<pre>{html.escape(message[pos:])}</pre>")
    return "".join(parts)


def html_report(report: GradeReport) -> str:
    """The HTML report: per exercise and test the points and the message, difference pictures embedded.

    Parameters
    ----------
    report : GradeReport
        A finished grading (:func:`grade`).

    Returns
    -------
    str
        A self-contained HTML page (figures as ``data:`` URIs); hidden results only once published.
    """
    pub = report.published
    rows = []
    for ex in report.exercises:
        rows.append(f'<h2>Exercise {ex.number}: {html.escape(ex.title or ex.name)} '
                    f'<span class="score">{exercise_line(ex, pub)}</span></h2>')
        if ex.problem:
            rows.append(f'<p class="problem">{html.escape(ex.problem)}</p>')
        rows += [f'<p class="note">grader note: {html.escape(n)}</p>' for n in ex.notes]
        rows += [f'<p class="note">review (instructor): {html.escape(n)}</p>' for n in (ex.review if pub else [])]
        rows.append("<table><tr><th>test</th><th>points</th><th>result</th></tr>")
        for t in _shown_tests(ex, pub):
            cls = "pass" if t.status == "passed" else "fail"
            detail = "" if t.status == "passed" or not t.message else f'<tr class="detail"><td colspan="3">{_embed_figures(t.message)}</td></tr>'
            rows.append(f'<tr class="{cls}"><td>{html.escape(t.name)}{" (hidden)" if t.hidden else ""}</td>'
                        f"<td>{t.score:g} / {t.points:g}</td><td>{html.escape(t.status)}</td></tr>{detail}")
        rows.append("</table>")
    body = "\n".join(rows)
    hidden_note = (f'<p class="note">{HIDDEN_NOTE}</p>' if not pub and any(e.has_hidden for e in report.exercises) else "")
    return f"""<!doctype html>
<html><head><meta charset="utf-8"><title>volkit grade report</title>
<style>
body {{ font-family: sans-serif; max-width: 1100px; margin: 2em auto; }}
table {{ border-collapse: collapse; width: 100%; }} td, th {{ border-bottom: 1px solid #ddd; padding: 4px 8px; text-align: left; }}
tr.pass td {{ color: #165e16; }} tr.fail td {{ color: #9b1c1c; }} tr.detail td {{ color: #222; background: #fafafa; }}
pre {{ white-space: pre-wrap; font-size: 12px; }} img {{ max-width: 100%; }} .score {{ float: right; }} .problem {{ color: #9b1c1c; font-weight: bold; }}
</style></head><body>
<h1>volkit grade report <span class="score">{total_line(report)}</span></h1>
<p>Submission: <code>{html.escape(str(report.submission))}</code>, graded in {report.seconds:.1f} s.
Passing a test is evidence, not proof, that your code is right.</p>
{hidden_note}
<p class="note">{html.escape(confinement_line(report))}</p>
{body}
</body></html>
"""


def write_outputs(report: GradeReport, out: Path) -> dict:
    """Write ``results.json`` (:func:`gradescope_json`), ``report.html`` and ``summary.txt`` atomically.

    Parameters
    ----------
    report : GradeReport
        A finished grading (:func:`grade`).
    out : Path
        The output folder (it exists).

    Returns
    -------
    dict of str to Path
        The paths written, under the keys ``json``, ``html`` and ``summary``.
    """
    from .._io_util import atomic_write_text

    paths = {"json": out / "results.json", "html": out / "report.html", "summary": out / "summary.txt"}
    atomic_write_text(paths["json"], json.dumps(gradescope_json(report), indent=1))
    atomic_write_text(paths["html"], html_report(report))
    atomic_write_text(paths["summary"], summary(report) + "\n")
    return paths
