"""Run a student's functions in a separate process with a time and a memory limit.

The tests (and the grader's scoring) stay in the trusted test process; only
the student's file is imported, in a *worker* process per exercise
(:mod:`volkit.course._worker`). Each call of a student function is a message
to the worker: the arguments are sent as plain data (volumes, transfer
functions and volkit's own stage functions by value or by name; any other
callable, such as a reference ``field`` the marcher must call, as a callback
into the test process), the result comes back as plain data and is decoded
with an unpickler that accepts numpy arrays and nothing else.

What a submission cannot do to the grader:

* loop forever: each call has a wall-clock limit (``time_limit``); on expiry
  the worker's process group is killed and the test fails with "time limit";
* allocate without bound: the worker's address space is capped
  (``RLIMIT_AS``), so huge allocations raise MemoryError there;
* flood the disk: no file it writes, its printed output included, may
  exceed 64 MiB (``RLIMIT_FSIZE``);
* crash the grader: a segfault, ``os._exit`` or ``sys.exit`` ends or
  interrupts only the worker; the test fails with what happened and the
  worker is restarted for the next test;
* tamper with the tests or the score: test modules, the reference
  implementations and the points table live in other processes; the worker
  runs in a copy of the submission folder, so the submission is never
  modified, even by the student's own code writing relative paths;
* step outside its folders, where the Linux kernel has Landlock (5.13 and
  later; :mod:`volkit.course._landlock`): before importing the student's file
  the worker confines itself for good, so it can write only beneath its copy
  of the submission and a scratch home, read only the Python installation,
  volkit and the system folders (not the course folder with its hidden tests
  and solutions), and, on newer kernels, open no TCP connection (ABI 4) and
  signal no process outside the sandbox (ABI 6). :attr:`Worker.confinement`
  says what is enforced; ``VOLKIT_LANDLOCK=0`` turns it off.

Residual risk, stated honestly: the worker runs under the grader's user id.
Without Landlock (an older or non-Linux kernel) a deliberately malicious
submission could write to that user's absolute paths or signal its
processes; with it, it can still read what the system folders hold, use
CPU up to the limits, and talk UDP. Run the grader in a throw-away container
(as Gradescope does) for complete isolation.
"""

from __future__ import annotations

import os
import select
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import weakref
from pathlib import Path

import numpy as np

from . import _codec
from .impl import ImplementationError

OUTPUT_LIMIT = 64 * 2**20  # bytes: the largest file the student's process may write (its printed output included)

#: ``(file name, confinement)`` of every worker started in this process (the grader's runner reports them).
CONFINEMENTS: list = []

__all__ = ["SandboxPool", "SandboxError", "SandboxTimeout", "SandboxCrash", "StudentError"]


class SandboxError(AssertionError):
    """The student's code could not be run to completion (reported as a test failure)."""


class SandboxTimeout(SandboxError):
    pass


class SandboxCrash(SandboxError):
    pass


class StudentError(Exception):
    """An exception raised inside the student's code, re-raised in the test process.

    ``type_name`` is the original exception class name; the tests can check
    for ``NotImplementedError`` through :func:`is_not_implemented`.
    """

    def __init__(self, type_name: str, message: str, where: str = "", tb: str = ""):
        self.type_name, self.message, self.where, self.tb = type_name, message, where, tb
        super().__init__(f"{type_name}: {message}{where}")


class StudentNotImplementedError(StudentError, NotImplementedError):
    pass


def _volkit_path() -> str:
    return str(Path(__file__).resolve().parents[2])


def _limits(memory_mb: int, cpu_s: int):
    def apply():  # runs in the child between fork and exec
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_s, cpu_s + 5))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        resource.setrlimit(resource.RLIMIT_FSIZE, (OUTPUT_LIMIT, OUTPUT_LIMIT))  # no file (or output log) beyond this
        try:  # die with the test process (Linux prctl PR_SET_PDEATHSIG)
            import ctypes

            ctypes.CDLL(None).prctl(1, signal.SIGKILL)
        except Exception:  # pragma: no cover - non-Linux
            pass

    return apply


class Proxy:
    """A student function living in a worker; calling it runs it there."""

    def __init__(self, worker: "Worker", name: str):
        self._worker, self.__name__ = worker, name
        self.__qualname__ = name

    def __call__(self, *args, **kwargs):
        return self._worker.call(self.__name__, args, kwargs)

    def __repr__(self):
        return f"<sandboxed {self._worker.filename}:{self.__name__}>"


class Worker:
    """One student file imported in a resource-limited process (restarted after a crash or timeout)."""

    def __init__(self, pool: "SandboxPool", name: str, path: Path):
        self.pool, self.name, self.path = pool, name, path
        self.filename = path.name
        self.proc = None
        self._volumes = weakref.WeakKeyDictionary()
        self._import_error = None
        #: What the worker's Landlock confinement enforces: ``{"abi", "fs", "net", "signals"}`` (after it started).
        self.confinement = None

    # ---------------------------------------------------------------- process
    def _start(self):
        r_child, w_parent = os.pipe()
        r_parent, w_child = os.pipe()
        self._log = self.pool.workdir / f"{self.name}.log"
        log = open(self._log, "ab")
        env = {k: v for k, v in os.environ.items() if not k.startswith(("VOLKIT_IMPL", "PYTEST", "VOLKIT_GRADE"))}
        scratch = self.pool.scratch
        env.update(PYTHONPATH=_volkit_path(), OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1",
                   MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1", VOLKIT_SANDBOXED="1",
                   HOME=str(scratch), TMPDIR=str(scratch / "tmp"), MPLCONFIGDIR=str(scratch / "matplotlib"),
                   XDG_CACHE_HOME=str(scratch / "cache"),
                   VOLKIT_SANDBOX_WRITABLE=os.pathsep.join([str(self.path.parent), str(scratch)]))
        cpu = int(max(10, 4 * self.pool.time_limit * 10))
        try:
            self.proc = subprocess.Popen(
                [sys.executable, "-u", "-m", "volkit.course._worker", str(r_child), str(w_child), str(self.path)],
                stdin=subprocess.DEVNULL, stdout=log, stderr=log, pass_fds=(r_child, w_child), cwd=self.pool.workdir / "submission",
                env=env, start_new_session=True, preexec_fn=_limits(self.pool.memory_mb, cpu))
        finally:
            os.close(r_child)
            os.close(w_child)
            log.close()
        self._r, self._w = r_parent, w_parent
        self._volumes = weakref.WeakKeyDictionary()
        try:
            kind, payload = self._recv(self.pool.import_limit, "importing the file")
            if kind == "ready" and isinstance(payload, dict):
                self.confinement = payload
                CONFINEMENTS.append((self.filename, dict(payload)))
        except SandboxError as exc:  # a hang or crash at import happens every time: remember it, fail fast
            self._import_error = str(exc)
            raise ImplementationError(self._import_error) from None
        if kind == "import_error":
            self._import_error = payload if payload.startswith(self.filename) else f"{self.filename}: {payload}"
            self._kill()
            raise ImplementationError(self._import_error)
        self._import_error = None

    def _kill(self):
        if self.proc is None:
            return
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            self.proc.wait(timeout=5)
        except subprocess.TimeoutExpired:  # pragma: no cover
            pass
        for fd in (self._r, self._w):
            try:
                os.close(fd)
            except OSError:
                pass
        self.proc = None

    def close(self):
        if self.proc is not None:
            try:
                _codec.send(self._w, ("exit",))
            except OSError:
                pass
            self._kill()

    def _output_tail(self, n=1500) -> str:
        try:
            data = self._log.read_bytes()[-n:].decode("utf-8", "replace").strip()
        except OSError:
            return ""
        return f"\nlast output of your code:\n{data}" if data else ""

    def _recv(self, limit, what):
        deadline = time.monotonic() + limit

        def wait():
            left = deadline - time.monotonic()
            if left <= 0 or not select.select([self._r], [], [], left)[0]:
                self._kill()
                raise SandboxTimeout(f"{self.filename}: time limit: {what} did not finish within {limit:g} s "
                                     "(an infinite loop, or far too slow?)" + self._output_tail())

        try:
            return _codec.recv(self._r, safe=True, wait=wait)
        except EOFError:
            code = self.proc.wait(timeout=5) if self.proc else None
            self.proc = None
            if code is not None and code < 0:
                how = f"was killed by signal {signal.Signals(-code).name}"
                if -code == signal.SIGXCPU:
                    how += " (CPU time limit)"
                elif -code == signal.SIGXFSZ:
                    how += f" (it wrote more than {OUTPUT_LIMIT >> 20} MiB: output or a file)"
            else:
                how = f"exited with status {code}"
            for fd in (self._r, self._w):
                try:
                    os.close(fd)
                except OSError:
                    pass
            raise SandboxCrash(f"{self.filename}: the process running your code {how} while {what} "
                               "(os._exit, a crash, or the memory limit?)" + self._output_tail()) from None
        except _codec.ProtocolError as exc:
            self._kill()
            raise SandboxCrash(f"{self.filename}: the process running your code sent an invalid message ({exc})") from None

    def ensure(self):
        if self._import_error is not None:  # the file does not change: report the same error again
            raise ImplementationError(self._import_error)
        if self.proc is None:
            self._start()

    # ---------------------------------------------------------------- calls
    def attribute(self, attr):
        self.ensure()
        _codec.send(self._w, ("attr", attr))
        kind, payload = self._recv(self.pool.import_limit, f"looking up {attr}")
        if kind == "attr_callable":
            return Proxy(self, attr)
        if kind == "attr_value":
            return self._dec(payload)
        if kind == "attr_missing":
            raise ImplementationError(f"{self.filename} has no function {attr!r} (was it renamed? the tests call {attr}; "
                                      f"functions found: {', '.join(payload) or 'none'})")
        raise ImplementationError(f"{self.filename}: {attr} cannot be sent to the tests ({payload})")

    def call(self, name, args, kwargs):
        self.ensure()
        handles = {}
        what = f"running {name}()"
        deadline = time.monotonic() + self.pool.time_limit
        try:
            _codec.send(self._w, ("call", name, self._enc(args, handles), self._enc(kwargs, handles)))
        except (BrokenPipeError, OSError):
            self._kill()
            raise SandboxCrash(f"{self.filename}: the process running your code is gone" + self._output_tail()) from None
        while True:
            kind, *rest = self._recv(max(deadline - time.monotonic(), 0.0), what)
            if kind == "return":
                for h, state in (rest[1] if len(rest) > 1 else []):
                    gen = handles.get(h)
                    if isinstance(gen, np.random.Generator):
                        try:
                            gen.bit_generator.state = self._dec(state)
                        except (TypeError, ValueError, KeyError):
                            raise SandboxCrash(f"{self.filename}: the random generator came back in an invalid state") from None
                return self._dec(rest[0])
            if kind == "raise":
                type_name, message, where, tb = rest
                if type_name == "NotImplementedError":
                    raise StudentNotImplementedError(type_name, message)
                raise StudentError(type_name, message, where, tb)
            if kind == "callback":
                handle, cargs, ckwargs = rest
                try:
                    out = handles[handle](*self._dec(cargs), **self._dec(ckwargs))
                    reply = ("cb_result", self._enc(out, handles))
                except Exception as exc:  # noqa: BLE001 - report to the student's code
                    reply = ("cb_error", f"{type(exc).__name__}: {exc}")
                _codec.send(self._w, reply)
                continue
            self._kill()
            raise SandboxCrash(f"{self.filename}: unexpected message {kind!r} from the worker")

    # ---------------------------------------------------------------- encoding
    def _enc(self, x, handles, depth=0):
        from .. import _render
        from .._transfer import TransferFunction
        from .._volume import Volume

        if depth > 20:
            raise TypeError("argument nested too deeply")
        if x is None or isinstance(x, (bool, int, float, str, bytes, np.ndarray, np.generic)):
            return x
        if isinstance(x, tuple):
            return {"k": "tuple", "v": [self._enc(v, handles, depth + 1) for v in x]}
        if isinstance(x, list):
            return {"k": "list", "v": [self._enc(v, handles, depth + 1) for v in x]}
        if isinstance(x, dict):
            return {"k": "dict", "v": [(self._enc(a, handles, depth + 1), self._enc(b, handles, depth + 1)) for a, b in x.items()]}
        if isinstance(x, Volume):
            token = self._volumes.get(x)
            first = token is None
            if first:
                self.pool.counter += 1
                token = self._volumes[x] = self.pool.counter
            return {"k": "volume", "id": token, "data": np.asarray(x.data) if first else None,
                    "spacing": x.spacing, "origin": x.origin, "name": x.name}
        if isinstance(x, TransferFunction):
            if x.points is not None:
                v, s, e = x.points
                return {"k": "tf_points", "values": v, "sigma_t": s, "emission": e, "name": x.name}
            return {"k": "tf_callback", "handle": self._handle(x, handles), "domain": x.domain, "name": x.name}
        if isinstance(x, _render.Scene):
            cam = x.camera
            return {"k": "scene", "volume": self._enc(x.volume, handles, depth + 1), "transfer": self._enc(x.transfer, handles, depth + 1),
                    "camera": {"k": "dict", "v": [("eye", cam.eye), ("target", cam.target), ("up", cam.up), ("fov", cam.fov),
                                                  ("projection", cam.projection), ("ortho_height", cam.ortho_height)]},
                    "background": self._enc(tuple(x.background), handles), "name": x.name}
        if isinstance(x, np.random.Generator):
            # By state: the worker draws from an identical generator, and its final state is copied back.
            h = self._handle(x, handles)
            return {"k": "generator", "handle": h, "state": self._enc(x.bit_generator.state, handles, depth + 1)}
        if isinstance(x, Proxy):
            if x._worker is self:
                return {"k": "own", "name": x.__name__}
            return {"k": "callback", "handle": self._handle(x, handles)}
        if callable(x):
            mod, qual = getattr(x, "__module__", "") or "", getattr(x, "__qualname__", "") or ""
            if mod == _render.__name__ and qual == "_stages.<locals>.field" and x.__closure__:
                import inspect

                nl = inspect.getclosurevars(x).nonlocals
                if all(k in nl for k in ("volume", "transfer", "reconstruct", "classify")):
                    return {"k": "field", **{k: self._enc(nl[k], handles, depth + 1) for k in ("volume", "transfer", "reconstruct", "classify")}}
            if mod.startswith("volkit.") and not mod.startswith("volkit.course") and "<" not in qual:
                import importlib

                try:
                    obj = importlib.import_module(mod)
                    for part in qual.split("."):
                        obj = getattr(obj, part)
                except (ImportError, AttributeError):
                    obj = None
                if obj is x:
                    return {"k": "ref", "module": mod, "name": qual}
            return {"k": "callback", "handle": self._handle(x, handles)}
        raise TypeError(f"cannot send an argument of type {type(x).__name__} to the sandbox")

    @staticmethod
    def _handle(fn, handles):
        h = len(handles) + 1
        handles[h] = fn
        return h

    def _dec(self, x):
        from ..march import MarchResult

        if isinstance(x, dict) and "k" in x:
            k = x["k"]
            if k == "tuple":
                return tuple(self._dec(v) for v in x["v"])
            if k == "list":
                return [self._dec(v) for v in x["v"]]
            if k == "dict":
                return {self._dec(a): self._dec(b) for a, b in x["v"]}
            if k == "volume_data":
                from .._volume import Volume

                return Volume(x["data"], x["spacing"], x["origin"], str(x["name"]))
            if k == "marchresult":
                v = {f: self._dec(val) for f, val in x["v"].items()}
                return MarchResult(**v)
            raise SandboxCrash(f"{self.filename}: unknown value tag {k!r} from the worker")
        return x


class SandboxPool:
    """Workers for the exercises of one submission, sharing a private copy of the submission folder.

    Parameters
    ----------
    time_limit : float
        Seconds of wall time per call of a student function.
    memory_mb : int
        Address-space limit of each worker, MiB (numpy and volkit need about 300).
    import_limit : float
        Seconds allowed for importing the student's file.
    """

    def __init__(self, time_limit: float = 30.0, memory_mb: int = 2048, import_limit: float | None = None):
        self.time_limit = float(time_limit)
        self.memory_mb = int(memory_mb)
        self.import_limit = float(import_limit if import_limit is not None else max(5.0, time_limit))
        self.workdir = Path(tempfile.mkdtemp(prefix="volkit-sandbox-"))
        #: The workers' home and temp folder (matplotlib's and Mesa's caches), writable under Landlock.
        self.scratch = self.workdir / "home"
        (self.scratch / "tmp").mkdir(parents=True)
        self._copied = {}
        self._workers = {}
        self.counter = 0

    def _copy(self, folder: Path) -> Path:
        folder = folder.resolve()
        if folder not in self._copied:
            dst = self.workdir / "submission"
            if dst.exists():  # a second folder (rare): keep them apart
                dst = self.workdir / f"submission{len(self._copied)}"
            shutil.copytree(folder, dst, ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".git"), symlinks=True)
            self._copied[folder] = dst
        return self._copied[folder]

    def proxy(self, name: str, path: Path) -> Worker:
        path = Path(path).resolve()
        if path not in self._workers:
            copy = self._copy(path.parent) / path.name
            (self.workdir / "submission").mkdir(exist_ok=True)
            self._workers[path] = Worker(self, name, copy)
        return self._workers[path]

    def close(self):
        for w in self._workers.values():
            w.close()
        self._workers.clear()
        shutil.rmtree(self.workdir, ignore_errors=True)
