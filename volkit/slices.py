"""Slice views: axial, coronal and sagittal planes of a volume, window/level, and the marched ray drawn on them.

The three standard views of a medical viewer (3D Slicer, ITK-SNAP, a scanner console), as plain numpy:

:func:`slice_plane`
    One plane of a volume as a 2D image in display order and its world extent (``imshow``-ready).
:func:`window_level`
    The radiology window: ``[level - window/2, level + window/2]`` mapped linearly to ``[0, 1]``, clipped.
:func:`ray_on_slice`
    Where a marched ray runs on a slice: its segment projected onto the plane, the point where it crosses
    the plane, and the sample points of a :class:`volkit.RayRecord` (from :func:`volkit.trace`) projected.
:func:`plot_slices`
    A matplotlib figure of the three views with the ray and its samples drawn, and a colourbar in data units.

Orientation
-----------
volkit reads its world axes as the patient axes of DICOM (LPS): ``x`` (array axis 0) runs towards the
patient's **left**, ``y`` (array axis 1) towards **posterior** (the back), ``z`` (array axis 2) towards
**superior** (the head). The views (:data:`VIEWS`):

========  ===========  =========================  ==========================================
view      plane        horizontal on screen       vertical on screen
========  ===========  =========================  ==========================================
axial     z = const    x (array axis 0)           y (axis 1), anterior (small y) at the top
coronal   y = const    x (array axis 0)           z (axis 2), superior (large z) at the top
sagittal  x = const    y (array axis 1), anterior z (axis 2), superior at the top
                       (small y) on the left
========  ===========  =========================  ==========================================

The default display convention is **radiological** (as a radiologist reads a scan, facing the patient):
the patient's right on the screen's left in the axial and coronal views, so ``x`` grows to the right.
``convention="neurological"`` mirrors those two views (the patient's right on the screen's right, as
seen from behind). The sagittal view is the same in both.

Pixel centres sit on the grid's nodes (the samples are node-centred, :class:`volkit.Volume`), so an
image's extent reaches half a spacing beyond the volume's bounds on each side; world points drawn with
the returned extent land where they are.

Examples
--------
The panel of a viewer, in a few lines::

    import volkit
    from volkit import slices

    scene = volkit.load_scene("ct_head")                 # mu in 1/cm
    record = volkit.trace_pixel(scene, 96, 96, 192, 192)  # the marched ray of one pixel
    image, extent = slices.slice_plane(scene.volume, "axial", 32)       # node k = 32: the array slice
    shown = slices.window_level(image, *slices.preset_window("brain", units="mu"))
    hit = slices.ray_on_slice(record.origin, record.direction, record.t_enter, record.t_exit, "axial",
                              position=0.0, record=record)
    fig = slices.plot_slices(scene.volume, ray=record, window=0.1, level=0.2)

>>> import numpy as np
>>> from volkit import Volume
>>> from volkit.slices import slice_plane, window_level
>>> v = Volume(np.arange(24.0).reshape(2, 3, 4))
>>> image, extent = slice_plane(v, "axial", 1)  # z = 1: rows y (anterior at the top), columns x
>>> image.tolist(), extent
([[1.0, 13.0], [5.0, 17.0], [9.0, 21.0]], (-0.5, 1.5, 2.5, -0.5))
>>> window_level(np.array([-300.0, 40.0, 500.0]), 400.0, 40.0).tolist()
[0.0, 0.5, 1.0]

References
----------
DICOM PS3.3, C.7.6.2.1.1 (Image Orientation: the patient-based LPS coordinate system).
3D Slicer documentation, "Coordinate systems" (RAS and LPS; radiological and neurological display).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from ._errors import VolkitError
from ._scene import RayRecord, Scene
from ._volume import Volume
from .acquire.ct import MU_WATER, WINDOWS
from .filters import window_fraction
from .reconstruct import get_filter

__all__ = ["View", "VIEWS", "Slice", "RayOnSlice", "slice_plane", "window_level", "preset_window", "ray_on_slice",
           "plot_slices", "slice_index", "WINDOWS"]

_AXIS_NAMES = "xyz"


@dataclass(frozen=True)
class View:
    """One of the three standard views (see the module's table).

    Attributes
    ----------
    name : str
        ``"axial"``, ``"coronal"`` or ``"sagittal"``.
    normal : int
        The array (and world) axis held constant: 2, 1, 0.
    horizontal, vertical : int
        The array axes shown across and up/down the screen.
    vertical_down : bool
        True when the vertical world coordinate grows down the screen (axial: anterior at the top).
    mirrored : bool
        True when ``convention="neurological"`` mirrors this view horizontally (axial, coronal).
    """

    name: str
    normal: int
    horizontal: int
    vertical: int
    vertical_down: bool
    mirrored: bool

    def labels(self) -> tuple[str, str]:
        """The axis labels of the view.

        Returns
        -------
        (str, str)
            Horizontal and vertical, e.g. ``("x [world]", "y [world]")`` for the axial view.
        """
        return f"{_AXIS_NAMES[self.horizontal]} [world]", f"{_AXIS_NAMES[self.vertical]} [world]"


#: The views by name: axial (z = const), coronal (y = const), sagittal (x = const).
VIEWS = {
    "axial": View("axial", 2, 0, 1, True, True),
    "coronal": View("coronal", 1, 0, 2, False, True),
    "sagittal": View("sagittal", 0, 1, 2, False, False),
}

_CONVENTIONS = ("radiological", "neurological")


class Slice(NamedTuple):
    """A slice image in display order (``image[row, column]``, row 0 at the top) and its world extent.

    ``extent`` is ``(left, right, bottom, top)`` in world units of the view's horizontal and vertical axes,
    the pixel edges (half a spacing beyond the outermost nodes), as ``matplotlib.pyplot.imshow(image,
    extent=extent)`` takes it.
    """

    image: np.ndarray
    extent: tuple


class RayOnSlice(NamedTuple):
    """A ray drawn on a slice, in the slice's 2D world coordinates ``(horizontal, vertical)``.

    Attributes
    ----------
    segment : (2, 2) ndarray or None
        The marched part of the ray, ``[entry, exit]`` projected onto the plane (orthogonally: drop the
        normal coordinate); None when the ray misses the volume (``t_exit <= t_enter``).
    crossing : (2,) ndarray or None
        Where the marched part crosses the plane; None when it does not (it ends before the plane, or
        runs parallel to it).
    t_cross : float or None
        The ray parameter of the crossing.
    samples : (n, 2) ndarray or None
        The record's sample positions projected, when a record was given.
    offsets : (n,) ndarray or None
        Each sample's signed distance from the plane along its normal (world units).
    """

    segment: np.ndarray | None
    crossing: np.ndarray | None
    t_cross: float | None
    samples: np.ndarray | None
    offsets: np.ndarray | None


def _view(axis) -> View:
    try:
        return VIEWS[axis]
    except (KeyError, TypeError):
        raise VolkitError(f"axis must be one of {', '.join(VIEWS)}, got {axis!r}") from None


def _volume(volume, what: str) -> Volume:
    if isinstance(volume, Scene):
        volume = volume.volume
    if not isinstance(volume, Volume):
        raise VolkitError(f"{what} expects a volkit.Volume (or a Scene), got {type(volume).__name__}")
    if volume.oblique:
        raise VolkitError(f"{what} cuts along the array axes and needs an axis-aligned grid, got the oblique volume "
                          f"{volume.name!r}; snap it onto the world axes with volume.replace(direction=None) (or "
                          "volkit.io.load(..., oblique='snap'))")
    if volume.channels != 1:
        raise VolkitError(f"{what} shows a scalar volume, got {volume.channels} channels; pick one with "
                          "volume.with_data(volume.data[..., c])")
    return volume


def _check_convention(convention):
    if convention not in _CONVENTIONS:
        raise VolkitError(f"convention must be 'radiological' or 'neurological', got {convention!r}")


def _is_index(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, (bool, np.bool_))


def _display(plane: np.ndarray, view: View, convention: str) -> np.ndarray:
    """A plane ``(n_horizontal, n_vertical)`` in display order: rows top to bottom, columns left to right."""
    image = plane.T
    if not view.vertical_down:
        image = image[::-1]
    if convention == "neurological" and view.mirrored:
        image = image[:, ::-1]
    return np.ascontiguousarray(image)


def _extent(volume: Volume, view: View, convention: str) -> tuple:
    def edges(a):
        lo = float(volume.origin[a]) - 0.5 * float(volume.spacing[a])
        return lo, lo + volume.shape[a] * float(volume.spacing[a])

    left, right = edges(view.horizontal)
    if convention == "neurological" and view.mirrored:
        left, right = right, left
    low, high = edges(view.vertical)
    bottom, top = (high, low) if view.vertical_down else (low, high)
    return left, right, bottom, top


def slice_index(volume, axis, position) -> int:
    """The grid node nearest to a world position along a view's normal (the index of the exact slice there).

    Parameters
    ----------
    volume : Volume or Scene
        An axis-aligned scalar volume.
    axis : {"axial", "coronal", "sagittal"}
    position : float
        World coordinate along the view's normal (z, y or x).

    Returns
    -------
    int
        ``round((position - origin) / spacing)``, clamped to the grid.
    """
    volume = _volume(volume, "slice_index")
    view = _view(axis)
    a = view.normal
    k = int(np.floor((float(position) - volume.origin[a]) / volume.spacing[a] + 0.5))
    return int(np.clip(k, 0, volume.shape[a] - 1))


def slice_plane(volume, axis, index_or_position, *, reconstruct="trilinear", convention="radiological") -> Slice:
    """One axial, coronal or sagittal plane of a volume, as an image in display order with its world extent.

    An integer is a node index along the view's normal (array axis 2, 1 or 0): the image is that array slice,
    exactly, reordered for the screen. A float is a world coordinate along the normal: the plane is
    reconstructed there with ``reconstruct`` at the plane's in-plane nodes (for trilinear, the linear
    interpolation of the two neighbouring slices; the interpolating filters return a node's own slice, up to
    rounding, when the position falls on it).

    Parameters
    ----------
    volume : Volume or Scene
        An axis-aligned scalar volume (a scene's volume).
    axis : {"axial", "coronal", "sagittal"}
        The view: axial holds z (array axis 2), coronal y (axis 1), sagittal x (axis 0) constant.
    index_or_position : int or float
        Node index ``0 .. n - 1`` (int) or world coordinate inside the volume's bounds (float).
    reconstruct : str or callable
        The reconstruction filter for a position between nodes (a registry name or ``f(volume, points)``;
        pass the render's filter to see the field the marcher samples).
    convention : {"radiological", "neurological"}
        Radiological: patient's right (small x) on the screen's left in the axial and coronal views.

    Returns
    -------
    Slice
        ``(image, extent)``: ``image[row, column]`` with row 0 at the top of the screen (float64), and
        ``extent = (left, right, bottom, top)`` in world units (the pixel edges), for ``imshow``.

    Examples
    --------
    >>> import numpy as np
    >>> from volkit import Volume
    >>> v = Volume(np.arange(8.0).reshape(2, 2, 2))
    >>> slice_plane(v, "sagittal", 1).image.tolist()  # x = 1: columns y, rows z from the top
    [[5.0, 7.0], [4.0, 6.0]]
    >>> slice_plane(v, "sagittal", 0.5).image.tolist()  # halfway: the mean of the two slices
    [[3.0, 5.0], [2.0, 4.0]]
    """
    volume = _volume(volume, "slice_plane")
    view = _view(axis)
    _check_convention(convention)
    a, n = view.normal, volume.shape[view.normal]
    if _is_index(index_or_position):
        k = int(index_or_position)
        if not 0 <= k < n:
            raise VolkitError(f"slice_plane: {view.name} index {k} is outside the grid (0 .. {n - 1} along "
                              f"{_AXIS_NAMES[a]}); pass a float for a world position")
        plane = np.take(volume.data, k, axis=a)
    else:
        try:
            p = float(index_or_position)
        except (TypeError, ValueError):
            raise VolkitError(f"slice_plane: index_or_position must be an int (node index) or a float (world "
                              f"position), got {index_or_position!r}") from None
        lower, upper = volume.bounds
        if not lower[a] <= p <= upper[a]:
            raise VolkitError(f"slice_plane: {view.name} position {p:g} is outside the volume "
                              f"({_AXIS_NAMES[a]} in [{lower[a]:g}, {upper[a]:g}])")
        filt = get_filter(reconstruct)
        h, v = view.horizontal, view.vertical
        points = np.empty((volume.shape[h], volume.shape[v], 3))
        points[..., a] = p
        points[..., h] = (volume.origin[h] + volume.spacing[h] * np.arange(volume.shape[h]))[:, None]
        points[..., v] = (volume.origin[v] + volume.spacing[v] * np.arange(volume.shape[v]))[None, :]
        plane = np.asarray(filt(volume, points), dtype=np.float64)
        if plane.shape != points.shape[:-1] or not np.all(np.isfinite(plane)):
            raise VolkitError(f"slice_plane: the reconstruction filter {getattr(filt, '__name__', filt)!r} must "
                              f"return one finite value per point, shape {points.shape[:-1]}, got {plane.shape}")
    return Slice(_display(plane, view, convention), _extent(volume, view, convention))


def window_level(values, window, level) -> np.ndarray:
    """The radiology window: ``clip((values - (level - window/2)) / window, 0, 1)``.

    Values at or below ``level - window/2`` show black (0), at or above ``level + window/2`` white (1),
    linearly in between; ``level`` itself shows mid-grey 0.5. In Hounsfield units for CT: the presets of
    :data:`WINDOWS` (:func:`preset_window`) are soft tissue W400/L40, brain W80/L40, bone W1800/L400,
    lung W1500/L-600, and others.

    Parameters
    ----------
    values : array_like
        Data values (finite).
    window : float
        The width of the displayed range, > 0, in data units.
    level : float
        Its centre, in data units.

    Returns
    -------
    ndarray of float64
        Display values in [0, 1], the shape of ``values``.
    """
    try:
        x = np.asarray(values, dtype=np.float64)
        w, c = float(window), float(level)
    except (TypeError, ValueError):
        raise VolkitError("window_level: values, window and level must be numbers") from None
    if not (np.isfinite(w) and w > 0):
        raise VolkitError(f"window_level: window must be a finite width > 0 in data units, got {window!r}")
    if not np.isfinite(c):
        raise VolkitError(f"window_level: level must be a finite number (data units), got {level!r}")
    if not np.all(np.isfinite(x)):
        raise VolkitError("window_level: values contain NaN or inf; clean the data first (volkit.filters)")
    return np.clip(window_fraction(x, w, c), 0.0, 1.0)


def preset_window(name: str, units: str = "hu", mu_water: float = MU_WATER) -> tuple[float, float]:
    """A CT window preset ``(window, level)`` from :data:`WINDOWS`, in Hounsfield units or in 1/cm.

    The presets are in HU (soft tissue W400/L40, brain W80/L40, bone W1800/L400, lung W1500/L-600, ...).
    For a volume of linear attenuation (``units="mu"``, as :func:`volkit.acquire.ct.shepp_logan` makes by
    default) they are converted with ``mu = mu_water (1 + HU / 1000)``: the level maps like a value, the
    width scales by ``mu_water / 1000``.

    Parameters
    ----------
    name : str
        A key of :data:`WINDOWS`.
    units : {"hu", "mu"}
        The units of the data the window is for.
    mu_water : float
        Attenuation of water in 1/cm (``units="mu"``).

    Returns
    -------
    (float, float)
        ``(window, level)`` in the data's units.
    """
    try:
        w, c = WINDOWS[name]
    except (KeyError, TypeError):
        raise VolkitError(f"unknown window preset {name!r}; valid presets: {', '.join(sorted(WINDOWS))}") from None
    if units == "hu":
        return float(w), float(c)
    if units == "mu":
        return float(mu_water * w / 1000.0), float(mu_water * (1.0 + c / 1000.0))
    raise VolkitError(f"preset_window: units must be 'hu' (Hounsfield) or 'mu' (1/cm), got {units!r}")


def _vector(v, name):
    a = np.asarray(v, dtype=np.float64).reshape(-1)
    if a.shape != (3,) or not np.all(np.isfinite(a)):
        raise VolkitError(f"ray_on_slice: {name} must be 3 finite numbers, got {v!r}")
    return a


def ray_on_slice(ray_origin, ray_direction, t_enter, t_exit, axis, position, *, record=None) -> RayOnSlice:
    """The marched part of a ray, ``origin + t direction`` for ``t_enter <= t <= t_exit``, drawn on a slice.

    The slice's 2D coordinates are world coordinates of the view's horizontal and vertical axes (``x, y``
    axial, ``x, z`` coronal, ``y, z`` sagittal), the same whichever convention the image is shown in: plot
    them over ``imshow(image, extent=extent)`` of :func:`slice_plane`. The segment is the orthogonal
    projection of the marched part onto the plane; it crosses the plane at ``t = (position - o_n) / d_n``
    when that lies in ``[t_enter, t_exit]``. A ray along the normal projects to a point, a ray in the plane
    onto itself.

    Parameters
    ----------
    ray_origin, ray_direction : (3,)
        The ray, in world coordinates; ``t`` is measured along ``ray_direction`` as given (a record's
        ``direction`` is a unit vector).
    t_enter, t_exit : float
        The marched interval (a record's ``t_enter`` and ``t_exit``).
    axis : {"axial", "coronal", "sagittal"}
    position : float
        The plane's world coordinate along the view's normal (z, y or x).
    record : RayRecord, optional
        Its sample positions are projected too (:func:`volkit.trace`).

    Returns
    -------
    RayOnSlice
        ``segment`` (2, 2) or None, ``crossing`` (2,) or None, ``t_cross``, ``samples`` (n, 2) and
        ``offsets`` (n,) (None without a record).

    Examples
    --------
    >>> r = ray_on_slice((0, 0, -5), (0, 0, 1), 4.0, 6.0, "axial", 0.5)  # along z: a point on the axial plane
    >>> r.segment.tolist(), r.crossing.tolist(), r.t_cross
    ([[0.0, 0.0], [0.0, 0.0]], [0.0, 0.0], 5.5)
    """
    view = _view(axis)
    o, d = _vector(ray_origin, "ray_origin"), _vector(ray_direction, "ray_direction")
    if not np.any(d):
        raise VolkitError("ray_on_slice: ray_direction must be a non-zero vector")
    try:
        te, tx, p = float(t_enter), float(t_exit), float(position)
    except (TypeError, ValueError):
        raise VolkitError("ray_on_slice: t_enter, t_exit and position must be numbers") from None
    if not (np.isfinite(te) and np.isfinite(tx) and np.isfinite(p)):
        raise VolkitError(f"ray_on_slice: t_enter, t_exit and position must be finite, got {t_enter!r}, {t_exit!r}, "
                          f"{position!r}")
    keep = [view.horizontal, view.vertical]
    a = view.normal
    segment = crossing = t_cross = None
    if tx > te:
        segment = np.stack([o + te * d, o + tx * d])[:, keep]
        if d[a] != 0:
            t = (p - o[a]) / d[a]
            if te <= t <= tx:
                t_cross, crossing = float(t), (o + t * d)[keep]
    samples = offsets = None
    if record is not None:
        if not isinstance(record, RayRecord):
            raise VolkitError(f"ray_on_slice: record must be a volkit.RayRecord (volkit.trace), got {type(record).__name__}")
        pos = np.asarray(record.position, dtype=np.float64).reshape(-1, 3)
        samples, offsets = pos[:, keep], pos[:, a] - p
    return RayOnSlice(segment, crossing, t_cross, samples, offsets)


def _ray_args(ray):
    """``(origin, direction, t_enter, t_exit, record)`` of a RayRecord or a 4-tuple."""
    if ray is None:
        return None
    if isinstance(ray, RayRecord):
        return ray.origin, ray.direction, ray.t_enter, ray.t_exit, ray
    try:
        o, d, te, tx = ray
    except (TypeError, ValueError):
        raise VolkitError("plot_slices: ray must be a volkit.RayRecord (volkit.trace) or a tuple (origin, direction, "
                          "t_enter, t_exit)") from None
    return o, d, te, tx, None


def _default_positions(volume: Volume, ray, views) -> dict:
    """Node indices per view: through the middle of the marched ray, else through the volume's centre."""
    centre = volume.center
    if ray is not None and float(ray[3]) > float(ray[2]):
        centre = np.asarray(ray[0], float) + 0.5 * (float(ray[2]) + float(ray[3])) * np.asarray(ray[1], float)
    return {v: slice_index(volume, v, centre[VIEWS[v].normal]) for v in views}


def _world(volume: Volume, view: View, where) -> float:
    if _is_index(where):
        return float(volume.origin[view.normal] + int(where) * volume.spacing[view.normal])
    return float(where)


def _draw_segment(ax, segment, extent):
    """The marched segment: a line from the entry (a dot) with an arrowhead at the exit, where it has a length."""
    ax.plot(*segment.T, "-", color="tab:orange", lw=1.5)
    ax.plot(*segment[0], "o", color="tab:orange", ms=4)
    size = max(abs(extent[1] - extent[0]), abs(extent[3] - extent[2]))
    if np.hypot(*(segment[1] - segment[0])) > 0.02 * size:
        ax.annotate("", xy=segment[1], xytext=segment[0] + 0.9 * (segment[1] - segment[0]),
                    arrowprops=dict(arrowstyle="-|>", color="tab:orange", lw=1.5))


def plot_slices(volume, *, ray=None, window=None, level=None, axes=None, positions=None, views=tuple(VIEWS),
                reconstruct="trilinear", convention="radiological", cmap="gray", units="data units", colorbar=True):
    """The three views of a volume under a window, the marched ray and its samples drawn, a colourbar in data units.

    Each view shows :func:`window_level` of its :func:`slice_plane`, dashed lines where the other two planes
    cut it, and, given a ray, its marched segment (orange, from a dot at the entry to an arrowhead at the exit), the point where it crosses the plane (a circled
    cross) and the record's samples (dots; filled within half a voxel of the plane, hollow further away).

    Parameters
    ----------
    volume : Volume or Scene
        An axis-aligned scalar volume.
    ray : RayRecord or (origin, direction, t_enter, t_exit), optional
        The ray to draw (a record's samples are drawn too).
    window, level : float, optional
        The display window in data units (:func:`preset_window` for the CT presets); default the range of
        the three slices.
    axes : sequence of matplotlib Axes, optional
        One per view; default a new figure.
    positions : dict, optional
        View name -> node index (int) or world position (float); default the nodes nearest the middle of
        the marched ray, else the volume's centre.
    views : sequence of str
        The views to draw, in order (default axial, coronal, sagittal).
    reconstruct : str or callable
        The filter for positions between nodes (:func:`slice_plane`).
    convention : {"radiological", "neurological"}
    cmap : str
        The colour map of the display values.
    units : str
        Names the data's units on the colourbar (e.g. ``"HU"``, ``"1/cm"``).
    colorbar : bool
        Add the colourbar (default True); an application redrawing the same axes (the explorer) adds it once.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    volume = _volume(volume, "plot_slices")
    _check_convention(convention)
    views = [_view(v).name for v in views]
    if not views:
        raise VolkitError("plot_slices: views must name at least one of axial, coronal, sagittal")
    ray = _ray_args(ray)
    where = _default_positions(volume, ray, views)
    for key, value in dict(positions or {}).items():
        _view(key)
        where[key] = value
    shown = {v: slice_plane(volume, v, where[v], reconstruct=reconstruct, convention=convention) for v in views}
    if (window is None) != (level is None):
        raise VolkitError("plot_slices: give both window and level (data units), or neither for the slices' range")
    if window is None:
        lo = min(float(s.image.min()) for s in shown.values())
        hi = max(float(s.image.max()) for s in shown.values())
        window, level = (hi - lo if hi > lo else 1.0), 0.5 * (lo + hi)
    window_level(0.0, window, level)  # checks window and level before any figure exists
    if axes is None:
        fig, axes = plt.subplots(1, len(views), figsize=(4.2 * len(views) + 1.2, 4.4), constrained_layout=True,
                                 squeeze=False)
        axes = list(axes[0])
    else:
        axes = list(np.ravel(axes)) if not hasattr(axes, "imshow") else [axes]
        if len(axes) != len(views):
            raise VolkitError(f"plot_slices: axes must hold one axes per view ({len(views)}), got {len(axes)}")
        fig = axes[0].figure
    planes = {v: _world(volume, VIEWS[v], where[v]) for v in views}
    for ax, name in zip(axes, views):
        view, (image, extent) = VIEWS[name], shown[name]
        ax.imshow(window_level(image, window, level), extent=extent, cmap=cmap, vmin=0.0, vmax=1.0,
                  interpolation="nearest")
        for other in views:  # where the other planes cut this one
            o = VIEWS[other].normal
            if o == view.horizontal:
                ax.axvline(planes[other], color="gold", lw=0.7, ls="--", alpha=0.8)
            elif o == view.vertical:
                ax.axhline(planes[other], color="gold", lw=0.7, ls="--", alpha=0.8)
        if ray is not None:
            r = ray_on_slice(*ray[:4], name, planes[name], record=ray[4])
            if r.samples is not None and len(r.samples):
                near = np.abs(r.offsets) <= 0.5 * float(volume.spacing[view.normal])
                ax.plot(*r.samples[~near].T, "o", ms=2.5, mfc="none", mec="cyan", mew=0.6)
                ax.plot(*r.samples[near].T, "o", ms=3, color="cyan")
            if r.segment is not None:
                _draw_segment(ax, r.segment, extent)
            if r.crossing is not None:
                ax.plot(*r.crossing, "o", ms=9, mfc="none", mec="red", mew=1.2)
                ax.plot(*r.crossing, "+", ms=9, color="red", mew=1.2)
        ax.set_xlim(extent[0], extent[1])
        ax.set_ylim(extent[2], extent[3])
        xl, yl = view.labels()
        ax.set_xlabel(xl, fontsize=8)
        ax.set_ylabel(yl, fontsize=8)
        ax.tick_params(labelsize=7)
        ax.locator_params(nbins=5)
        at = where[name]
        node = f" (node {at})" if _is_index(at) else ""
        ax.set_title(f"{name}, {_AXIS_NAMES[view.normal]} = {planes[name]:.3g}{node}", fontsize=9)
    if colorbar:
        cbar = fig.colorbar(ScalarMappable(Normalize(level - 0.5 * window, level + 0.5 * window), cmap=cmap), ax=axes,
                            shrink=0.85)
        cbar.set_label(f"{volume.name} [{units}], W {window:.3g} L {level:.3g}", fontsize=8)
        cbar.ax.tick_params(labelsize=7)
    return fig
