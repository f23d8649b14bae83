"""Run a student's functions in a separate process with a time and a memory limit.

The tests (and the grader's scoring) stay in the trusted test process; only
the student's file is imported, in a *worker* process per exercise
(:mod:`volkit.course._worker`). Each call of a student function is a message
to the worker: the arguments are sent as plain data (volumes, transfer
functions and volkit's own stage functions by value or by name; any other
callable, such as a reference ``field`` the marcher must call, as a callback
into the test process), the result comes back as plain data and is decoded
with an unpickler that accepts numpy arrays and nothing else.

Threat model: the submission is hostile and knows this code; the grader may
run as root (as in Gradescope's containers) on a kernel it does not choose,
possibly without Landlock. No single layer carries the claim; each is tested
on its own by an attack that must fail (``tests/test_course_attacks.py``).

Before any student code runs
    The worker is started in isolated mode (``python -I``: no ``PYTHON*``
    variables, no user site, neither the script's nor the working folder on
    ``sys.path``); volkit comes from the folder the grader names
    (:func:`worker_command`), bytecode from a cache outside the course
    (``-X pycache_prefix``; filled before any student code runs by
    :mod:`volkit.course._warm`: the installation's own bytecode, volkit compiled
    from its sources, never the course's ``__pycache__``; the workers only read
    it). Its working folder is fresh and private and holds
    only the exercise's file, so a ``volkit/`` package, ``sitecustomize.py``,
    ``conftest.py``, ``pytest.ini`` or ``.pth`` file in the submission is never
    seen. Its environment is built from scratch (:func:`worker_env`): no grader
    variable, no key, no path to the results; its descriptors are its two pipes
    and its log.
Landlock (Linux 5.13+, :mod:`volkit.course._landlock`)
    writes only beneath its folder, reads only the runtime, volkit and system
    folders (not the course with its hidden tests and solutions), and on newer
    kernels opens no TCP connection (ABI 4) and signals no process outside
    (ABI 6). Without it the grader refuses to grade unless told
    ``--allow-unconfined``, and the worker refuses on its own when the grader
    asked for it (``VOLKIT_SANDBOX_REQUIRE``) and it could not be set up. A private user id (below) is
    the other filesystem barrier: with it, grading goes on without Landlock.
An unprivileged user id (grader running as root, :class:`Identity`)
    each worker gets a private user and group id (``setgroups`` to none but the
    GPU render nodes' groups) before exec: it cannot read the course's hidden
    tests, solutions, history or outputs (the grader closes them to other users
    while grading, ``grade.course_kept_private``), cannot write the course,
    cannot read the runner's memory (the HMAC key) nor signal it.
    ``RLIMIT_NPROC`` caps its processes; on kill, everything its user id owns is
    killed at once (``kill(-1)``), ``setsid`` children included.
Seccomp (:mod:`volkit.course._seccomp`, no root needed)
    no ``socket()`` at all (no TCP, UDP, DNS, raw, netlink), no ``ptrace`` or
    ``process_vm_readv``, no io_uring, keyring or bpf.
A network namespace (grader running as root)
    the worker's own, with no interface up: no route out even if a socket
    were opened.
Limits
    address space (``RLIMIT_AS``), file size and printed output (64 MiB,
    ``RLIMIT_FSIZE``), CPU time per request (:class:`Clock`: the worker's CPU
    time, so load and the test process's own callbacks are not charged; a
    wall-clock backstop stops sleeping code; the first timeout stops the
    exercise), no core files; the worker dies with the test process
    (``PR_SET_PDEATHSIG``), and the test process is a child subreaper that
    reaps whatever a worker left behind.
The grader around it (:mod:`volkit.course.grade`)
    scores from results signed with a key the worker never holds (the runner is
    not dumpable, so even a process of its user id cannot read the key from its
    memory), in a private temporary folder per grading; it hashes the course
    files (tests, conftest, pytest's configuration, solutions, volkit) around
    each exercise and refuses to go on when they change.
Fair play (not security)
    in the worker of exercise NN the volkit reference it re-implements
    (:data:`REIMPLEMENTED`) raises "Exercise NN: re-implement X, don't call
    volkit's X" while the student's code runs; a determined student can still
    reach the original (it is in the process), which a similarity check must
    catch.

What remains, stated honestly: where the grader is *not* root and the kernel
has no Landlock (refused unless ``--allow-unconfined``), the worker runs under
the grader's own user id, so it can read and write what that user can and
signal its processes (only seccomp, the limits and the hashing stand); orphans
that clear their environment can then escape the reaper. With every layer, the
worker can still read the system folders, use the CPU up to its limits and
keep the children it started running until the worker is stopped; a kernel
bug is out of scope. Grade in a throw-away container all the same.
"""

from __future__ import annotations

import dataclasses
import os
import re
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

_LIVE: set = set()  # pids of the workers of every pool in this process (spared when orphans are reaped)

#: ``(file name, confinement)`` of every worker started in this process (the grader's runner reports them).
CONFINEMENTS: list = []

__all__ = ["SandboxPool", "SandboxError", "SandboxTimeout", "SandboxCrash", "StudentError"]


#: The volkit reference each exercise re-implements (by the ``exNN`` of its file name). In that exercise's worker
#: a call of one of them from the student's code raises "Exercise NN: re-implement X, don't call volkit's X";
#: the tests (another process) and volkit's own code in the worker keep the real ones. One line per exercise.
REIMPLEMENTED = {
    "01": ("volkit.reconstruct.trilinear",),
    "02": ("volkit.classify.post",),
    "03": ("volkit.march.intersect_box",),
    "04": ("volkit.march.front_to_back",),
    "05": ("volkit.march.front_to_back",),
    "07": ("volkit.acquire.ct.ramp_filter",),
    "08": ("volkit.grids.barycentric",),
    "09": ("volkit.filters.bilateral",),
    "10": ("volkit.light.shadow_transmittance",),
    "11": ("volkit.montecarlo.free_flight",),
    "12": ("volkit.iso.isosurface_hit",),
    "13": ("volkit.accel.dda",),
    "14": ("volkit.physical.planck",),
    "15": ("volkit.accel.stored_steps",),
    "16": ("volkit.acquire.pet.mlem_update",),
    "17": ("volkit.acquire.ultrasound.envelope",),
    "18": ("volkit.acquire.mri.density_compensation",),
    "19": ("volkit.acquire.ct.angle_weights",),
    "20": ("volkit.project.project",),
    "21": ("volkit.preintegrate.segment",),
    "22": ("volkit.surface.shade",),
    "23": ("volkit._transfer2d.lookup",),
    "24": ("volkit.slices.window_level", "volkit.filters.window_level", "volkit.filters.window_fraction"),
    "25": ("volkit._lights.smoothstep",),
    "26": ("volkit.post.reinhard", "volkit.post.srgb", "volkit.post.reinhard_srgb"),
    "27": ("volkit.shade.blinn_phong",),
    "28": ("volkit.iso_medium.composite_hit",),
    "29": ("volkit.preintegrate.lit_emission",),
}


def reimplemented(filename: str) -> tuple:
    """The dotted names of the references the exercise in ``filename`` (``exNN_*``) re-implements.

    Parameters
    ----------
    filename : str
        The student's file name, ``exNN_<topic>.py``.

    Returns
    -------
    tuple of str
        E.g. ``("volkit.reconstruct.trilinear",)``: in that exercise's worker these refuse to answer; empty for
        other names.
    """
    m = re.match(r"ex(\d\d)_", filename)
    return REIMPLEMENTED.get(m.group(1), ()) if m else ()


def disabled_layers() -> set:
    """Layers turned off for a test or an instructor's experiment: ``VOLKIT_SANDBOX_DISABLE=landlock,uid,...``.

    ``VOLKIT_LANDLOCK=0`` (older spelling) is the same as ``landlock`` in that list. A grading with Landlock off
    is refused unless the instructor allows it (``volkit grade --allow-unconfined``).

    Returns
    -------
    set of str
        The layer names turned off (``landlock``, ``uid``, ``seccomp``, ...); empty normally.
    """
    off = {w.strip() for w in os.environ.get("VOLKIT_SANDBOX_DISABLE", "").split(",") if w.strip()}
    if os.environ.get("VOLKIT_LANDLOCK") == "0":
        off.add("landlock")
    return off


def unconfined_reason() -> str:
    """Why the workers would have no filesystem barrier here ('' when they have one).

    Either layer is a barrier between the student's code and the course's hidden tests, solutions and the
    runner's key: Landlock, or (the grader running as root) a private unprivileged user id. Without both,
    only seccomp, the limits and the course hashing would stand, and grading is refused unless allowed.

    Returns
    -------
    str
        The reason in words (which layer is missing and why), or ``""``.
    """
    from . import _landlock

    if "landlock" in disabled_layers():
        landlock = "Landlock is turned off (VOLKIT_LANDLOCK=0 or VOLKIT_SANDBOX_DISABLE)"
    elif _landlock.abi_version() < 1:
        landlock = "this kernel has no Landlock (Linux 5.13 or later, with Landlock enabled, is needed)"
    else:
        return ""
    if Identity.choose(0).dropped:
        return ""
    return (f"{landlock} and the workers cannot run under a separate user id (the grader is not root, or the "
            "interpreter is not readable by other users: set VOLKIT_WORKER_PYTHON to one that is)")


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


def volkit_parent() -> str:
    """The folder holding the ``volkit`` package the grader runs (passed to the worker explicitly).

    Returns
    -------
    str
        The absolute path of the folder above ``volkit/``.
    """
    return str(Path(__file__).resolve().parents[2])


# The worker's bootstrap: volkit comes from the folder the grader names, never from the working directory or
# PYTHONPATH (``-I``: isolated mode, no user site, no PYTHON* variables, no script or working folder on sys.path).
_BOOT = ("import sys; sys.path.insert(0, sys.argv[1]); from volkit.course._worker import main; "
         "sys.exit(main(sys.argv[2:]))")

# Variables a worker keeps from the grader's environment: locale and the GPU drivers' settings, nothing else.
_ENV_KEEP = ("PATH", "LANG", "LANGUAGE", "TZ", "LD_LIBRARY_PATH", "PYOPENGL_PLATFORM")
_ENV_KEEP_PREFIX = ("LC_", "MESA_", "LIBGL_", "GALLIUM_", "LP_", "EGL_", "__EGL", "__GLX", "__GL_", "NVIDIA_", "CUDA_")


def worker_command(pycache: Path, rfd: int, wfd: int, path: Path) -> list:
    """The command line of a worker that imports ``path`` and talks over the pipe ends ``rfd``/``wfd``.

    Parameters
    ----------
    pycache : Path
        The bytecode cache of the worker (``-X pycache_prefix``).
    rfd, wfd : int
        The worker's ends of the request and reply pipes (inherited file descriptors).
    path : Path
        The student's file, in the worker's folder.

    Returns
    -------
    list of str
        ``[python, "-I", "-u", ...]``: isolated mode, so only the grader's volkit is importable.
    """
    return [worker_python(), "-I", "-u", "-X", f"pycache_prefix={pycache}", "-c", _BOOT, volkit_parent(),
            str(rfd), str(wfd), str(path)]


def scratch_file_name(scratch: Path) -> str:
    """The student's file in a worker's folder (the only ``ex*`` file there).

    Parameters
    ----------
    scratch : Path
        The worker's private folder (it holds the student's file, ``home/`` and ``tmp/``).

    Returns
    -------
    str
        Its name, or ``""`` when there is none.
    """
    return next((p.name for p in scratch.glob("ex*") if p.is_file()), "")


def worker_env(scratch: Path, pycache: Path, pycache_writable: bool) -> dict:
    """A worker's environment: a few of the grader's variables (never its keys or paths) and its own home.

    Parameters
    ----------
    scratch : Path
        The worker's private folder (it holds the student's file, ``home/`` and ``tmp/``).
    pycache : Path
        The worker's bytecode cache (readable; writable when ``pycache_writable``).
    pycache_writable : bool
        Whether the worker may write the cache (not when it is shared between gradings).

    Returns
    -------
    dict of str to str
        The environment: locale and GPU driver variables, one BLAS thread, ``HOME``/``TMPDIR`` in ``scratch``,
        the folders Landlock opens, and the policy (disabled layers, the references it re-implements).
    """
    env = {k: v for k, v in os.environ.items() if k in _ENV_KEEP or k.startswith(_ENV_KEEP_PREFIX)}
    env.update(OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", MPLBACKEND="Agg",
               VOLKIT_SANDBOXED="1", HOME=str(scratch / "home"), TMPDIR=str(scratch / "tmp"),
               MPLCONFIGDIR=str(scratch / "home" / "matplotlib"), XDG_CACHE_HOME=str(scratch / "home" / "cache"),
               USER="volkit-worker", LOGNAME="volkit-worker",
               VOLKIT_SANDBOX_WRITABLE=os.pathsep.join([str(scratch), *([str(pycache)] if pycache_writable else [])]),
               VOLKIT_SANDBOX_READABLE=str(pycache))
    off = disabled_layers()
    if "landlock" in off:
        env["VOLKIT_LANDLOCK"] = "0"
    if off:
        env["VOLKIT_SANDBOX_DISABLE"] = ",".join(sorted(off))
    try:  # the worker compares its own network namespace with this one
        env["VOLKIT_SANDBOX_PARENT_NETNS"] = str(os.stat("/proc/self/ns/net").st_ino)
    except OSError:
        pass
    names = reimplemented(scratch_file_name(scratch))
    if names:
        env["VOLKIT_SANDBOX_REIMPLEMENT"] = ",".join(names)
    env.setdefault("LP_NUM_THREADS", str(min(os.cpu_count() or 1, 8)))  # llvmpipe's threads count against NPROC_LIMIT
    if os.environ.get("VOLKIT_SANDBOX_REQUIRE") == "fs":  # the worker refuses without a filesystem barrier
        env.update(VOLKIT_SANDBOX_REQUIRE="fs", VOLKIT_SANDBOX_GRADER_UID=str(os.geteuid()))
    return env


NPROC_LIMIT = 64  # processes (threads included) a worker's private user id may have at once
_CLONE_NEWNET = 0x40000000
_PR_SET_PDEATHSIG, _PR_SET_CHILD_SUBREAPER = 1, 36
UID_BASE = 2**30  # private user ids: UID_BASE + 64 * (runner pid) + worker number; no account has them


def _libc():
    import ctypes

    return ctypes.CDLL(None, use_errno=True)


def worker_python() -> str:
    """The interpreter of the workers: ``VOLKIT_WORKER_PYTHON``, else the grader's own.

    Under a private user id it must be readable by everyone (``/usr``, a virtual environment in the course
    folder); an interpreter beneath a private home (``/root/.pyenv``) is not, and the workers then keep the
    grader's user id (the report says so).

    Returns
    -------
    str
        The interpreter's path.
    """
    return os.environ.get("VOLKIT_WORKER_PYTHON") or sys.executable


def _needed_by_worker() -> list:
    """Folders the worker must read: the interpreter's, the standard library, numpy's and volkit's."""
    paths = [os.path.realpath(worker_python()), os.path.dirname(os.path.realpath(worker_python())), volkit_parent()]
    if worker_python() == sys.executable:
        paths += [os.path.realpath(os.path.dirname(os.__file__)), os.path.dirname(os.path.realpath(np.__file__))]
    return paths


def _can_become(uid: int, gid: int) -> bool:
    """Whether a child switched to ``uid``/``gid`` could run a worker (a user namespace may not map the id, a
    private home may hide the interpreter)."""
    needed = _needed_by_worker()
    return _as_user(uid, gid, lambda: all(os.access(p, os.R_OK | os.X_OK) for p in needed))


def _as_user(uid: int, gid: int, action) -> bool:
    """Run ``action()`` in a forked child switched to ``uid``/``gid``; whether it returned true."""
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        try:
            os.setgroups([])
            os.setresgid(gid, gid, gid)
            os.setresuid(uid, uid, uid)
            os._exit(0 if action() else 1)
        except BaseException:
            os._exit(1)
    return os.waitpid(pid, 0)[1] == 0


def gpu_groups() -> list:
    """Groups owning the GPU render nodes that others cannot open (``/dev/dri/renderD*``): a worker keeps them.

    Returns
    -------
    list of int
        Sorted group ids (empty without such render nodes).
    """
    import glob

    groups = set()
    for node in glob.glob("/dev/dri/renderD*"):
        try:
            st = os.stat(node)
        except OSError:
            continue
        if st.st_mode & 0o006 != 0o006:
            groups.add(st.st_gid)
    return sorted(groups)


class Identity:
    """The user a worker runs as: a private, unprivileged user id when the grader is root, else the grader's own.

    ``private`` means no other process uses the id, so killing everything it owns kills exactly the worker and
    whatever it started (``setsid`` children included), and ``RLIMIT_NPROC`` caps exactly its processes. Set
    ``VOLKIT_WORKER_UID`` to choose a shared id instead (e.g. 65534, ``nobody``, where a user namespace maps no
    other); ``VOLKIT_SANDBOX_DISABLE=uid`` keeps the grader's id (tests of the other layers).
    """

    def __init__(self, uid=None, gid=None, private=False, groups=()):
        self.uid, self.gid, self.private, self.groups = uid, gid, private, list(groups)

    @property
    def dropped(self) -> bool:
        return self.uid is not None

    @classmethod
    def choose(cls, number: int) -> "Identity":
        """The identity of this pool's worker ``number``.

        Parameters
        ----------
        number : int
            The worker's number in its pool (one private user id per worker).

        Returns
        -------
        Identity
            A private user id where the grader is root and a child can use it, else ``VOLKIT_WORKER_UID`` or
            ``nobody`` (shared), else the grader's own (``dropped`` false).
        """
        if os.name != "posix" or os.geteuid() != 0 or "uid" in disabled_layers():
            return cls()
        chosen = os.environ.get("VOLKIT_WORKER_UID")
        if chosen:
            uid = int(chosen)
            return cls(uid, uid, False, gpu_groups()) if _can_become(uid, uid) else cls()
        uid = UID_BASE + 64 * (os.getpid() % 2**22) + number % 64
        if _can_become(uid, uid):
            return cls(uid, uid, True, gpu_groups())
        return cls(65534, 65534, False, gpu_groups()) if _can_become(65534, 65534) else cls()

    def give(self, *paths):
        """Hand ``paths`` (the worker's own folder and files) to this user.

        Parameters
        ----------
        *paths : Path
            Files and folders to ``chown`` (nothing happens when the grader's own id is kept).
        """
        if self.dropped:
            for p in paths:
                os.chown(p, self.uid, self.gid)


def _pre_exec(memory_mb: int, cpu_s: int, identity: Identity):
    def apply():  # runs in the child between fork and exec: nothing of the student's has run yet
        import resource

        resource.setrlimit(resource.RLIMIT_AS, (memory_mb * 2**20, memory_mb * 2**20))
        resource.setrlimit(resource.RLIMIT_CPU, (cpu_s, cpu_s + 5))
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        resource.setrlimit(resource.RLIMIT_FSIZE, (OUTPUT_LIMIT, OUTPUT_LIMIT))  # no file (or output log) beyond this
        try:
            libc = _libc()
        except OSError:  # pragma: no cover - no C library to call
            return
        if identity.dropped:
            if "netns" not in disabled_layers():
                libc.unshare(_CLONE_NEWNET)  # root only: a network namespace with no interface up (best effort)
            if identity.private:
                resource.setrlimit(resource.RLIMIT_NPROC, (NPROC_LIMIT, NPROC_LIMIT))
            os.setgroups(identity.groups)
            os.setresgid(identity.gid, identity.gid, identity.gid)
            os.setresuid(identity.uid, identity.uid, identity.uid)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)  # die with the test process (after the uid change, which clears it)

    return apply


def _kill_uid(uid: int):
    """SIGKILL every process of ``uid`` at once: ``kill(-1)`` from a child that became ``uid`` (it spares itself)."""
    _as_user(uid, uid, lambda: os.kill(-1, signal.SIGKILL))


def _children_of(pid: int) -> list:
    """``[(child pid, uid, session)]`` of ``pid``'s children (orphans of a worker come here: the runner is a
    subreaper)."""
    out = []
    for entry in os.listdir("/proc") if os.path.isdir("/proc") else []:
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat", "rb") as f:
                fields = f.read().rsplit(b")", 1)[1].split()
            if int(fields[1]) == pid:
                out.append((int(entry), os.stat(f"/proc/{entry}").st_uid, int(fields[3])))
        except (OSError, ValueError, IndexError):
            continue
    return out


def _reap_escaped(identity: Identity, keep: set, session: int | None = None):
    """Kill and reap what a worker left behind: its orphans (reparented to this subreaper), rounds until none.

    An orphan shows up here only once the kernel has reparented it, which a loaded machine can delay past the
    worker's own exit: the search ends after three empty scans 20 ms apart, not at the first. A child killed
    with the worker's process group before it left the worker's ``session`` is a zombie whose environment can no
    longer be read: the session tells it is the worker's.
    """
    empty = 0
    for _ in range(40):
        found = [pid for pid, uid, sid in _children_of(os.getpid())
                 if pid not in keep and ((session is not None and sid == session)
                                         or (uid == identity.uid if identity.dropped else _sandboxed(pid)))]
        if not found:
            empty += 1
            if empty >= 3:
                return
            time.sleep(0.02)
            continue
        empty = 0
        for pid in found:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ProcessLookupError, ChildProcessError, PermissionError):
                pass


def _sandboxed(pid: int) -> bool:
    """Whether ``pid`` descends from a worker (same user id: its environment says so, unless it cleared it)."""
    try:
        with open(f"/proc/{pid}/environ", "rb") as f:
            return b"VOLKIT_SANDBOXED=1" in f.read().split(b"\0")
    except OSError:
        return False


def cpu_seconds(pid: int) -> float | None:
    """CPU time (user + system, all threads) the process ``pid`` has used, or None where /proc cannot say.

    Parameters
    ----------
    pid : int
        A process id.

    Returns
    -------
    float or None
        Seconds, from ``/proc/<pid>/stat``.
    """
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            fields = f.read().rsplit(b")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
    except (OSError, IndexError, ValueError):
        return None


class Clock:
    """The student's time for one request: the worker's CPU time, so load on the machine and the test process's
    own work (callbacks such as a reference ``field``, run in the test process) are not charged.

    A worker that waits without using the CPU (sleeping, blocked: under 2% of the wall time) is stopped by a
    wall-clock backstop of ``4 * limit + 5`` s, from which the time spent serving its callbacks is subtracted
    too; a busy one starved by a loaded machine only at ten times that.
    """

    POLL = 0.2  # seconds between looks at the worker's CPU time

    def __init__(self, pid: int, limit: float):
        self.pid, self.limit = pid, float(limit)
        self.cpu0 = cpu_seconds(pid)
        self.wall0 = time.monotonic()
        self.paused = 0.0  # seconds spent in the test process serving callbacks
        self.backstop = 4.0 * self.limit + 5.0 if self.cpu0 is not None else self.limit

    def used(self) -> tuple:
        """``(cpu, wall)`` seconds charged so far (cpu is None without /proc).

        Returns
        -------
        cpu : float or None
            The worker's CPU seconds since the request began.
        wall : float
            Wall seconds since then, less the time spent serving callbacks.
        """
        cpu = cpu_seconds(self.pid)
        wall = time.monotonic() - self.wall0 - self.paused
        return (None if cpu is None or self.cpu0 is None else cpu - self.cpu0), wall

    def over(self) -> str:
        """'' while within the limit, else the reason in words.

        Returns
        -------
        str
            ``""``, or why the request is stopped (CPU limit, idle past the backstop, or an overloaded machine).
        """
        cpu, wall = self.used()
        if cpu is not None and cpu > self.limit:
            return f"your code ran {cpu:.1f} s of CPU time, limit {self.limit:g} s"
        if wall > self.backstop:
            if cpu is None:
                return f"your code ran {wall:.1f} s, limit {self.limit:g} s"
            if cpu < 0.02 * wall:  # idle, not starved: a busy worker on a loaded machine still gets a share
                return f"your code waited {wall:.1f} s without finishing (sleeping or blocked; it used {cpu:.1f} s of CPU)"
            if wall > 10 * self.backstop:
                return (f"your code ran {wall:.1f} s and used only {cpu:.1f} s of CPU time (limit {self.limit:g} s): "
                        "the machine is overloaded")
        return ""

    def callback(self):
        """A context that keeps the time the test process spends on a callback off the student's clock.

        Returns
        -------
        context manager
            Its ``with`` block's wall time is added to ``paused``.
        """
        clock = self

        class _Pause:
            def __enter__(self):
                self.t = time.monotonic()

            def __exit__(self, *exc):
                clock.paused += time.monotonic() - self.t

        return _Pause()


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

    def __init__(self, pool: "SandboxPool", name: str, path: Path, identity: "Identity"):
        self.pool, self.name, self.path, self.identity = pool, name, path, identity
        self.filename = path.name
        self.proc = None
        self._volumes = weakref.WeakKeyDictionary()
        self._import_error = None
        self._stopped = ""  # the first time-limit message of this exercise, once there is one
        self._session = None  # the worker's session id (its pid: start_new_session), kept after it has exited
        #: What the worker's Landlock confinement enforces: ``{"abi", "fs", "net", "signals"}`` (after it started).
        self.confinement = None

    # ---------------------------------------------------------------- process
    def _start(self):
        r_child, w_parent = os.pipe()
        r_parent, w_child = os.pipe()
        self._log = self.pool.workdir / f"{self.name}.log"
        log = os.fdopen(os.open(self._log, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o600), "ab")
        cpu = int(max(10, 4 * self.pool.time_limit * 10))
        pycache, writable = self.pool.pycache, self.pool.pycache_writable
        if writable:  # no shared cache: the worker keeps its own, in its folder
            pycache = self.path.parent / "home" / "pycache"
        try:
            self.proc = subprocess.Popen(
                worker_command(pycache, r_child, w_child, self.path),
                stdin=subprocess.DEVNULL, stdout=log, stderr=log, pass_fds=(r_child, w_child), cwd=self.path.parent,
                env=worker_env(self.path.parent, pycache, writable), start_new_session=True,
                preexec_fn=_pre_exec(self.pool.memory_mb, cpu, self.identity))
        finally:
            os.close(r_child)
            os.close(w_child)
            log.close()
        _LIVE.add(self.proc.pid)
        self._session = self.proc.pid
        self._r, self._w = r_parent, w_parent
        self._volumes = weakref.WeakKeyDictionary()
        try:
            kind, payload, *rest = self._recv(Clock(self.proc.pid, self.pool.import_limit), "importing the file")
            if kind in ("ready", "refused") and isinstance(payload, dict):
                self.confinement = payload
                CONFINEMENTS.append((self.filename, dict(payload)))
        except SandboxError as exc:  # a hang or crash at import happens every time: remember it, fail fast
            self._import_error = str(exc)
            raise ImplementationError(self._import_error) from None
        if kind == "refused":
            self._import_error = f"{self.filename}: {rest[0] if rest else 'refused'}"
            self._kill()
            raise ImplementationError(self._import_error)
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
        _LIVE.discard(self.proc.pid)
        self._end_escaped()
        for fd in (self._r, self._w):
            try:
                os.close(fd)
            except OSError:
                pass
        self.proc = None

    def _end_escaped(self):
        """End whatever the worker started and left running (``setsid`` children included)."""
        if self.identity.private:  # everything its user id owns, at once
            _kill_uid(self.identity.uid)
        _reap_escaped(self.identity, _LIVE, self._session)

    def close(self):
        """Ask the worker to exit, then end it and whatever it started."""
        if self.proc is not None:
            try:
                _codec.send(self._w, ("exit",))
            except OSError:
                pass
            self._kill()
        else:
            self._end_escaped()

    def _output_tail(self, n=1500) -> str:
        try:
            data = self._log.read_bytes()[-n:].decode("utf-8", "replace").strip()
        except OSError:
            return ""
        return f"\nlast output of your code:\n{data}" if data else ""

    def _recv(self, clock: Clock, what):
        def wait():
            while not select.select([self._r], [], [], Clock.POLL)[0]:
                why = clock.over()
                if why:
                    self._kill()
                    raise SandboxTimeout(f"{self.filename}: time limit: {why}, while {what} (an infinite loop, "
                                         "or far too slow?)" + self._output_tail())

        try:
            return _codec.recv(self._r, safe=True, wait=wait)
        except EOFError:
            code = self.proc.wait(timeout=5) if self.proc else None
            if self.proc is not None:
                _LIVE.discard(self.proc.pid)
                self._end_escaped()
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
        """Start the worker if it is not running.

        Raises
        ------
        ImplementationError
            Again, when the file failed to import before (it does not change).
        SandboxTimeout
            When an earlier request of this exercise hit the time limit (later tests fail at once).
        """
        if self._import_error is not None:  # the file does not change: report the same error again
            raise ImplementationError(self._import_error)
        if self._stopped:  # one timeout stops the exercise: no later test waits for the limit again
            raise SandboxTimeout(f"{self.filename}: not run: an earlier test of this exercise hit the time limit "
                                 f"({self._stopped.split(': time limit: ', 1)[-1]})")
        if self.proc is None:
            self._start()

    # ---------------------------------------------------------------- calls
    def attribute(self, attr):
        """Look up a name of the student's module in the worker.

        Parameters
        ----------
        attr : str
            The name (a function the tests call, or a constant).

        Returns
        -------
        Proxy or object
            A :class:`Proxy` for a callable, else the value, sent back.
        """
        self.ensure()
        _codec.send(self._w, ("attr", attr))
        kind, payload = self._recv(Clock(self.proc.pid, self.pool.import_limit), f"looking up {attr}")
        if kind == "attr_callable":
            return Proxy(self, attr)
        if kind == "attr_value":
            return self._dec(payload)
        if kind == "attr_missing":
            raise ImplementationError(f"{self.filename} has no function {attr!r} (was it renamed? the tests call {attr}; "
                                      f"functions found: {', '.join(payload) or 'none'})")
        raise ImplementationError(f"{self.filename}: {attr} cannot be sent to the tests ({payload})")

    def call(self, name, args, kwargs):
        """Call the student's function ``name`` in the worker, serving its callbacks, under the time limit.

        Parameters
        ----------
        name : str
            The function.
        args : tuple
            Positional arguments, encoded for the worker (volumes, scenes, stages; callables become callbacks
            run in this process).
        kwargs : dict
            Keyword arguments, likewise.

        Returns
        -------
        object
            The function's result, decoded (random generators passed in are updated to the worker's state).

        Raises
        ------
        StudentError
            The exception the student's code raised (:class:`StudentNotImplementedError` for a stub).
        SandboxTimeout, SandboxCrash
            When the code runs too long, or its process dies.
        """
        self.ensure()
        handles = {}
        what = f"running {name}()"
        clock = Clock(self.proc.pid, self.pool.time_limit)
        try:
            _codec.send(self._w, ("call", name, self._enc(args, handles), self._enc(kwargs, handles)))
        except (BrokenPipeError, OSError):
            self._kill()
            raise SandboxCrash(f"{self.filename}: the process running your code is gone" + self._output_tail()) from None
        while True:
            try:
                kind, *rest = self._recv(clock, what)
            except SandboxTimeout as exc:  # the exercise stops here: its later tests fail at once, saying why
                self._stopped = str(exc).split("\n", 1)[0]
                raise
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
                with clock.callback():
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
        from .. import _surfaces
        from .. import light as _light
        from .._lights import LIGHT_TYPES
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
                    "spacing": x.spacing, "origin": x.origin, "name": x.name,
                    "direction": np.asarray(x.direction) if x.oblique else None}
        if isinstance(x, TransferFunction):
            if x.points is not None:
                v, s, e = x.points
                # from_points interpolates the albedo linearly between the control values: its values there are it
                return {"k": "tf_points", "values": v, "sigma_t": s, "emission": e, "name": x.name,
                        "albedo": x.albedo(v) if x.scatters else None}
            return {"k": "tf_callback", "handle": self._handle(x, handles), "domain": x.domain, "name": x.name,
                    "albedo": self._handle(x.albedo, handles) if x.scatters else None}
        if isinstance(x, _render.Scene):
            cam = x.camera
            return {"k": "scene", "volume": self._enc(x.volume, handles, depth + 1), "transfer": self._enc(x.transfer, handles, depth + 1),
                    "camera": {"k": "dict", "v": [("eye", cam.eye), ("target", cam.target), ("up", cam.up), ("fov", cam.fov),
                                                  ("projection", cam.projection), ("ortho_height", cam.ortho_height)]},
                    "background": self._enc(tuple(x.background), handles), "name": x.name,
                    "options": self._enc(dict(x.options), handles, depth + 1),
                    "lights": [self._enc(lt, handles, depth + 1) for lt in x.lights],
                    "phase": None if x.phase is None else self._enc(x.phase, handles, depth + 1),
                    "surfaces": [self._enc(sf, handles, depth + 1) for sf in x.surfaces]}
        if isinstance(x, LIGHT_TYPES):
            return {"k": "light", "type": type(x).__name__,
                    "v": {f.name: np.asarray(getattr(x, f.name)) for f in dataclasses.fields(x)}}
        if isinstance(x, _surfaces.SURFACE_TYPES + _surfaces.MATERIAL_TYPES):
            tag = "surface" if isinstance(x, _surfaces.SURFACE_TYPES) else "material"
            return {"k": tag, "type": type(x).__name__,
                    "v": {f.name: (self._enc(getattr(x, f.name), handles, depth + 1) if f.name == "material"
                                   else np.asarray(getattr(x, f.name))) for f in dataclasses.fields(x)}}
        if callable(x) and getattr(x, "__qualname__", "") == "henyey_greenstein.<locals>.phase" and hasattr(x, "g"):
            return {"k": "henyey_greenstein", "g": float(x.g)}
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

                return Volume(x["data"], x["spacing"], x["origin"], str(x["name"]), direction=x.get("direction"))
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
        #: Compiled bytecode of the workers, never the ``__pycache__`` folders beside the sources. The grader
        #: fills one ahead (``VOLKIT_SANDBOX_PYCACHE``) that workers only read; else each pool has its own.
        shared = os.environ.get("VOLKIT_SANDBOX_PYCACHE")
        self.pycache = Path(shared) if shared else self.workdir / "pycache"
        self.pycache_writable = not shared
        self.pycache.mkdir(exist_ok=True)
        try:  # orphans of a worker (a setsid child whose parent died) come to this process, to be reaped
            _libc().prctl(_PR_SET_CHILD_SUBREAPER, 1)
        except (OSError, AttributeError):  # pragma: no cover - not Linux
            pass
        self._workers = {}
        self.counter = 0

    def scratch(self, path: Path, identity: "Identity") -> Path:
        """A fresh private folder holding only a copy of the student's file ``path``: the worker's working folder.

        Nothing else of the submission goes in (no ``volkit/`` folder, ``sitecustomize.py``, ``conftest.py``,
        ``.pth`` file): the file is imported by its path after confinement, and the copy keeps the submission
        unchanged whatever the student's code writes.

        Parameters
        ----------
        path : Path
            The student's file.
        identity : Identity
            The user the worker will run as; the folder is handed to it.

        Returns
        -------
        Path
            The copy of the file in the new folder.
        """
        folder = self.workdir / f"w{len(self._workers) + 1}"
        for sub in ("home", "tmp"):
            (folder / sub).mkdir(parents=True, mode=0o700)
        folder.chmod(0o700)
        shutil.copyfile(path, folder / path.name)
        identity.give(folder, folder / "home", folder / "tmp", folder / path.name)
        return folder / path.name

    def proxy(self, name: str, path: Path) -> Worker:
        """The worker of the student's file ``path`` (one per file, created and started on first use).

        Parameters
        ----------
        name : str
            The exercise, ``exNN_<topic>``.
        path : Path
            The student's file.

        Returns
        -------
        Worker
            Its :meth:`Worker.attribute` and :meth:`Worker.call` reach the file's functions.
        """
        path = Path(path).resolve()
        if path not in self._workers:
            identity = Identity.choose(len(self._workers) + 1)
            if identity.dropped:  # the worker must reach its folder (and the shared bytecode) through ours
                for folder in [self.workdir, *self.workdir.parents]:
                    if not folder.name.startswith(("volkit-sandbox-", "runner-", "volkit-grading-")):
                        break  # only the grader's own private folders: passage (x), no listing (r)
                    folder.chmod(0o711)
            self._workers[path] = Worker(self, name, self.scratch(path, identity), identity)
        return self._workers[path]

    def close(self):
        """End every worker and remove the pool's folder."""
        for w in self._workers.values():
            w.close()
        self._workers.clear()
        shutil.rmtree(self.workdir, ignore_errors=True)
