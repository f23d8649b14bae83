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
``VOLKIT_SHOW``    "1" to keep figures open (interactive use)
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from ._io_util import atomic_path

__all__ = ["setup", "Lesson"]


@dataclass
class Lesson:
    name: str
    quick: bool
    out: Path
    scene: str | None
    show: bool
    image_size: tuple | None = None

    def size(self, full: int, quick: int) -> int:
        """``quick`` in quick mode, ``full`` otherwise."""
        return quick if self.quick else full

    def image(self, full: int, quick: int) -> int:
        """The main image size (square): the width of ``VOLKIT_SIZE`` when set, else :meth:`size`."""
        return self.image_size[0] if self.image_size else self.size(full, quick)

    def save(self, fig, name: str) -> Path:
        """Save a matplotlib figure as ``<out>/<name>.png`` (atomically) and close it unless showing."""
        import matplotlib.pyplot as plt

        path = self.out / f"{name}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=110, bbox_inches="tight", format="png")
        print(f"wrote {path}")
        if not self.show:
            plt.close(fig)
        return path


def setup(name: str) -> Lesson:
    """Read the lesson parameters from the environment and create the output folder."""
    if os.environ.get("VOLKIT_SHOW", "0") != "1":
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
            raise ValueError(f"VOLKIT_SIZE must look like 256x256, got {os.environ['VOLKIT_SIZE']!r}") from None
        if w < 1 or h < 1:
            raise ValueError(f"VOLKIT_SIZE must be positive, got {os.environ['VOLKIT_SIZE']!r}")
        size = (w, h)
    return Lesson(name=name, quick=quick, out=out, scene=os.environ.get("VOLKIT_SCENE") or None,
                  show=os.environ.get("VOLKIT_SHOW", "0") == "1", image_size=size)
