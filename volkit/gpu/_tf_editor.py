"""The explorer's transfer-function editor: control points of sigma_t and of the colour over the data's histogram.

:class:`TFEditor` draws, on one matplotlib axes and its twin, the data's histogram (grey, log counts), the
piecewise-linear ``sigma_t`` (black, left axis) and the emission's red, green and blue (right axis) through
their control points. Dragging a point moves it: up and down changes its ``sigma_t`` or its colour channel,
left and right its data value (between its neighbours; the two end points stay on the domain). Each move hands
a new :class:`volkit.TransferFunction` (:meth:`TransferFunction.from_points`, the albedo kept) to a callback.
Used by :mod:`volkit.gpu.explore`; the points are also moved by :meth:`TFEditor.move` (tests, lessons).
"""

from __future__ import annotations

import numpy as np

from .._errors import VolkitError
from .._transfer import TransferFunction

__all__ = ["TFEditor", "control_points"]

#: Control points sampled from a transfer function that has none (an analytic one).
SAMPLED_POINTS = 9
#: What a point is: its sigma_t, or one colour channel of its emission.
CURVES = ("sigma_t", "red", "green", "blue")
_COLOURS = ("black", "tab:red", "tab:green", "tab:blue")


def control_points(tf: TransferFunction):
    """The editable points of ``tf``: its own control points, or ``SAMPLED_POINTS`` samples across its domain.

    Parameters
    ----------
    tf : volkit.TransferFunction

    Returns
    -------
    values : (n,) array
    sigma_t : (n,) array
    emission : (n, 3) array
    albedo : (n, 3) array or None
        None for a medium that does not scatter.
    """
    if tf.points is not None:
        v, s, e = (np.array(a, dtype=np.float64) for a in tf.points)
    else:
        v = np.linspace(*tf.domain, SAMPLED_POINTS)
        s, e = (np.array(a, dtype=np.float64) for a in tf(v))
    albedo = np.array(tf.albedo(v), dtype=np.float64) if tf.scatters else None
    return v, s, e.reshape(len(v), 3), albedo


class TFEditor:
    """Draggable control points of a transfer function on ``ax`` (and a twin axes for the colour).

    Parameters
    ----------
    ax : matplotlib Axes
    data : array
        The volume's values (a histogram of them is drawn behind the curves).
    on_change : callable
        ``on_change(tf, preview)``: called at each move with the new transfer function; ``preview`` is True
        while a point is being dragged.
    pick_radius : float
        How near a press must be to a point, in points (1/72 inch).
    """

    def __init__(self, ax, data, on_change, pick_radius=7.0):
        self.ax, self.on_change, self.pick_radius = ax, on_change, float(pick_radius)
        self.ax2 = ax.twinx()
        self.data = np.asarray(data, dtype=np.float64)
        self.drag = None  # (curve index, point index) while a point is dragged
        self.tf = None
        self._hist = None
        ax.set_navigate(False)
        self.ax2.set_navigate(False)
        ax.set_ylabel("sigma_t", fontsize=7)
        self.ax2.set_ylabel("emission", fontsize=7)
        for a in (ax, self.ax2):
            a.tick_params(labelsize=6)
        self.lines = [(ax if c == 0 else self.ax2).plot([], [], "-o", color=col, ms=4, lw=1.2)[0]
                      for c, col in enumerate(_COLOURS)]

    @property
    def artists(self):
        """The editor's axes (both: the twin holds the colour); a move changes only :attr:`lines` in them."""
        return [self.ax, self.ax2]

    def load(self, tf: TransferFunction):
        """Show ``tf``'s control points (its own or sampled, :func:`control_points`) over the histogram.

        Parameters
        ----------
        tf : volkit.TransferFunction
        """
        self.source = tf
        self.values, self.sigma_t, self.emission, self.albedo = control_points(tf)
        lo, hi = tf.domain
        self.tf = None  # no edit yet: the explorer renders ``source`` itself until a point moves
        ax = self.ax
        if self._hist is not None:
            self._hist.remove()
        counts, edges = np.histogram(self.data[np.isfinite(self.data)], bins=64, range=(lo, hi))
        top_s = 2.0 * max(float(self.sigma_t.max()), 1e-3)
        top_e = 2.0 * max(float(self.emission.max()), 1e-3)
        height = np.log1p(counts) / max(np.log1p(counts.max()), 1.0) * 0.9 * top_s
        # one filled step patch (not 64 bars: a drag redraws this axes at every motion)
        self._hist = ax.stairs(height, edges, fill=True, color="0.85", zorder=0)
        ax.set_xlim(lo, hi)
        ax.set_ylim(0.0, top_s)
        self.ax2.set_ylim(0.0, top_e)
        self._refresh()

    def _refresh(self):
        self.lines[0].set_data(self.values, self.sigma_t)
        for c in range(3):
            self.lines[c + 1].set_data(self.values, self.emission[:, c])

    def current(self) -> TransferFunction:
        """The transfer function through the points as they are now.

        Returns
        -------
        volkit.TransferFunction
        """
        name = self.source.name if self.source.name.endswith("(edited)") else f"{self.source.name} (edited)"
        return TransferFunction.from_points(self.values, self.sigma_t, self.emission, name=name, albedo=self.albedo)

    def move(self, curve, i, value=None, y=None, preview=False):
        """Move control point ``i``: its data value and/or its height on ``curve``; then call ``on_change``.

        Parameters
        ----------
        curve : "sigma_t", "red", "green" or "blue" (or its index in :data:`CURVES`)
        i : int
            The point's index.
        value : float, optional
            Its new data value, kept strictly between its neighbours (the end points keep theirs).
        y : float, optional
            Its new ``sigma_t`` or colour channel, clipped to the axis (0 to twice the largest at the start).
        preview : bool
            Passed on to ``on_change`` (a drag in progress).

        Returns
        -------
        volkit.TransferFunction
            The new transfer function.
        """
        c = CURVES.index(curve) if isinstance(curve, str) else int(curve)
        n = len(self.values)
        if not (0 <= c < len(CURVES)) or not (0 <= int(i) < n):
            raise VolkitError(f"TFEditor.move: curve must be one of {', '.join(CURVES)} and i in 0..{n - 1}, "
                              f"got {curve!r}, {i!r}")
        i = int(i)
        if value is not None and 0 < i < n - 1:
            lo, hi = self.values[i - 1], self.values[i + 1]
            gap = 1e-3 * (hi - lo)
            self.values[i] = float(np.clip(value, lo + gap, hi - gap))
        if y is not None:
            top = (self.ax if c == 0 else self.ax2).get_ylim()[1]
            y = float(np.clip(y, 0.0, top))
            if c == 0:
                self.sigma_t[i] = y
            else:
                self.emission[i, c - 1] = y
        self._refresh()
        self.tf = self.current()
        self.on_change(self.tf, preview)
        return self.tf

    # ---- mouse -------------------------------------------------------------------------------------------------
    def pick(self, event):
        """The ``(curve, point)`` nearest to a mouse event within ``pick_radius``, else None.

        Parameters
        ----------
        event : matplotlib.backend_bases.MouseEvent

        Returns
        -------
        tuple of int or None
        """
        if event.inaxes not in (self.ax, self.ax2):
            return None
        radius = self.pick_radius * self.ax.figure.dpi / 72.0
        best, where = radius, None
        for c, line in enumerate(self.lines):
            xy = line.axes.transData.transform(np.column_stack(line.get_data()))
            d = np.hypot(xy[:, 0] - event.x, xy[:, 1] - event.y)
            k = int(np.argmin(d))
            if d[k] < best or where is None and d[k] <= best:  # a tie goes to the first curve (sigma_t)
                best, where = d[k], (c, k)
        return where

    def on_mouse(self, event) -> bool:
        """A mouse event: a press picks the point under it, a motion drags it there (a preview), a release ends the
        drag.

        Parameters
        ----------
        event : matplotlib.backend_bases.MouseEvent
            ``button_press_event``, ``motion_notify_event`` or ``button_release_event``.

        Returns
        -------
        bool
            True when the event concerned a point (picked, moved or released).
        """
        if event.name == "button_press_event":
            self.drag = self.pick(event) if event.button == 1 else None
            return self.drag is not None
        if event.name == "button_release_event":
            dragged, self.drag = self.drag is not None, None
            return dragged
        if self.drag is None or event.x is None:
            return False
        c, i = self.drag
        value, y = self.lines[c].axes.transData.inverted().transform((event.x, event.y))
        self.move(c, i, value=value, y=y, preview=True)
        return True
