"""The interactive explorer of the lectures: a GPU render and the ray behind any pixel.

``volkit explore SCENE`` (or :func:`explore` in a notebook with an interactive matplotlib backend, ipympl's
``%matplotlib widget``: the explorer uses matplotlib's own widgets and events only, no desktop toolkit) opens a
window with the fragment-shader render on the left and, once a pixel is clicked, the per-sample plots of that
pixel's ray on the right (extinction, transmittance, contributions, accumulated radiance;
:func:`volkit.figures.plot_ray`).

Controls
    * click a pixel: trace its ray (the CPU reference with the GPU's
      tabulated transfer function and the same jitter, so the traced ``L``
      is the GPU pixel; both are printed above the plots);
    * drag on the image: orbit the camera about its target (a drag across the whole image turns it by 180
      degrees about the camera's up axis; up and down change the elevation, stopping short of the poles;
      :meth:`Explorer.orbit`);
    * the transfer-function editor (under the plots): the data's histogram with ``sigma_t`` (black, left axis)
      and the emission's red, green and blue (right axis) through their control points; drag a point up or
      down to change it, left or right to move it along the data values (:mod:`volkit.gpu._tf_editor`,
      :meth:`Explorer.set_tf_point`);
    * ``step`` slider: sample distance in voxels; radio buttons: the reconstruction filter, the
      classification, the transfer-function preset, the marcher (every GPU marcher a name alone builds,
      :data:`MARCH_CHOICES`) and the light (the scene's, none, or a default one of each kind the GPU lights,
      :data:`LIGHTS`); check box: hardware texture filtering. Each change re-renders; a combination the GPU
      refuses is reported above the plots (wrapped at the window's edge) and undone;
    * ``<`` / ``>`` buttons or the left/right arrow keys: advance the march one
      sample at a time; the current sample is highlighted in the plots and
      marked in the image, and its numbers are shown below the image. Samples count from 0, as in
      :class:`volkit.RayRecord`, :meth:`Explorer.set_sample` and ``volkit explore --sample``: the screen's
      ``sample 40 of 0..101`` is ``record.t[40]`` of a 102-sample ray. A step redraws only what it moves
      (blitted over the kept frame), not the whole figure; its numbers are drawn from cached glyphs
      (:mod:`volkit.gpu._glyphs`);
    * while a control is dragged (the step slider, a transfer-function point, the orbit) the image is rendered
      ``preview_scale`` times smaller on each side; the full-size render, the re-traced ray and the plots follow
      on the mouse release or after an idle moment (:meth:`Explorer.settle`).

Every update, a control change included, gives the existing artists new data (no axes is cleared and plotted
again) and draws again only the axes and texts that changed, on a kept frame of the window
(:mod:`volkit.gpu._redraw`: the window is drawn in full only at its first drawing, a resize or a
``canvas.draw()``); the window's strings are drawn from glyph images recorded at their first drawing
(:mod:`volkit.gpu._text_cache`). ``benchmarks/bench_explore.py`` measures each interaction.

Every control is a plain method (:meth:`Explorer.select_pixel`, :meth:`Explorer.set_step`,
:meth:`Explorer.orbit`, :meth:`Explorer.set_tf_point`, :meth:`Explorer.set_light`, :meth:`Explorer.step_sample`,
...) so tests and lessons can drive it without a window.
"""

from __future__ import annotations

import contextlib
import dataclasses
import warnings

import numpy as np
from matplotlib.widgets import TextBox

from .. import Camera, TransferFunction, load_scene, registry, trace_pixel
from .. import plan as _plan
from .._errors import VolkitError, check_positive
from .._plan import image_error
from .._render import Scene, default_step
from .._transfer import PRESETS
from ..figures import background_step, plot_ray, ray_xlim
from . import cpu_twin, render
from ._glyphs import GlyphText
from ._redraw import Redrawer
from ._slice_panel import SlicePanel
from ._text_cache import TextCache
from ._tf_editor import TFEditor

__all__ = ["Explorer", "explore", "explorer", "FILTERS", "CLASSIFIERS", "MARCHERS", "MARCH_CHOICES", "LIGHTS",
           "orbit_camera", "estimate_error", "PLAN_TOLERANCE"]

#: The explorer's buttons, from :mod:`volkit.registry`: the stages with a GPU twin.
FILTERS = registry.names("reconstruct", gpu=True)
CLASSIFIERS = registry.names("classify", gpu=True)
#: The marchers with ``explore=True`` in the registry (the explorer's buttons before every GPU marcher had one).
MARCHERS = registry.names("march", explore=True)
#: Every marcher the explorer can run (``Explorer(march=)``, ``volkit explore --march``, the marcher buttons): the GPU
#: marchers a name alone builds.
MARCH_CHOICES = registry.selectable("march", gpu=True)
#: The light buttons besides "scene" and "none": each light kind the GPU renders that has a default for a scene
#: (the registry's ``preset``: above and to the right of the camera).
LIGHTS = tuple(e.name for e in registry.entries("light", gpu=True) if e.preset is not None)
#: The albedo a chosen light gives a transfer function that does not scatter (a light needs a scattering medium).
LIGHT_ALBEDO = 0.8
#: Where things are in the window (figure fractions: left, bottom, width, height).
LAYOUT = dict(
    image=(0.02, 0.40, 0.37, 0.54), plots=(0.45, 0.50, 0.53, 0.405), tf=(0.45, 0.29, 0.30, 0.15),
    slider=(0.08, 0.305, 0.25, 0.022), filter=(0.02, 0.145, 0.075, 0.085), classify=(0.02, 0.01, 0.075, 0.105),
    hw=(0.105, 0.19, 0.10, 0.04), prev=(0.105, 0.13, 0.045, 0.04), next=(0.16, 0.13, 0.045, 0.04),
    preset=(0.215, 0.01, 0.085, 0.22), march=(0.31, 0.01, 0.085, 0.22), light=(0.405, 0.01, 0.075, 0.16),
    plan=(0.50, 0.19, 0.05, 0.04), estimate=(0.555, 0.19, 0.085, 0.04), apply=(0.645, 0.19, 0.07, 0.04),
    tolerance=(0.80, 0.19, 0.07, 0.04), plan_text=(0.50, 0.175), help=(0.50, 0.105), slice=(0.80, 0.27, 0.18, 0.18),
)
#: The planner's tolerance in the window until one is typed (issue 13): RMSE of linear radiance against the
#: converged image of the same model, as :func:`volkit.plan`'s default.
PLAN_TOLERANCE = 1e-3
#: The largest side :func:`estimate_error` renders at: its RMSE over a sampled view stands for the full image's.
ESTIMATE_SIDE = 96


#: The controls, on screen beside the marcher buttons.
HELP = ("click a pixel: trace its ray;  drag on the image: orbit;  drag the transfer function's points\n"
        "\u2190 / \u2192 arrow keys (or < >): one sample back / on;  Home / End: first / last sample\n"
        "samples count from 0;  click the slice: next view")


def _project(camera, point, width, height):
    """Pixel coordinates (column, row from the top) of a world point; None behind the camera."""
    q = np.asarray(point, dtype=np.float64) - camera.eye
    z = float(q @ camera.forward)
    hy = camera.half_extent
    hx = hy * width / height
    if camera.projection == "perspective":
        if z <= 0:
            return None
        u, v = (q @ camera.right) / (z * hx), (q @ camera.true_up) / (z * hy)
    else:
        u, v = (q @ camera.right) / hx, (q @ camera.true_up) / hy
    return (u + 1.0) * 0.5 * width - 0.5, (1.0 - v) * 0.5 * height - 0.5


def _rgb8(display):
    """Display values in [0, 1] as opaque 8-bit RGBA: what the screen shows, and matplotlib resamples it far faster
    than float data (no colour-map pass) and twice as fast as 8-bit RGB (no conversion to RGBA at each drawing)."""
    rgba = np.full(np.shape(display)[:2] + (4,), 255, dtype=np.uint8)
    rgba[..., :3] = np.round(np.clip(np.nan_to_num(display), 0.0, 1.0) * 255.0)
    return rgba


#: The elevation an orbit stops at, short of the poles (where the up vector would be the viewing direction).
MAX_ELEVATION = 89.0


def orbit_camera(camera: Camera, azimuth: float, elevation: float = 0.0) -> Camera:
    """The camera moved on the sphere about its target: ``azimuth`` degrees about its up axis (right-handed, as
    :meth:`volkit.Camera.orbit`'s azimuth) and ``elevation`` degrees towards up (clipped at +-``MAX_ELEVATION``).

    Parameters
    ----------
    camera : volkit.Camera
    azimuth, elevation : float
        Degrees.

    Returns
    -------
    volkit.Camera
        Same target, distance, up vector, field of view and projection.
    """
    up = camera.up / np.linalg.norm(camera.up)
    offset = camera.eye - camera.target
    distance = float(np.linalg.norm(offset))
    along = float(offset @ up)
    level = offset - along * up
    if np.linalg.norm(level) < 1e-12 * distance:  # looking along the up axis: any horizontal direction
        level = np.cross(up, camera.right)
    level = level / np.linalg.norm(level)
    el = np.clip(np.degrees(np.arcsin(np.clip(along / distance, -1.0, 1.0))) + float(elevation),
                 -MAX_ELEVATION, MAX_ELEVATION)
    az = np.radians(float(azimuth))
    level = np.cos(az) * level + np.sin(az) * np.cross(up, level)
    el = np.radians(el)
    eye = camera.target + distance * (np.cos(el) * level + np.sin(el) * up)
    return Camera(eye=eye, target=camera.target, up=camera.up, fov=camera.fov, projection=camera.projection,
                  ortho_height=camera.ortho_height)


def estimate_error(scene, width, height, *, step, reconstruct="trilinear", classify="post", march="front_to_back",
                   threshold=1e-3, seed=None, hardware_filter=False) -> dict:
    """The error of a GPU render against the converged image of its model, estimated a posteriori (issue 13).

    The converged image is the planner's (:func:`volkit.plan`): the same reconstruction and classification,
    front-to-back (a projection: the same projection), step to zero, no early termination. It is extrapolated
    from renders at ``step``, ``step / 2`` and ``step / 4``: their differences give the observed order
    ``p = log2(|D1| / |D2|)`` (clipped to [0.5, 2], the midpoint rule's order at most) and Richardson's limit
    ``F(h/4) + (F(h/4) - F(h/2)) / (2^p - 1)``. The estimate is the RMSE of the render with the given settings
    (its marcher, threshold and jitter) against that limit, in linear radiance, over the same view rendered at
    most ``ESTIMATE_SIDE`` pixels across.

    Parameters
    ----------
    scene : volkit.Scene
    width, height : int
        The image whose error is estimated (rendered smaller when larger than ``ESTIMATE_SIDE``).
    step, reconstruct, classify, march, threshold, seed, hardware_filter
        The render's settings, as for :func:`volkit.gpu.render`.

    Returns
    -------
    dict
        ``error`` (RMSE against the limit), ``order`` (observed), ``residual`` (the finest level's distance to the
        limit: how far the extrapolation reached), ``size`` (the width and height rendered), ``reference`` (the
        marcher of the converged model).

    References
    ----------
    L. F. Richardson, "The deferred approach to the limit", Phil. Trans. R. Soc. A 226 (1927).
    """
    step = check_positive(step, "step")
    scale = min(1.0, ESTIMATE_SIDE / max(width, height))
    w, h = max(4, round(width * scale)), max(4, round(height * scale))
    stage = registry.get("march", march) if isinstance(march, str) else march
    reference = march if not getattr(stage, "composites", True) else "front_to_back"
    common = dict(reconstruct=reconstruct, classify=classify, hardware_filter=hardware_filter, diagnostics=False)
    current = render(scene, w, h, step=step, march=march, threshold=threshold, seed=seed, **common).radiance

    def converging(s):
        lit = dict(shadow_step=s) if scene.lit else {}
        return render(scene, w, h, step=s, march=reference, threshold=0.0, **lit, **common).radiance

    f1, f2, f4 = (converging(step / k) for k in (1, 2, 4))
    d1, d2 = image_error(f1, f2), image_error(f2, f4)
    order = float(np.clip(np.log2(d1 / d2), 0.5, 2.0)) if d1 > 0 and d2 > 0 else 2.0
    limit = f4 + (f4 - f2) / (2.0**order - 1.0)
    return dict(error=image_error(current, limit), order=order, residual=image_error(f4, limit), size=(w, h),
                reference=reference)


class _QuietTextBox(TextBox):
    """matplotlib's TextBox, except that a click elsewhere while it is not being typed in is ignored: matplotlib's
    draws the whole figure at every click anywhere (``stop_typing``), which would undo the blitting."""

    def _click(self, event):
        if event.inaxes is not self.ax and not self.capturekeystrokes:
            return
        super()._click(event)


def _scattering(tf: TransferFunction) -> TransferFunction:
    """``tf`` with the constant albedo ``LIGHT_ALBEDO`` (its sigma_t and emission unchanged)."""
    albedo = np.full(3, LIGHT_ALBEDO)
    if tf.points is not None:
        v, s, e = tf.points
        return TransferFunction.from_points(v, s, e, name=tf.name, albedo=np.repeat(albedo[None], len(v), axis=0))
    return TransferFunction(tf, domain=tf.domain, name=tf.name,
                            albedo=lambda x: np.broadcast_to(albedo, np.shape(x) + (3,)).copy())


class Explorer:
    """The explorer's state and callbacks around one matplotlib figure.

    Parameters
    ----------
    scene : volkit.Scene
    width, height : int
        Render size (default 384 x 384).
    step : float, optional
        Sample distance in world units (default half a voxel).
    reconstruct, classify : stage names, as for :func:`volkit.gpu.render`
    hardware_filter : bool
        Start with the texture unit's filtering instead of the manual, exact one (default).
    seed : int, optional
        Jitter, shared by the render and the traced rays.
    threshold : float
        Early-termination threshold.
    density : float
        ``sigma_t`` multiplier of the transfer-function presets picked in the window.
    march : one of :data:`MARCH_CHOICES`
        ``adaptive`` is ``volkit.accel.adaptive(power=1, max_factor=4)``; ``stored_steps`` is
        ``volkit.accel.stored_steps(StepGrid(scene, tau_max=0.05))`` (no jitter: its intervals
        follow the bricks, so the seed is not used with it).
    fig : matplotlib Figure, optional
        Draw into this figure (default: a new ``pyplot`` figure).
    preview_scale : int
        While a control is dragged the image is rendered this many times smaller on each side (default 4: a
        sixteenth of the pixels) and blitted; the full size follows on the mouse release or after ``idle_ms``
        without a change.
    idle_ms : int
        The idle moment after which a preview is rendered at full size (default 300 ms; backends with timers).
    """

    def __init__(self, scene: Scene, width: int = 384, height: int = 384, *, step=None, reconstruct="trilinear",
                 classify="post", hardware_filter=False, seed=None, threshold=1e-3, density=4.0, march="front_to_back",
                 fig=None, preview_scale=4, idle_ms=300):
        if not isinstance(scene, Scene):
            raise VolkitError(f"explore expects a volkit.Scene, got {type(scene).__name__}")
        if getattr(scene.transfer, "gradient_range", None) is not None:  # its presets and editor are 1D
            raise VolkitError("the explorer edits 1D transfer functions; a 2D one (value x gradient magnitude) renders with "
                              "volkit.render(scene, classify='post2d') or `volkit render` (lesson 04 draws its widgets)")
        if getattr(scene.transfer, "rgb_extinction", False):  # the editor, trace panel and T readout are scalar
            raise VolkitError("the explorer edits and plots one extinction; this scene's sigma_t is per RGB channel: "
                              "render it with volkit.render or `volkit render`, and follow a ray per channel with "
                              "volkit.trace or `volkit trace` (its figure draws sigma_t and T per channel)")
        if reconstruct not in FILTERS:
            raise VolkitError(registry.unknown("reconstruct", reconstruct, FILTERS))
        if classify not in CLASSIFIERS:
            raise VolkitError(registry.unknown("classify", classify, CLASSIFIERS))
        self._check_march(march)
        self.march = march
        self._marcher = None
        self.scene, self.base_transfer = scene, scene.transfer
        self.camera = scene.camera
        self.width, self.height = int(width), int(height)
        self.voxel = default_step(scene.volume) * 2.0  # the smallest spacing
        self.step = float(step if step is not None else (scene.options.get("step") or default_step(scene.volume)))
        self.reconstruct, self.classify, self.hardware_filter = reconstruct, classify, bool(hardware_filter)
        self.seed, self.threshold, self.density = seed, float(threshold), float(density)
        self.preset = "scene"
        #: "scene" (its own lights), "none", or one of LIGHTS (its registry preset for this scene).
        self.light = "scene" if scene.lights else "none"
        self.light_choices = (("scene",) if scene.lights else ()) + ("none",) + LIGHTS
        self._light_value = None
        #: The transfer function the editor made (None until a point is moved; a preset or "scene" resets it).
        self.edited = None
        self.pixel = None
        self.record = None
        self.sample = 0
        self.image = None
        self.renders = 0
        #: A change while a control is dragged renders at reduced size (:meth:`rerender` ``preview=True``); the
        #: preview Image is kept here, ``image`` stays the last full-size render until the drag ends.
        self.preview_scale, self.preview, self.pending = max(1, int(preview_scale)), None, False
        self.autodraw = True  # ask the canvas to redraw after each change (the benchmark times drawing apart)
        self._batching, self._redraw_pending = 0, False  # redraws inside a _batch() are one at its end
        self._press = None  # (x, y, camera, orbiting) while the mouse button is down on the image
        #: The planner in the window (issue 13): its tolerance, its last plan and the last error estimate.
        self.tolerance, self.plan_result, self.estimate = PLAN_TOLERANCE, None, None
        self._build(fig)
        self._idle = self.fig.canvas.new_timer(interval=int(idle_ms))  # no-op timers on Agg: the release settles
        self._idle.single_shot = True
        self._idle.add_callback(self.settle)
        self.rerender()

    # ---- figure ------------------------------------------------------------------------------------------------
    def _build(self, fig):
        import matplotlib.pyplot as plt
        from matplotlib.widgets import Button, CheckButtons, RadioButtons, Slider

        self.fig = fig if fig is not None else plt.figure(figsize=(15, 9.5))
        f = self.fig
        # the window's strings are drawn from rendered glyphs kept between drawings (matplotlib renders each glyph of
        # each string anew at every drawing: most of a full drawing's cost); installed on each renderer drawn with
        self.text_cache = TextCache()
        figure_draw = f.draw

        def draw(renderer):
            self.text_cache.install(renderer)
            return figure_draw(renderer)

        f.draw = draw
        # the window's updates draw only what changed (volkit.gpu._redraw); made before the widgets, so that its
        # handler of the draw event runs before theirs
        self.redrawer = Redrawer(f)
        self.ax_img = f.add_axes(LAYOUT["image"])
        self.ax_img.set_axis_off()
        self.ax_img.set_navigate(False)  # a drag orbits the camera (no pan or zoom of the toolbar)
        left, bottom, width, height = LAYOUT["plots"]
        h = height / 4
        self.axes = [f.add_axes([left, bottom + (3 - i) * h + 0.012, width, h - 0.012]) for i in range(4)]
        for ax in self.axes:
            ax.set_visible(False)
        self.im = self.ax_img.imshow(_rgb8(np.zeros((self.height, self.width, 3))), interpolation="nearest")
        self.marker_pixel = self.ax_img.plot([], [], "+", ms=14, mew=2, color="cyan")[0]
        self.marker_sample = self.ax_img.plot([], [], "o", ms=8, mfc="none", mew=1.8, color="orange")[0]
        # the sample's numbers change at every step: drawn from cached glyphs (Agg renders each glyph anew, ~0.3 ms)
        x0, y0 = LAYOUT["image"][0], LAYOUT["image"][1] - 0.01
        self.text = f.add_artist(GlyphText(x0, y0, "click a pixel to trace its ray", fontsize=9))
        self.title = f.suptitle("", fontsize=11)
        # wrap=True: a long refusal breaks at the window's right edge instead of running off it
        self.hint = f.text(left, bottom + height + 0.005, "", fontsize=9, va="bottom", wrap=True)
        self.help = f.text(*LAYOUT["help"], HELP, fontsize=8, va="top", linespacing=1.5)

        self.ax_tf = f.add_axes(LAYOUT["tf"])
        self.ax_tf.set_title("transfer function: drag the points", fontsize=8, loc="left", pad=2)
        data = self.scene.volume.data
        self.tf_editor = TFEditor(self.ax_tf, data if data.ndim == 3 else data[..., 0], self._tf_changed)
        self.tf_editor.load(self.base_transfer)
        # the marched ray on an axial, coronal or sagittal slice (volkit.slices), window/level over the domain
        lo, hi = self.base_transfer.domain
        self.slice_panel = SlicePanel(f.add_axes(LAYOUT["slice"]), self.scene.volume, hi - lo, 0.5 * (lo + hi))
        self.w_step = Slider(f.add_axes(LAYOUT["slider"]), "step [voxels]", 0.1, 2.0, valinit=self.step / self.voxel,
                             valfmt="%.3f")
        self.w_step.drawon = False  # the explorer draws (a blitted preview while dragged), not the slider
        self.w_step.on_changed(lambda v: self.set_step(v * self.voxel, preview=self.w_step.drag_active))
        self.w_filter = RadioButtons(f.add_axes(LAYOUT["filter"]), FILTERS, active=FILTERS.index(self.reconstruct))
        self.w_filter.on_clicked(self._widget(self.set_reconstruct, self.w_filter, lambda: self.reconstruct, FILTERS))
        self.w_classify = RadioButtons(f.add_axes(LAYOUT["classify"]), CLASSIFIERS,
                                       active=CLASSIFIERS.index(self.classify))
        self.w_classify.on_clicked(self._widget(self.set_classify, self.w_classify, lambda: self.classify, CLASSIFIERS))
        presets = ("scene",) + tuple(sorted(PRESETS))
        self.w_preset = RadioButtons(f.add_axes(LAYOUT["preset"]), presets, active=0)
        self.w_preset.on_clicked(self._widget(self.set_preset, self.w_preset, lambda: self.preset, presets))
        self.w_march = RadioButtons(f.add_axes(LAYOUT["march"]), MARCH_CHOICES, active=MARCH_CHOICES.index(self.march))
        self.w_march.on_clicked(self._widget(self.set_march, self.w_march, lambda: self.march, MARCH_CHOICES))
        lights = self.light_choices
        self.w_light = RadioButtons(f.add_axes(LAYOUT["light"]), lights, active=lights.index(self.light))
        self.w_light.on_clicked(self._widget(self.set_light, self.w_light, lambda: self.light, lights))
        for radio in (self.w_filter, self.w_classify, self.w_preset, self.w_march, self.w_light):
            for label in radio.labels:
                label.set_fontsize(8)
        self.w_hw = CheckButtons(f.add_axes(LAYOUT["hw"]), ["hardware filter"], [self.hardware_filter])
        self.w_hw.on_clicked(lambda label: self.set_hardware_filter(not self.hardware_filter))
        self.w_plan = Button(f.add_axes(LAYOUT["plan"]), "plan")
        self.w_plan.on_clicked(self._reported(lambda event: self.plan()))
        self.w_estimate = Button(f.add_axes(LAYOUT["estimate"]), "estimate error")
        self.w_estimate.on_clicked(self._reported(lambda event: self.estimate_error()))
        self.w_apply = Button(f.add_axes(LAYOUT["apply"]), "apply plan")
        self.w_apply.on_clicked(self._reported(lambda event: self.apply_plan()))
        for b in (self.w_plan, self.w_estimate, self.w_apply):
            b.label.set_fontsize(8)
        self.w_tolerance = _QuietTextBox(f.add_axes(LAYOUT["tolerance"]), "tolerance (RMSE) ",
                                         initial=f"{self.tolerance:g}", label_pad=0.02)
        self.w_tolerance.label.set_fontsize(8)
        self.w_tolerance.on_submit(self._reported(self.set_tolerance))
        x, y = LAYOUT["plan_text"]
        self.plan_text = f.text(x, y, "plan: the cheapest settings for the tolerance (a few seconds); estimate error: "
                                "this image's, by step halving", fontsize=8, va="top", wrap=True)
        self.w_prev = Button(f.add_axes(LAYOUT["prev"]), "<")
        self.w_prev.on_clicked(lambda event: self.step_sample(-1))
        self.w_next = Button(f.add_axes(LAYOUT["next"]), ">")
        self.w_next.on_clicked(lambda event: self.step_sample(+1))
        # a button's hover colour is drawn by the explorer's update (on_motion), not by the button on the canvas
        # behind the kept frame's back (the next update would restore the frame without it); the text box drew the
        # whole figure at each hover change
        self._hovering = (self.w_plan, self.w_estimate, self.w_apply, self.w_prev, self.w_next, self.w_tolerance)
        for widget in self._hovering:
            widget.drawon = False
        #: The radio groups' names on screen (label -> matplotlib Text above the group).
        self.group_labels = {label: radio.ax.set_title(label, fontsize=8, loc="left", pad=2) for radio, label in
                             ((self.w_filter, "filter"), (self.w_classify, "classification"),
                              (self.w_preset, "transfer function"), (self.w_march, "marcher"),
                              (self.w_light, "light"))}
        self.cids = [f.canvas.mpl_connect("button_press_event", self.on_press),
                     f.canvas.mpl_connect("motion_notify_event", self.on_motion),
                     f.canvas.mpl_connect("button_release_event", self.on_release),
                     f.canvas.mpl_connect("key_press_event", self.on_key)]

    def _widget(self, setter, radio, current, choices):
        """A radio-button callback: a refused choice is reported above the plots and the button set back."""
        def callback(label):
            before = current()
            with self._batch():
                try:
                    setter(label)
                except VolkitError as exc:
                    if label != before:
                        radio.set_active(choices.index(before))  # calls back with the old, valid value
                    self.hint.set_text(f"not available: {exc}")
                    self._redraw()
        return callback

    def _reported(self, action):
        """A button's callback: a refusal (VolkitError) is reported above the plots instead of raised."""
        def callback(arg):
            with self._batch():
                try:
                    action(arg)
                except VolkitError as exc:
                    self.hint.set_text(f"not available: {exc}")
                    self._redraw()
        return callback

    # ---- events ------------------------------------------------------------------------------------------------
    def _drag_threshold(self):
        return 4.0 * self.fig.dpi / 100.0  # pixels the mouse moves before a press on the image becomes an orbit

    def on_press(self, event):
        """A mouse press: on the image it starts a click or an orbit; on the transfer function it picks a point.

        Parameters
        ----------
        event : matplotlib.backend_bases.MouseEvent
        """
        if event.button != 1:
            return
        if event.inaxes is self.ax_img and event.xdata is not None:
            self._press = (event.x, event.y, event.xdata, event.ydata, self.camera, False)
        elif event.inaxes is self.slice_panel.ax:
            self.slice_panel.next_view(self.record, self.sample)
            self._redraw()
        elif event.inaxes in self.tf_editor.artists:
            self.tf_editor.on_mouse(event)

    def on_motion(self, event):
        """A mouse motion: orbits while the image is dragged, moves a dragged transfer-function point.

        A drag across the image's width turns the camera by 180 degrees about its up axis, one across its height
        by 180 degrees of elevation (clipped short of the poles); the scene follows the mouse.

        Parameters
        ----------
        event : matplotlib.backend_bases.MouseEvent
        """
        if any(widget.ax.stale for widget in self._hovering):  # a button's hover colour changed
            self._redraw()
        if self.tf_editor.on_mouse(event):
            return
        if self._press is None or event.x is None:
            return
        x0, y0, px, py, camera, orbiting = self._press
        dx, dy = event.x - x0, event.y - y0
        if not orbiting and np.hypot(dx, dy) < self._drag_threshold():
            return
        self._press = (x0, y0, px, py, camera, True)
        box = self.ax_img.get_window_extent()
        self.camera = orbit_camera(camera, -180.0 * dx / box.width, -180.0 * dy / box.height)
        self._new_camera(preview=True)

    def on_release(self, event):
        """A mouse release: a click on the image selects its pixel; a drag ended, so a pending preview is rendered
        at full size (:meth:`settle`).

        Parameters
        ----------
        event : matplotlib.backend_bases.MouseEvent
        """
        press, self._press = self._press, None
        with self._batch():
            self.tf_editor.on_mouse(event)
            if press is not None and not press[5]:
                x, y = int(np.floor(press[2] + 0.5)), int(np.floor(press[3] + 0.5))
                if 0 <= x < self.width and 0 <= y < self.height:
                    self.settle()
                    self.select_pixel(x, y)
                    return
            self.settle()

    def settle(self):
        """Render at full size if the image on screen is a preview (a drag's end, or an idle moment).

        Returns
        -------
        volkit.Image or None
            The full-size render, or None when nothing was pending.
        """
        self._idle.stop()
        if not self.pending:
            return None
        return self.rerender()

    def on_key(self, event):
        """Left/right arrows (or ``,`` / ``.``) step through the samples; home/end jump.

        Parameters
        ----------
        event : matplotlib.backend_bases.KeyEvent
            The key press (``event.key``); other keys are ignored.
        """
        key = event.key
        if key in ("right", "."):
            self.step_sample(+1)
        elif key in ("left", ","):
            self.step_sample(-1)
        elif key == "home":
            self.set_sample(0)
        elif key == "end" and self.record is not None:
            self.set_sample(len(self.record) - 1)

    # ---- state changes -----------------------------------------------------------------------------------------
    @property
    def stages(self) -> dict:
        """The stage arguments of the render and the traces (step, filter, classification, marcher, threshold)."""
        return dict(step=self.step, reconstruct=self.reconstruct, classify=self.classify, march=self._march_stage(),
                    threshold=self.threshold)

    @property
    def ray_seed(self):
        """The jitter seed of the render and the traced rays (None with stored steps, which do not jitter)."""
        return self.seed if getattr(self._march_stage(), "jitters", True) else None

    def _march_stage(self):
        if not registry.entry("march", self.march).factory:
            return self.march
        if self._marcher is None:  # one stage for the GPU render and the CPU trace: the preset on the GPU's scene
            self._marcher = registry.build("march", self.march, cpu_twin(self.render_scene), self.classify)
        return self._marcher

    @staticmethod
    def _check_march(march, reconstruct=None):
        """An unknown marcher name is refused here; a combination the GPU does not run (``reconstruct``, lights) is
        refused by the engine at the render, with its own message."""
        if march not in MARCH_CHOICES:
            raise VolkitError(registry.unknown("march", march, MARCH_CHOICES))

    @property
    def transfer(self) -> TransferFunction:
        """The transfer function rendered: the editor's, else the preset's, else the scene's."""
        if self.edited is not None:
            return self.edited
        return self.base_transfer if self.preset == "scene" else self._preset_tf

    @property
    def lights(self) -> tuple:
        """The lights rendered: the scene's, none, or the chosen kind's default for this scene."""
        if self.light == "scene":
            return self.scene.lights
        if self.light == "none":
            return ()
        if self._light_value is None:
            self._light_value = registry.build("light", self.light, self.scene)
        return (self._light_value,)

    @property
    def render_scene(self) -> Scene:
        """The scene as the window shows it: the chosen transfer function, camera and lights (a chosen light gives a
        medium without albedo the albedo ``LIGHT_ALBEDO``); the phase, surfaces, background and options are the
        scene's own."""
        tf, lights = self.transfer, self.lights
        if lights and self.light not in ("scene", "none") and not tf.scatters:
            tf = _scattering(tf)
        return dataclasses.replace(self.scene, transfer=tf, camera=self.camera, lights=lights)

    @property
    def preview_size(self) -> tuple:
        """The image size of a preview render while a control is dragged: ``preview_scale`` times smaller."""
        s = self.preview_scale
        return max(1, round(self.width / s)), max(1, round(self.height / s))

    def _apply(self, preview=False, **changes):
        """Set attributes and render; a render the GPU refuses restores them and raises its error."""
        old = {k: getattr(self, k) for k in changes}
        for k, v in changes.items():
            setattr(self, k, v)
        if "_marcher" not in changes:
            self._marcher = None  # the stored steps bound the classified volume of the scene as it is now
        try:
            return self.rerender(preview=preview)
        except VolkitError:
            for k, v in old.items():
                setattr(self, k, v)
            self._marcher = None
            raise

    def rerender(self, preview: bool = False):
        """Render with the current controls on the GPU, refresh the image and re-trace the selected pixel.

        Parameters
        ----------
        preview : bool
            A change while a control is dragged: render at :attr:`preview_size`, stretched over the image, and
            redraw only the image and the dragged control; the ray is not re-traced and the title still names the
            last full-size render, which follows at :meth:`settle` (the mouse release, or ``idle_ms`` without a
            change).

        Returns
        -------
        volkit.Image
            The new render (``self.image``; the preview in ``self.preview``).
        """
        scene = self.render_scene
        w, h = self.preview_size if preview else (self.width, self.height)
        image = render(scene, w, h, hardware_filter=self.hardware_filter, seed=self.ray_seed, diagnostics=False,
                       **self.stages)
        self.renders += 1
        self.im.set_data(_rgb8(image.display))
        if not preview:  # the title names the full-size render (a preview's would be drawn anew at each motion)
            light = "" if not scene.lit else f", lit ({self.light})"
            self.title.set_text(f"{scene.name}: GPU {w}x{h}, {self.reconstruct}, {self.classify}-classification, "
                                f"{self.march}, step {self.step:.4g}{light}"
                                f"{' (hardware filter)' if self.hardware_filter else ''}, "
                                f"{1e3 * image.info['seconds']:.0f} ms")
        if preview:
            self.preview, self.pending = image, True
            self._idle.stop()
            self._idle.start()
            self._redraw()
            return image
        self.image, self.preview, self.pending = image, None, False
        if self.estimate is not None:
            self._show_plan()  # marks the estimate as before the change
        self._twin = cpu_twin(scene)
        if self.pixel is not None:
            self._trace()
        self._draw()
        return self.image

    def select_pixel(self, x: int, y: int):
        """Trace the ray of pixel ``(x, y)`` (column, row from the top) and plot its samples.

        Parameters
        ----------
        x, y : int
            Column and row of the pixel, inside the image.

        Returns
        -------
        volkit.RayRecord
            The CPU twin's samples of that ray (also in ``self.record``); the first sample is highlighted.
        """
        if not (0 <= x < self.width and 0 <= y < self.height):
            raise VolkitError(f"pixel ({x}, {y}) is outside the {self.width}x{self.height} image")
        self.pixel = (int(x), int(y))
        self.sample = 0
        self._trace()
        self._draw()
        return self.record

    def _trace(self):
        x, y = self.pixel
        self.record = trace_pixel(self._twin, x, y, self.width, self.height, seed=self.ray_seed, **self.stages)
        self.sample = int(np.clip(self.sample, 0, max(len(self.record) - 1, 0)))

    def set_sample(self, i: int):
        """Highlight sample ``i`` of the traced ray (nothing happens before a pixel is selected).

        Parameters
        ----------
        i : int
            Sample index, clamped to the record's range.
        """
        if self.record is None:
            return
        self.sample = int(np.clip(i, 0, max(len(self.record) - 1, 0)))
        self._draw(plots=False)

    def step_sample(self, delta: int = 1):
        """Advance the march by ``delta`` samples (negative: back).

        Parameters
        ----------
        delta : int
            Samples to move (default 1); the highlight stops at the first and last sample.
        """
        self.set_sample(self.sample + int(delta))

    def set_step(self, step: float, preview: bool = False):
        """Change the step size and render again.

        Parameters
        ----------
        step : float
            Distance between samples in world units, > 0.
        preview : bool
            Render a reduced-size preview (the slider is being dragged; :meth:`rerender`).

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        if not (np.isfinite(step) and step > 0):
            raise VolkitError(f"step must be a positive number of world units, got {step!r}")
        return self._apply(preview=preview, step=float(step))

    def set_reconstruct(self, name: str):
        """Change the reconstruction filter and render again.

        Parameters
        ----------
        name : str
            A filter of the GPU (``FILTERS``); a marcher that needs a continuous filter refuses ``nearest``.

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        if name not in FILTERS:
            raise VolkitError(registry.unknown("reconstruct", name, FILTERS))
        return self._apply(reconstruct=name)

    def set_classify(self, name: str):
        """Change the classification and render again.

        Parameters
        ----------
        name : str
            One of ``CLASSIFIERS`` (the GPU's: post, pre, pre-integrated, ...).

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        if name not in CLASSIFIERS:
            raise VolkitError(registry.unknown("classify", name, CLASSIFIERS))
        return self._apply(classify=name)

    def set_march(self, name: str):
        """Change the marcher and render again.

        Parameters
        ----------
        name : str
            One of :data:`MARCH_CHOICES` (front-to-back, the other rules, adaptive and stored per-brick steps of
            lesson 10, the projections); a combination the GPU refuses raises its error, the state unchanged.

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        self._check_march(name)
        return self._apply(march=name)

    def set_preset(self, name: str):
        """Change the transfer function and render again (the editor shows the new one's points).

        Parameters
        ----------
        name : str
            ``"scene"`` (the scene's own transfer function) or a preset of :data:`volkit.TRANSFER_PRESETS`, scaled
            to the scene's value domain and the explorer's density.

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        if name != "scene":
            if name not in PRESETS:
                raise VolkitError(f"unknown transfer-function preset {name!r}; choose scene or one of "
                                  f"{', '.join(sorted(PRESETS))}")
            self._preset_tf = TransferFunction.preset(name, domain=self.base_transfer.domain, density=self.density)
        with self._batch():
            image = self._apply(preset=name, edited=None)
            self.tf_editor.load(self.transfer)
            self._redraw()
        return image

    def set_tf_point(self, i: int, *, value=None, sigma_t=None, emission=None, preview=False):
        """Move control point ``i`` of the transfer function (as dragging it in the editor does) and render.

        Parameters
        ----------
        i : int
            The point's index in the editor (the transfer function's own control points, or samples of it).
        value : float, optional
            Its data value (kept between its neighbours; the end points stay).
        sigma_t : float, optional
            Its extinction.
        emission : (3,) floats, optional
            Its colour (each channel clipped to the editor's axis).
        preview : bool
            A drag in progress: a reduced-size preview (:meth:`rerender`).

        Returns
        -------
        volkit.Image
            The new GPU render.
        """
        ed = self.tf_editor
        if emission is not None:
            e = np.asarray(emission, dtype=np.float64).reshape(-1)
            if e.shape != (3,):
                raise VolkitError(f"set_tf_point: emission must be 3 numbers (RGB), got {emission!r}")
            for c in range(3):
                ed.move(c + 1, i, y=e[c], preview=None)
        if value is not None or sigma_t is not None or emission is None:
            ed.move("sigma_t", i, value=value, y=sigma_t, preview=None)
        return self._tf_changed(ed.tf, preview)

    def _tf_changed(self, tf, preview):
        """The editor's callback: render with its transfer function (``preview=None``: not yet, more moves follow)."""
        if preview is None:
            return None
        return self._apply(preview=bool(preview), edited=tf)

    def set_light(self, name: str):
        """Light the scene with its own lights, none, or the default light of one kind, and render again.

        Parameters
        ----------
        name : str
            ``"scene"`` (when it has lights), ``"none"`` or one of :data:`LIGHTS` (the registry's preset: above and
            to the right of the camera; a medium without albedo gets ``LIGHT_ALBEDO``).

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`); a combination the GPU refuses raises its error, unchanged.
        """
        if name not in self.light_choices:
            raise VolkitError(f"unknown light {name!r}; choose one of {', '.join(self.light_choices)}")
        self._light_value = None
        return self._apply(light=name)

    def orbit(self, azimuth: float, elevation: float = 0.0, preview: bool = False):
        """Move the camera on its sphere about the target (:func:`orbit_camera`) and render again.

        Parameters
        ----------
        azimuth, elevation : float
            Degrees about the camera's up axis (right-handed) and towards it.
        preview : bool
            A drag in progress: a reduced-size preview.

        Returns
        -------
        volkit.Image
            The new GPU render.
        """
        self.camera = orbit_camera(self.camera, azimuth, elevation)
        return self._new_camera(preview)

    def reset_camera(self):
        """Back to the scene's camera, and render again.

        Returns
        -------
        volkit.Image
        """
        self.camera = self.scene.camera
        return self._new_camera(False)

    def _new_camera(self, preview):
        # a chosen light stays where its preset put it for the scene's own camera: orbiting shows the shadowed side
        return self.rerender(preview=preview)

    # ---- the planner (issue 13) --------------------------------------------------------------------------------
    def set_tolerance(self, text):
        """The planner's tolerance (the text box's callback).

        Parameters
        ----------
        text : str or float
            A positive number, the RMSE of linear radiance allowed.

        Returns
        -------
        float
        """
        self.tolerance = check_positive(text, "tolerance", "the largest RMSE allowed, e.g. 1e-3")
        return self.tolerance

    def _settings(self):
        return (self.step, self.reconstruct, self.classify, self.march, self.threshold, self.hardware_filter,
                self.ray_seed, id(self.transfer), tuple(self.camera.eye), self.light, self.width, self.height)

    def plan(self, tolerance=None):
        """Plan the scene as shown (:func:`volkit.plan` on the GPU at the window's size) and estimate the error of the
        current image (:meth:`estimate_error`); both are shown under the controls.

        Parameters
        ----------
        tolerance : float, optional
            The RMSE allowed (default: the window's tolerance, ``PLAN_TOLERANCE`` until one is typed).

        Returns
        -------
        volkit.Plan
            Also in ``self.plan_result``; :meth:`apply_plan` takes its settings.
        """
        if tolerance is not None:
            self.set_tolerance(tolerance)
        if self.classify not in ("post", "pre"):
            raise VolkitError(f"the planner plans post or pre classification, not {self.classify!r}")
        self.plan_result = _plan(self.render_scene, self.width, self.height, self.tolerance, backend="gpu",
                                 reconstruct=self.reconstruct, classify=self.classify)
        self.estimate_error()
        return self.plan_result

    def estimate_error(self):
        """Estimate the error of the current image against the converged image of its model (:func:`estimate_error`)
        and show it with the last plan.

        Returns
        -------
        dict
            :func:`estimate_error`'s result (also in ``self.estimate``).
        """
        self.estimate = estimate_error(self.render_scene, self.width, self.height, hardware_filter=self.hardware_filter,
                                       seed=self.ray_seed, **self.stages)
        self._estimated = self._settings()
        self._show_plan()
        self._redraw()
        return self.estimate

    def _show_plan(self):
        lines = []
        p = self.plan_result
        if p is not None:
            how = f"{p.spp} spp path tracing" if p.spp is not None else (
                f"{p.method}, step {p.step:.4g}, {p.reconstruct}, {p.classify}, threshold {p.threshold:g}")
            lines.append(f"plan for RMSE <= {p.tolerance:g}: {how}; predicted {p.predicted_seconds:.2g} s, error "
                         f"{p.predicted_error:.2g} (planned in {p.planning_seconds:.1f} s)")
        e = self.estimate
        if e is not None:
            stale = "" if self._settings() == self._estimated else " (before the last change: estimate again)"
            lines.append(f"this image: estimated error {e['error']:.2g} RMSE{stale} against {e['reference']} with step "
                         f"-> 0, no termination (observed order {e['order']:.2g}, {e['size'][0]}x{e['size'][1]})")
        self.plan_text.set_text("\n".join(lines))

    def apply_plan(self):
        """Take the last plan's settings (step, marcher, filter, classification, threshold) and render again.

        Returns
        -------
        volkit.Image
            The new GPU render.
        """
        p = self.plan_result
        if p is None:
            raise VolkitError("no plan yet: press 'plan' first")
        if p.spp is not None:
            raise VolkitError(f"the plan path traces ({p.spp} spp, volkit.montecarlo.path_trace): the explorer marches")
        name = p.march if isinstance(p.march, str) else registry.kind_of(p.march)
        with self._batch():  # the render, the radio buttons, the slider and the planner's line: one redraw
            image = self._apply(step=float(p.step), march=name, reconstruct=p.reconstruct, classify=p.classify,
                                threshold=float(p.threshold), _marcher=None if isinstance(p.march, str) else p.march)
            for radio, value in ((self.w_march, name), (self.w_filter, p.reconstruct), (self.w_classify, p.classify)):
                labels = [t.get_text() for t in radio.labels]
                if value in labels and radio.value_selected != value:
                    radio.eventson = False
                    radio.set_active(labels.index(value))
                    radio.eventson = True
            self.w_step.eventson = False
            self.w_step.set_val(min(max(self.step / self.voxel, self.w_step.valmin), self.w_step.valmax))
            self.w_step.eventson = True
            self._show_plan()
            return image

    def set_hardware_filter(self, on: bool):
        """Filter with the GPU's texture unit or with the shader's exact interpolation, and render again.

        Parameters
        ----------
        on : bool
            True: the texture unit's linear filtering of the volume (trilinear) and the transfer table
            (``hardware_filter`` of :func:`volkit.gpu.render`); False: the exact manual interpolation.

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        return self._apply(hardware_filter=bool(on))

    # ---- drawing -----------------------------------------------------------------------------------------------
    def _draw(self, plots=True):
        """Refresh the artists; ``plots=False`` (a sample step) only moves the highlight, fast."""
        rec = self.record
        if rec is None or self.pixel is None:
            self._redraw()
            return
        x, y = self.pixel
        fast = False
        if plots and len(rec) and self._update_plots(rec):
            pass
        elif plots or not len(rec) or len(self.axes[0].lines) < 2:
            for ax in self.axes:
                ax.set_visible(True)
            plot_ray(self.axes, rec, highlight=self.sample if len(rec) else None)
        else:  # the highlight is the last line plot_ray added to each axes: a step redraws only what it moves
            fast = True
            t = rec.t[self.sample]
            for ax in self.axes:
                ax.lines[-1].set_xdata([t, t])
        self.marker_pixel.set_data([x], [y])
        pv = self.image.radiance[y, x]
        fmt = lambda v: "(" + ", ".join(f"{c:.5f}" for c in v) + ")"
        self.hint.set_text(f"pixel ({x}, {y}): {len(rec)} samples" + (" (early termination)" if rec.terminated else "")
                           + f"\ntraced L = {fmt(rec.L)}   GPU pixel = {fmt(pv)}")
        if fast:
            self.slice_panel.mark(self.sample)
        else:
            self.slice_panel.show(rec, self.sample)
        if len(rec):
            i = self.sample
            p = rec.position[i]
            xy = _project(self.camera, p, self.width, self.height)
            self.marker_sample.set_data(*(([xy[0]], [xy[1]]) if xy else ([], [])))
            self.text.set_text(
                f"sample {i} of 0..{len(rec) - 1}  t = {rec.t[i]:.4f}  dt = {rec.dt[i]:.4f}  "
                f"p = ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f})\n"
                f"value = {rec.value[i]:.4f}  sigma_t = {rec.sigma_t[i]:.4f}  Lv = {fmt(rec.emission[i])}\n"
                f"T after = {rec.transmittance[i]:.5f}  L so far = {fmt(rec.radiance[i])}")
        else:
            self.marker_sample.set_data([], [])
            self.text.set_text(f"pixel ({x}, {y}): the ray misses the volume")
        self._redraw()

    def _redraw(self):
        """Bring the window up to date: only what changed is drawn again (:class:`volkit.gpu._redraw.Redrawer`: the
        top-level artists marked stale, on the kept frame), then the artists a sample step moves, over it."""
        if self._batching:
            self._redraw_pending = True
        elif self.autodraw:
            self.redrawer.update(self._moving())

    @contextlib.contextmanager
    def _batch(self):
        """The redraws asked for inside are one, at the end (an event's handler that changes several things)."""
        self._batching += 1
        try:
            yield
        finally:
            self._batching -= 1
            if not self._batching and self._redraw_pending:
                self._redraw_pending = False
                self._redraw()

    def _moving(self):
        """The artists a sample step changes, drawn over the kept frame at every update: each plot's highlight line,
        the pixel's and the sample's markers (image, slice) and the sample's numbers; while a transfer-function
        point is dragged, the editor's curves too (so that a motion does not redraw its axes)."""
        plots = [ax.lines[-1] for ax in self.axes if len(ax.lines) >= 2]  # plot_ray draws the highlight last
        dragged = list(self.tf_editor.lines) if self.tf_editor.drag is not None else []
        return plots + [self.marker_pixel, self.marker_sample, self.text, self.slice_panel.marker] + dragged

    def _update_plots(self, rec) -> bool:
        """Give the lines :func:`volkit.figures.plot_ray` drew new data (much faster than re-plotting).

        Returns False when the axes do not hold plot_ray's lines (then the caller re-plots).
        """
        ax_s, ax_t, ax_c, ax_l = self.axes
        if [len(ax.lines) for ax in self.axes] != [2, 3, 4, 10] or not ax_s.get_visible():
            return False
        t = rec.t
        x_end, before, after = background_step(rec)
        ax_s.lines[0].set_data(t, rec.sigma_t)
        ax_t.lines[0].set_data(np.concatenate([[rec.t_enter], t + 0.5 * rec.dt]), np.concatenate([[1.0], rec.transmittance]))
        ax_t.lines[1].set_data(t, rec.transmittance)
        for c in range(3):
            ax_c.lines[c].set_data(t, rec.contribution[:, c])
            ax_l.lines[2 * c].set_data(t, rec.radiance[:, c])
            ax_l.lines[2 * c + 1].set_ydata([rec.L[c], rec.L[c]])
            ax_l.lines[6 + c].set_data([x_end, x_end], [before[c], after[c]])  # L += T * background
        h = t[int(np.clip(self.sample, 0, len(t) - 1))]
        for ax in self.axes:
            ax.lines[-1].set_xdata([h, h])
            ax.set_xlim(*ray_xlim(rec))
        for ax in (ax_s, ax_c, ax_l):
            ax.relim(visible_only=True)
            ax.autoscale_view(scalex=False)
        return True

    def close(self):
        """Disconnect the event handlers and close the window."""
        import matplotlib.pyplot as plt

        for cid in self.cids:
            self.fig.canvas.mpl_disconnect(cid)
        self.redrawer.disconnect()
        self.fig.__dict__.pop("draw", None)  # the text cache's hook
        plt.close(self.fig)


#: Said when the explorer opens on a notebook's inline backend, which shows a still picture without events.
INLINE_HINT = ("the explorer needs an interactive matplotlib backend; in a notebook run `%matplotlib widget` "
               "(ipympl, in the lessons extra) before explore(), else the figure is a still picture")


def explore(scene, width: int = 384, height: int = 384, **kwargs) -> Explorer:
    """Open the explorer on ``scene`` (a :class:`volkit.Scene`, a preset name or a TOML path).

    In a notebook, select an interactive matplotlib backend first: ``%matplotlib widget`` (ipympl, in the
    ``lessons`` extra); the explorer uses matplotlib's widgets and events only, so it runs there as in a window.
    On the inline backend (a still picture) it warns with that hint.

    Parameters
    ----------
    scene : volkit.Scene, preset name or TOML path
    width, height : int
    **kwargs
        As for :class:`Explorer`.

    Returns
    -------
    Explorer
    """
    if not isinstance(scene, Scene):
        scene = load_scene(scene)
    if kwargs.get("fig") is None:
        import matplotlib

        if "inline" in matplotlib.get_backend():
            warnings.warn(INLINE_HINT, stacklevel=2)
    return Explorer(scene, width, height, **kwargs)


explorer = explore  # the former volkit.gpu.explorer
