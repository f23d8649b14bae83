"""The explorer's slice panel: an axial, coronal or sagittal slice with the traced ray drawn on it.

:class:`SlicePanel` shows, on one matplotlib axes, the plane of :func:`volkit.slices.slice_plane` through the
middle of the traced ray's marched part (window/level over the transfer function's domain), the ray's marched
segment projected onto it (:func:`volkit.slices.ray_on_slice`), its samples and the current sample. A click on
the panel shows the next view. Used by :mod:`volkit.gpu.explore`.
"""

from __future__ import annotations

import numpy as np

from .._errors import VolkitError

__all__ = ["SlicePanel"]


class SlicePanel:
    """The slice view of the explorer.

    Parameters
    ----------
    ax : matplotlib Axes
    volume : volkit.Volume
        Axis-aligned and scalar (others are refused with a message on the panel).
    window, level : float
        The display window (:func:`volkit.slices.window_level`).
    """

    def __init__(self, ax, volume, window, level):
        self.ax, self.volume, self.window, self.level = ax, volume, float(window), float(level)
        self.view = "axial"
        self.index = None  # the node index of the plane shown
        self.ray = None  # the RayOnSlice drawn
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_frame_on(False)  # no spines over the marker (a blitted marker is drawn after them)
        ax.set_navigate(False)
        self.image = None
        self.segment = ax.plot([], [], "-", color="tab:orange", lw=1.2)[0]
        self.samples = ax.plot([], [], ".", color="yellow", ms=1.5, alpha=0.6)[0]
        self.marker = ax.plot([], [], "o", ms=6, mfc="none", mew=1.5, color="orange")[0]
        self.note = ax.text(0.5, 0.5, "click a pixel:\nits ray on a slice", transform=ax.transAxes, ha="center",
                            va="center", fontsize=7)
        self._title()

    def _title(self):
        where = "" if self.index is None else f" {self.index}"
        self.ax.set_title(f"{self.view} slice{where} (click: next view)", fontsize=8, loc="left", pad=2)

    def next_view(self, record=None, sample=0):
        """Show the next of the axial, coronal and sagittal views.

        Parameters
        ----------
        record : volkit.RayRecord, optional
            The traced ray to draw.
        sample : int
            The current sample.
        """
        from ..slices import VIEWS

        names = list(VIEWS)
        self.view = names[(names.index(self.view) + 1) % len(names)]
        self.show(record, sample)

    def show(self, record, sample=0):
        """Draw ``record``'s ray on the slice through the middle of its marched part (None: the volume's centre).

        Parameters
        ----------
        record : volkit.RayRecord or None
        sample : int
            The current sample (marked).
        """
        from .. import slices

        vol = self.volume
        try:
            centre = vol.center
            if record is not None and record.t_exit > record.t_enter:
                centre = record.origin + 0.5 * (record.t_enter + record.t_exit) * record.direction
            view = slices.VIEWS[self.view]
            self.index = slices.slice_index(vol, self.view, centre[view.normal])
            plane = slices.slice_plane(vol, self.view, self.index)
        except VolkitError as exc:
            self.note.set_text(f"no slices: {exc}")
            return
        shown = slices.window_level(plane.image, self.window, self.level)
        if self.image is None:
            self.image = self.ax.imshow(shown, extent=plane.extent, cmap="gray", vmin=0.0, vmax=1.0,
                                        interpolation="nearest", zorder=0)
        else:
            self.image.set_data(shown)
            self.image.set_extent(plane.extent)
        self.ax.set_xlim(plane.extent[0], plane.extent[1])
        self.ax.set_ylim(plane.extent[2], plane.extent[3])
        self.note.set_text("")
        self.ray = None
        if record is not None:
            position = float(vol.origin[view.normal] + self.index * vol.spacing[view.normal])
            self.ray = slices.ray_on_slice(record.origin, record.direction, record.t_enter, record.t_exit, self.view,
                                           position, record=record)
        seg = self.ray.segment if self.ray is not None else None
        self.segment.set_data(*(seg.T if seg is not None else ([], [])))
        pts = self.ray.samples if self.ray is not None else None
        self.samples.set_data(*(pts.T if pts is not None and len(pts) else ([], [])))
        self._title()
        self.mark(sample)

    def mark(self, sample):
        """Mark sample ``sample`` of the ray drawn (a sample step of the explorer).

        Parameters
        ----------
        sample : int
        """
        pts = None if self.ray is None else self.ray.samples
        if pts is None or not len(pts):
            self.marker.set_data([], [])
            return
        i = int(np.clip(sample, 0, len(pts) - 1))
        self.marker.set_data([pts[i, 0]], [pts[i, 1]])
