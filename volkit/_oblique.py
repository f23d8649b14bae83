"""Oblique grids: rays meet the rotated box in the volume's own frame; stages that need axis-aligned grids say so.

A :class:`volkit.Volume` with a ``direction`` (a rotation) is a rotated box. A ray
``o + t d`` is rigidly transformed into the volume's frame, ``R^T (o - origin)``
and ``R^T d``; a rotation keeps lengths, so the ``t`` of the entry and exit
there are the world ``t`` (the per-ray record stays in world units). The
reconstruction filters already work in index space (``Volume.world_to_index``
applies ``R^T``), so the CPU renderer needs nothing else.
"""

from __future__ import annotations

import numpy as np

from ._errors import VolkitError
from .march import intersect_box

__all__ = ["ray_interval", "require_axis_aligned", "snap_error"]


def ray_interval(volume, origins, directions):
    """Entry and exit ray parameters of rays ``(N, 3)`` with the volume's (possibly rotated) box.

    Parameters
    ----------
    volume : Volume
    origins, directions : (N, 3)

    Returns
    -------
    t_enter, t_exit : (N,)
        As :func:`volkit.march.intersect_box`; for an axis-aligned volume exactly its result on ``volume.bounds``.
    """
    if not volume.oblique:
        return intersect_box(origins, directions, *volume.bounds)
    r = volume.direction
    o = (np.asarray(origins, dtype=np.float64) - volume.origin) @ r
    d = np.asarray(directions, dtype=np.float64) @ r
    return intersect_box(o, d, np.zeros(3), (np.asarray(volume.shape) - 1) * volume.spacing)


def snap_error(volume) -> float:
    """World distance the farthest sample moves if the grid is snapped onto the axes (rotation dropped).

    Parameters
    ----------
    volume : Volume

    Returns
    -------
    float
    """
    n = (np.asarray(volume.shape) - 1) * volume.spacing
    local = np.array([[a, b, c] for a in (0, n[0]) for b in (0, n[1]) for c in (0, n[2])])
    return float(np.linalg.norm(local @ volume.direction.T - local, axis=1).max())


def require_axis_aligned(volume, what: str) -> None:
    """Refuse an oblique volume in a stage that samples axis-aligned grids, naming the alternatives.

    Parameters
    ----------
    volume : Volume
    what : str
        The stage, for the message (e.g. ``"the GPU renderer"``).

    Returns
    -------
    None
    """
    if getattr(volume, "oblique", False):
        angle = float(np.degrees(np.arccos(np.clip((np.trace(volume.direction) - 1.0) / 2.0, -1.0, 1.0))))
        raise VolkitError(
            f"{what} needs an axis-aligned volume, and {volume.name!r} is oblique (rotated {angle:.2f} degrees off the "
            "world axes); render it with backend='cpu' (exact), or snap it onto the axes with "
            f"volume.replace(direction=None) / load(..., oblique='snap'), which moves samples by up to "
            f"{snap_error(volume):.4g} world units")
