"""Atomic file output: write to a temporary file beside the target, then rename."""

from __future__ import annotations

import contextlib
import os
import signal
import tempfile
import threading
from pathlib import Path

__all__ = ["atomic_path", "atomic_write_bytes", "atomic_write_text"]


def _umask() -> int:
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def _terminate_cleanly():
    """While writing: SIGTERM raises SystemExit (exit status 143) so the temporary file is removed on the way out.

    Only where Python's default applies (the main thread, no handler of the program's own); the previous
    handler is restored afterwards.
    """
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGTERM) != signal.SIG_DFL:
        yield
        return

    def stop(signum, frame):
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, stop)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, signal.SIG_DFL)


@contextlib.contextmanager
def atomic_path(path):
    """Yield a temporary path next to ``path``; on success it replaces ``path``, on error it is removed.

    A reader never sees a half-written file, and a failed write leaves any
    previous file untouched. A SIGTERM during the write (a job killed by its
    scheduler, ``kill``) removes the temporary file too.
    """
    path = Path(path)
    with _terminate_cleanly():  # installed before the temporary file exists, so no SIGTERM can orphan it
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part" + path.suffix, dir=path.parent)
        except OSError as exc:
            from ._errors import VolkitError

            raise VolkitError(f"cannot write {path}: {exc.strerror} (in {path.parent}); choose another output folder") from None
        try:
            os.close(fd)
            os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes it private (0600); give it the mode open() would
            yield tmp
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            raise


def atomic_write_bytes(path, data: bytes) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(data)


def atomic_write_text(path, text: str) -> None:
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text)
