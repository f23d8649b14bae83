"""``volkit release OUT``: build the student pack.

The pack holds what a student needs and nothing of the solutions:

* ``exercises/`` (the generated stubs), ``lessons/``, ``docs/course_map.md``;
* the public tests: ``tests/conftest.py`` and ``tests/exercises/``;
* the volkit library (``volkit/``, with ``pyproject.toml``, ``Makefile`` and
  ``README.md``) so ``make demo``, ``pytest tests/exercises`` and
  ``volkit grade exercises`` work;
* ``STUDENT.md``, how to work on and check the exercises.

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

STUDENT_MD = """# volkit: the student pack

Set up once (a virtual environment with volkit and the test tools):

    make install-test        # or: python3 -m venv .venv && .venv/bin/pip install -e '.[test]'

Read the lesson named at the top of each exercise (`lessons/NN_topic.py`; run one with
`volkit lesson N`, or open it as a notebook with `jupytext --to ipynb lessons/NN_topic.py`).

Write your code in `exercises/exNN_topic.py` where it raises `NotImplementedError`
(in `exercises/ex06_composite.glsl`, where the `#error` line is). Keep the function
names and signatures: the tests plug your functions into the real renderer.

Check your work:

    python -m pytest tests/exercises            # all public tests, your exercises/
    python -m pytest tests/exercises/test_ex04_march.py -x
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
    """What of the solutions or hidden tests made it into ``pack`` (empty when nothing did)."""
    pack = Path(pack)
    root = Path(root) if root else repo_root()
    blocks, lines = _region_texts(root / "solutions")
    hidden = _hidden_names(root / "tests" / "hidden")
    public = set()
    for p in (root / "tests" / "exercises").glob("test_*.py"):
        public |= {n.name for n in ast.walk(ast.parse(p.read_text())) if isinstance(n, ast.FunctionDef)}
    hidden -= public  # a hidden test may share a name with a public one; only its own names are secrets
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
        for name in hidden:
            if re.search(rf"\b{re.escape(name)}\b", text):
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
    """Build the student pack in ``out`` (a new or empty folder; ``force`` replaces an existing one)."""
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


SETUP_SH = """#!/usr/bin/env bash
# Gradescope runs this once when it builds the autograder image.
set -euo pipefail
apt-get update -qq && apt-get install -y -qq python3 python3-pip python3-venv libegl1 libgl1 libosmesa6 > /dev/null || true
cd /autograder/source
python3 -m pip install -q -e '.[test]'
"""

RUN_AUTOGRADER = """#!/usr/bin/env bash
# Gradescope runs this for every submission; the score file is results/results.json.
cd /autograder/source
mkdir -p /autograder/results
python3 -m volkit.cli grade /autograder/submission --out /autograder/results/volkit \\
    --results /autograder/results/results.json --quiet
"""


def _copy_items(items, root: Path, dst: Path):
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
    """Build the Gradescope autograder bundle in ``out``: ``setup.sh``, ``run_autograder`` and the sources they use.

    Zip the folder's contents and upload them as the assignment's autograder.
    It holds the hidden tests (it never reaches students) but no solutions.
    """
    root = Path(root).resolve() if root else repo_root()
    out = Path(out).resolve()
    if out.exists() and any(out.iterdir()) and not force:
        raise VolkitError(f"autograder: {out} exists and is not empty; choose a new folder or pass --force")
    if out.exists():
        shutil.rmtree(out)
    src = out / "source"
    _copy_items(AUTOGRADER_ITEMS, root, src)
    marked = [p for p in src.rglob("*") if p.is_file() and p.suffix in (".py", ".glsl")
              and re.search(r"^\s*(#|//) BEGIN SOLUTION\s*$", p.read_text(errors="replace"), re.MULTILINE)]
    if marked:  # AUTOGRADER_ITEMS holds no solutions; this guards against a change to it
        shutil.rmtree(out)
        raise VolkitError(f"autograder: solution regions would be bundled: {', '.join(str(p) for p in marked[:5])}")
    for name, text in (("setup.sh", SETUP_SH), ("run_autograder", RUN_AUTOGRADER)):
        path = out / name
        path.write_text(text)
        path.chmod(0o755)
    shutil.copy2(out / "run_autograder", src / "run_autograder")
    return out
