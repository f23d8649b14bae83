"""Load the implementation of an exercise that the tests should exercise.

The exercise tests never import ``solutions/`` or ``exercises/`` directly;
they ask the ``load_impl`` fixture (``tests/conftest.py``) for a module by
exercise name::

    def test_linear_field(load_impl):
        mod = load_impl("ex01_trilinear")
        values = mod.trilinear(volume, points)

Which folder the module comes from is chosen by ``pytest --impl`` or the
environment variable ``VOLKIT_IMPL``:

``solutions`` (default where it exists)
    the instructor's reference solutions (``solutions/`` at the repository root);
``exercises`` (default in the student pack, which has no ``solutions/``)
    the generated student stubs (every test must then fail with the stub's message);
any other value
    a path to a folder holding ``exNN_<topic>.py`` files (a student's submission).

With ``--sandbox`` (what ``volkit grade`` uses) the module is not imported
into the test process at all: every function call is forwarded to a
separate, resource-limited worker process (:mod:`volkit.course.sandbox`).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import sys
from pathlib import Path

__all__ = ["ImplementationError", "Impl", "resolve_root", "load", "repo_root", "GLSL_STUB", "glsl_snippet"]

# A GLSL stub cannot raise, so the generated stub carries this directive instead (volkit.course.generate).
GLSL_STUB = re.compile(r"^\s*#error\s+(Exercise .*not implemented.*)$", re.MULTILINE)


def glsl_snippet(source: str) -> str:
    """A GLSL exercise's snippet, or the generated stub's own "not implemented" error.

    Python stubs raise NotImplementedError themselves; a GLSL stub cannot, so it is relayed
    here, the one place for both the grader's process and the sandboxed worker.

    Parameters
    ----------
    source : str
        The text of a ``.glsl`` exercise file.

    Returns
    -------
    str
        ``source`` unchanged when it is no longer the stub.

    Raises
    ------
    NotImplementedError
        With the stub's message (exercise, function, file, lesson) when the ``#error`` line is still there.
    """
    m = GLSL_STUB.search(source)
    if m:
        raise NotImplementedError(m.group(1).strip())
    return source


class ImplementationError(AssertionError):
    """The implementation under test cannot be used (missing file, syntax error, missing function).

    A subclass of AssertionError so pytest reports it as a plain test failure
    with this message (no traceback into volkit).
    """


def repo_root() -> Path:
    """The folder holding ``solutions/``, ``exercises/`` and ``tests/`` (the repository or the student pack).

    Returns
    -------
    Path
        ``$VOLKIT_COURSE_ROOT`` when set; else the working folder or the nearest folder above this file that holds
        ``exercises/`` and ``tests/``; else the folder above the ``volkit`` package.
    """
    env = os.environ.get("VOLKIT_COURSE_ROOT")
    if env:
        return Path(env).resolve()
    here = Path(__file__).resolve()
    for parent in [Path.cwd().resolve(), *here.parents]:
        if (parent / "exercises").is_dir() and (parent / "tests").is_dir():
            return parent
    return here.parents[2]


def resolve_root(impl: str | None) -> Path:
    """The folder of the implementation named by ``--impl`` / ``VOLKIT_IMPL`` (default ``solutions``).

    Parameters
    ----------
    impl : str or None
        ``"solutions"``, ``"exercises"`` (folders of :func:`repo_root`) or a folder path; None reads
        ``VOLKIT_IMPL``, and without it picks ``solutions`` where it exists (the repository), else ``exercises``
        (the student pack).

    Returns
    -------
    Path
        The absolute folder (it need not exist; :func:`load` says so).
    """
    impl = impl or os.environ.get("VOLKIT_IMPL")
    if not impl:  # the repository tests solutions/; the student pack (no solutions/) tests exercises/
        impl = "solutions" if (repo_root() / "solutions").is_dir() else "exercises"
    if impl in ("solutions", "exercises"):
        return repo_root() / impl
    return Path(impl).expanduser().resolve()


def _find_file(root: Path, name: str) -> Path:
    for ext in (".py", ".glsl"):
        p = root / f"{name}{ext}"
        if p.is_file():
            return p
    present = sorted(p.name for p in root.glob("ex*")) if root.is_dir() else []
    hint = f"; files present: {', '.join(present)}" if present else (f"; the folder {root} does not exist" if not root.is_dir() else "")
    raise ImplementationError(f"{name}: the file {name}.py (or .glsl) is missing from {root}{hint}")


class Impl:
    """An exercise implementation: attribute access yields its functions, with clear errors.

    ``impl.source`` is the text of the file; for a GLSL exercise ``impl.glsl``
    is the shader snippet (raising the stub's NotImplementedError if it is
    still the stub).
    """

    def __init__(self, name: str, path: Path, module=None, proxy=None):
        self._name, self._path, self._module, self._proxy = name, path, module, proxy

    @property
    def path(self) -> Path:
        return self._path

    @property
    def source(self) -> str:
        return self._path.read_text()

    @property
    def glsl(self) -> str:
        return glsl_snippet(self.source)

    def gpu_render(self, scene, width, height, slot="composite", **kwargs):
        """Render ``scene`` on the GPU with this GLSL exercise in shader slot ``slot``.

        Sandboxed, the shader is compiled and run in the worker process, so a shader that hangs or
        crashes the driver only takes the worker down.

        Parameters
        ----------
        scene : volkit.Scene
            The scene to render.
        width, height : int
            Image size in pixels.
        slot : str
            The shader slot the exercise fills (default ``"composite"``).
        **kwargs
            Further arguments of :func:`volkit.gpu.render` (step, march, ...).

        Returns
        -------
        dict
            ``radiance`` (H, W, 3), ``transmittance``, ``samples`` and ``depth`` (H, W) arrays of the render.
        """
        if self._proxy is not None:
            return self._proxy.attribute("gpu_render")(scene, width, height, slot, kwargs)
        from .. import gpu

        img = gpu.render(scene, width, height, slots={slot: self.glsl}, **kwargs)
        return {"radiance": img.radiance, "transmittance": img.transmittance, "samples": img.samples, "depth": img.depth}

    def __getattr__(self, attr):
        if attr.startswith("_"):
            raise AttributeError(attr)
        if self._proxy is not None:
            return self._proxy.attribute(attr)
        try:
            return getattr(self._module, attr)
        except AttributeError:
            names = sorted(n for n, v in vars(self._module).items() if callable(v) and not n.startswith("_"))
            raise ImplementationError(
                f"{self._path.name} has no function {attr!r} (was it renamed? the tests call {attr}; "
                f"functions found: {', '.join(names) or 'none'})"
            ) from None

    def __repr__(self) -> str:
        mode = "sandboxed" if self._proxy is not None else "in-process"
        return f"<exercise {self._name} from {self._path} ({mode})>"


_CACHE: dict = {}


def import_file(path: Path, name: str):
    """Import a Python file as a fresh module with a name unique to its path (no clash between folders).

    Parameters
    ----------
    path : Path
        The ``.py`` file.
    name : str
        The exercise name, part of the module's name ``volkit_impl_<hash of path>_<name>``.

    Returns
    -------
    module
        The executed module (registered in ``sys.modules``; removed again when importing fails).

    Raises
    ------
    ImplementationError
        When the file does not compile (with the line).
    """
    tag = hashlib.sha1(str(path).encode()).hexdigest()[:10]
    modname = f"volkit_impl_{tag}_{name}"
    spec = importlib.util.spec_from_file_location(modname, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[modname] = module
    try:
        spec.loader.exec_module(module)
    except SyntaxError as exc:
        sys.modules.pop(modname, None)
        raise ImplementationError(f"{path.name} does not compile: {exc.msg} (line {exc.lineno}): {(exc.text or '').strip()}") from None
    except BaseException:
        sys.modules.pop(modname, None)
        raise
    return module


def load(name: str, impl: str | None = None, sandbox=None) -> Impl:
    """Load exercise ``name`` (e.g. ``"ex01_trilinear"``) from the implementation ``impl``.

    Parameters
    ----------
    name : str
        The exercise, ``exNN_<topic>``; its ``.py`` or ``.glsl`` file is looked up.
    impl : str, optional
        Which implementation (:func:`resolve_root`; default ``VOLKIT_IMPL`` or ``solutions``).
    sandbox : volkit.course.sandbox.SandboxPool, optional
        None: import in this process; a pool: run the file in its resource-limited worker.

    Returns
    -------
    Impl
        The implementation (cached per file and sandbox); attribute access gives its functions.

    Raises
    ------
    ImplementationError
        When the file is missing (naming the files present) or does not compile.
    """
    root = resolve_root(impl)
    path = _find_file(root, name)
    key = (str(path), id(sandbox))
    if key in _CACHE:
        return _CACHE[key]
    if sandbox is not None:
        result = Impl(name, path, proxy=sandbox.proxy(name, path))
    elif path.suffix == ".glsl":
        result = Impl(name, path)
    else:
        result = Impl(name, path, module=import_file(path, name))
    _CACHE[key] = result
    return result
