"""``volkit grade --batch DIR -j N``: grade a class's submissions, one sandboxed grading per student.

``DIR`` holds one entry per student: a folder, or a ``.zip`` (as Gradescope and most course sites hand them
out); the student's id is the entry's name (``alice/``, ``alice.zip`` -> ``alice``). Each student is graded
by its own ``volkit grade`` process (:func:`volkit.course.grade.grade`, with all its confinement), ``jobs``
at a time. One student's submission that crashes, hangs, tampers or holds nothing gradable ends in a line of
the summary naming why, never in a stopped batch.

Outputs, in ``out``:

* ``students/ID/``: the student's own report (``summary.txt``, ``report.html``, ``results.json``; hidden results
  as ``volkit grade`` shows them: after ``--publish`` only) and ``grade.log``;
* ``gradebook.csv``: one row per student (see :data:`GRADEBOOK_COLUMNS`), for Canvas's and Moodle's grade import;
* ``summary.txt`` (also printed): per student the total, the students not graded and why, grader notes, and the
  pairs of students whose written code is a near-copy of each other's (:func:`similar_pairs`): flagged for the
  instructor to review, never penalised;
* ``batch.json``: all of it, machine-readable.
"""

from __future__ import annotations

import csv
import io
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import zipfile
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .._errors import VolkitError
from .impl import repo_root

__all__ = ["grade_batch", "BatchReport", "StudentResult", "similar_pairs", "gradebook_csv", "batch_summary",
           "GRADEBOOK_COLUMNS"]

#: The gradebook's columns, in order. ``Student`` and ``SIS Login ID`` are the student's id (the name of their folder or
#: zip: name them by the course site's login so the import matches the rows); then one column per exercise (its
#: points, hidden tests included) and ``Total``. A student who could not be graded has empty score cells (an import
#: leaves those grades unchanged), never a silent 0.
GRADEBOOK_COLUMNS = ("Student", "SIS Login ID", "<one column per exercise: exNN_topic>", "Total")

_ZIP_MAX_BYTES = 64 << 20  # a submission of exercise files is kilobytes; a larger archive is refused unpacked
_ZIP_MAX_FILES = 2000
_RESULT_NAME = re.compile(r"^Exercise (\d\d): ")


@dataclass
class StudentResult:
    """One student's grading in a batch."""

    student: str
    source: str  # the folder or zip graded
    status: str = "not run"  # graded, failed
    problem: str = ""  # why it was not graded (one line)
    score: float = 0.0
    max_score: float = 0.0
    exercises: dict = field(default_factory=dict)  # number -> [score, max_score]
    notes: list = field(default_factory=list)  # grader notes and instructor review notes, "NN: note"
    seconds: float = 0.0
    folder: str = ""  # students/ID


@dataclass
class BatchReport:
    """A batch grading: the students, the exercise columns and the similarity flags."""

    folder: Path
    out: Path
    exercises: list  # [(number, name)] in column order
    students: list
    pairs: list = field(default_factory=list)  # [(student_a, student_b, number, similarity)]
    seconds: float = 0.0
    jobs: int = 1
    paths: dict = field(default_factory=dict)


def _student_id(entry: Path) -> str:
    name = entry.stem if entry.is_file() else entry.name
    return re.sub(r"[^A-Za-z0-9._@+-]", "_", name).strip(".") or "student"


def list_submissions(folder: Path) -> list[tuple[str, Path]]:
    """``[(student id, folder or zip)]`` of a batch folder, sorted by id.

    Parameters
    ----------
    folder : the batch folder (one sub-folder or ``.zip`` per student)

    Returns
    -------
    list of (str, Path)
    """
    if not folder.is_dir():
        raise VolkitError(f"--batch {str(folder)!r} is not a folder; pass the folder holding one folder or .zip per student")
    found = {}
    for entry in sorted(folder.iterdir()):
        if entry.name.startswith(".") or entry.name == "__MACOSX" or entry.is_symlink():
            continue
        if not (entry.is_dir() or (entry.is_file() and entry.suffix.lower() == ".zip")):
            continue
        sid = _student_id(entry)
        if sid in found:
            raise VolkitError(f"--batch: two submissions for student {sid!r} ({found[sid].name}, {entry.name}); keep one")
        found[sid] = entry
    if not found:
        raise VolkitError(f"--batch: {folder} holds no student folder or .zip (one per student, named by the student's id)")
    return sorted(found.items())


def unpack(archive: Path, dest: Path) -> Path:
    """Unpack a student's zip into ``dest`` safely: no absolute or ``..`` paths, no links, bounded size.

    Parameters
    ----------
    archive : the .zip
    dest : an empty folder

    Returns
    -------
    Path : ``dest``
    """
    try:
        with zipfile.ZipFile(archive) as z:
            infos = z.infolist()
            if len(infos) > _ZIP_MAX_FILES or sum(i.file_size for i in infos) > _ZIP_MAX_BYTES:
                raise VolkitError(f"{archive.name}: more than {_ZIP_MAX_FILES} files or {_ZIP_MAX_BYTES >> 20} MiB unpacked; "
                                  "a submission holds the exNN_*.py files only")
            for info in infos:
                parts = Path(info.filename).parts
                if info.filename.startswith(("/", "\\")) or ".." in parts or (info.external_attr >> 16) & 0o170000 == 0o120000:
                    raise VolkitError(f"{archive.name}: unsafe entry {info.filename!r} (an absolute path, '..' or a link)")
                target = dest.joinpath(*parts)
                if info.is_dir():
                    target.mkdir(parents=True, exist_ok=True)
                    continue
                target.parent.mkdir(parents=True, exist_ok=True)
                with z.open(info) as src, open(target, "wb") as dst:
                    shutil.copyfileobj(src, dst)
    except (zipfile.BadZipFile, OSError) as exc:
        raise VolkitError(f"{archive.name} is not a readable zip ({exc}); upload the exNN_*.py files zipped") from None
    return dest


def _scores(results: dict) -> dict:
    """number -> [score, max_score] from a student's results.json (hidden tests included, review entries not)."""
    out = {}
    for t in results.get("tests", []):
        m = _RESULT_NAME.match(str(t.get("name", "")))
        if not m or str(t.get("name", "")).endswith("(instructor only)"):
            continue
        s = out.setdefault(m.group(1), [0.0, 0.0])
        s[0] += float(t.get("score") or 0.0)
        s[1] += float(t.get("max_score") or 0.0)
    return out


def _notes(results: dict) -> list:
    """The grader's notes (problems, forged lines, time limits) and the instructor's review entries."""
    notes = []
    for line in str(results.get("output", "")).splitlines():
        m = _RESULT_NAME.match(line)
        if m and " -- " in line:
            notes += [f"{m.group(1)}: {n}" for n in line.split(" -- ")[1:]]
    for t in results.get("tests", []):
        m = _RESULT_NAME.match(str(t.get("name", "")))
        if m and str(t.get("name", "")).endswith("(instructor only)"):
            notes += [f"{m.group(1)}: review: {n}" for n in str(t.get("output", "")).splitlines() if n]
    return notes


def _last_error(log: str) -> str:
    lines = [ln for ln in log.strip().splitlines() if ln.strip()]
    errors = [ln for ln in lines if ln.startswith("volkit: error:")]
    line = (errors or lines or ["no output"])[-1]
    return line.removeprefix("volkit: error: ")[:600]


def _descendants(pid: int) -> list[int]:
    """The processes below ``pid`` (children, theirs, ...), read from ``/proc``; [] where there is none."""
    parents = {}
    try:
        names = os.listdir("/proc")
    except OSError:
        return []
    for name in names:
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat") as f:
                    parents[int(name)] = int(f.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    found, todo = [], [pid]
    while todo:
        p = todo.pop()
        kids = [c for c, pp in parents.items() if pp == p]
        found += kids
        todo += kids
    return found


def stop_tree(pid: int):
    """Kill the grading ``pid`` and everything it started: its test runner and worker run in sessions of their own,
    so killing its process group alone would leave them running. Two passes catch a worker started meanwhile.

    Parameters
    ----------
    pid : the ``volkit grade`` process (a session leader)
    """
    for _ in range(2):
        procs = _descendants(pid)
        for p in [pid, *procs]:
            for kill in (lambda q: os.killpg(os.getpgid(q), signal.SIGKILL), lambda q: os.kill(q, signal.SIGKILL)):
                try:
                    kill(p)
                except (ProcessLookupError, PermissionError, OSError):
                    pass


def _grade_one(sid: str, source: Path, out: Path, scratch: Path, args: list, timeout: float | None) -> StudentResult:
    res = StudentResult(sid, str(source), folder=f"students/{sid}")
    folder = out / "students" / sid
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    t0 = time.monotonic()
    try:
        sub = unpack(source, Path(tempfile.mkdtemp(prefix=f"{sid}-", dir=scratch))) if source.is_file() else source
    except VolkitError as exc:
        res.status, res.problem = "failed", str(exc)
        return res
    from .grade import SHARED_PYCACHE

    shared = {SHARED_PYCACHE: str(scratch / "pycache")} if (scratch / "pycache").is_dir() else {}
    env = dict(os.environ, **shared, PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[2]),
                                                       os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    if not shared:
        env.pop(SHARED_PYCACHE, None)
    cmd = [sys.executable, "-m", "volkit.cli", "grade", str(sub), "--out", str(folder), "--quiet", *args]
    log = folder / "grade.log"
    with open(log, "wb") as logf:
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=logf, stderr=subprocess.STDOUT, env=env,
                                start_new_session=True)
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            stop_tree(proc.pid)
            proc.wait()
            code = None
    res.seconds = time.monotonic() - t0
    results = folder / "results.json"
    if code is None:
        res.status, res.problem = "failed", f"the grading did not finish within {timeout:g} s (--student-timeout); stopped"
    elif code != 0 or not results.is_file():
        res.status, res.problem = "failed", _last_error(log.read_text(errors="replace"))
    else:
        data = json.loads(results.read_text())
        res.status, res.exercises, res.notes = "graded", _scores(data), _notes(data)
        res.score, res.max_score = float(data.get("score", 0.0)), float(data.get("max_score", 0.0))
    return res


def similar_pairs(submissions: dict, root: Path, exercises: list, threshold: float | None = None) -> list:
    """Pairs of students whose written code in an exercise is a near-copy of each other's.

    Only what each student wrote counts (:func:`volkit.course.locked.written_code`: the solution regions and
    added helpers, never the given code), compared by token 5-grams (:func:`volkit.course.locked.pair_similarity`).
    Never runs student code. A flag asks for review: short exercises have natural solutions that look alike.

    Parameters
    ----------
    submissions : student id -> the folder holding that student's ``exNN_*`` files
    root : the course folder (its ``exercises/`` stubs)
    exercises : ``[(number, name)]`` to compare
    threshold : flag at or above this similarity (default :data:`volkit.course.locked.SIMILARITY_FLAG`)

    Returns
    -------
    list of (student_a, student_b, number, similarity), most similar first
    """
    from . import locked

    threshold = locked.SIMILARITY_FLAG if threshold is None else threshold
    pairs = []
    for number, name in exercises:
        stub_path = root / "exercises" / f"{name}.py"
        if not stub_path.is_file():
            continue  # a GLSL exercise: no Python syntax tree to compare
        stub = stub_path.read_text()
        prints = {}
        for sid, folder in sorted(submissions.items()):
            path = folder / f"{name}.py"
            try:
                fp = locked.fingerprint(locked.written_code(stub, path.read_text(errors="replace")))
            except (OSError, SyntaxError, ValueError, RecursionError):
                continue  # missing or does not compile: the grading says so
            if len(fp) >= locked.MIN_GRAMS:
                prints[sid] = fp
        ids = sorted(prints)
        for i, a in enumerate(ids):
            for b in ids[i + 1:]:
                share = locked.pair_similarity(prints[a], prints[b])
                if share >= threshold:
                    pairs.append((a, b, number, share))
    return sorted(pairs, key=lambda p: (-p[3], p[2], p[0], p[1]))


def gradebook_csv(report: BatchReport) -> str:
    """The gradebook (columns: :data:`GRADEBOOK_COLUMNS`).

    Parameters
    ----------
    report : BatchReport

    Returns
    -------
    str: the CSV text, one header row and one row per student
    """
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(["Student", "SIS Login ID", *(name for _, name in report.exercises), "Total"])
    for s in report.students:
        if s.status != "graded":
            w.writerow([s.student, s.student, *([""] * len(report.exercises)), ""])
            continue
        w.writerow([s.student, s.student, *(f"{s.exercises.get(n, [0.0])[0]:g}" for n, _ in report.exercises),
                    f"{s.score:g}"])
    return buf.getvalue()


def _maxima(report: BatchReport) -> dict:
    graded = [s for s in report.students if s.status == "graded"]
    return {n: max((s.exercises.get(n, [0, 0])[1] for s in graded), default=0.0) for n, _ in report.exercises}


def batch_summary(report: BatchReport) -> str:
    """The batch's summary: one line per student, who was not graded and why, notes, similar pairs.

    Parameters
    ----------
    report : BatchReport

    Returns
    -------
    str
    """
    maxima = _maxima(report)
    total_max = sum(maxima.values())
    graded = [s for s in report.students if s.status == "graded"]
    failed = [s for s in report.students if s.status != "graded"]
    lines = [f"volkit grade --batch {report.folder}: {len(report.students)} student(s), {len(graded)} graded, "
             f"{len(failed)} not graded, in {report.seconds:.1f} s (-j {report.jobs})",
             "Exercises (max points): " + ", ".join(f"{name} ({maxima[n]:g})" for n, name in report.exercises), ""]
    width = max(len(s.student) for s in report.students)
    for s in report.students:
        if s.status == "graded":
            lines.append(f"  {s.student:{width}s}  {s.score:g} / {total_max:g}  ({s.seconds:.1f} s)")
        else:
            lines.append(f"  {s.student:{width}s}  NOT GRADED: {s.problem}")
    noted = [s for s in graded if s.notes]
    if noted:
        lines += ["", "Notes (grader and review, for the instructor):"]
        for s in noted:
            lines += [f"  {s.student}: exercise {n}" for n in s.notes]
    lines += ["", "Similar pairs (written code, token 5-grams; review them, nothing was deducted):"]
    lines += [f"  {a} ~ {b}: exercise {n}, {share:.0%} similar" for a, b, n, share in report.pairs] or ["  none"]
    lines += ["", f"Gradebook: {report.paths.get('csv', 'gradebook.csv')} (hidden tests included); "
                  f"per-student reports in {report.out / 'students'}"]
    return "\n".join(lines)


def grade_batch(folder, *, root=None, out="out/batch", jobs=2, exercises=None, hidden=True, publish=False,
                time_limit=30.0, memory_mb=2048, allow_unconfined=False, budget=None, student_timeout=None,
                quiet=False) -> BatchReport:
    """Grade every student's submission in ``folder``; see the module notes.

    Parameters
    ----------
    folder : one sub-folder or ``.zip`` per student, named by the student's id
    root : the course folder (default: found from here)
    out : folder for the per-student reports, ``gradebook.csv``, ``summary.txt`` and ``batch.json``
    jobs : students graded at once
    exercises : only these exercise numbers or names (default: all)
    hidden, publish, time_limit, memory_mb, allow_unconfined, budget : as for :func:`volkit.course.grade.grade`
        (``budget`` per student)
    student_timeout : seconds after which one student's grading is stopped (default: ``budget`` + 60 when a
        budget is given, else none)
    quiet : no progress line per student on stderr

    Returns
    -------
    BatchReport
    """
    from .grade import discover, find_submission_folder, make_shared_pycache, refuse_unconfined

    t0 = time.monotonic()
    folder = Path(folder).expanduser().resolve()
    root = Path(root).resolve() if root else repo_root()
    out = Path(out).resolve()
    if jobs < 1:
        raise VolkitError(f"-j {jobs}: grade at least one student at a time")
    subs = list_submissions(folder)
    if out == folder or folder in out.parents:
        raise VolkitError(f"--out {out} lies inside the batch folder {folder}; write the reports elsewhere")
    unconfined = refuse_unconfined(allow_unconfined)  # once for all, before any student
    columns = discover(root, hidden=hidden)
    if exercises:
        wanted = {str(e) for e in exercises}
        columns = [e for e in columns if e.number in wanted or e.name in wanted or e.number.lstrip("0") in wanted]
    if not columns:
        raise VolkitError(f"no exercise to grade in {root} (check --exercise and --root)")
    out.mkdir(parents=True, exist_ok=True)
    args = ["--root", str(root), "--time-limit", f"{time_limit:g}", "--memory-limit", str(int(memory_mb)),
            *(f"--exercise={e.number}" for e in columns), *(["--no-hidden"] if not hidden else []),
            *(["--publish"] if publish else []), *(["--allow-unconfined"] if allow_unconfined else []),
            *(["--budget", f"{budget:g}"] if budget is not None else [])]
    if student_timeout is None and budget is not None:
        student_timeout = float(budget) + 60.0
    report = BatchReport(folder, out, [(e.number, e.name) for e in columns], [], jobs=jobs)
    scratch = Path(tempfile.mkdtemp(prefix="volkit-batch-"))
    if not unconfined:  # compiled once for the whole class by trusted code; a worker that can write the grader's
        make_shared_pycache(scratch / "pycache")  # files (unconfined) must not reach the next student's runner
    lock, done = threading.Lock(), []

    def one(item):
        sid, source = item
        try:
            res = _grade_one(sid, source, out, scratch, args, student_timeout)
        except Exception as exc:  # noqa: BLE001 -- one student's failure must not stop the batch
            res = StudentResult(sid, str(source), status="failed", problem=f"{type(exc).__name__}: {exc}")
        with lock:
            done.append(res)
            if not quiet:
                what = f"{res.score:g} / {res.max_score:g} points" if res.status == "graded" else f"NOT GRADED: {res.problem}"
                print(f"  [{len(done)}/{len(subs)}] {sid}: {what} ({res.seconds:.1f} s)", file=sys.stderr, flush=True)
        return res

    try:
        with ThreadPoolExecutor(max_workers=jobs) as pool:
            report.students = list(pool.map(one, subs))
        graded_from = {}
        for s, (sid, source) in zip(report.students, subs):
            if s.status != "graded":
                continue
            base = Path(tempfile.mkdtemp(prefix=f"{sid}-sim-", dir=scratch)) if source.is_file() else None
            try:
                graded_from[sid] = find_submission_folder(unpack(source, base) if base else source)
            except VolkitError:
                continue
        report.pairs = similar_pairs(graded_from, root, report.exercises)
    finally:
        shutil.rmtree(scratch, ignore_errors=True)
    report.seconds = time.monotonic() - t0
    report.paths = write_batch_outputs(report)
    return report


def write_batch_outputs(report: BatchReport) -> dict:
    """Write ``gradebook.csv``, ``summary.txt`` and ``batch.json`` into ``report.out`` (atomically).

    Parameters
    ----------
    report : BatchReport

    Returns
    -------
    dict: ``csv``, ``summary``, ``json`` -> the paths written
    """
    from .._io_util import atomic_write_text

    paths = {"csv": report.out / "gradebook.csv", "summary": report.out / "summary.txt", "json": report.out / "batch.json"}
    report.paths = paths
    atomic_write_text(paths["csv"], gradebook_csv(report))
    atomic_write_text(paths["summary"], batch_summary(report) + "\n")
    data = {"folder": str(report.folder), "seconds": round(report.seconds, 2), "jobs": report.jobs,
            "exercises": [{"number": n, "name": name, "max_score": _maxima(report)[n]} for n, name in report.exercises],
            "students": [asdict(s) for s in report.students],
            "similar_pairs": [{"students": [a, b], "exercise": n, "similarity": round(share, 4)}
                              for a, b, n, share in report.pairs]}
    atomic_write_text(paths["json"], json.dumps(data, indent=1))
    return {k: str(v) for k, v in paths.items()}
