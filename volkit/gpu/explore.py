"""The interactive explorer of the lectures: a GPU render and the ray behind any pixel.

``volkit explore SCENE`` (or :func:`explore` in a notebook with an
interactive matplotlib backend such as ``%matplotlib widget``) opens a
window with the fragment-shader render on the left and, once a pixel is
clicked, the per-sample plots of that pixel's ray on the right (extinction,
transmittance, contributions, accumulated radiance; :func:`volkit.figures.plot_ray`).

Controls
    * click a pixel: trace its ray (the CPU reference with the GPU's
      tabulated transfer function and the same jitter, so the traced ``L``
      is the GPU pixel; both are printed in the title);
    * ``step`` slider: sample distance in voxels; radio buttons: the
      reconstruction filter, pre/post classification, the transfer-function
      preset, the marcher (front-to-back, adaptive steps, stored per-brick
      steps of slide 42); check box: hardware texture filtering. Each change
      re-renders (a combination the GPU does not support is reported under
      the plots and undone);
    * ``<`` / ``>`` buttons or the left/right arrow keys: advance the march one
      sample at a time; the current sample is highlighted in the plots and
      marked in the image, and its numbers are shown below the image. Samples count from 0, as in
      :class:`volkit.RayRecord`, :meth:`Explorer.set_sample` and ``volkit explore --sample``: the screen's
      ``sample 40 of 0..101`` is ``record.t[40]`` of a 102-sample ray. A step redraws only what it moves
      (blitting onto the figure kept without them), not the whole figure; its numbers are drawn from cached
      glyphs (:mod:`volkit.gpu._glyphs`);
    * while a control is dragged (the step slider) the image is rendered ``preview_scale`` times smaller on each
      side and blitted with the control; the full-size render, the re-traced ray and the plots follow on the
      mouse release or after an idle moment (:meth:`Explorer.settle`). ``benchmarks/bench_explore.py`` measures
      each interaction.

Every control is a plain method (:meth:`Explorer.select_pixel`,
:meth:`Explorer.set_step`, :meth:`Explorer.step_sample`, ...) so tests and
lessons can drive it without a window.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .. import TransferFunction, load_scene, registry, trace_pixel
from .._errors import VolkitError
from .._render import Scene, default_step
from .._transfer import PRESETS
from ..figures import background_step, plot_ray, ray_xlim
from . import cpu_twin, render
from ._glyphs import GlyphText

__all__ = ["Explorer", "explore", "explorer", "FILTERS", "CLASSIFIERS", "MARCHERS", "MARCH_CHOICES"]

#: The explorer's buttons, from :mod:`volkit.registry`: the stages with a GPU twin.
FILTERS = registry.names("reconstruct", gpu=True)
CLASSIFIERS = registry.names("classify", gpu=True)
#: The marchers the explorer offers (GPU twins with default parameters); see :meth:`Explorer.set_march`.
MARCHERS = registry.names("march", explore=True)
#: Every marcher the explorer can run (``Explorer(march=)``, ``volkit explore --march``): the GPU marchers a name alone
#: builds; one that has no button gets one of its own while it is chosen.
MARCH_CHOICES = registry.selectable("march", gpu=True)


#: The controls, on screen beside the marcher buttons.
HELP = ("click a pixel: trace its ray\n"
        "\u2190 / \u2192 arrow keys (or < >):\n   one sample back / on\n"
        "Home / End: first / last sample\n"
        "samples count from 0")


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
    """Display values in [0, 1] as 8-bit RGB: what the screen shows, and matplotlib resamples it far faster than
    float data (no colour-map pass)."""
    return np.round(np.clip(np.nan_to_num(display), 0.0, 1.0) * 255.0).astype(np.uint8)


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
    march : one of :data:`MARCH_CHOICES` (the buttons: :data:`MARCHERS`, and this one)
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
        if reconstruct not in FILTERS:
            raise VolkitError(registry.unknown("reconstruct", reconstruct, FILTERS))
        if classify not in CLASSIFIERS:
            raise VolkitError(registry.unknown("classify", classify, CLASSIFIERS))
        self._check_march(march, reconstruct)
        self.march = march
        self._marcher = None
        self.scene, self.base_transfer = scene, scene.transfer
        self.width, self.height = int(width), int(height)
        self.voxel = default_step(scene.volume) * 2.0  # the smallest spacing
        self.step = float(step if step is not None else (scene.options.get("step") or default_step(scene.volume)))
        self.reconstruct, self.classify, self.hardware_filter = reconstruct, classify, bool(hardware_filter)
        self.seed, self.threshold, self.density = seed, float(threshold), float(density)
        self.preset = "scene"
        self.pixel = None
        self.record = None
        self.sample = 0
        self.image = None
        self.renders = 0
        #: A change while a control is dragged renders at reduced size (:meth:`rerender` ``preview=True``); the
        #: preview Image is kept here, ``image`` stays the last full-size render until the drag ends.
        self.preview_scale, self.preview, self.pending = max(1, int(preview_scale)), None, False
        self.autodraw = True  # ask the canvas to redraw after each change (the benchmark times drawing apart)
        self._background, self._capturing = None, False  # the blitting of a sample step (_blit_step)
        self._build(fig)
        self._idle = self.fig.canvas.new_timer(interval=int(idle_ms))  # no-op timers on Agg: the release settles
        self._idle.single_shot = True
        self._idle.add_callback(self.settle)
        self.rerender()

    # ---- figure ------------------------------------------------------------------------------------------------
    def _build(self, fig):
        import matplotlib.pyplot as plt
        from matplotlib.widgets import Button, CheckButtons, RadioButtons, Slider

        self.fig = fig if fig is not None else plt.figure(figsize=(13, 7.4))
        f = self.fig
        self.ax_img = f.add_axes([0.02, 0.27, 0.44, 0.66])
        self.ax_img.set_axis_off()
        self.axes = [f.add_axes([0.53, 0.70 - 0.145 * i, 0.45, 0.135]) for i in range(4)]
        for ax in self.axes:
            ax.set_visible(False)
        self.im = self.ax_img.imshow(np.zeros((self.height, self.width, 3)), interpolation="nearest")
        self.marker_pixel = self.ax_img.plot([], [], "+", ms=14, mew=2, color="cyan")[0]
        self.marker_sample = self.ax_img.plot([], [], "o", ms=8, mfc="none", mew=1.8, color="orange")[0]
        # the sample's numbers change at every step: drawn from cached glyphs (Agg renders each glyph anew, ~0.3 ms)
        self.text = f.add_artist(GlyphText(0.02, 0.225, "click a pixel to trace its ray", fontsize=9))
        self.title = f.suptitle("")
        # wrap=True: a long refusal breaks at the window's right edge instead of running off it
        self.hint = f.text(0.53, 0.85, "", fontsize=9, va="bottom", wrap=True)
        self.help = f.text(0.835, 0.175, HELP, fontsize=8, va="top", linespacing=1.5)

        ax = f.add_axes([0.08, 0.12, 0.33, 0.03])
        self.w_step = Slider(ax, "step [voxels]", 0.1, 2.0, valinit=self.step / self.voxel, valfmt="%.3f")
        self.w_step.drawon = False  # the explorer draws (a blitted preview while dragged), not the slider
        self.w_step.on_changed(lambda v: self.set_step(v * self.voxel, preview=self.w_step.drag_active))
        ax = f.add_axes([0.02, 0.01, 0.10, 0.085])
        self.w_filter = RadioButtons(ax, FILTERS, active=FILTERS.index(self.reconstruct))
        self.w_filter.on_clicked(self._widget(self.set_reconstruct, self.w_filter, lambda: self.reconstruct, FILTERS))
        ax = f.add_axes([0.13, 0.01, 0.06, 0.085])
        self.w_classify = RadioButtons(ax, ("post", "pre"), active=("post", "pre").index(self.classify))
        self.w_classify.on_clicked(self.set_classify)
        presets = ("scene",) + tuple(sorted(PRESETS))
        ax = f.add_axes([0.53, 0.005, 0.13, 0.168])
        self.w_preset = RadioButtons(ax, presets, active=0)
        self.w_preset.on_clicked(self.set_preset)
        ax = f.add_axes([0.68, 0.005, 0.14, 0.12])
        buttons = MARCHERS if self.march in MARCHERS else MARCHERS + (self.march,)
        self.w_march = RadioButtons(ax, buttons, active=buttons.index(self.march))
        self.w_march.on_clicked(self._widget(self.set_march, self.w_march, lambda: self.march, buttons))
        ax = f.add_axes([0.20, 0.01, 0.12, 0.05])
        self.w_hw = CheckButtons(ax, ["hardware filter"], [self.hardware_filter])
        self.w_hw.on_clicked(lambda label: self.set_hardware_filter(not self.hardware_filter))
        ax = f.add_axes([0.34, 0.02, 0.04, 0.05])
        self.w_prev = Button(ax, "<")
        self.w_prev.on_clicked(lambda event: self.step_sample(-1))
        ax = f.add_axes([0.39, 0.02, 0.04, 0.05])
        self.w_next = Button(ax, ">")
        self.w_next.on_clicked(lambda event: self.step_sample(+1))
        #: The radio groups' names on screen (label -> matplotlib Text above the group).
        self.group_labels = {label: radio.ax.set_title(label, fontsize=8, loc="left", pad=2) for radio, label in
                             ((self.w_filter, "filter"), (self.w_classify, "classification"),
                              (self.w_preset, "transfer function"), (self.w_march, "marcher"))}
        self.cids = [f.canvas.mpl_connect("button_press_event", self.on_click),
                     f.canvas.mpl_connect("button_release_event", self.on_release),
                     f.canvas.mpl_connect("key_press_event", self.on_key),
                     f.canvas.mpl_connect("draw_event", self._on_draw)]

    def _widget(self, setter, radio, current, choices):
        """A radio-button callback: a refused choice is reported under the plots and the button set back."""
        def callback(label):
            before = current()
            try:
                setter(label)
            except VolkitError as exc:
                if label != before:
                    radio.set_active(choices.index(before))  # calls back with the old, valid value
                self.hint.set_text(f"not available: {exc}")
                self._redraw()
        return callback

    # ---- events ------------------------------------------------------------------------------------------------
    def on_click(self, event):
        """A mouse click: select the pixel under it when it is in the image.

        Parameters
        ----------
        event : matplotlib.backend_bases.MouseEvent
            The click (``inaxes``, ``xdata``, ``ydata`` in image coordinates); clicks elsewhere are ignored.
        """
        if event.inaxes is not self.ax_img or event.xdata is None:
            return
        x, y = int(np.floor(event.xdata + 0.5)), int(np.floor(event.ydata + 0.5))
        if 0 <= x < self.width and 0 <= y < self.height:
            self.select_pixel(x, y)

    def on_release(self, event):
        """A mouse release: a drag ended, so a pending preview is rendered at full size (:meth:`settle`).

        Parameters
        ----------
        event : matplotlib.backend_bases.MouseEvent
        """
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
    def _check_march(march, reconstruct):
        if march not in MARCH_CHOICES:
            raise VolkitError(registry.unknown("march", march, MARCH_CHOICES))
        if march != "front_to_back" and reconstruct == "nearest":
            raise VolkitError(f"the GPU {march} marcher needs a continuous filter (trilinear or catmull_rom), not nearest")

    @property
    def render_scene(self) -> Scene:
        """The scene with the transfer function picked in the window; everything else (lights, phase, surfaces,
        camera, background, options) is the scene's own."""
        tf = self.base_transfer if self.preset == "scene" else self._preset_tf
        return dataclasses.replace(self.scene, transfer=tf)

    @property
    def preview_size(self) -> tuple:
        """The image size of a preview render while a control is dragged: ``preview_scale`` times smaller."""
        s = self.preview_scale
        return max(1, round(self.width / s)), max(1, round(self.height / s))

    def rerender(self, preview: bool = False):
        """Render with the current controls on the GPU, refresh the image and re-trace the selected pixel.

        Parameters
        ----------
        preview : bool
            A change while a control is dragged: render at :attr:`preview_size`, stretched over the image, and
            redraw only the image and the dragged control (blitted); the ray is not re-traced. The full-size
            render follows at :meth:`settle` (the mouse release, or ``idle_ms`` without a change).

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
        info = image.info
        self.title.set_text(f"{scene.name}: GPU {w}x{h}{' preview' if preview else ''}, {self.reconstruct}, "
                            f"{self.classify}-classification, {self.march}, step {self.step:.4g}"
                            f"{' (hardware filter)' if self.hardware_filter else ''}, {1e3 * info['seconds']:.0f} ms")
        if preview:
            self.preview, self.pending = image, True
            self._idle.stop()
            self._idle.start()
            self._blit(self._preview_artists())
            return image
        self.image, self.preview, self.pending = image, None, False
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
        self.step = float(step)
        return self.rerender(preview=preview)

    def set_reconstruct(self, name: str):
        """Change the reconstruction filter and render again.

        Parameters
        ----------
        name : str
            A filter of the GPU (``FILTERS``); ``nearest`` only with the front-to-back marcher.

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        if name not in FILTERS:
            raise VolkitError(registry.unknown("reconstruct", name, FILTERS))
        self._check_march(self.march, name)
        self.reconstruct = name
        return self.rerender()

    def set_classify(self, name: str):
        """Change the classification order and render again.

        Parameters
        ----------
        name : str
            ``"pre"`` or ``"post"`` (``CLASSIFIERS``).

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        if name not in CLASSIFIERS:
            raise VolkitError(registry.unknown("classify", name, CLASSIFIERS))
        self.classify = name
        self._marcher = None  # the stored steps bound the classified volume
        return self.rerender()

    def set_march(self, name: str):
        """Change the marcher and render again.

        Parameters
        ----------
        name : str
            One of :data:`MARCH_CHOICES` (the buttons offer :data:`MARCHERS`: front-to-back, adaptive and stored
            per-brick steps of lesson 10, the projections).

        Returns
        -------
        volkit.Image
            The new GPU render (:meth:`rerender`).
        """
        self._check_march(name, self.reconstruct)
        self.march = name
        self._marcher = None
        return self.rerender()

    def set_preset(self, name: str):
        """Change the transfer function and render again.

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
            self._preset_tf = TransferFunction.preset(name, domain=self.base_transfer.domain, density=self.density)
        self.preset = name
        self._marcher = None  # new bounds for the stored steps
        return self.rerender()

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
        self.hardware_filter = bool(on)
        return self.rerender()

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
        if len(rec):
            i = self.sample
            p = rec.position[i]
            xy = _project(self.scene.camera, p, self.width, self.height)
            self.marker_sample.set_data(*(([xy[0]], [xy[1]]) if xy else ([], [])))
            self.text.set_text(
                f"sample {i} of 0..{len(rec) - 1}  t = {rec.t[i]:.4f}  dt = {rec.dt[i]:.4f}  "
                f"p = ({p[0]:.3f}, {p[1]:.3f}, {p[2]:.3f})\n"
                f"value = {rec.value[i]:.4f}  sigma_t = {rec.sigma_t[i]:.4f}  Lv = {fmt(rec.emission[i])}\n"
                f"T after = {rec.transmittance[i]:.5f}  L so far = {fmt(rec.radiance[i])}")
        else:
            self.marker_sample.set_data([], [])
            self.text.set_text(f"pixel ({x}, {y}): the ray misses the volume")
        if fast:
            self._blit_step()
        else:
            self._redraw()

    def _redraw(self):
        self._background = None  # the figure changes beyond a step's artists
        if self.autodraw:
            self.fig.canvas.draw_idle()

    def _moving(self):
        """The artists a sample step changes: each plot's highlight line, the sample's marker and its numbers."""
        return [ax.lines[-1] for ax in self.axes] + [self.marker_sample, self.text]

    def _preview_artists(self):
        """The artists a preview (a dragged control) changes: the image, its markers and the controls that can be
        dragged (the title and the plots follow at the full-size render)."""
        return [self.im, self.marker_pixel, self.marker_sample, self.w_step.ax]

    def _on_draw(self, event):
        if not self._capturing:
            self._background = None  # a full drawing (a resize, a re-render): capture the background again

    def _blit_step(self):
        """Redraw a sample step by blitting only :meth:`_moving` (:meth:`_blit`)."""
        self._blit(self._moving())

    def _blit(self, moving):
        """Redraw only ``moving`` by blitting: the figure without them is kept as a background (captured at the
        first such redraw after a full drawing, once per set of artists), restored, and only they are drawn on
        it. Canvases that cannot blit redraw the whole figure."""
        if not self.autodraw:
            return
        canvas = self.fig.canvas
        if not (getattr(canvas, "supports_blit", False) and hasattr(canvas, "copy_from_bbox")):
            canvas.draw_idle()
            return
        key = tuple(id(a) for a in moving)
        if self._background is None or self._background[0] != key:
            shown = [a.get_visible() for a in moving]
            for artist in moving:
                artist.set_visible(False)
            self._capturing = True
            try:
                canvas.draw()
                self._background = (key, canvas.copy_from_bbox(self.fig.bbox))
            finally:
                self._capturing = False
                for artist, v in zip(moving, shown):
                    artist.set_visible(v)
        else:
            canvas.restore_region(self._background[1])
        for artist in moving:
            if artist.get_visible():
                self.fig.draw_artist(artist)
        canvas.blit(self.fig.bbox)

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
        plt.close(self.fig)


def explore(scene, width: int = 384, height: int = 384, **kwargs) -> Explorer:
    """Open the explorer on ``scene`` (a :class:`volkit.Scene`, a preset name or a TOML path).

    In a notebook, select an interactive matplotlib backend first (``%matplotlib widget``).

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
    return Explorer(scene, width, height, **kwargs)


explorer = explore  # the former volkit.gpu.explorer
