"""The interactive explorer, driven headlessly with synthetic matplotlib events (Agg backend)."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from matplotlib.backend_bases import KeyEvent, MouseEvent

import volkit
from volkit import gpu

pytestmark = pytest.mark.gpu

W, H = 48, 40


@pytest.fixture(scope="module")
def explorer(gpu_context):
    from volkit.gpu.explore import Explorer

    ex = Explorer(volkit.load_scene("blobs"), W, H, hardware_filter=False, seed=3)
    yield ex
    ex.close()


def click(ex, x, y, button=1):
    """A mouse press and release at the centre of image pixel (x, y), in display coordinates, through the canvas
    (the release of a press that did not move selects the pixel; a drag orbits)."""
    ex.fig.canvas.draw()
    dx, dy = ex.ax_img.transData.transform((x, y))
    for name in ("button_press_event", "button_release_event"):
        ex.fig.canvas.callbacks.process(name, MouseEvent(name, ex.fig.canvas, dx, dy, button=button))


def key(ex, name):
    ex.fig.canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", ex.fig.canvas, name))


def plotted_sigma(ex):
    line = ex.axes[0].lines[0]
    return np.asarray(line.get_xdata()), np.asarray(line.get_ydata())


def test_click_shows_that_rays_samples(explorer):
    ex = explorer
    click(ex, 20, 17)
    assert ex.pixel == (20, 17)
    expected = volkit.trace_pixel(gpu.cpu_twin(ex.scene), 20, 17, W, H, seed=3, **ex.stages)
    t, sigma = plotted_sigma(ex)
    assert np.array_equal(t, expected.t) and np.array_equal(sigma, expected.sigma_t)
    # The accumulated-radiance plot ends at the traced L, which is the GPU pixel (parity tolerance, test_gpu.py).
    red = ex.axes[3].lines[0].get_ydata()
    assert red[-1] == pytest.approx(expected.radiance[-1, 0])
    assert np.abs(expected.L - ex.image.radiance[17, 20]).max() <= 2e-3
    assert f"({20}, {17})" in ex.hint.get_text()
    # A click outside the image changes nothing.
    for name in ("button_press_event", "button_release_event"):
        ex.fig.canvas.callbacks.process(name, MouseEvent(name, ex.fig.canvas, 1, 1, button=1))
    assert ex.pixel == (20, 17)


def test_step_control_walks_the_march(explorer):
    ex = explorer
    click(ex, 24, 20)
    assert ex.sample == 0
    key(ex, "right")
    key(ex, "right")
    assert ex.sample == 2
    vline = ex.axes[1].lines[-1]  # the highlight drawn last by plot_ray
    assert np.allclose(vline.get_xdata(), ex.record.t[2])
    assert ex.text.get_text().startswith(f"sample 2 of 0..{len(ex.record) - 1} ")  # counted from 0, as ex.sample
    # The sample's position projects onto the clicked pixel (it lies on that pixel's ray).
    mx, my = ex.marker_sample.get_data()
    assert abs(mx[0] - 24) < 1e-6 and abs(my[0] - 20) < 1e-6
    ex.step_sample(-5)
    assert ex.sample == 0
    key(ex, "end")
    assert ex.sample == len(ex.record) - 1
    ex.step_sample(+1)
    assert ex.sample == len(ex.record) - 1


def test_controls_rerender_and_retrace(explorer):
    ex = explorer
    click(ex, 24, 20)
    ex.autodraw = False  # the state and the images are checked, not the drawing (a full one costs ~1 s of Agg text)
    try:
        _check_controls(ex)
    finally:
        ex.autodraw = True


def _check_controls(ex):
    before = ex.renders
    n_before = len(ex.record)
    ex.w_step.set_val(1.0)  # one voxel: about half the samples
    assert ex.renders == before + 1 and ex.step == pytest.approx(ex.voxel)
    assert len(ex.record) < n_before
    ex.w_filter.set_active(0)  # nearest
    assert ex.reconstruct == "nearest" and ex.image.info["reconstruct"] == "nearest"
    ex.w_classify.set_active(1)  # pre
    assert ex.classify == "pre" and ex.image.info["classify"] == "pre"
    labels = [t.get_text() for t in ex.w_preset.labels]
    ex.w_preset.set_active(labels.index("coolwarm"))
    assert ex.preset == "coolwarm" and ex.render_scene.transfer.name == "coolwarm"
    ex.w_hw.set_active(0)
    assert ex.hardware_filter is True
    assert ex.renders == before + 5
    # The plots follow the new settings: the traced ray is re-traced with them.
    expected = volkit.trace_pixel(gpu.cpu_twin(ex.render_scene), 24, 20, W, H, seed=3, **ex.stages)
    t, sigma = plotted_sigma(ex)
    assert np.array_equal(t, expected.t) and np.array_equal(sigma, expected.sigma_t)
    assert np.abs(expected.L - ex.image.radiance[20, 24]).max() <= 2e-3


def test_cli_snapshot(tmp_path, explorer, capsys, monkeypatch):
    import volkit.gpu.cli as gpu_cli
    from volkit.cli import main

    opened = []

    class Recorded(gpu_cli.Explorer):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            opened.append(self)

    monkeypatch.setattr(gpu_cli, "Explorer", Recorded)
    out = tmp_path / "explore.png"
    # trapezoid: a render marcher without an explorer button (it gets one while chosen)
    assert main(["explore", "constant", "--size", "24x24", "--pixel", "12,12", "--sample", "3", "--march", "trapezoid",
                 "--save", str(out)]) == 0
    assert out.stat().st_size > 1000 and f"wrote {out}" in capsys.readouterr().out
    # --sample 3 is the screen's "sample 3" and the record's index 3 (both count from 0; it showed "sample 4/..")
    ex = opened[-1]
    assert ex.sample == 3 and ex.text.get_text().startswith(f"sample 3 of 0..{len(ex.record) - 1} ")
    n = len(ex.record)
    assert main(["explore", "constant", "--size", "24x24", "--pixel", "12,12", "--sample", str(n), "--save", str(out)]) == 2
    assert f"--sample {n} is outside the samples 0..{n - 1}" in capsys.readouterr().err
    assert main(["explore", "constant", "--sample", "3", "--save", str(out)]) == 2
    assert "--sample needs --pixel" in capsys.readouterr().err
    assert main(["explore", "constant", "--size", "24x24", "--pixel", "40,12", "--save", str(out)]) == 2
    assert main(["explore", "constant", "--save", str(tmp_path / "x.txt")]) == 2


def _inside(box, fig_box, slack=1.0):
    return (box.x0 >= fig_box.x0 - slack and box.x1 <= fig_box.x1 + slack and box.y0 >= fig_box.y0 - slack
            and box.y1 <= fig_box.y1 + slack)


def test_the_screen_names_its_controls(explorer):
    """Issue 14 item 7: the keys are explained on screen and each radio group has a label, all inside the window
    and clear of the other controls and plots (window extents of the Agg drawing, in pixels)."""
    ex = explorer
    ex.select_pixel(24, 20)
    ex.fig.canvas.draw()
    renderer = ex.fig.canvas.get_renderer()
    fig_box = ex.fig.bbox
    help_text = ex.help.get_text()
    assert "arrow keys" in help_text and "Home" in help_text and "count from 0" in help_text
    radios = {"filter": ex.w_filter, "classification": ex.w_classify, "transfer function": ex.w_preset,
              "marcher": ex.w_march, "light": ex.w_light}
    labels = ex.group_labels
    assert {name: t.get_text() for name, t in labels.items()} == {name: name for name in radios}
    visible = [ax for ax in ex.fig.axes if ax.get_visible()]
    for name, text in list(labels.items()) + [("help", ex.help)]:
        box = text.get_window_extent(renderer)
        assert _inside(box, fig_box), (name, box)
        assert name == "help" or box.y0 >= radios[name].ax.bbox.y1  # above its own group
        for ax in visible:
            if name in radios and ax is radios[name].ax:
                continue
            assert not box.overlaps(ax.get_tightbbox(renderer)), (name, ax, box)


def test_a_refusal_wraps_inside_the_window(explorer):
    """A refused combination's message (hint text, top right) breaks at the window's edge instead of running off."""
    ex = explorer
    ex.autodraw = False  # one drawing below, not one per re-render
    try:
        if ex.reconstruct != "nearest":
            ex.set_reconstruct("nearest")
        assert ex.march == "front_to_back"
        labels = [t.get_text() for t in ex.w_march.labels]
        ex.w_march.set_active(labels.index("adaptive"))  # refused with nearest: reported, the button set back
    finally:
        ex.autodraw = True
    assert ex.march == "front_to_back" and "not available" in ex.hint.get_text()
    ex.fig.canvas.draw()
    box = ex.hint.get_window_extent(ex.fig.canvas.get_renderer())
    assert _inside(box, ex.fig.bbox), (box, ex.fig.bbox)
    # and it did need wrapping: one line of it is wider than the room right of the hint's anchor
    room = ex.fig.bbox.x1 - ex.hint.get_transform().transform(ex.hint.get_position())[0]
    ex.hint.set_wrap(False)
    try:
        assert ex.hint.get_window_extent(ex.fig.canvas.get_renderer()).width > room
    finally:
        ex.hint.set_wrap(True)


def test_marcher_control_switches_render_and_trace_together(gpu_context):
    """Slide 42's marchers in the explorer: the traced ray is the GPU pixel's, for each marcher."""
    from volkit.gpu.explore import Explorer

    ex = Explorer(volkit.load_scene("blobs"), W, H, seed=3)
    ex.autodraw = False  # the renders and traces are checked, not the drawing
    try:
        ex.select_pixel(24, 20)
        uniform_dt = np.ptp(ex.record.dt[1:-1])
        for name in ("adaptive", "stored_steps"):
            ex.set_march(name)
            assert name in ex.title.get_text()
            rec = ex.record
            # same samples on both sides: float32 rounding only (tests/test_gpu.py's MAX_TOL argument)
            assert np.abs(rec.L - ex.image.radiance[20, 24]).max() <= 2e-3, (name, rec.L, ex.image.radiance[20, 24])
            assert np.ptp(rec.dt) > uniform_dt + 1e-9  # the steps now vary along the ray
        # a refused combination from the window: reported, and the radio button set back
        ex.w_filter.set_active(0)  # nearest
        assert ex.reconstruct == "trilinear" and "not available" in ex.hint.get_text()
        with pytest.raises(volkit.VolkitError, match="supports trilinear and catmull_rom"):  # the GPU's refusal
            ex.set_reconstruct("nearest")
        assert ex.reconstruct == "trilinear" and ex.march == "stored_steps"  # unchanged
        ex.set_march("front_to_back")
        ex.set_reconstruct("nearest")
        with pytest.raises(volkit.VolkitError, match="supports trilinear and catmull_rom"):
            ex.set_march("stored_steps")
        assert ex.march == "front_to_back"
    finally:
        ex.close()



def test_lit_scene_renders_whole_in_the_explorer(gpu_context):
    """The explorer's image of a lit scene is the scene's render: its lights, phase and surfaces pass through.

    The scene: the smoke_floor preset (a spot and an ambient light, a floor and a ball) with a forward
    Henyey-Greenstein phase (g = 0.6) instead of its isotropic default, so a dropped phase shows too. References: the
    same scene rendered by volkit.gpu.render (identical inputs, the same shader: bitwise equal) and by the CPU twin
    (tests/test_gpu_light.py's parity tolerance, 2e-3 per pixel: float32 rounding and rare termination ties). Before
    the fix the explorer rebuilt the Scene without lights, phase and surfaces: an unlit image without the floor.
    A matplotlib Figure without pyplot has a canvas that does not draw, which keeps the test fast.
    """
    import dataclasses

    from matplotlib.figure import Figure

    from volkit.gpu.explore import Explorer

    scene = dataclasses.replace(volkit.load_scene("smoke_floor"), phase=volkit.light.henyey_greenstein(0.6))
    ex = Explorer(scene, 16, 16, seed=3, fig=Figure())
    try:
        kw = dict(seed=3, **ex.stages)
        assert np.array_equal(ex.image.radiance, gpu.render(scene, 16, 16, **kw).radiance)
        cpu_img = volkit.render(gpu.cpu_twin(scene), 16, 16, **kw)
        assert np.abs(ex.image.radiance - cpu_img.radiance).max() <= 2e-3
        # the phase matters here: the isotropic render differs by far more than the tolerance
        iso = gpu.render(dataclasses.replace(scene, phase=None), 16, 16, **kw)
        assert np.abs(iso.radiance - cpu_img.radiance).max() > 2e-2
        # A control keeps them: a new transfer preset changes the transfer function only.
        ex.set_preset("coolwarm")
        rs = ex.render_scene
        assert rs.transfer.name == "coolwarm" and rs.camera is scene.camera and rs.phase is scene.phase
        assert [id(x) for x in rs.lights + rs.surfaces] == [id(x) for x in scene.lights + scene.surfaces]
    finally:
        ex.close()


def test_a_sample_step_redraws_only_what_it_moves(explorer):
    """Issue 14 item 6: stepping through the samples blits the highlight, the sample marker and the sample's numbers
    onto a kept background instead of drawing the whole figure (one full drawing, at the first step, to capture the
    background; none after). The blitted window is the full drawing of the same state, except where the axes' spines
    cross the highlight line: a full drawing puts the spines (zorder 2.5) over the lines, a blit draws the line last.
    """
    ex = explorer
    ex.select_pixel(24, 20)
    canvas = ex.fig.canvas
    canvas.draw()
    before = np.asarray(canvas.buffer_rgba()).copy()
    draws = []
    cid = canvas.mpl_connect("draw_event", lambda event: draws.append(event))
    try:
        for _ in range(4):
            ex.step_sample(+1)
    finally:
        canvas.mpl_disconnect(cid)
    assert ex.sample == 4 and len(draws) == 1
    blit = np.asarray(canvas.buffer_rgba()).copy()
    assert np.abs(blit.astype(int) - before).max() > 100  # the step is on screen: the highlight moved
    canvas.draw()
    full = np.asarray(canvas.buffer_rgba())
    rows, cols = np.nonzero(np.abs(blit.astype(int) - full).max(axis=2))
    y = canvas.get_width_height()[1] - rows  # display coordinates, from the bottom
    edges = np.array([e for ax in ex.axes for e in (ax.bbox.y0, ax.bbox.y1)])
    near_spine = np.abs(y[:, None] - edges[None, :]).min(axis=1) <= 2.5  # spine width 0.8 pt plus antialiasing
    hx = ex.axes[0].transData.transform((ex.record.t[4], 0))[0]
    bad = ~(near_spine & (np.abs(cols - hx) <= 3))
    assert near_spine.all() and (np.abs(cols - hx) <= 3).all(), list(zip(cols[bad], y[bad]))[:10]


def test_an_rgb_extinction_scene_is_refused_by_name_not_by_a_traceback():
    # The explorer's transfer-function editor, trace panel and T readout carry one transmittance; a scene whose
    # sigma_t is per RGB channel failed with numpy's "shape mismatch" from matplotlib's line drawing.
    import dataclasses

    from volkit.gpu.explore import Explorer

    tf = volkit.TransferFunction.from_points([0, 1], sigma_t=[[0, 0, 0], [2, 5, 9]], emission=[[0, 0, 0], [1, 1, 1]])
    scene = dataclasses.replace(volkit.load_scene("blobs"), transfer=tf)
    with pytest.raises(volkit.VolkitError, match=r"RGB.*volkit trace"):
        Explorer(scene, 16, 16)
