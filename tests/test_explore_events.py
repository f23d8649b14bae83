"""The explorer driven by matplotlib events on the Agg canvas, as a window or a notebook (ipympl) delivers them.

Issue 14 items 6, 8 and 9 and issue 13's planner line: a dragged control previews at reduced size and settles at
full size, the transfer-function editor, the orbit, the marcher and light choices. The figure is small (dpi 40), so
a full drawing is cheap; the renders are 48 x 40.
"""

import matplotlib

matplotlib.use("Agg")

import dataclasses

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
    """Item 6: while the step slider is dragged each change renders at a quarter of the size on each side and draws
    only the image and the slider again (no full drawing for the whole drag); the release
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
        # no full drawing: the explorer's first drawing kept the frame, and each preview draws the image and
        # the slider again on it (volkit.gpu._redraw), not the plots
        assert len(draws) == 0 and ex.redrawer.captures == 1
        redrawn = ex.redrawer.redrawn
        assert ex.ax_img in redrawn and ex.w_step.ax in redrawn and ex.title not in redrawn
        assert ex.axes[0] not in redrawn and ex.tf_editor.ax not in redrawn and ex.w_march.ax not in redrawn
        assert len(redrawn) <= len(ex.fig.get_children()) // 3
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


@pytest.fixture(scope="module")
def ex(gpu_context, blobs):
    """One explorer for the tests below (each puts back what it changes); no full drawings (autodraw off)."""
    from volkit.gpu.explore import Explorer

    explorer = Explorer(blobs, W, H, fig=agg_figure())
    explorer.autodraw = False
    yield explorer
    explorer.close()


def direct(scene, **kw):
    return gpu.render(scene, W, H, diagnostics=False, **kw).radiance


def test_dragging_the_transfer_functions_points(ex, blobs):
    """Item 8: a sigma_t point dragged by the mouse changes the transfer function the render uses: the image is the
    GPU render of the same control points built directly (the same 256-entry table: bitwise). Dragged to 0 at every
    point, nothing absorbs or emits (the emission enters as sigma_t * Lv), so every pixel is the background: T = 1
    exactly and L = T * background, equal up to float32's rounding of the background (relative 6e-8)."""
    ed = ex.tf_editor
    v, s, e = (np.array(a) for a in blobs.transfer.points)  # the fire preset's control points
    assert np.array_equal(ed.values, v) and np.array_equal(ed.sigma_t, s)
    line = ed.lines[0]  # sigma_t
    i = int(np.argmax(s))
    try:
        mouse(ex, "button_press_event", ed.ax, v[i], s[i])
        mouse(ex, "motion_notify_event", ed.ax, v[i], 0.5 * s[i])
        assert ex.pending and ex.preview.radiance.shape == (10, 12, 3)  # a preview while dragged
        mouse(ex, "button_release_event", ed.ax, v[i], 0.5 * s[i])
        assert not ex.pending and ex.edited is not None
        s2 = np.asarray(line.get_ydata())
        # the point went where the mouse went, to a pixel (matplotlib's events carry whole pixels)
        pixel = np.diff(ed.ax.get_ylim())[0] / ed.ax.get_window_extent().height
        assert abs(s2[i] - 0.5 * s[i]) <= pixel and np.array_equal(np.delete(s2, i), np.delete(s, i))
        tf = volkit.TransferFunction.from_points(v, s2, e)
        assert np.array_equal(ex.image.radiance, direct(dataclasses.replace(blobs, transfer=tf), **ex.stages))
        for k in range(len(v)):  # every point down to 0 (below the axis: clipped to 0)
            mouse(ex, "button_press_event", ed.ax, ed.values[k], ed.sigma_t[k])
            mouse(ex, "motion_notify_event", ed.ax, ed.values[k], -1.0)
            mouse(ex, "button_release_event", ed.ax, ed.values[k], -1.0)
        assert np.all(ed.sigma_t == 0) and np.all(ex.edited(np.linspace(0, 1, 11))[0] == 0)
        assert np.allclose(ex.image.radiance, np.array(blobs.background), rtol=1e-7, atol=0)
    finally:
        ex.set_preset("scene")  # back to the scene's transfer function (the editor reloads it)
    assert ex.edited is None and np.array_equal(ed.sigma_t, s)


def test_dragging_the_image_orbits_the_camera(ex, blobs):
    """Item 8: a drag across half the image's width turns the camera by 90 degrees about its up axis (the scene
    follows the mouse: the camera moves the other way). blobs' camera is Camera.orbit(azimuth 35, elevation 20,
    distance 4.2, up z), so the drag gives Camera.orbit(azimuth -55): the same eye to rounding (1e-12), and the
    image is the direct GPU render with that camera to float32 rounding of the ray setup (1e-5). A drag is not a
    click: no pixel is selected."""
    box = ex.ax_img.get_window_extent()
    x0, y0 = box.x0 + 0.25 * box.width, box.y0 + 0.5 * box.height
    canvas = ex.fig.canvas
    pixel = ex.pixel
    try:
        events = [MouseEvent(name, canvas, x, y0, button=1) for name, x in (
            ("button_press_event", x0), ("motion_notify_event", x0 + 0.3 * box.width),
            ("motion_notify_event", x0 + 0.5 * box.width), ("button_release_event", x0 + 0.5 * box.width))]
        for event in events[:3]:
            canvas.callbacks.process(event.name, event)
        assert ex.pending  # previews while dragged
        canvas.callbacks.process(events[3].name, events[3])
        # events carry whole pixels: the turn is 180 degrees times the distance they delivered over the width (~90)
        turn = -180.0 * (events[3].x - events[0].x) / box.width
        assert turn == pytest.approx(-90.0, abs=180.0 / box.width)
        expected = volkit.Camera.orbit(target=(0, 0, 0), distance=4.2, azimuth=35 + turn, elevation=20, fov=40)
        assert np.allclose(ex.camera.eye, expected.eye, atol=1e-12, rtol=0)
        assert np.array_equal(ex.camera.target, expected.target) and np.array_equal(ex.camera.up, expected.up)
        reference = direct(dataclasses.replace(blobs, camera=expected), **ex.stages)
        assert np.abs(ex.image.radiance - reference).max() <= 1e-5
        assert np.abs(ex.image.radiance - direct(blobs, **ex.stages)).max() > 0.05  # it did turn
        assert ex.pixel == pixel and not ex.pending
        # the method turns by exactly 90 degrees: the direct render with the camera at azimuth 35 + 90
        ex.reset_camera()
        ex.orbit(90.0)
        expected = volkit.Camera.orbit(target=(0, 0, 0), distance=4.2, azimuth=125, elevation=20, fov=40)
        assert np.allclose(ex.camera.eye, expected.eye, atol=1e-12, rtol=0)
        assert np.abs(ex.image.radiance - direct(dataclasses.replace(blobs, camera=expected), **ex.stages)).max() <= 1e-5
        # up and down change the elevation, stopping short of the pole
        ex.orbit(0.0, 500.0)
        el = np.degrees(np.arcsin((ex.camera.eye - ex.camera.target)[2] / 4.2))
        assert el == pytest.approx(89.0)
    finally:
        ex.reset_camera()


def test_marcher_and_light_buttons_come_from_the_registry(ex, blobs):
    """Item 8: a button for every GPU marcher a name builds and every light kind with a default (registry
    entries, not a hand list). A click on the 'point' button lights the scene with PointLight.preset and the
    transfer function gains albedo 0.8: the direct GPU render of that scene, bitwise. A refused combination (a lit
    scene on the adaptive marcher) is a message, the button set back, no exception."""
    from volkit import registry
    from volkit._lights import PointLight

    marchers = [t.get_text() for t in ex.w_march.labels]
    assert tuple(marchers) == registry.selectable("march", gpu=True)
    lights = [t.get_text() for t in ex.w_light.labels]
    assert lights == ["none"] + [e.name for e in registry.entries("light", gpu=True) if e.preset]
    assert {"point", "directional", "ambient", "spot", "projective"} <= set(lights)
    label = ex.w_light.labels[lights.index("point")]
    cx, cy = label.get_window_extent(ex.fig.canvas.get_renderer()).get_points().mean(axis=0)
    canvas = ex.fig.canvas
    try:
        for name in ("button_press_event", "button_release_event"):
            canvas.callbacks.process(name, MouseEvent(name, canvas, cx, cy, button=1))
        assert ex.light == "point"
        lit = dataclasses.replace(blobs, lights=(PointLight.preset(blobs),),
                                  transfer=volkit.TransferFunction.preset("fire", density=4.0, albedo=0.8))
        assert np.array_equal(ex.image.radiance, direct(lit, **ex.stages))
        assert np.abs(ex.image.radiance - direct(blobs, **ex.stages)).max() > 0.01  # the light shows
        ex.w_march.set_active(marchers.index("adaptive"))
        assert ex.march == "front_to_back" and ex.w_march.value_selected == "front_to_back"
        assert "not available: GPU lighting supports front_to_back" in ex.hint.get_text()
    finally:
        ex.set_light("none")
    assert ex.render_scene.lights == ()


def press_button(ex, button):
    """A click on a matplotlib Button (it fires on the release inside its axes)."""
    x, y = button.ax.bbox.get_points().mean(axis=0)
    for name in ("button_press_event", "button_release_event"):
        ex.fig.canvas.callbacks.process(name, MouseEvent(name, ex.fig.canvas, x, y, button=1))


def test_the_planners_choice_and_the_images_estimated_error(ex, blobs):
    """Issue 13: the 'plan' button runs volkit.plan on the scene as shown (GPU, the window's size and tolerance) and
    estimates the current image's error against the converged image of its model by step halving; 'apply plan'
    takes the plan's settings. The estimate is checked against an independent reference, the front-to-back render
    at step / 32 without termination: by the triangle inequality |estimate - measured| <= RMSE(limit - reference),
    and the extrapolated limit is nearer the converged image than the finest level F(step / 4) is, whose distance
    to the limit is the estimate's ``residual``; the reference's own error is about the error at step / 32, 1/1024
    of the error at the step for the midpoint rule's second order (2 voxels: the error is well above termination's)."""
    ex.set_step(2.0 * ex.voxel)
    ex.w_tolerance.set_val("abc")  # a typed tolerance is submitted; a bad one is a message
    assert ex.tolerance == 1e-3 and "tolerance must be a number, got 'abc'" in ex.hint.get_text()
    ex.w_tolerance.set_val("2e-3")
    assert ex.tolerance == 2e-3
    press_button(ex, ex.w_plan)
    p, e = ex.plan_result, ex.estimate
    assert isinstance(p, volkit.Plan) and p.tolerance == 2e-3 and p.backend == "gpu" and (p.width, p.height) == (W, H)
    assert any(c.chosen and c.name == p.method for c in p.candidates)
    text = ex.plan_text.get_text()
    assert f"plan for RMSE <= 0.002: {p.method}" in text and f"estimated error {e['error']:.2g}" in text
    w, h = e["size"]
    assert (w, h) == (W, H)  # below ESTIMATE_SIDE: the image's own size
    current = gpu.render(ex.render_scene, w, h, diagnostics=False, **ex.stages).radiance
    reference = gpu.render(ex.render_scene, w, h, step=ex.step / 32, march="front_to_back", threshold=0.0,
                           reconstruct=ex.reconstruct, classify=ex.classify, diagnostics=False).radiance
    measured = float(np.sqrt(np.mean((current - reference) ** 2)))
    assert abs(e["error"] - measured) <= e["residual"] + measured / 1024, (e, measured)
    assert e["error"] > 5 * e["residual"]  # the check is not empty: the slack is a small part of the error
    # a change marks the estimate as stale; 'apply plan' renders the plan's settings (the direct render, bitwise)
    press_button(ex, ex.w_apply)
    kw = p.render_kwargs()
    kw.pop("backend")
    assert ex.step == p.step and ex.threshold == p.threshold and ex.reconstruct == p.reconstruct
    assert ex.w_march.value_selected == ex.march
    assert np.array_equal(ex.image.radiance, gpu.render(ex.render_scene, W, H, diagnostics=False, seed=ex.ray_seed,
                                                        **kw).radiance)
    assert "before the last change" in ex.plan_text.get_text()


def test_the_notebook_canvas(gpu_context, blobs):
    """Item 9: the explorer on matplotlib's web canvas (FigureCanvasWebAggCore, which ipympl's ``%matplotlib widget``
    canvas subclasses; it does not advertise blitting, so steps redraw in full) inside a running event loop, as in
    a Jupyter kernel: a transfer-function point dragged without a release is rendered at full size by the idle
    timer (asyncio; a 50 ms single shot, awaited 10 times over), an arrow key steps the march, a click on a radio
    button changes the filter."""
    import asyncio

    from matplotlib.backends.backend_webagg_core import FigureCanvasWebAggCore, FigureManagerWebAgg

    from volkit.gpu.explore import FILTERS, Explorer

    async def session():
        fig = Figure(figsize=(13, 7.4), dpi=40)
        FigureManagerWebAgg(FigureCanvasWebAggCore(fig), 1)
        ex = Explorer(blobs, W, H, fig=fig, idle_ms=50)
        try:
            ed = ex.tf_editor
            mouse(ex, "button_press_event", ed.ax, ed.values[-1], ed.sigma_t[-1])
            mouse(ex, "motion_notify_event", ed.ax, ed.values[-1], 0.5 * ed.sigma_t[-1])
            assert ex.pending and ex.preview.radiance.shape == (10, 12, 3)
            await asyncio.sleep(0.5)
            assert not ex.pending and ex.image.radiance.shape == (H, W, 3) and ex.edited is not None
            ex.select_pixel(24, 20)
            canvas = ex.fig.canvas
            canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", canvas, "right"))
            assert ex.sample == 1
            label = ex.w_filter.labels[FILTERS.index("catmull_rom")]
            x, y = label.get_window_extent(canvas.get_renderer()).get_points().mean(axis=0)
            for name in ("button_press_event", "button_release_event"):
                canvas.callbacks.process(name, MouseEvent(name, canvas, x, y, button=1))
            assert ex.reconstruct == "catmull_rom" and ex.image.info["reconstruct"] == "catmull_rom"
        finally:
            ex.close()

    asyncio.run(session())


def test_explore_on_the_inline_backend_says_how_to_get_events(monkeypatch):
    """In a notebook without ``%matplotlib widget`` the figure would be a still picture: explore() says so."""
    import volkit.gpu.explore as explore_module

    monkeypatch.setattr(matplotlib, "get_backend", lambda: "module://matplotlib_inline.backend_inline")
    monkeypatch.setattr(explore_module, "Explorer", lambda scene, w, h, **kw: (scene, w, h))
    with pytest.warns(UserWarning, match="%matplotlib widget"):
        assert explore_module.explore("blobs", 8, 8)[1:] == (8, 8)


def test_the_slice_panel_shows_the_marched_ray(ex, blobs):
    """Item 8's slice views: after a click the panel shows the axial slice through the middle of the ray's marched
    part (volkit.slices.slice_plane at that node, window/level over the transfer function's domain), the marched
    segment projected on it and the current sample, which an arrow key moves; a click on the panel shows the next
    view (coronal). The expected values are volkit.slices' own functions on the same inputs."""
    from volkit import slices

    ex.select_pixel(24, 20)
    panel, rec, vol = ex.slice_panel, ex.record, blobs.volume
    mid = rec.origin + 0.5 * (rec.t_enter + rec.t_exit) * rec.direction
    for view in ("axial", "coronal"):
        k = slices.slice_index(vol, view, mid[slices.VIEWS[view].normal])
        assert panel.view == view and panel.index == k
        plane = slices.slice_plane(vol, view, k)
        assert np.array_equal(panel.image.get_array(), slices.window_level(plane.image, 1.0, 0.5))
        assert tuple(panel.image.get_extent()) == tuple(plane.extent)
        where = vol.origin[slices.VIEWS[view].normal] + k * vol.spacing[slices.VIEWS[view].normal]
        ray = slices.ray_on_slice(rec.origin, rec.direction, rec.t_enter, rec.t_exit, view, where, record=rec)
        assert np.array_equal(np.column_stack(panel.segment.get_data()), ray.segment)
        ex.fig.canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", ex.fig.canvas, "right"))
        assert np.array_equal(np.ravel(panel.marker.get_data()), ray.samples[ex.sample])
        if view == "axial":  # a click on the panel: the next view
            x, y = panel.ax.bbox.get_points().mean(axis=0)
            ex.fig.canvas.callbacks.process("button_press_event", MouseEvent("button_press_event", ex.fig.canvas,
                                                                             x, y, button=1))
    panel.next_view(ex.record, ex.sample)
    panel.next_view(ex.record, ex.sample)
    assert panel.view == "axial"


def test_the_window_draws_its_text_from_the_cache_pixel_for_pixel(ex):
    """Item 6: the window's strings are drawn from the glyph images recorded at their first drawing
    (volkit.gpu._text_cache), not rendered anew by FreeType at each drawing. The reference is matplotlib's own
    drawing of the same state with the cache switched off: the cached drawings (the one that records and the one
    that replays) are the same pixels, bit for bit (the replay makes matplotlib's own compositing calls), and the
    replay renders no string anew."""
    canvas, cache = ex.fig.canvas, ex.text_cache
    ex.select_pixel(24, 20)
    cache.clear()
    cache.enabled = False
    try:
        canvas.draw()
    finally:
        cache.enabled = True
    plain = np.asarray(canvas.buffer_rgba()).copy()
    canvas.draw()
    recorded, misses, hits = np.asarray(canvas.buffer_rgba()).copy(), cache.misses, cache.hits
    assert len(cache) > 50  # the tick labels, the controls' labels, the help, the titles
    canvas.draw()
    assert np.array_equal(recorded, plain) and np.array_equal(np.asarray(canvas.buffer_rgba()), plain)
    assert cache.misses == misses and cache.hits - hits >= len(cache)


def test_a_control_change_updates_the_artists_in_place_and_redraws_only_what_changed(ex, blobs):
    """Item 6: a control change (here the transfer-function preset's radio button, clicked through the canvas) gives
    the same Line2D and AxesImage objects new data, the new ray's samples and the new render, and brings the window up to
    date without a full drawing: only the top-level artists that changed are drawn again on the kept frame
    (volkit.gpu._redraw). The reference for the pixels is a full drawing of the same state (the frame captured
    anew): the same pixels, bit for bit. The sample step after it draws nothing in full either (it used to
    capture its background with one)."""
    canvas = ex.fig.canvas
    ex.select_pixel(24, 20)
    ex.autodraw = True
    try:
        ex.redrawer.invalidate()
        ex._redraw()  # a frame, from one full drawing
        lines = [list(ax.lines) for ax in ex.axes]
        im, slice_image, before = ex.im, ex.slice_panel.image, np.asarray(canvas.buffer_rgba()).copy()
        label = ex.w_preset.labels[[t.get_text() for t in ex.w_preset.labels].index("coolwarm")]
        x, y = label.get_window_extent(canvas.get_renderer()).get_points().mean(axis=0)
        draws, stop = count_draws(canvas)
        try:
            for name in ("button_press_event", "button_release_event"):
                canvas.callbacks.process(name, MouseEvent(name, canvas, x, y, button=1))
            assert ex.preset == "coolwarm" and ex.render_scene.transfer.name == "coolwarm"
            ex.step_sample(+1)
        finally:
            stop()
        assert len(draws) == 0 and ex.sample == 1
        assert [list(ax.lines) for ax in ex.axes] == lines and list(ex.ax_img.images) == [im]
        assert ex.slice_panel.image is slice_image
        expected = volkit.trace_pixel(gpu.cpu_twin(ex.render_scene), 24, 20, W, H, seed=ex.ray_seed, **ex.stages)
        assert np.array_equal(lines[0][0].get_xdata(), expected.t)
        assert np.array_equal(lines[0][0].get_ydata(), expected.sigma_t)
        assert np.array_equal(lines[3][0].get_ydata(), expected.radiance[:, 0])
        assert np.array_equal(lines[1][-1].get_xdata(), [expected.t[1]] * 2)  # the highlight, at sample 1
        # the image shows the new render: its display values as 8-bit RGB, rounded, opaque
        shown = np.asarray(im.get_array())
        assert np.array_equal(shown[..., :3], np.round(np.clip(ex.image.display, 0, 1) * 255).astype(np.uint8))
        assert np.all(shown[..., 3] == 255)
        assert np.abs(np.asarray(canvas.buffer_rgba()).astype(int) - before).max() > 20  # the window did change
        # more kinds of update on the same kept frame (it is updated in place, so an error would stay in it): a click
        # on another pixel (new plot limits and tick labels) and on the slice panel (its next view)
        draws, stop = count_draws(canvas)
        updates = ex.redrawer.updates
        try:
            ex.select_pixel(10, 30)
            x, y = ex.slice_panel.ax.bbox.get_points().mean(axis=0)
            canvas.callbacks.process("button_press_event", MouseEvent("button_press_event", canvas, x, y, button=1))
        finally:
            stop()
        assert ex.slice_panel.view == "coronal" and len(draws) == 0 and ex.redrawer.updates == updates + 2
        partial = np.asarray(canvas.buffer_rgba()).copy()
        ex.redrawer.invalidate()
        ex._redraw()
        assert np.array_equal(np.asarray(canvas.buffer_rgba()), partial)
    finally:
        ex.autodraw = False
        ex.set_preset("scene")
        if ex.slice_panel.view != "axial":
            ex.slice_panel.next_view(ex.record, ex.sample)
            ex.slice_panel.next_view(ex.record, ex.sample)


def test_a_buttons_hover_colour_stays_through_the_updates(ex):
    """The explorer's buttons show their hover colour through its updates: the kept frame gets it (a button that
    drew it on the canvas itself lost it at the next update, which restores the frame). Pixels inside the 'plan'
    button, away from its label, are matplotlib's colours of the button: hovercolor 0.95 and color 0.85 grey."""
    from matplotlib.colors import to_rgba

    canvas, button = ex.fig.canvas, ex.w_plan
    box = button.ax.bbox
    x, y = box.x0 + 0.1 * box.width, box.y0 + 0.5 * box.height
    row, col = int(canvas.get_width_height()[1] - y), int(x)
    grey = lambda c: round(255 * to_rgba(c)[0])  # Agg's 8 bits: within a level of it (the two are 25 levels apart)
    shown = lambda: int(np.asarray(canvas.buffer_rgba())[row, col, 0])
    ex.autodraw = True
    try:
        ex._redraw()
        assert abs(shown() - grey(button.color)) <= 1
        canvas.callbacks.process("motion_notify_event", MouseEvent("motion_notify_event", canvas, x, y))
        assert abs(shown() - grey(button.hovercolor)) <= 1
        ex.set_sample(ex.sample)  # an update (a sample step's): the frame holds the hover colour
        ex.set_preset("coolwarm")  # and a control change's
        assert abs(shown() - grey(button.hovercolor)) <= 1
        canvas.callbacks.process("motion_notify_event", MouseEvent("motion_notify_event", canvas, 1, 1))
        assert abs(shown() - grey(button.color)) <= 1
    finally:
        ex.autodraw = False
        ex.set_preset("scene")
