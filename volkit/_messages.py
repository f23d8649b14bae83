"""One-line messages for the command line: errors and warnings without tracebacks or source lines."""

from __future__ import annotations

import sys

__all__ = ["one_line", "show_warning"]


def one_line(exc: BaseException) -> str:
    """The exception's message on one line (libraries such as nibabel write messages over several).

    Parameters
    ----------
    exc : BaseException

    Returns
    -------
    str
    """
    text = " ".join(str(exc).split())
    return text or type(exc).__name__


def show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """A ``warnings.showwarning`` that prints ``volkit: warning: MESSAGE`` (no file name, no source line).

    Parameters
    ----------
    message, category, filename, lineno, file, line
        As for :func:`warnings.showwarning`.

    Returns
    -------
    None
    """
    stream = sys.stderr if file is None else file
    try:
        stream.write(f"volkit: warning: {one_line(message)}\n")
    except OSError:  # stderr closed: nothing to warn on
        pass
