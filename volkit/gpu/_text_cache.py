"""Rendered glyphs for matplotlib's Agg renderer: the explorer's window redraws its text from a cache.

Matplotlib (3.11) lays out every string and renders each of its glyphs anew with FreeType at every drawing, and
the explorer's window holds some 200 strings (tick labels, radio and button labels, the help, the titles): most
of the cost of a full drawing after a control change. :class:`TextCache` records, the first time a string is
drawn, the glyph images the renderer composites (its calls of ``draw_text_image``) and replays them at the next
drawings. The cache is keyed by the string, its font, angle and resolution and the fraction of a pixel of its
position (FreeType places the glyphs from it to 1/64 pixel): the same key renders the same glyph images, shifted
by whole pixels. The replay makes the same compositing calls with the same gc (colour, alpha, clip box), so the
pixels are those matplotlib draws (``tests/test_explore_events.py`` compares whole windows).

TeX is drawn by matplotlib as before; so is anything whose drawing calls more than ``draw_text_image`` (mathtext
with a fraction bar or a root, a later matplotlib): it is detected at the recording and not cached.
Used by :mod:`volkit.gpu.explore` (:meth:`TextCache.install` on the figure's renderer); it imports matplotlib only.
"""

from __future__ import annotations

import math

import matplotlib as mpl
import numpy as np

__all__ = ["TextCache"]


class _Recorder:
    """Stands in for the C++ Agg renderer while a string is drawn: keeps each glyph image and where it went."""

    def __init__(self):
        self.glyphs = []

    def draw_text_image(self, image, x, y, angle, gc):
        self.glyphs.append((np.array(image, dtype=np.uint8), int(x), int(y), angle))


class TextCache:
    """The glyph images of the plain strings drawn by Agg renderers, keyed by everything that changes their pixels.

    Parameters
    ----------
    capacity : int
        The cache is emptied when it holds this many strings (a window's text is a few hundred).
    """

    def __init__(self, capacity: int = 4096):
        self.capacity = int(capacity)
        self._strings = {}  # key -> tuple of (glyph image, column, bottom row relative to the pen's pixel, angle)
        self.hits = self.misses = 0
        #: False: the installed renderers draw text as matplotlib does (the cache is kept).
        self.enabled = True

    def install(self, renderer) -> bool:
        """Make ``renderer`` (a matplotlib ``RendererAgg``) draw plain text through this cache.

        Installing twice is harmless; other renderers (PDF, SVG, Cairo) are left as they are.

        Parameters
        ----------
        renderer : matplotlib renderer

        Returns
        -------
        bool
            Whether ``renderer`` now draws through the cache.
        """
        from matplotlib.backends.backend_agg import RendererAgg

        if not isinstance(renderer, RendererAgg):
            return False
        if getattr(renderer.draw_text, "_volkit_text_cache", None) is self:
            return True
        original = type(renderer).draw_text.__get__(renderer)

        def draw_text(gc, x, y, s, prop, angle, ismath=False, mtext=None):
            if ismath not in (False, True) or not self.enabled:  # TeX: drawn by matplotlib
                return original(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)
            return self._draw(renderer, original, gc, x, y, s, prop, angle, mtext, ismath)

        draw_text._volkit_text_cache = self
        renderer.draw_text = draw_text
        return True

    def clear(self):
        """Forget every string."""
        self._strings.clear()

    def __len__(self):
        return len(self._strings)

    def _draw(self, renderer, original, gc, x, y, s, prop, angle, mtext, ismath=False):
        # the pen position in RendererAgg's FreeType coordinates (y up from the bottom): its whole pixel shifts the
        # recorded glyphs, its fraction is part of the key (FreeType positions glyphs to 1/64 pixel from it)
        ux, uy = float(x), renderer.height - float(y)
        nx, ny = math.floor(ux), math.floor(uy)
        features = mtext.get_fontfeatures() if mtext is not None and hasattr(mtext, "get_fontfeatures") else None
        language = mtext.get_language() if mtext is not None and hasattr(mtext, "get_language") else None
        font = (tuple(prop.get_family()), prop.get_style(), prop.get_variant(), prop.get_weight(), prop.get_stretch(),
                prop.get_size_in_points(), prop.get_file(), prop.get_math_fontfamily())
        key = (s, bool(ismath), font, float(angle), float(renderer.dpi), bool(gc.get_antialiased()), ux - nx, uy - ny,
               None if features is None else tuple(features), language, mpl.rcParams["text.hinting"],
               mpl.rcParams["text.hinting_factor"], mpl.rcParams["mathtext.fontset"] if ismath else None)
        col0, row0 = nx, int(renderer.height) - ny
        glyphs = self._strings.get(key)
        if glyphs is None:
            self.misses += 1
            recorder, agg = _Recorder(), renderer._renderer
            renderer._renderer = recorder
            try:
                original(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)
            except AttributeError:  # it drew with more than draw_text_image (mathtext's rules): drawn by matplotlib
                renderer._renderer = agg
                return original(gc, x, y, s, prop, angle, ismath=ismath, mtext=mtext)
            finally:
                renderer._renderer = agg
            glyphs = tuple((g, c - col0, r - row0, a) for g, c, r, a in recorder.glyphs)
            if len(self._strings) >= self.capacity:
                self._strings.clear()
            self._strings[key] = glyphs
        else:
            self.hits += 1
        draw = renderer._renderer.draw_text_image
        for image, c, r, a in glyphs:
            draw(image, c + col0, r + row0, a, gc)
        return None
