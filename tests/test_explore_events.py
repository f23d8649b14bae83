"""The explorer driven by matplotlib events on the Agg canvas, as a window or a notebook (ipympl) delivers them.

Issue 14 items 6, 8 and 9 and issue 13's planner line: a dragged control previews at reduced size and settles at
full size, the transfer-function editor, the orbit, the marcher and light choices. The figure is small (dpi 40), so
a full drawing is cheap; the renders are 48 x 40.
"""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.backend_bases import KeyEvent, MouseEvent
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

import volkit
from volkit import gpu

pytestmark = pytest.mark.gpu

W, H = 48, 40


def agg_figure():
    fig = Figure(figsize=(13, 7.4), dpi=40)
    FigureCanvasAgg(fig)
    return fig


def mouse(ex, name, ax, x, y, button=1, data=True):
    """A mouse event at data coordinates (x, y) of ``ax`` (axes fractions with ``data=False``), through the canvas."""
    transform = ax.transData if data else ax.transAxes
    dx, dy = transform.transform((x, y))
    event = MouseEvent(name, ex.fig.canvas, dx, dy, button=button)
    ex.fig.canvas.callbacks.process(name, event)


def count_draws(canvas):
    draws = []
    cid = canvas.mpl_connect("draw_event", lambda event: draws.append(event))
    return draws, lambda: canvas.mpl_disconnect(cid)


@pytest.fixture(scope="module")
def blobs():
    return volkit.load_scene("blobs")


def test_a_dragged_slider_previews_small_and_settles_at_full_size(gpu_context, blobs):
    """Item 6: while the step slider is dragged each change renders at a quarter of the size on each side and blits
    the image and the slider (one full drawing, to capture the background, for the whole drag); the release
    renders at full size. Both renders are the GPU's render of the same settings, bit for bit (same inputs, same
    shader), and the ray is re-traced at the new step."""
    from volkit.gpu.explore import Explorer

    ex = Explorer(blobs, W, H, seed=3, fig=agg_figure(), preview_scale=4)
    try:
        ex.autodraw = False  # no full drawing but the one the drag needs (each costs seconds of Agg text)
        ex.select_pixel(24, 20)
        before, n_before = ex.image, len(ex.record)
        draws, stop = count_draws(ex.fig.canvas)
        ax = ex.w_step.ax
        ex.autodraw = True
        try:
            mouse(ex, "button_press_event", ax, 0.5, 0.5)  # data x is the slider's value: 0.5 voxel
            for v in (0.7, 0.9, 1.0):
                mouse(ex, "motion_notify_event", ax, v, 0.5)
        finally:
            stop()
            ex.autodraw = False
        assert len(draws) == 1  # the capture of the background; the three previews are blitted
        assert ex.pending and ex.image is before and ex.preview.radiance.shape == (10, 12, 3)
        assert ex.step == pytest.approx(ex.voxel * 1.0)
        small = gpu.render(ex.render_scene, 12, 10, seed=3, diagnostics=False, **ex.stages)
        assert np.array_equal(ex.preview.radiance, small.radiance)
        mouse(ex, "button_release_event", ax, 1.0, 0.5)
        assert not ex.pending and ex.preview is None and ex.image.radiance.shape == (H, W, 3)
        full = gpu.render(ex.render_scene, W, H, seed=3, diagnostics=False, **ex.stages)
        assert np.array_equal(ex.image.radiance, full.radiance)
        # one voxel instead of half: about half the samples, and the trace is the new image's pixel
        assert len(ex.record) < 0.7 * n_before
        assert np.abs(ex.record.L - ex.image.radiance[20, 24]).max() <= 2e-3  # tests/test_gpu.py's parity tolerance
        # the idle moment settles a preview too (the canvas timer's callback; Agg's timers do not run)
        ex.set_step(0.8 * ex.voxel, preview=True)
        assert ex.pending
        assert ex.settle() is ex.image and not ex.pending and ex.image.radiance.shape == (H, W, 3)
        assert ex.settle() is None  # nothing pending
    finally:
        ex.close()
