"""Bringing a matplotlib window up to date by drawing only what changed: the explorer's updates.

A full drawing of the explorer's window (some 30 axes and texts) costs far more than what a control changes
(the image, the four plots, the title, the hint, the control itself). :class:`Redrawer` keeps the window's
*frame*, the figure drawn without the artists a sample step moves and without the widgets' animated buttons
(matplotlib leaves those out of a drawing and the widgets draw them after it), and, for each of the figure's
top-level artists (its axes and texts), the box of the pixels its drawing changed. An update:

1. restores the frame;
2. takes the top-level artists matplotlib marked stale (a change marks an artist and its parents stale) and the
   boxes their pixels were in; it sets those boxes back to the figure's background and draws there, in the
   figure's order, every top-level artist whose pixels reach them, then puts back the pixels outside the boxes.
   Where a changed artist's new pixels reach outside the boxes, the boxes grow and this is done again;
3. keeps the result as the new frame, draws the animated and the moving artists on it and blits.

So the frame is, pixel for pixel, a full drawing of the figure without the moving artists (an artist's pixels
cannot spill past the box its drawing changed), and the moving artists are drawn last, over the axes' spines, as a
blit draws them. The moving artists do not mark their axes stale (their changes are drawn at every update).
A drawing by anyone else (the window's first drawing, a resize, ``canvas.draw()``, saving) makes the next update
capture a new frame with one full drawing, measuring where each top-level artist draws.

Canvases that cannot blit, and figures with a layout engine (which moves axes at each full drawing), are drawn in
full (``draw_idle``). Used by :mod:`volkit.gpu.explore`; it imports matplotlib only.
"""

from __future__ import annotations

import numpy as np

__all__ = ["Redrawer"]

#: How many times an update may grow its boxes before it falls back to a full drawing.
MAX_GROWTH = 3


def _changed_box(before, after):
    """The box (row0, row1, col0, col1; ends excluded, row 0 at the top) of the pixels that differ, or None."""
    diff = before.view(np.uint32)[..., 0] != after.view(np.uint32)[..., 0]
    rows = np.flatnonzero(diff.any(axis=1))
    if not len(rows):
        return None
    cols = np.flatnonzero(diff.any(axis=0))
    return int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1


def _looks(artist):
    """What an animated collection (a radio or check button's marks) shows, to compare; None for other artists."""
    from matplotlib.collections import Collection

    if not isinstance(artist, Collection):
        return None
    return (artist.get_visible(), artist.axes.get_visible(), *(np.asarray(f()).tobytes() for f in (
        artist.get_facecolor, artist.get_edgecolor, artist.get_offsets, artist.get_sizes)))


def _union(a, b):
    if a is None:
        return b
    if b is None:
        return a
    return min(a[0], b[0]), max(a[1], b[1]), min(a[2], b[2]), max(a[3], b[3])


def _meets(box, boxes):
    return box is not None and any(box[0] < b[1] and b[0] < box[1] and box[2] < b[3] and b[2] < box[3] for b in boxes)


def _inside(box, boxes):
    return box is None or any(b[0] <= box[0] and box[1] <= b[1] and b[2] <= box[2] and box[3] <= b[3] for b in boxes)


class Redrawer:
    """Partial updates of one figure on an Agg-based canvas that blits (module docstring).

    Create it before any widget of the figure, so that its handler of the canvas's ``draw_event`` runs first.

    Parameters
    ----------
    fig : matplotlib Figure
    pad : int
        Pixels added around each box (antialiasing reaches a pixel past a shape's edge; the boxes are measured,
        so this is a margin only).
    """

    def __init__(self, fig, pad: int = 1):
        self.fig, self.pad = fig, int(pad)
        self._frame = None  # (renderer, the figure without the moving and animated artists as an array)
        self._background = None  # the figure's patch alone (what a full drawing starts from)
        self._decorated = None  # (what the animated artists show, the frame with them drawn on it)
        self._ink = {}  # id(top-level artist) -> (artist, the box its drawing changed or None)
        self._cut = {}  # id(moving artist) -> (artist, its stale callback, kept while it moves)
        self._capturing = False
        #: Counters: full drawings made to capture a frame, and partial updates.
        self.captures = self.updates = 0
        #: The top-level artists the last update drew (for tests and the benchmark).
        self.redrawn = []
        self.cid = fig.canvas.mpl_connect("draw_event", self._on_draw)

    # ---- the public side -------------------------------------------------------------------------------------
    def update(self, moving=()):
        """Bring the canvas up to date: redraw what changed on the kept frame, then ``moving`` over it, and blit.

        Parameters
        ----------
        moving : list of matplotlib artists
            The artists drawn over the frame at every update (a sample step's highlight, markers and numbers); they
            are left out of the frame.
        """
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        canvas = self.fig.canvas
        if (not (isinstance(canvas, FigureCanvasAgg) and getattr(canvas, "supports_blit", False))
                or self.fig.get_layout_engine() is not None):
            canvas.draw_idle()
            return
        moving = self._set_moving(moving)
        shown = [a.get_visible() for a in moving]
        for a in moving:
            a.set_visible(False)
        try:
            renderer = canvas.get_renderer()
            if self._frame is None or self._frame[0] is not renderer or not self._partial(renderer, moving):
                self._capture(canvas)
                renderer = canvas.get_renderer()
        finally:
            for a, v in zip(moving, shown):
                a.set_visible(v)
        self._present(renderer, moving)

    def invalidate(self):
        """Forget the frame: the next update captures a new one with a full drawing."""
        self._frame = None

    def disconnect(self):
        """Stop watching the canvas and give the moving artists back their stale callbacks."""
        self.fig.canvas.mpl_disconnect(self.cid)
        self._set_moving(())

    # ---- the frame -------------------------------------------------------------------------------------------
    def _on_draw(self, event):
        if not self._capturing:
            self._frame = None  # somebody else drew the figure (with the moving artists in it)

    def _children(self):
        """The figure's top-level artists in its drawing order (matplotlib's Figure.draw)."""
        fig = self.fig
        return sorted((a for a in fig.get_children() if a is not fig.patch and not a.get_animated()),
                      key=lambda a: a.get_zorder())

    @staticmethod
    def _buffer(renderer):
        return np.asarray(renderer.buffer_rgba())

    def _box(self, artist, changed, height):
        """Where an artist's pixels are: the box its drawing changed, and an axes' own box (its face may be the
        background's colour and change nothing, yet hide what lies under it)."""
        if hasattr(artist, "bbox") and hasattr(artist, "get_position") and artist.get_visible():
            x0, y0, x1, y1 = artist.bbox.extents
            own = (max(0, int(np.floor(height - y1))), int(np.ceil(height - y0)), max(0, int(np.floor(x0))),
                   int(np.ceil(x1)))
            changed = _union(changed, own)
        return changed

    def _capture(self, canvas):
        """A full drawing that measures each top-level artist's box and keeps the frame."""
        children = self._children()
        state = {}

        def measured(artist, draw):
            def wrapper(renderer, *args, **kwargs):
                buf = self._buffer(renderer)
                before = state.get("last")
                if before is None:
                    before = state["background"] = buf.copy()
                draw(renderer, *args, **kwargs)
                after = buf.copy()
                box = self._box(artist, _changed_box(before, after), buf.shape[0])
                self._ink[id(artist)] = (artist, box)
                state["last"] = after
            return wrapper

        for a in children:
            a.draw = measured(a, a.draw)
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        self._ink = {}
        self._capturing = True
        try:
            FigureCanvasAgg.draw(canvas)  # into the buffer now (some toolkits' draw() only queues a drawing)
        finally:
            self._capturing = False
            for a in children:
                a.__dict__.pop("draw", None)
        renderer = canvas.get_renderer()
        buf = self._buffer(renderer)
        # the frame is the figure before the draw event's handlers (the widgets' animated buttons) drew on it
        frame = state.get("last")
        self._background = state.get("background")
        if frame is None:  # nothing but the patch
            frame = buf.copy()
            self._background = frame.copy()
        self._frame = (renderer, frame)
        self._decorated = None
        for a in children:
            a.stale = False  # drawn (an empty text or a hidden axes returns before saying so)
        self.captures += 1
        self.redrawn = list(children)

    def _partial(self, renderer, moving) -> bool:
        """Redraw the stale top-level artists on the frame (module docstring); False: a full drawing is needed."""
        buf = self._buffer(renderer)
        frame = self._frame[1]
        if buf.shape != frame.shape:
            return False
        children = self._children()
        moving_ids = {id(a) for a in moving}  # a top-level moving artist is drawn over the frame, never in it
        stale = [a for a in children if a.stale and id(a) not in moving_ids]
        if not stale:
            self.redrawn = []
            return True
        if any(id(a) not in self._ink or self._ink[id(a)][0] is not a for a in children):
            return False  # an artist added since the frame: where it draws is not known
        buf[...] = frame
        boxes = [self._ink[id(a)][1] for a in stale if self._ink[id(a)][1] is not None]
        stale_ids = {id(a) for a in stale}
        h, w = buf.shape[:2]
        for _ in range(MAX_GROWTH):
            rects = [(max(0, r0 - self.pad), min(h, r1 + self.pad), max(0, c0 - self.pad), min(w, c1 + self.pad))
                     for r0, r1, c0, c1 in boxes]
            drawn = [a for a in children if id(a) in stale_ids or _meets(self._ink[id(a)][1], rects)]
            # nothing is drawn outside the boxes of what is drawn (a stale artist's new pixels are checked below)
            u0, u1, v0, v1 = None, None, None, None
            for box in rects + [self._ink[id(a)][1] for a in drawn if self._ink[id(a)][1] is not None]:
                u0, u1, v0, v1 = _union((u0, u1, v0, v1) if u0 is not None else None, box)
            kept = buf[u0:u1, v0:v1].copy()
            fresh = [a for a in children if not a.stale]
            for r0, r1, c0, c1 in rects:
                buf[r0:r1, c0:c1] = self._background[r0:r1, c0:c1]
            new = {}
            for a in drawn:
                if id(a) in stale_ids:
                    before = buf.copy()
                    a.draw(renderer)
                    new[id(a)] = self._box(a, _changed_box(before, buf), h)
                else:
                    a.draw(renderer)
            grown = [b for b in new.values() if not _inside(b, rects)]
            if not grown:
                inside = [buf[r0:r1, c0:c1].copy() for r0, r1, c0, c1 in rects]
                buf[u0:u1, v0:v1] = kept
                for (r0, r1, c0, c1), pixels in zip(rects, inside):
                    buf[r0:r1, c0:c1] = pixels
                for a in stale:  # where it may draw: where it drew before or now (fewer regrowths next time)
                    self._ink[id(a)] = (a, _union(self._ink[id(a)][1], new[id(a)]))
                # drawn; or marked by this drawing itself (an axes' drawing updates its twin's ticks, unchanged)
                for a in drawn + fresh:
                    a.stale = False
                frame[u0:u1, v0:v1] = buf[u0:u1, v0:v1]
                self._decorated = None
                self.updates += 1
                self.redrawn = drawn
                return True
            buf[...] = frame
            boxes = boxes + grown
        return False

    def _present(self, renderer, moving):
        """The frame with the animated artists (the widgets' buttons, drawn on a copy kept until they change) and the
        moving artists over it, blitted."""
        buf = self._buffer(renderer)
        animated = [c for ax in self.fig.axes for c in ax.get_children() if c.get_animated()]
        # the widgets draw their animated artists themselves (which leaves them not stale): compare what they show
        looks = [_looks(a) for a in animated]
        if self._decorated is None or self._decorated[0] != looks or None in looks:
            buf[...] = self._frame[1]
            for a in animated:
                if a.get_visible() and a.axes.get_visible():
                    a.draw(renderer)
            self._decorated = (looks, buf.copy())
        else:
            buf[...] = self._decorated[1]
        for a in moving:
            if a.get_visible() and (a.axes is None or a.axes.get_visible()):
                a.draw(renderer)
        self.fig.canvas.blit(self.fig.bbox)

    def _set_moving(self, moving):
        """Keep ``moving``'s changes from marking their parents stale; artists that stop moving mark them again."""
        moving = list(moving)
        ids = {id(a) for a in moving}
        for key, (a, callback) in list(self._cut.items()):
            if key not in ids:  # drawn in the frame again: its parent is redrawn with it
                del self._cut[key]
                a.stale_callback = callback
                a.stale = True
        for a in moving:
            if id(a) not in self._cut:
                a.stale = True  # the frame may hold it: its parent is redrawn without it
                self._cut[id(a)] = (a, a.stale_callback)
                a.stale_callback = None
        return moving
