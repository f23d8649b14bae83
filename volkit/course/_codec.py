"""Messages between the test process and the sandboxed worker that runs a student's code.

Values travel as pickles of plain data: numbers, strings, numpy arrays and
tagged dicts (``{"k": kind, ...}``) for tuples, volumes, transfer functions,
marcher results and callables. The test process reads the worker's messages
with :class:`SafeUnpickler`, which refuses every global except numpy's array
and scalar constructors, so a submission cannot make the grader execute code
by sending a crafted pickle. Frames are length-prefixed and capped.
"""

from __future__ import annotations

import io
import os
import pickle
import struct

import numpy as np

MAX_FRAME = 256 * 2**20  # bytes; a bigger message from the worker is refused

_ALLOWED = {
    ("numpy._core.multiarray", "_reconstruct"), ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"), ("numpy.core.multiarray", "scalar"),
    ("numpy", "ndarray"), ("numpy", "dtype"),
    ("numpy._core.numeric", "_frombuffer"), ("numpy.core.numeric", "_frombuffer"),
}


class ProtocolError(Exception):
    pass


class SafeUnpickler(pickle.Unpickler):
    def find_class(self, module, name):
        if (module, name) in _ALLOWED:
            return super().find_class(module, name)
        raise ProtocolError(f"refused to unpickle {module}.{name} from the worker")


def send(fd: int, message) -> None:
    data = pickle.dumps(message, protocol=4)
    view = memoryview(struct.pack("<Q", len(data)) + data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _read_exact(fd: int, n: int, wait=None) -> bytes:
    chunks, got = [], 0
    while got < n:
        if wait is not None:
            wait()
        chunk = os.read(fd, min(n - got, 1 << 20))
        if not chunk:
            raise EOFError("pipe closed")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def recv(fd: int, *, safe: bool, wait=None):
    """Read one message; ``wait()`` is called before each read (it raises on timeout)."""
    (n,) = struct.unpack("<Q", _read_exact(fd, 8, wait))
    if n > MAX_FRAME:
        raise ProtocolError(f"message of {n} bytes exceeds the {MAX_FRAME >> 20} MiB limit")
    data = _read_exact(fd, n, wait)
    if safe:
        return SafeUnpickler(io.BytesIO(data)).load()
    return pickle.loads(data)


def check_plain(value, depth=0):
    """Raise TypeError unless ``value`` is made of plain data the test process may decode."""
    if depth > 20:
        raise TypeError("nested too deeply")
    if value is None or isinstance(value, (bool, int, float, complex, str, bytes)):
        return
    if isinstance(value, np.ndarray):
        if value.dtype.hasobject:
            raise TypeError("a numpy array of Python objects (dtype=object)")
        return
    if isinstance(value, np.generic):
        return
    if isinstance(value, (list, tuple)):
        for v in value:
            check_plain(v, depth + 1)
        return
    if isinstance(value, dict):
        for k, v in value.items():
            check_plain(k, depth + 1)
            check_plain(v, depth + 1)
        return
    raise TypeError(f"an object of type {type(value).__name__}")
