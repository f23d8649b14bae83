"""Helpers the lessons share: parameters from the environment and figure output.

A lesson is a jupytext percent-format script in ``lessons/``. It starts with::

    from volkit.lesson import setup
    lesson = setup("05_ray_marching")

and then reads ``lesson.quick`` (smaller images and fewer samples, for CI),
``lesson.size(full, quick)`` (any quantity), ``lesson.image(full, quick)``
(the main image size, which ``VOLKIT_SIZE`` overrides) and ``lesson.scene``,
and saves figures with ``lesson.save(fig, "name")``. Parameters come from
environment variables so the same file runs as a script, in CI, and as a
notebook (``volkit lesson N --quick --size 384x384 --scene fog`` sets them):

``VOLKIT_QUICK``   "1" for quick mode (default "0")
``VOLKIT_OUT``     output folder (default ``out/<lesson name>``)
``VOLKIT_SCENE``   scene preset or TOML path the lesson should use, if it takes one
``VOLKIT_SIZE``    ``WxH``: the main image size, e.g. for a live demo at full resolution
``VOLKIT_CHECK_FIGURES`` "1": write ``<name>.problems.json`` beside each figure (what the tests check)
``VOLKIT_SHOW``    "1" to keep figures open (interactive use), "0" to close them after saving; unset: open
                  inside a Jupyter kernel (a lesson opened as a notebook shows its figures inline), closed
                  elsewhere (scripts and CI stay headless on the Agg backend)
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from pathlib import Path

from ._errors import VolkitError
from ._io_util import atomic_path

__all__ = ["setup", "Lesson", "in_jupyter_kernel"]


@dataclass
class Lesson:
    name: str
    quick: bool
    out: Path
    scene: str | None
    show: bool
    image_size: tuple | None = None

    def size(self, full: int, quick: int) -> int:
        """``quick`` in quick mode, ``full`` otherwise.

        Parameters
        ----------
        full : int
            The size (pixels, samples, repeats, ...) of a full run, for the lecture.
        quick : int
            The size in quick mode (``VOLKIT_QUICK=1``: CI and ``volkit lesson --quick``).

        Returns
        -------
        int
            The one that applies to this run.
        """
        return quick if self.quick else full

    def image(self, full: int, quick: int) -> int:
        """The main image size (square): the width of ``VOLKIT_SIZE`` when set, else :meth:`size`.

        Parameters
        ----------
        full, quick : int
            Image width in pixels of a full and of a quick run.

        Returns
        -------
        int
            The image width (and height) in pixels.
        """
        return self.image_size[0] if self.image_size else self.size(full, quick)

    def timed(self, fn, repeats: int | None = None, seconds=None):
        """Time ``fn()`` as the charts of the lessons do: the median of several calls, after one warm-up call.

        Parameters
        ----------
        fn : callable
            Called with no arguments.
        repeats : int, optional
            Timed calls (default 5, in quick mode 3). The median, unlike the minimum or one call, does not
            zig-zag with one slow or lucky call.
        seconds : callable, optional
            ``seconds(result)`` is the time of one call (e.g. a GPU image's ``info["draw_seconds"]``);
            default: the wall time of the call.

        Returns
        -------
        (float, object)
            The median seconds and the last call's result.
        """
        import time

        import numpy as np

        repeats = self.size(5, 3) if repeats is None else int(repeats)
        if repeats < 1:
            raise VolkitError(f"timed: repeats must be at least 1, got {repeats}")
        fn()
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = fn()
            times.append(time.perf_counter() - t0 if seconds is None else seconds(result))
        return float(np.median(times)), result

    def save(self, fig, name: str) -> Path:
        """Save a matplotlib figure as ``<out>/<name>.png`` (atomically) and close it unless showing.

        Under ``VOLKIT_CHECK_FIGURES=1`` the automatic figure checks are written beside it
        (``<name>.problems.json``).

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure to save (at 110 dpi, tight bounding box).
        name : str
            File name without the extension.

        Returns
        -------
        Path
            The PNG written.
        """
        import matplotlib.pyplot as plt

        path = self.out / f"{name}.png"
        if os.environ.get("VOLKIT_CHECK_FIGURES") == "1":
            self._check(fig, name)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
        print(f"wrote {path}")
        if not self.show:
            plt.close(fig)
        return path

    def _check(self, fig, name: str):
        """``VOLKIT_CHECK_FIGURES=1`` (tests/test_lessons.py): write what :func:`volkit.figures.figure_problems`
        finds in the figure to ``<out>/<name>.problems.json``."""
        import json

        from .figures import figure_problems

        with atomic_path(self.out / f"{name}.problems.json") as tmp:
            Path(tmp).write_text(json.dumps({"figure": name, "problems": figure_problems(fig)}, indent=1))


def in_jupyter_kernel() -> bool:
    """True when this code runs inside a Jupyter (IPython) kernel, e.g. a lesson opened as a notebook.

    Returns
    -------
    bool
        Whether an IPython kernel is running this process (IPython is not imported to find out).
    """
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None and hasattr(ipython, "get_ipython") else None
    return getattr(shell, "kernel", None) is not None


def _show() -> bool:
    value = os.environ.get("VOLKIT_SHOW", "")
    if value not in ("", "0", "1"):
        raise VolkitError(f"VOLKIT_SHOW must be 0 or 1 (or unset), got {value!r}")
    return value == "1" if value else in_jupyter_kernel()


def setup(name: str) -> Lesson:
    """Read the lesson parameters from the environment and create the output folder.

    Parameters
    ----------
    name : str
        The lesson's file stem, e.g. ``"05_ray_marching"``: the default output folder is ``out/<name>``.

    Returns
    -------
    Lesson
        The parameters. Outside a Jupyter kernel and without ``VOLKIT_SHOW=1`` matplotlib is switched to
        the headless Agg backend; inside a kernel its inline backend is left alone.
    """
    show = _show()
    if not show:
        import matplotlib

        matplotlib.use("Agg")
    quick = os.environ.get("VOLKIT_QUICK", "0") == "1"
    out = Path(os.environ.get("VOLKIT_OUT", Path("out") / name))
    out.mkdir(parents=True, exist_ok=True)
    size = None
    if os.environ.get("VOLKIT_SIZE"):
        try:
            w, h = (int(v) for v in os.environ["VOLKIT_SIZE"].lower().split("x"))
        except ValueError:
            raise VolkitError(f"VOLKIT_SIZE must look like 256x256, got {os.environ['VOLKIT_SIZE']!r}") from None
        if w < 1 or h < 1:
            raise VolkitError(f"VOLKIT_SIZE must be positive, got {os.environ['VOLKIT_SIZE']!r}")
        size = (w, h)
    return Lesson(name=name, quick=quick, out=out, scene=os.environ.get("VOLKIT_SCENE") or None,
                  show=show, image_size=size)
