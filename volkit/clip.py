"""Clipping planes: cut-aways that keep the half-spaces ``n . x >= c`` of the volume (a render option).

``render(scene, clip=[(normal, offset), ...])`` keeps the points ``x`` with
``normal . x >= offset`` for every plane (the normal points into the kept
half; a plane's normal is normalised, so ``offset`` is the plane's signed
distance from the world origin along it). The kept region is the volume's box
intersected with the half-spaces, a convex set, so each ray meets it in one
interval: the box's ``[t_enter, t_exit]`` clipped in closed form,

    ``a = n . d``, ``b = c - n . o``:  ``a > 0``: ``t >= b / a``;  ``a < 0``: ``t <= b / a``;
    ``a = 0``: all of the ray if ``b <= 0``, none of it otherwise,

before any marcher runs (both engines clip the interval the same way), so it
works with every marcher and the samples start on the cut. Shadow rays of a
lit scene end where they leave the kept region (:func:`exit_distance`): the
removed medium casts no shadow. A ray that keeps nothing misses (``t_enter =
t_exit = 0``) and shows the background.

To keep a wedge's complement (cut a quarter out) split the render: the kept
region must be convex.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._errors import VolkitError

__all__ = ["ClipPlane", "clip_planes", "clip_interval", "exit_distance", "MAX_PLANES"]

#: Planes one render takes (the GPU's uniform arrays hold this many).
MAX_PLANES = 8


@dataclass(frozen=True)
class ClipPlane:
    """The kept half-space ``normal . x >= offset`` (``normal`` a unit vector).

    Parameters
    ----------
    normal : (3,) floats
        Points into the kept half; normalised on creation (``offset`` divided by its length).
    offset : float
        The plane's signed distance from the world origin along the unit normal.
    """

    normal: tuple
    offset: float = 0.0

    def __post_init__(self):
        n = np.asarray(self.normal, dtype=np.float64)
        c = float(self.offset) if np.isscalar(self.offset) or np.ndim(self.offset) == 0 else np.nan
        length = float(np.linalg.norm(n)) if n.shape == (3,) else 0.0
        if n.shape != (3,) or not np.all(np.isfinite(n)) or not length > 0 or not np.isfinite(c):
            raise VolkitError(f"clip plane: normal must be 3 finite numbers, not all 0, and offset a finite number; "
                              f"got normal={self.normal!r}, offset={self.offset!r} (e.g. ClipPlane((1, 0, 0), 0.0))")
        object.__setattr__(self, "normal", tuple(float(v) for v in n / length))
        object.__setattr__(self, "offset", c / length)


def clip_planes(clip) -> tuple:
    """The clipping planes of a render option: None, one plane or a list of planes.

    Parameters
    ----------
    clip : None, ClipPlane, (normal, offset) or a sequence of them

    Returns
    -------
    tuple of ClipPlane
        Empty for None.

    Raises
    ------
    VolkitError
        A malformed plane, or more than :data:`MAX_PLANES`.
    """
    if clip is None:
        return ()
    if isinstance(clip, ClipPlane) or (isinstance(clip, (tuple, list)) and len(clip) == 2 and np.isscalar(clip[1])
                                        and not isinstance(clip[1], str)):
        clip = [clip]  # one plane (normal, offset)
    if not isinstance(clip, (tuple, list)):
        raise VolkitError(f"clip must be a list of planes (normal, offset), e.g. [((1, 0, 0), 0.0)]; got {clip!r}")
    try:
        planes = tuple(p if isinstance(p, ClipPlane) else ClipPlane(*p) for p in clip)
    except TypeError:
        raise VolkitError(f"clip must be a list of planes (normal, offset), e.g. [((1, 0, 0), 0.0)]; got {clip!r}") from None
    if len(planes) > MAX_PLANES:
        raise VolkitError(f"clip: at most {MAX_PLANES} planes, got {len(planes)}")
    return planes


def clip_interval(origins, directions, t_enter, t_exit, planes):
    """Clip each ray's interval ``[t_enter, t_exit]`` to the kept half-spaces (module notes), in closed form.

    GPU twin: ``glsl/clip_planes.glsl`` (``clip_interval``).

    Parameters
    ----------
    origins, directions : (N, 3)
    t_enter, t_exit : (N,)
        The box's interval (:func:`volkit.march.intersect_box`).
    planes : tuple of ClipPlane

    Returns
    -------
    t_enter, t_exit : (N,)
        The clipped intervals; ``0, 0`` where nothing is kept (a miss, as for the box).
    """
    te = np.array(t_enter, dtype=np.float64, copy=True).reshape(-1)
    tx = np.array(t_exit, dtype=np.float64, copy=True).reshape(-1)
    if not planes:
        return te, tx
    o = np.asarray(origins, dtype=np.float64).reshape(-1, 3)
    d = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    for plane in planes:
        n = np.asarray(plane.normal)
        a, b = d @ n, plane.offset - o @ n
        t = b / np.where(a == 0.0, 1.0, a)
        te = np.where(a > 0.0, np.maximum(te, t), te)
        tx = np.where(a < 0.0, np.minimum(tx, t), tx)
        tx = np.where((a == 0.0) & (b > 0.0), -np.inf, tx)  # parallel to the plane, on its removed side
    miss = ~(tx > te)
    return np.where(miss, 0.0, te), np.where(miss, 0.0, tx)


def exit_distance(points, directions, planes):
    """How far each point, inside the kept region, travels along its direction before leaving it (inf: never).

    GPU twin: ``glsl/clip_planes.glsl`` (``clip_exit``): the shadow rays of a clipped render end there.

    Parameters
    ----------
    points, directions : (M, 3)
    planes : tuple of ClipPlane

    Returns
    -------
    (M,) distances >= 0
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    w = np.asarray(directions, dtype=np.float64).reshape(-1, 3)
    out = np.full(len(p), np.inf)
    for plane in planes:
        n = np.asarray(plane.normal)
        a, b = w @ n, plane.offset - p @ n
        out = np.where(a < 0.0, np.minimum(out, np.maximum(b / np.where(a < 0.0, a, -1.0), 0.0)), out)
    return out
