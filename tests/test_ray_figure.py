"""The signature figure (volkit.figures.ray_figure): its accumulated-L panel ends at the pixel's radiance."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

import volkit
from volkit.figures import ray_figure

W = H = 24


@pytest.fixture(scope="module")
def fog():
    scene = volkit.load_scene("fog")
    image = volkit.render(scene, W, H, progress=False)
    px = (W // 2, H // 2)
    return image, volkit.trace_pixel(scene, *px, W, H), px


def test_accumulated_panel_ends_at_the_pixel(fog):
    """Slide 36's last line, L += T * background, is on the panel: the last plotted value of each colour is the pixel."""
    image, record, (x, y) = fog
    assert not record.terminated and record.T > 0.1  # fog: the background carries much of the pixel (the step matters)
    fig = ray_figure(image, record, (x, y))
    try:
        ax_l = fig.axes[4]
        assert ax_l.get_ylabel() == "accumulated L"
        for c, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            lines = [ln for ln in ax_l.lines if matplotlib.colors.same_color(ln.get_color(), colour)
                     and len(ln.get_xdata()) > 1 and ln.get_linestyle() != ":"]
            # The last plotted point of this colour: the one furthest along the ray (the background step at t_exit).
            xs = np.concatenate([np.asarray(ln.get_xdata(), float) for ln in lines])
            ys = np.concatenate([np.asarray(ln.get_ydata(), float) for ln in lines])
            last = np.flatnonzero(xs == xs.max())
            end = ys[last[np.argmax(np.abs(ys[last] - record.radiance[-1, c]))]]
            # The trace repeats the render's samples, so the two agree to rounding (tests/test_render.py).
            assert end == pytest.approx(image.radiance[y, x, c], abs=1e-12)
            assert xs.max() == pytest.approx(record.t_exit)
            # ... and the step is the background seen through the medium, T * background (closed form of slide 36).
            assert end - record.radiance[-1, c] == pytest.approx(record.T * record.background[c], abs=1e-12)
            assert record.T * record.background[c] > 0.1
        legend = [t.get_text() for t in ax_l.get_legend().get_texts()]
        assert {"R", "G", "B", "pixel L"} <= set(legend) and any("background" in t for t in legend)
    finally:
        plt.close(fig)


def test_terminated_ray_adds_no_background():
    """After early termination the march adds no background: the step has zero height and the curve ends at L."""
    scene = volkit.load_scene("blobs")
    image = volkit.render(scene, W, H, progress=False, threshold=0.5)
    rec = volkit.trace_pixel(scene, W // 2, H // 2, W, H, threshold=0.5)
    assert rec.terminated
    x_end, before, after = volkit.figures.background_step(rec)
    np.testing.assert_allclose(after, before, atol=0)
    np.testing.assert_allclose(after, image.radiance[H // 2, W // 2], atol=1e-12)
    assert x_end == pytest.approx(rec.t[-1] + 0.5 * rec.dt[-1]) and x_end < rec.t_exit
