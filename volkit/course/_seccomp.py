"""A seccomp-BPF filter for the worker: no sockets, no reading other processes' memory (Linux, no root needed).

Seccomp lets a process hand the kernel a small BPF program that inspects each system call before it runs; like
Landlock it holds for good, for the process and all its children, but it needs neither Landlock nor root (only
``PR_SET_NO_NEW_PRIVS``). :func:`install` refuses, with ``EACCES`` (Python's ``PermissionError``):

* ``socket()`` of every family: no TCP, no UDP, so no DNS (its lookups are UDP, or go through a local daemon's
  Unix socket, refused too), no raw or packet sockets, no netlink. ``socketpair()`` stays allowed: it reaches
  nothing outside the process tree;
* ``ptrace``, ``process_vm_readv`` / ``process_vm_writev``: no reading or writing another process's memory;
* ``io_uring_*`` (it can open sockets on its own), ``bpf``, ``perf_event_open``;
* ``add_key`` / ``request_key`` / ``keyctl``: the kernel keyring, whose ``dns_resolver`` upcall resolves names.

The 64-bit x86 and ARM system call numbers are built in; on another architecture, or a 32-bit call made from a
64-bit process (the x32 or compat ABIs), the process is killed rather than allowed through.

References: the kernel's ``Documentation/userspace-api/seccomp_filter.rst``, ``man 2 seccomp``.
"""

from __future__ import annotations

import ctypes
import errno
import os
import platform

__all__ = ["install", "supported"]

# (AUDIT_ARCH, {name: number}) per machine; the numbers from the kernel's syscall tables
_TABLES = {
    "x86_64": (0xC000003E, {"socket": 41, "ptrace": 101, "process_vm_readv": 310, "process_vm_writev": 311,
                            "io_uring_setup": 425, "io_uring_enter": 426, "io_uring_register": 427, "bpf": 321,
                            "perf_event_open": 298, "add_key": 248, "request_key": 249, "keyctl": 250}),
    "aarch64": (0xC00000B7, {"socket": 198, "ptrace": 117, "process_vm_readv": 270, "process_vm_writev": 271,
                             "io_uring_setup": 425, "io_uring_enter": 426, "io_uring_register": 427, "bpf": 280,
                             "perf_event_open": 241, "add_key": 217, "request_key": 218, "keyctl": 219}),
}
_X32_BIT = 0x40000000

_LD_ABS_W, _JEQ_K, _JGE_K, _RET_K = 0x20, 0x15, 0x35, 0x06  # BPF_LD|BPF_W|BPF_ABS, BPF_JMP|BPF_JEQ|BPF_K, ...
_RET_ALLOW, _RET_KILL_PROCESS, _RET_ERRNO = 0x7FFF0000, 0x80000000, 0x00050000
_OFF_NR, _OFF_ARCH = 0, 4  # offsets in struct seccomp_data
_PR_SET_NO_NEW_PRIVS, _PR_SET_SECCOMP, _SECCOMP_MODE_FILTER = 38, 22, 2


class _Insn(ctypes.Structure):
    _fields_ = [("code", ctypes.c_uint16), ("jt", ctypes.c_uint8), ("jf", ctypes.c_uint8), ("k", ctypes.c_uint32)]


class _Prog(ctypes.Structure):
    _fields_ = [("len", ctypes.c_ushort), ("filter", ctypes.POINTER(_Insn))]


def supported() -> bool:
    """True on Linux on a machine whose system call numbers are built in (x86-64, arm64)."""
    return platform.system() == "Linux" and platform.machine() in _TABLES


def program(machine: str | None = None) -> list:
    """The filter as ``(code, jt, jf, k)`` instructions (see the module notes)."""
    arch, numbers = _TABLES[machine or platform.machine()]
    denied = sorted(numbers.values())
    n = len(denied)
    # layout: 0 ld arch | 1 jeq arch | 2 ld nr | 3 jge x32 | 4..4+n-1 jeq nr | 4+n allow | 5+n deny | 6+n kill
    deny, kill = 5 + n, 6 + n
    prog = [(_LD_ABS_W, 0, 0, _OFF_ARCH), (_JEQ_K, 0, kill - 2, arch), (_LD_ABS_W, 0, 0, _OFF_NR),
            (_JGE_K, kill - 4, 0, _X32_BIT)]
    for i, nr in enumerate(denied):
        here = 4 + i
        prog.append((_JEQ_K, deny - here - 1, 0, nr))
    prog += [(_RET_K, 0, 0, _RET_ALLOW), (_RET_K, 0, 0, _RET_ERRNO | errno.EACCES), (_RET_K, 0, 0, _RET_KILL_PROCESS)]
    return prog


def install() -> bool:
    """Install the filter on this process (and its future children) for good; False where it is not supported.

    Raises OSError when the kernel refuses it.
    """
    if not supported():
        return False
    insns = program()
    arr = (_Insn * len(insns))(*[_Insn(*i) for i in insns])
    prog = _Prog(len(insns), arr)
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(_PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"prctl(PR_SET_NO_NEW_PRIVS): {os.strerror(err)}")
    if libc.prctl(_PR_SET_SECCOMP, _SECCOMP_MODE_FILTER, ctypes.byref(prog), 0, 0) != 0:
        err = ctypes.get_errno()
        raise OSError(err, f"prctl(PR_SET_SECCOMP): {os.strerror(err)}")
    return True
