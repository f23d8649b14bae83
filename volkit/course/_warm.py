"""The grader's bytecode warm-up, run as a script before any student code: ``python -I -B _warm.py VOLKIT_PARENT PREFIX``.

It fills ``PREFIX`` (a ``pycache_prefix`` tree) with the bytecode of what the workers and the test runners import.
The standard library and the installed packages (numpy, scipy, pytest) are imported first without the prefix, from
the bytecode their installation compiled (what the grader's own process runs), and their ``.pyc`` files are copied
into the prefix when they match their sources, else compiled there. volkit, which lives in the course folder, is
never read from the course's ``__pycache__`` (whose files the course hashing does not cover): it is compiled from its
sources into the prefix. Run as a script (not ``-m``), so that nothing of the course is imported before the prefix
is set.
"""

import importlib.util
import os
import py_compile
import shutil
import sys

#: Imported from the installation's bytecode and copied (the workers import numpy and, through volkit, scipy; the
#: test runners pytest).
INSTALLED = ("numpy", "scipy.special", "scipy.ndimage", "pytest", "_pytest.python", "_pytest.fixtures",
             "_pytest.assertion.rewrite", "_pytest.terminal", "_pytest.runner", "_pytest.main")
#: Compiled from the course's sources into the prefix.
COURSE = ("volkit", "volkit.course._worker", "volkit.course._landlock", "volkit.course._seccomp", "volkit.course.stages",
          "volkit.course.sandbox", "volkit.course.impl", "volkit.course.feedback")


def _valid(pyc: str, source: str) -> bool:
    """Whether ``pyc`` is this interpreter's bytecode of ``source`` as it is now (timestamp header: magic, flags,
    mtime, size; a hash-based one is checked by the interpreter itself when loaded)."""
    try:
        with open(pyc, "rb") as f:
            head = f.read(16)
        st = os.stat(source)
    except OSError:
        return False
    if len(head) < 16 or head[:4] != importlib.util.MAGIC_NUMBER:
        return False
    if int.from_bytes(head[4:8], "little") & 1:
        return True
    return (int.from_bytes(head[8:12], "little") == int(st.st_mtime) & 0xFFFFFFFF
            and int.from_bytes(head[12:16], "little") == st.st_size & 0xFFFFFFFF)


def main(parent: str, prefix: str) -> int:
    course = os.path.realpath(parent) + os.sep
    for name in INSTALLED:
        try:
            importlib.import_module(name)
        except ImportError:
            pass
    sys.pycache_prefix = prefix
    for mod in list(sys.modules.values()):
        source = getattr(mod, "__file__", None)
        if not source or not source.endswith(".py"):
            continue
        dest = importlib.util.cache_from_source(source)  # under the prefix now
        sys.pycache_prefix = None
        installed = importlib.util.cache_from_source(source)
        sys.pycache_prefix = prefix
        try:
            os.makedirs(os.path.dirname(dest), exist_ok=True)
            if not os.path.realpath(source).startswith(course) and _valid(installed, source):
                shutil.copyfile(installed, dest)  # a package installed in the course folder is compiled instead
            else:
                py_compile.compile(source, cfile=dest, doraise=True)
        except (OSError, py_compile.PyCompileError):
            pass  # only slower: that module is compiled where it is imported
    sys.dont_write_bytecode = False  # the prefix only: -B kept the installation's own folders unwritten until now
    sys.path.insert(0, parent)
    for name in COURSE:
        try:
            importlib.import_module(name)
        except ImportError:
            pass
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
