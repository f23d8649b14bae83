"""A monospaced text artist that draws from cached glyph images: the explorer's fast-changing numbers.

Matplotlib renders every glyph of a text anew at each drawing (FreeType, about 0.3 ms a glyph here); the
sample's numbers of the explorer, some 200 glyphs, cost most of a sample step that way. :class:`GlyphText`
renders each character once per size (into a cell of the font's advance, rounded up to whole pixels), then
composes a string by indexing those cells with numpy and draws the result as one image.
Used by :mod:`volkit.gpu.explore`; it imports matplotlib only.
"""

from __future__ import annotations

import math

import numpy as np
from matplotlib.artist import Artist
from matplotlib.colors import to_rgba
from matplotlib.font_manager import FontProperties
from matplotlib.transforms import Bbox

__all__ = ["GlyphText"]


class GlyphText(Artist):
    """Monospaced multi-line text anchored at its top left, drawn from a per-size glyph cache.

    Parameters
    ----------
    x, y : float
        The top-left corner in figure coordinates.
    text : str
    fontsize : float
        In points.
    color : matplotlib colour
    linespacing : float
        Line height in units of the font size.
    """

    def __init__(self, x, y, text="", fontsize=9.0, color="black", linespacing=1.25):
        super().__init__()
        self._xy = (float(x), float(y))
        self._text = str(text)
        self._prop = FontProperties(family="monospace", size=fontsize)
        self._rgba = np.array(to_rgba(color))
        self._linespacing = float(linespacing)
        self._cells = {}  # (dpi, char) -> (h, w) coverage in [0, 1]
        self._metrics = {}  # dpi -> (cell width, line height, baseline from the cell top)

    def get_text(self) -> str:
        """The text shown.

        Returns
        -------
        str
        """
        return self._text

    def set_text(self, text):
        """Show ``text`` (lines separated by newlines).

        Parameters
        ----------
        text : str
        """
        self._text = str(text)
        self.stale = True

    def _cell_metrics(self, renderer):
        dpi = float(renderer.dpi)
        if dpi not in self._metrics:
            w, _, _ = renderer.get_text_width_height_descent("0" * 20, self._prop, ismath=False)
            _, h, d = renderer.get_text_width_height_descent("lfdgjpq|()[]{}Th", self._prop, ismath=False)
            size_px = renderer.points_to_pixels(self._prop.get_size_in_points())
            line = max(int(math.ceil(self._linespacing * size_px)), int(math.ceil(h)) + 2)
            self._metrics[dpi] = (max(1, int(math.ceil(w / 20))), line, int(math.ceil(h - d)) + 1)
        return self._metrics[dpi]

    def _cell(self, renderer, char):
        from matplotlib.backends.backend_agg import RendererAgg

        dpi = float(renderer.dpi)
        key = (dpi, char)
        if key not in self._cells:
            cw, lh, base = self._cell_metrics(renderer)
            r = RendererAgg(cw + 2, lh, dpi)  # one spare pixel each side for the antialiased edges
            gc = r.new_gc()
            gc.set_foreground("black")
            if not char.isspace():
                r.draw_text(gc, 1, base, char, self._prop, 0)  # the baseline, in pixels from the top (Agg: y down)
            self._cells[key] = np.asarray(r.buffer_rgba())[:, 1:cw + 1, 3].astype(np.float32) / 255.0
        return self._cells[key]

    def _coverage(self, renderer):
        """The text's glyph coverage as an (rows, columns) array in [0, 1], row 0 at the top."""
        cw, lh, _ = self._cell_metrics(renderer)
        lines = self._text.split("\n")
        cols = max((len(line) for line in lines), default=0)
        out = np.zeros((lh * len(lines), cw * cols), dtype=np.float32)
        for i, line in enumerate(lines):
            if line:
                cells = [self._cell(renderer, ch) for ch in line]
                out[i * lh:(i + 1) * lh, :cw * len(line)] = np.concatenate(cells, axis=1)
        return out

    def _origin(self, renderer):
        x, y = self.figure.transFigure.transform(self._xy)
        return float(x), float(y)

    def get_window_extent(self, renderer=None):
        """The text's box in display coordinates.

        Parameters
        ----------
        renderer : matplotlib renderer, optional

        Returns
        -------
        matplotlib.transforms.Bbox
        """
        if renderer is None:
            renderer = self.figure.canvas.get_renderer()
        cw, lh, _ = self._cell_metrics(renderer)
        lines = self._text.split("\n")
        x, y = self._origin(renderer)
        return Bbox.from_extents(x, y - lh * len(lines), x + cw * max((len(s) for s in lines), default=0), y)

    def draw(self, renderer):
        """Draw the composed glyph image (the Artist interface).

        Parameters
        ----------
        renderer : matplotlib renderer
        """
        if not self.get_visible() or not self._text:
            self.stale = False
            return
        alpha = self._coverage(renderer)
        if alpha.size:
            rgba = np.empty(alpha.shape + (4,), dtype=np.uint8)
            rgba[..., :3] = np.round(255 * self._rgba[:3]).astype(np.uint8)
            rgba[..., 3] = np.round(255 * self._rgba[3] * alpha).astype(np.uint8)
            x, y = self._origin(renderer)
            gc = renderer.new_gc()
            # draw_image takes the rows from the bottom up (as matplotlib's images hand them over)
            renderer.draw_image(gc, round(x), round(y) - alpha.shape[0], np.ascontiguousarray(rgba[::-1]))
            gc.restore()
        self.stale = False

