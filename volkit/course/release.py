"""``volkit release OUT``: build the student pack.

The pack holds what a student needs and nothing of the solutions:

* ``exercises/`` (the generated stubs), ``lessons/``, ``docs/course_map.md``;
* the public tests: ``tests/conftest.py`` and ``tests/exercises/``;
* the volkit library (``volkit/``, with ``pyproject.toml``, ``Makefile`` and
  ``README.md``) so ``make demo``, ``pytest tests/exercises`` and
  ``volkit grade exercises`` work;
* ``STUDENT.md`` (also the pack's ``README.md``), how to work on and check the exercises;
  the Makefile's ``make exercises`` runs the public tests there.

Only files git tracks are copied (no converted notebooks, lesson outputs or caches of the working copy).

Never ``solutions/``, never ``tests/hidden/``, never the library's own test
suite (it reads ``solutions/``). After building, :func:`leaks` scans the
pack: no solution or hidden-test file, no ``BEGIN SOLUTION`` marker, no
solution region (as a block, or any distinctive line of it) in the
student-facing files (exercises, lessons, tests, docs), and no hidden test
name anywhere. The library itself ships the reference stages by design
(``volkit.classify.post`` *is* a reference), so it is only checked for the
markers and hidden tests. The pack is built in a temporary folder and moved
into place only when the scan is clean.
"""

from __future__ import annotations

import ast
import re
import shutil
import tempfile
from pathlib import Path

from .._errors import VolkitError
from . import generate as gen
from .impl import repo_root

__all__ = ["release", "autograder", "leaks", "PACK_ITEMS", "AUTOGRADER_ITEMS"]

PACK_ITEMS = ["exercises", "lessons", "docs/course_map.md", "tests/conftest.py", "tests/exercises", "volkit",
              "pyproject.toml", "Makefile", "README.md"]
# The Gradescope autograder bundle: the tests (public and hidden) and the library; still no solutions.
AUTOGRADER_ITEMS = ["exercises", "tests/conftest.py", "tests/exercises", "tests/hidden", "volkit", "pyproject.toml", "README.md"]
_IGNORE = shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache", "*.egg-info", ".ipynb_checkpoints")
_STUDENT_DIRS = ("exercises", "lessons", "tests", "docs")
TEST_COMMAND = gen.TEST_COMMAND

STUDENT_MD = """# volkit: the student pack

Set up once (a virtual environment with volkit and the test tools):

    make install-test        # or: python3 -m venv .venv && .venv/bin/pip install -e '.[test]'

Read the lesson named at the top of each exercise (`lessons/NN_topic.py`; run one with
`volkit lesson N`, or open it as a notebook with `jupytext --to ipynb lessons/NN_topic.py`).

Write your code in `exercises/exNN_topic.py` where it raises `NotImplementedError`
(in `exercises/ex06_composite.glsl`, where the `#error` line is). Keep the function
names and signatures: the tests plug your functions into the real renderer.

Then activate the environment in each new shell (or prefix the commands with `.venv/bin/`):

    . .venv/bin/activate

Check your work:

    make exercises                              # the same as the next line
    python -m pytest tests/exercises --impl exercises          # all public tests, your exercises/
    python -m pytest tests/exercises/test_ex04_march.py --impl exercises -x
    volkit grade exercises                      # points, report in out/grade/report.html

The grade report shows where you are wrong: the inputs with expected and actual
values, for ray marching the first sample where you diverge, for images a
difference picture. Passing the public tests is evidence, not proof, that your
code is right: the final grade also uses tests you do not see.
"""


def _region_texts(solutions: Path):
    """(normalized block, distinctive lines) of every solution region."""
    blocks, lines = [], set()
    for p in gen.exercise_files(solutions):
        for r in gen.parse(p).regions:
            body = [ln.strip() for ln in r.lines if ln.strip() and not ln.strip().startswith(("#", "//"))]
            if body:
                blocks.append("\n".join(body))
            lines |= {ln for ln in body if len(ln) >= 30}
    return blocks, lines


def _hidden_names(hidden: Path) -> set[str]:
    names = set()
    for p in sorted(hidden.glob("test_*.py")) if hidden.is_dir() else []:
        tree = ast.parse(p.read_text())
        names |= {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef) and n.name.startswith("test_")}
        names.add(p.stem)
    return names


def leaks(pack, root=None) -> list[str]:
    """What of the solutions or hidden tests made it into ``pack`` (empty when nothing did).

    Parameters
    ----------
    pack : str or Path
        The student pack to inspect.
    root : str or Path, optional
        The course folder with ``solutions/`` and ``tests/hidden`` (default :func:`volkit.course.impl.repo_root`).

    Returns
    -------
    list of str
        One line per finding: a solutions or hidden-tests folder, a ``BEGIN/END SOLUTION`` marker, the name of a
        hidden test, or a solution region or line in a student-facing file.
    """
    pack = Path(pack)
    root = Path(root) if root else repo_root()
    blocks, lines = _region_texts(root / "solutions")
    hidden = _hidden_names(root / "tests" / "hidden")
    public = set()
    for p in (root / "tests" / "exercises").glob("test_*.py"):
        public |= {n.name for n in ast.walk(ast.parse(p.read_text())) if isinstance(n, ast.FunctionDef)}
    hidden -= public  # a hidden test may share a name with a public one; only its own names are secrets
    # Every name is a whole word (identifiers and file stems): a word equal to one of them is a match of this.
    hidden_word = re.compile(r"\b(" + "|".join(map(re.escape, sorted(hidden, key=len, reverse=True))) + r")\b") if hidden else None
    found = []
    for p in sorted(pack.rglob("*")):
        rel = p.relative_to(pack)
        if p.is_dir():
            if rel.parts[0] == "solutions" or rel.as_posix().startswith("tests/hidden"):
                found.append(f"{rel}/: a solutions or hidden-tests folder")
            continue
        try:
            text = p.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        if re.search(r"^\s*(#|//) (BEGIN|END) SOLUTION\s*$", text, re.MULTILINE):
            found.append(f"{rel}: contains a BEGIN/END SOLUTION marker")
        named = set(hidden_word.findall(text)) if hidden_word else set()  # one scan, not one per name
        for name in hidden:
            if name in named:
                found.append(f"{rel}: names the hidden test {name}")
        if rel.parts[0] in _STUDENT_DIRS:
            squeezed = "\n".join(ln.strip() for ln in text.splitlines() if ln.strip())
            for b in blocks:
                if b in squeezed:
                    found.append(f"{rel}: contains a whole solution region ({b.splitlines()[0][:60]} ...)")
            for ln in lines:
                if ln in text:
                    found.append(f"{rel}: contains the solution line {ln!r}")
    return found


def release(out, root=None, force: bool = False) -> Path:
    """Build the student pack in ``out`` (a new or empty folder; ``force`` replaces an existing one).

    The pack is assembled in a temporary folder beside ``out``, checked with :func:`leaks`, and renamed into place:
    a failed release leaves nothing behind.

    Parameters
    ----------
    out : str or Path
        The pack's folder, outside the course sources.
    root : str or Path, optional
        The course folder (default :func:`volkit.course.impl.repo_root`); its ``exercises/`` must be current.
    force : bool
        Replace a non-empty ``out`` (default False: refused).

    Returns
    -------
    Path
        The pack's absolute folder.
    """
    root = Path(root).resolve() if root else repo_root()
    out = Path(out).resolve()
    if out.exists() and any(out.iterdir()) and not force:
        raise VolkitError(f"release: {out} exists and is not empty; choose a new folder or pass --force")
    if root == out or root in out.parents and out.parts[len(root.parts)] in ("solutions", "exercises", "tests", "volkit"):
        raise VolkitError(f"release: {out} lies inside the course sources; choose a folder outside them")
    problems = gen.check(root / "solutions", root / "exercises")
    if problems:
        raise VolkitError("release: exercises/ is stale; run `volkit exercises` first:\n" + "\n".join(problems))
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        _copy_items(PACK_ITEMS, root, tmp)
        (tmp / "STUDENT.md").write_text(STUDENT_MD)
        (tmp / "README.md").write_text(STUDENT_MD)  # the developers' README speaks of solutions/ and tests/hidden
        if (tmp / "Makefile").is_file():
            (tmp / "Makefile").write_text(student_makefile((tmp / "Makefile").read_text()))
        found = leaks(tmp, root)
        if found:
            raise VolkitError("release: the pack would leak solutions or hidden tests:\n" + "\n".join(found[:20]))
        if out.exists():
            shutil.rmtree(out)
        tmp.rename(out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out


def student_makefile(text: str) -> str:
    """The course Makefile as the pack needs it.

    ``make exercises`` checks exercises/ against solutions/ in the course; the pack has no solutions/, so there it
    runs the public tests on the student's exercises. Targets that need folders the pack does not ship
    (``benchmarks/``) are dropped.

    Parameters
    ----------
    text : str
        The course's Makefile.

    Returns
    -------
    str
        The pack's Makefile.
    """
    rule = re.compile(r"^exercises:[^\n]*\n(?:\t[^\n]*\n)+", re.MULTILINE)
    if not rule.search(text):
        raise VolkitError("release: the Makefile has no `exercises:` rule to adapt for the pack; update "
                          "volkit.course.release.student_makefile")
    text = rule.sub(f"exercises: $(VENV)/.installed-test\n\t$(BIN)/{TEST_COMMAND}\n", text, count=1)
    for target in re.findall(r"^([\w-]+):[^\n]*benchmarks/", text, re.MULTILINE) + re.findall(
            r"^([\w-]+):[^\n]*\n(?:\t[^\n]*\n)*?\t[^\n]*benchmarks/", text, re.MULTILINE):
        text = re.sub(rf"^{re.escape(target)}:[^\n]*\n(?:\t[^\n]*\n)*\n?", "", text, flags=re.MULTILINE)
        text = re.sub(rf"(^\.PHONY:.*?) {re.escape(target)}\b", r"\1", text, flags=re.MULTILINE)
    return text


SETUP_SH = """#!/usr/bin/env bash
# Gradescope runs this once, as root, when it builds the autograder image. Any failure stops the build
# with its message: a half-installed grader would score every submission 0.
set -euo pipefail
AUTOGRADER="${AUTOGRADER:-/autograder}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
apt-get install -y -qq --no-install-recommends python3 python3-venv libegl1 libgl1 libgl1-mesa-dri
# Gradescope's images refuse system-wide pip installs (PEP 668): volkit lives in its own virtual environment.
python3 -m venv "$AUTOGRADER/venv"
"$AUTOGRADER/venv/bin/python" -m pip install -q --upgrade pip
"$AUTOGRADER/venv/bin/python" -m pip install -q -e "$AUTOGRADER/source[test]"
"$AUTOGRADER/venv/bin/python" -c "import volkit, pytest; print('volkit', volkit.__version__, 'installed')"
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Gradescope runs this for every submission; the score file is results/results.json.
set -uo pipefail
AUTOGRADER="${AUTOGRADER:-/autograder}"
cd "$AUTOGRADER/source"
mkdir -p "$AUTOGRADER/results"
"$AUTOGRADER/venv/bin/python" -m volkit.cli grade "$AUTOGRADER/submission" --out "$AUTOGRADER/results/volkit" \\
    --results "$AUTOGRADER/results/results.json" --quiet --budget "${VOLKIT_BUDGET:-540}" "$@" \\
    > "$AUTOGRADER/results/grade.log" 2>&1
status=$?
cat "$AUTOGRADER/results/grade.log"
if [ ! -s "$AUTOGRADER/results/results.json" ]; then
    # The grader itself failed: tell the student in results.json rather than leave Gradescope without a score.
    "$AUTOGRADER/venv/bin/python" - "$AUTOGRADER/results" <<'PY'
import json, pathlib, sys
res = pathlib.Path(sys.argv[1])
log = (res / "grade.log").read_text(errors="replace")[-3000:]
(res / "results.json").write_text(json.dumps({"score": 0, "output": "The autograder could not grade this submission; "
    "ask your instructor. Its last output:\\n" + log, "tests": []}))
PY
fi
exit $status
"""


def tracked_files(root: Path, items) -> list[Path] | None:
    """The files under ``items`` that git tracks in ``root`` (relative paths), or None when ``root`` is no git work tree.

    A pack is built from these only: notebooks converted from the lessons, lesson outputs, caches and
    anything else lying untracked in the working copy stay out.

    Parameters
    ----------
    root : the course folder
    items : files and folders relative to ``root``

    Returns
    -------
    list of Path, or None
    """
    import subprocess

    try:
        proc = subprocess.run(["git", "-C", str(root), "ls-files", "-z", "--cached", "--", *items], capture_output=True,
                              timeout=60, check=False)
    except (OSError, subprocess.TimeoutExpired):
        return None
    if proc.returncode != 0:
        return None
    return [Path(n) for n in proc.stdout.decode().split("\0") if n]


def _copy_items(items, root: Path, dst: Path):
    """Copy ``items`` of ``root`` into ``dst``: the git-tracked files where ``root`` is a repository, else all files."""
    tracked = tracked_files(root, items)
    if tracked:  # None: no git; empty: a course folder git does not track (copied in, or nested in another repository)
        for rel in tracked:
            src = root / rel
            if src.is_file():  # a tracked file deleted in the working copy is not shipped
                (dst / rel).parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(src, dst / rel)
        return
    for item in items:
        src = root / item
        if not src.exists():
            continue
        target = dst / item
        target.parent.mkdir(parents=True, exist_ok=True)
        if src.is_dir():
            shutil.copytree(src, target, ignore=_IGNORE)
        else:
            shutil.copy2(src, target)


def autograder(out, root=None, force: bool = False) -> Path:
    """Build the Gradescope autograder: the ``.zip`` to upload as the assignment's autograder.

    Gradescope unpacks the zip into ``/autograder/source`` and runs ``setup.sh`` (at the zip's root) once and
    ``run_autograder`` (copied to ``/autograder``) for each submission, so the zip holds both at its root, beside
    the course files they use: the exercise stubs, the tests (public and hidden: it never reaches students), the
    library. Never the solutions.

    Parameters
    ----------
    out : path of the zip (``.zip`` is appended when missing)
    root : the course folder (default: found from here)
    force : replace an existing zip

    Returns
    -------
    Path of the zip written
    """
    import zipfile

    from .._io_util import atomic_path

    root = Path(root).resolve() if root else repo_root()
    out = Path(out).resolve()
    if out.suffix != ".zip":
        out = out.with_name(out.name + ".zip")
    if out.exists() and not force:
        raise VolkitError(f"autograder: {out} exists; choose a new name or pass --force")
    with tempfile.TemporaryDirectory(prefix="volkit-autograder-") as tmp:
        src = Path(tmp)
        _copy_items(AUTOGRADER_ITEMS, root, src)
        marked = [p for p in src.rglob("*") if p.is_file() and p.suffix in (".py", ".glsl")
                  and re.search(r"^\s*(#|//) BEGIN SOLUTION\s*$", p.read_text(errors="replace"), re.MULTILINE)]
        if marked:  # AUTOGRADER_ITEMS holds no solutions; this guards against a change to it
            raise VolkitError(f"autograder: solution regions would be bundled: {', '.join(str(p.relative_to(src)) for p in marked[:5])}")
        for name, text in (("setup.sh", SETUP_SH), ("run_autograder", RUN_AUTOGRADER)):
            (src / name).write_text(text)
            (src / name).chmod(0o755)
        out.parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(out) as part:
            with zipfile.ZipFile(part, "w", compression=zipfile.ZIP_DEFLATED) as z:
                for p in sorted(src.rglob("*")):
                    if p.is_file():
                        info = zipfile.ZipInfo.from_file(p, p.relative_to(src).as_posix())
                        info.compress_type = zipfile.ZIP_DEFLATED
                        with open(p, "rb") as f:
                            z.writestr(info, f.read())
    return out
