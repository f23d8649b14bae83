"""Landlock (Linux >= 5.13): the worker confines itself before it imports a student's file.

Landlock is an unprivileged Linux security module. A process builds a ruleset and
restricts itself (and its future children) for good; nothing the process does
later can lift it. :func:`confine` allows:

* reading and executing beneath the Python installation, the ``volkit`` package
  and the system folders (``/usr``, ``/lib``, ``/etc``, ``/proc``, ``/sys``, ``/dev``, ...);
* reading and writing only beneath the worker's own folders (its copy of the
  submission and a scratch home / temp folder), plus ``/dev/null`` and the GPU's
  device nodes (``/dev/dri``, ``/dev/nvidia*``: drivers open them read-write).

Everything else is refused with ``PermissionError``: writing the grader's files or
anything outside the sandbox, reading the course folder (hidden tests, solutions),
and, where the kernel supports it, TCP connections and binds (ABI 4) and signals to
processes outside the sandbox, such as the grader (ABI 6).

References: the kernel's ``Documentation/userspace-api/landlock.rst`` (structures and
access rights below), ``man 7 landlock``.
"""

from __future__ import annotations

import ctypes
import os
import sys

__all__ = ["abi_version", "confine"]

# x86-64, arm64 and the other architectures share these syscall numbers (they came after the table unification).
_SYS_CREATE_RULESET, _SYS_ADD_RULE, _SYS_RESTRICT_SELF = 444, 445, 446
_CREATE_RULESET_VERSION = 1
_RULE_PATH_BENEATH = 1
_PR_SET_NO_NEW_PRIVS = 38

# filesystem access rights (ABI 1; REFER ABI 2, TRUNCATE ABI 3); IOCTL_DEV (ABI 5) is left unhandled so that
# GPU drivers keep working
_EXECUTE, _WRITE_FILE, _READ_FILE, _READ_DIR = 1 << 0, 1 << 1, 1 << 2, 1 << 3
_WRITE_RIGHTS_V1 = sum(1 << b for b in range(4, 13))  # remove dir/file, make char/dir/reg/sock/fifo/block/sym
_REFER, _TRUNCATE = 1 << 13, 1 << 14
_NET_BIND_TCP, _NET_CONNECT_TCP = 1 << 0, 1 << 1
_SCOPE_ABSTRACT_UNIX_SOCKET, _SCOPE_SIGNAL = 1 << 0, 1 << 1


class _RulesetAttr(ctypes.Structure):
    _fields_ = [("handled_access_fs", ctypes.c_uint64), ("handled_access_net", ctypes.c_uint64),
                ("scoped", ctypes.c_uint64)]


class _PathBeneathAttr(ctypes.Structure):
    _pack_ = 1
    _fields_ = [("allowed_access", ctypes.c_uint64), ("parent_fd", ctypes.c_int32)]


def _libc():
    return ctypes.CDLL(None, use_errno=True)


def abi_version() -> int:
    """The kernel's Landlock ABI version, 0 where Landlock is missing or disabled (or not Linux)."""
    if not sys.platform.startswith("linux"):
        return 0
    try:
        v = _libc().syscall(_SYS_CREATE_RULESET, None, ctypes.c_size_t(0), ctypes.c_uint32(_CREATE_RULESET_VERSION))
    except (OSError, AttributeError):
        return 0
    return max(int(v), 0)


def _read_roots(extra=()):
    roots = {sys.prefix, sys.base_prefix, sys.exec_prefix, getattr(sys, "base_exec_prefix", sys.prefix),
             os.path.dirname(os.path.realpath(sys.executable))}
    roots.update(p for p in sys.path if p and os.path.isdir(p) and "site-packages" in p)
    # System folders only: a course installed elsewhere (/opt, /srv, a home) stays unreadable with its hidden tests.
    roots.update(["/usr", "/lib", "/lib32", "/lib64", "/libx32", "/bin", "/sbin", "/etc", "/proc", "/sys", "/dev"])
    roots.update(extra)
    return sorted(r for r in roots if os.path.exists(r))


def confine(writable, readable=()) -> dict:
    """Restrict this process: read-only access to the runtime's folders (and ``readable``), full access beneath ``writable``.

    Returns ``{"abi": ABI, "fs": True, "net": bool, "signals": bool}`` describing what is enforced; raises OSError if the
    kernel refuses (the caller decides whether to go on unconfined). Does nothing and returns ``{"abi": 0}`` when the
    kernel has no Landlock.
    """
    abi = abi_version()
    if abi < 1:
        return {"abi": 0, "fs": False, "net": False, "signals": False}
    libc = _libc()
    write_rights = _WRITE_RIGHTS_V1 | _WRITE_FILE | (_REFER if abi >= 2 else 0) | (_TRUNCATE if abi >= 3 else 0)
    read_rights = _EXECUTE | _READ_FILE | _READ_DIR
    attr = _RulesetAttr(read_rights | write_rights, (_NET_BIND_TCP | _NET_CONNECT_TCP) if abi >= 4 else 0,
                        (_SCOPE_ABSTRACT_UNIX_SOCKET | _SCOPE_SIGNAL) if abi >= 6 else 0)
    size = ctypes.sizeof(_RulesetAttr) if abi >= 6 else (16 if abi >= 4 else 8)
    fd = libc.syscall(_SYS_CREATE_RULESET, ctypes.byref(attr), ctypes.c_size_t(size), ctypes.c_uint32(0))
    if fd < 0:
        err = ctypes.get_errno()
        raise OSError(err, f"landlock_create_ruleset: {os.strerror(err)}")
    try:
        def allow(path, rights):
            try:
                pfd = os.open(path, os.O_PATH | os.O_CLOEXEC)
            except OSError:
                return
            try:
                isdir = os.path.isdir(path)
                rule = _PathBeneathAttr(rights if isdir else rights & ~(_READ_DIR | _WRITE_RIGHTS_V1 | _REFER), pfd)
                if libc.syscall(_SYS_ADD_RULE, ctypes.c_int(fd), ctypes.c_int(_RULE_PATH_BENEATH), ctypes.byref(rule),
                                ctypes.c_uint32(0)) != 0:
                    err = ctypes.get_errno()
                    raise OSError(err, f"landlock_add_rule({path}): {os.strerror(err)}")
            finally:
                os.close(pfd)

        for root in _read_roots(readable):
            allow(root, read_rights)
        allow("/dev/null", read_rights | _WRITE_FILE | (_TRUNCATE if abi >= 3 else 0))
        import glob

        for dev in ["/dev/dri", *glob.glob("/dev/nvidia*")]:  # GPU drivers open their device nodes read-write
            allow(dev, read_rights | _WRITE_FILE)
        for path in writable:
            allow(os.path.realpath(path), read_rights | write_rights)
        if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"prctl(PR_SET_NO_NEW_PRIVS): {os.strerror(err)}")
        if libc.syscall(_SYS_RESTRICT_SELF, ctypes.c_int(fd), ctypes.c_uint32(0)) != 0:
            err = ctypes.get_errno()
            raise OSError(err, f"landlock_restrict_self: {os.strerror(err)}")
    finally:
        os.close(fd)
    return {"abi": abi, "fs": True, "net": abi >= 4, "signals": abi >= 6}
