"""``volkit exercises --mutants``: how much of each solution region the exercise's tests pin down.

Mutation testing (DeMillo, Lipton & Sayward 1978; the operators of Offutt et al. 1996, as mutmut and
cosmic-ray apply them): every small change of a solution region is a *mutant*, a plausible slip of a
student; the exercise's own tests (public and hidden) should fail on it (*kill* it). A surviving
mutant is either a gap in the tests or *equivalent* (it computes the same function; no test can kill it).

Operators, applied to the AST of the region's lines only (the given code outside stays):

* comparison: the boundary (``<`` and ``<=``, ``>`` and ``>=``) and the negation (``==`` and ``!=``,
  ``<`` and ``>=``, ...), ``is`` and ``is not``, ``in`` and ``not in``;
* arithmetic: ``+`` and ``-``, ``*`` and ``/``, ``//`` and ``/``, ``**`` and ``*``, ``%`` and ``//``,
  augmented assignments alike;
* constants: a number ``c`` becomes ``c + 1`` and ``c - 1``, ``True`` and ``False`` swap;
* logic: ``and`` and ``or``, ``not x`` becomes ``x``, ``-x`` becomes ``x``;
* statements: each assignment, expression statement, ``return`` value and ``if`` test removed
  (``pass``, ``return None``, the test forced to ``True`` / ``False``).

Each mutant is written to its own folder as the exercise's file and graded by the exercise's test files
alone (``pytest -x --impl FOLDER``) in its own process group with a wall-clock limit; a timeout counts
as killed (the grader's time limit would fail it). Survivors judged equivalent are listed, each with
the reason, in ``tests/course_mutants_equivalent.toml``; the score is killed / (mutants - equivalent).

GLSL exercises are not mutated here (their tests need a GPU context per mutant).
"""

from __future__ import annotations

import ast
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass
from pathlib import Path

from .._errors import VolkitError
from . import generate as gen

__all__ = ["Mutant", "mutants", "run", "execute", "score_table", "write_report", "load_equivalent", "EQUIVALENT_FILE"]

EQUIVALENT_FILE = Path("tests") / "course_mutants_equivalent.toml"

_CMP_SWAPS = {
    ast.Lt: (ast.LtE, ast.GtE), ast.LtE: (ast.Lt, ast.Gt), ast.Gt: (ast.GtE, ast.LtE), ast.GtE: (ast.Gt, ast.Lt),
    ast.Eq: (ast.NotEq,), ast.NotEq: (ast.Eq,), ast.Is: (ast.IsNot,), ast.IsNot: (ast.Is,), ast.In: (ast.NotIn,),
    ast.NotIn: (ast.In,),
}
_BIN_SWAPS = {
    ast.Add: (ast.Sub,), ast.Sub: (ast.Add,), ast.Mult: (ast.Div,), ast.Div: (ast.Mult, ast.FloorDiv),
    ast.FloorDiv: (ast.Div,), ast.Pow: (ast.Mult,), ast.Mod: (ast.FloorDiv,),
}
_SYMBOL = {ast.Lt: "<", ast.LtE: "<=", ast.Gt: ">", ast.GtE: ">=", ast.Eq: "==", ast.NotEq: "!=", ast.Is: "is",
           ast.IsNot: "is not", ast.In: "in", ast.NotIn: "not in", ast.Add: "+", ast.Sub: "-", ast.Mult: "*",
           ast.Div: "/", ast.FloorDiv: "//", ast.Pow: "**", ast.Mod: "%", ast.And: "and", ast.Or: "or"}


@dataclass
class Mutant:
    exercise: str  # "ex04_march"
    line: int  # 1-based line in the solution file
    operator: str  # "a < b -> a <= b"
    key: str  # stable across line shifts: exercise | line text | operator | occurrence
    source: str = ""  # the mutated file
    status: str = "not run"  # killed, survived, timeout, equivalent
    seconds: float = 0.0
    detail: str = ""  # the first failing test (killed) or nothing


def _region_lines(ex: gen.Exercise) -> set[int]:
    """1-based line numbers strictly inside the solution regions."""
    return {i + 1 for r in ex.regions for i in range(r.start + 1, r.end)}


class _Sites(ast.NodeVisitor):
    """Collect (node, field, replacement-maker, description) sites inside the region lines."""

    def __init__(self, lines: set[int]):
        self.lines, self.sites = lines, []

    def _inside(self, node) -> bool:
        return getattr(node, "lineno", None) in self.lines

    def visit_Compare(self, node):
        if self._inside(node):
            for i, op in enumerate(node.ops):
                for new in _CMP_SWAPS.get(type(op), ()):
                    self.sites.append((node, ("ops", i), new(), f"{_SYMBOL[type(op)]} -> {_SYMBOL[new]}"))
        self.generic_visit(node)

    def visit_BinOp(self, node):
        if self._inside(node):
            for new in _BIN_SWAPS.get(type(node.op), ()):
                self.sites.append((node, ("op", None), new(), f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[new]}"))
        self.generic_visit(node)

    def visit_AugAssign(self, node):
        if self._inside(node):
            for new in _BIN_SWAPS.get(type(node.op), ()):
                self.sites.append((node, ("op", None), new(), f"{_SYMBOL[type(node.op)]}= -> {_SYMBOL[new]}="))
        self._statement(node)
        self.generic_visit(node)

    def visit_BoolOp(self, node):
        if self._inside(node):
            new = ast.Or() if isinstance(node.op, ast.And) else ast.And()
            self.sites.append((node, ("op", None), new, f"{_SYMBOL[type(node.op)]} -> {_SYMBOL[type(new)]}"))
        self.generic_visit(node)

    def visit_UnaryOp(self, node):
        if self._inside(node) and isinstance(node.op, (ast.Not, ast.USub)):
            self.sites.append((node, ("self", None), node.operand, f"{'not x' if isinstance(node.op, ast.Not) else '-x'} -> x"))
        self.generic_visit(node)

    def visit_Constant(self, node):
        if self._inside(node):
            v = node.value
            if isinstance(v, bool):
                self.sites.append((node, ("value", None), not v, f"{v} -> {not v}"))
            elif isinstance(v, (int, float)) and not isinstance(v, bool):
                for d in (1, -1):
                    self.sites.append((node, ("value", None), v + d, f"{v!r} -> {v + d!r}"))

    def _statement(self, node):
        if self._inside(node):
            self.sites.append((node, ("stmt", None), ast.Pass(), "statement removed"))

    def visit_Assign(self, node):
        self._statement(node)
        self.generic_visit(node)

    def visit_AnnAssign(self, node):
        self._statement(node)
        self.generic_visit(node)

    def visit_Expr(self, node):
        if not (isinstance(node.value, ast.Constant) and isinstance(node.value.value, str)):
            self._statement(node)
        self.generic_visit(node)

    def visit_Return(self, node):
        if self._inside(node) and node.value is not None:
            self.sites.append((node, ("value", None), ast.Constant(None), "return value -> None"))
        self.generic_visit(node)

    def visit_If(self, node):
        if self._inside(node):
            for b in (True, False):
                self.sites.append((node, ("test", None), ast.Constant(b), f"if condition -> {b}"))
        self.generic_visit(node)

    def visit_While(self, node):
        if self._inside(node):
            self.sites.append((node, ("test", None), ast.Constant(False), "while condition -> False"))
        self.generic_visit(node)


def _apply(tree: ast.Module, index: int, lines: set[int]):
    """A copy of ``tree`` with site ``index`` mutated."""
    import copy

    new = copy.deepcopy(tree)
    v = _Sites(lines)
    v.visit(new)
    node, (fld, i), repl, _ = v.sites[index]
    if fld == "ops":
        node.ops[i] = repl
    elif fld == "self" or fld == "stmt":
        parent = next(p for p in ast.walk(new) for f, val in ast.iter_fields(p)
                      if val is node or (isinstance(val, list) and any(x is node for x in val)))
        for f, val in ast.iter_fields(parent):
            if val is node:
                setattr(parent, f, repl)
            elif isinstance(val, list) and any(x is node for x in val):
                val[[k for k, x in enumerate(val) if x is node][0]] = repl
    else:
        setattr(node, fld, repl)
    return ast.fix_missing_locations(new)


def mutants(path) -> list[Mutant]:
    """Every compilable mutant of the solution regions of the exercise file ``path`` (a Python solution).

    Parameters
    ----------
    path : str or Path
        A solution file ``solutions/exNN_<topic>.py``.

    Returns
    -------
    list of Mutant
        One per mutation site inside the regions whose mutated file compiles and differs from the original, each
        with a key stable across line shifts (``exercise | line text | operator | occurrence``); empty for GLSL.
    """
    ex = gen.parse(path)
    if ex.lang != "py":
        return []
    text = Path(path).read_text()
    src_lines = text.splitlines()
    tree = ast.parse(text)
    lines = _region_lines(ex)
    sites = _Sites(lines)
    sites.visit(tree)
    out, seen = [], {}
    original = ast.unparse(tree)
    for k, (node, _, _, desc) in enumerate(sites.sites):
        mutated = ast.unparse(_apply(tree, k, lines))
        if mutated == original:
            continue
        try:
            compile(mutated, str(path), "exec")
        except SyntaxError:
            continue
        line = node.lineno
        base = f"{ex.name} | {src_lines[line - 1].strip()} | {desc}"
        seen[base] = seen.get(base, 0) + 1
        out.append(Mutant(ex.name, line, desc, f"{base} | {seen[base]}", mutated))
    return out


def load_equivalent(root: Path) -> dict[str, str]:
    """key -> reason, from ``tests/course_mutants_equivalent.toml`` (empty when absent).

    Parameters
    ----------
    root : Path
        The course folder.

    Returns
    -------
    dict of str to str
        The mutant keys listed as equivalent (computing the same function), each with its reason.
    """
    path = Path(root) / EQUIVALENT_FILE
    if not path.is_file():
        return {}
    data = tomllib.loads(path.read_text())
    return {e["mutant"]: e["reason"] for e in data.get("equivalent", [])}


def _test_files(root: Path, ex_name: str) -> list[Path]:
    number = ex_name[2:4]
    files = sorted((root / "tests" / "exercises").glob(f"test_ex{number}_*.py"))
    files += sorted((root / "tests" / "hidden").glob(f"test_ex{number}_*_hidden.py"))
    return files


class _Server:
    """A process with pytest, numpy and volkit imported that forks one child per mutant.

    Each child starts its own session (a process group of its own), runs the exercise's tests on one
    mutant and exits; the server kills the group when the child outlives ``timeout``. Forking a warm
    interpreter saves the imports each mutant would otherwise repeat (most of a short test run).
    """

    def __init__(self, root: Path):
        env = {k: v for k, v in os.environ.items() if k not in ("VOLKIT_IMPL", "VOLKIT_SANDBOX")}
        env.update(MPLBACKEND="Agg", VOLKIT_COURSE_ROOT=str(root),
                   PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[2]), env.get("PYTHONPATH", "")]).rstrip(os.pathsep))
        self.proc = subprocess.Popen([sys.executable, "-m", "volkit.course.mutants", "--serve", str(root)], cwd=root, env=env,
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, start_new_session=True)

    def run(self, job: dict) -> dict:
        self.proc.stdin.write(json.dumps(job) + "\n")
        self.proc.stdin.flush()
        line = self.proc.stdout.readline()
        if not line:
            raise VolkitError(f"the mutant server stopped (exit status {self.proc.poll()})")
        return json.loads(line)

    def close(self):
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=10)
        except (OSError, subprocess.TimeoutExpired):
            os.killpg(self.proc.pid, signal.SIGKILL)
            self.proc.wait()


def _serve(root: str):
    """The server's loop: one JSON job per line on stdin, one JSON result per line on stdout."""
    import pytest  # noqa: F401  (imported before forking: the point of the server)
    import numpy  # noqa: F401
    import scipy.special  # noqa: F401
    import matplotlib.pyplot  # noqa: F401

    import volkit  # noqa: F401
    import volkit.course.feedback  # noqa: F401

    for line in sys.stdin:
        job = json.loads(line)
        log = Path(job["log"])
        t0 = time.monotonic()
        pid = os.fork()
        if pid == 0:  # the child: its own session, output to the log, pytest, exit with its status
            code = 3
            try:
                os.setsid()
                fd = os.open(log, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
                os.dup2(fd, 1)
                os.dup2(fd, 2)
                os.chdir(job["cwd"])
                os.environ["VOLKIT_FEEDBACK_DIR"] = job["feedback"]
                import pytest as _pytest

                code = int(_pytest.main(job["args"]))
            finally:
                os._exit(code)
        status = None
        while time.monotonic() - t0 < job["timeout"]:
            done, st = os.waitpid(pid, os.WNOHANG)
            if done:
                status = os.waitstatus_to_exitcode(st)
                break
            time.sleep(0.05)
        if status is None:
            try:
                os.killpg(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            os.waitpid(pid, 0)
        try:
            os.killpg(pid, signal.SIGKILL)  # anything the tests left behind in the mutant's group
        except (ProcessLookupError, PermissionError):
            pass
        sys.stdout.write(json.dumps({"status": status, "seconds": time.monotonic() - t0}) + "\n")
        sys.stdout.flush()


def _run_one(m: Mutant, root: Path, timeout: float, server: _Server) -> Mutant:
    with tempfile.TemporaryDirectory(prefix="volkit-mutant-") as tmp:
        folder = Path(tmp) / "impl"
        folder.mkdir()
        (folder / f"{m.exercise}.py").write_text(m.source)
        args = ["-q", "-x", "-p", "no:cacheprovider", "-p", "no:xdist", "-o", "addopts=", f"--rootdir={root}",
                f"--impl={folder}", *map(str, _test_files(root, m.exercise))]
        log = Path(tmp) / "pytest.log"
        res = server.run({"args": args, "cwd": tmp, "log": str(log), "feedback": str(Path(tmp) / "feedback"),
                          "timeout": timeout})
        m.seconds = res["seconds"]
        out = log.read_text(errors="replace") if log.is_file() else ""
        if res["status"] is None:
            m.status, m.detail = "timeout", f"no result within {timeout:g} s"
        elif res["status"] == 0:
            m.status = "survived"
        else:
            m.status = "killed"
            failed = [ln for ln in out.splitlines() if ln.startswith("FAILED ") or ln.startswith("ERROR ")]
            m.detail = failed[0].split(" ", 1)[1].split(" - ")[0] if failed else f"exit {res['status']}"
    return m


def run(root=None, exercises=None, seed=0, limit=None, jobs=2, timeout=120.0, progress=None) -> list[Mutant]:
    """Generate and run the mutants of ``root/solutions`` (those of ``exercises`` only, when given).

    Parameters
    ----------
    root : the course folder (``solutions/``, ``tests/``; default: found from here)
    exercises : exercise numbers or names (default: every Python exercise)
    seed : the seed of the sample and of the run order
    limit : at most this many mutants per exercise, drawn with ``seed`` (default: all)
    jobs : mutants run at once
    timeout : seconds per mutant's test run (its whole process group is killed after)
    progress : called with each finished mutant

    Returns
    -------
    list of Mutant, with ``status`` set (``equivalent`` for the listed survivors)
    """
    from .impl import repo_root

    root = Path(root).resolve() if root else repo_root()
    files = gen.exercise_files(root / "solutions")
    if exercises:
        wanted = {str(e) for e in exercises}
        files = [p for p in files if p.name[2:4] in wanted or p.stem in wanted or p.name[2:4].lstrip("0") in wanted]
        if not files:
            raise VolkitError(f"no solution for exercise(s) {', '.join(sorted(wanted))} in {root / 'solutions'}")
    rng = random.Random(seed)
    todo = []
    for p in files:
        ms = mutants(p)
        if limit is not None and len(ms) > limit:
            ms = sorted(rng.sample(ms, limit), key=lambda m: (m.line, m.key))
        todo += ms
    order = list(range(len(todo)))
    rng.shuffle(order)  # mix exercises so a slow one does not hold a worker at the end
    return execute([todo[i] for i in order], root, jobs=jobs, timeout=timeout, progress=progress)


def execute(todo: list[Mutant], root, jobs=2, timeout=120.0, progress=None) -> list[Mutant]:
    """Run each mutant of ``todo`` against its exercise's tests (see :func:`run`); returns ``todo``, statuses set.

    Parameters
    ----------
    todo : the mutants (their ``source`` is the file graded)
    root : the course folder
    jobs : mutants run at once (one warm server process each)
    timeout : seconds per mutant
    progress : called with each finished mutant

    Returns
    -------
    list of Mutant
    """
    import queue

    root = Path(root).resolve()
    equivalent = load_equivalent(root)
    servers: queue.Queue = queue.Queue()
    started = [_Server(root) for _ in range(max(1, min(int(jobs), len(todo))))]
    for srv in started:
        servers.put(srv)

    def one(m):
        srv = servers.get()
        try:
            _run_one(m, root, timeout, srv)
        finally:
            servers.put(srv)
        if m.status == "survived" and m.key in equivalent:
            m.status, m.detail = "equivalent", equivalent[m.key]
        if progress:
            progress(m)
        return m

    try:
        with ThreadPoolExecutor(max_workers=len(started)) as pool:
            list(pool.map(one, todo))
    finally:
        for srv in started:
            srv.close()
    return todo


def score_table(results: list[Mutant]) -> str:
    """Per exercise: mutants, killed (timeouts included), equivalent, survivors, and the score.

    Parameters
    ----------
    results : list of Mutant
        Mutants after :func:`execute` (their ``status`` set).

    Returns
    -------
    str
        The table, a total row, and the surviving mutants' keys and lines; the score is killed over non-equivalent.
    """
    rows = {}
    for m in results:
        r = rows.setdefault(m.exercise, {"n": 0, "killed": 0, "equivalent": 0, "survived": 0})
        r["n"] += 1
        r["killed" if m.status in ("killed", "timeout") else m.status if m.status in ("equivalent", "survived") else "survived"] += 1
    lines = [f"{'exercise':28s} {'mutants':>7s} {'killed':>7s} {'equiv.':>7s} {'survive':>7s} {'score':>7s}"]
    tot = {"n": 0, "killed": 0, "equivalent": 0, "survived": 0}
    for name in sorted(rows):
        r = rows[name]
        for k in tot:
            tot[k] += r[k]
        lines.append(_row(name, r))
    lines.append(_row("all", tot))
    survivors = [m for m in results if m.status == "survived"]
    if survivors:
        lines += ["", "surviving mutants (a gap in the tests, or equivalent: list it in "
                      f"{EQUIVALENT_FILE.as_posix()} with the reason):"]
        lines += [f"  {m.key}   (line {m.line})" for m in sorted(survivors, key=lambda m: (m.exercise, m.line))]
    return "\n".join(lines)


def _row(name, r) -> str:
    live = r["n"] - r["equivalent"]
    score = f"{100.0 * r['killed'] / live:.1f}%" if live else "-"
    return f"{name:28s} {r['n']:7d} {r['killed']:7d} {r['equivalent']:7d} {r['survived']:7d} {score:>7s}"


def write_report(results: list[Mutant], path) -> Path:
    """The results as JSON (without the mutated sources), written atomically.

    Parameters
    ----------
    results : list of Mutant
        The mutants to record.
    path : str or Path
        The JSON file to write.

    Returns
    -------
    Path
        ``path``.
    """
    from .._io_util import atomic_write_text

    rows = [{k: v for k, v in asdict(m).items() if k != "source"} for m in results]
    atomic_write_text(Path(path), json.dumps(rows, indent=1))
    return Path(path)


if __name__ == "__main__":  # the mutant server (see _Server)
    if len(sys.argv) == 3 and sys.argv[1] == "--serve":
        _serve(sys.argv[2])
