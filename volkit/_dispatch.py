"""The dispatcher: one :func:`render` that picks the engine (``backend="cpu"`` or ``"gpu"``).

The CPU engine (:mod:`volkit._cpu`) and the GPU engine (:mod:`volkit.gpu`) sit
side by side below this module and never import each other. The GPU package
is imported only when a GPU render is asked for.
"""

from __future__ import annotations

import difflib
import warnings

import volkit._oblique as _oblique
import volkit.march as _march
from ._cpu import render as _cpu_render
from ._cpu import trace, trace_pixel
from ._errors import VolkitError
from ._render import resolve_march
from ._scene import Image, Scene

__all__ = ["render", "trace", "trace_pixel", "BACKENDS", "GPU_OPTIONS"]

#: The engines :func:`render` can run.
BACKENDS = ("cpu", "gpu")
#: Options only the GPU engine takes (see :func:`volkit.gpu.render`).
GPU_OPTIONS = ("slots", "hardware_filter", "volume_format", "diagnostics", "skip_empty")


#: A plan predicted to take longer than this many seconds warns before rendering (:func:`render` with ``tolerance``).
LONG_PLAN_SECONDS = 120.0


def _warn_long_plan(chosen_plan, scattering: str) -> None:
    """Warn, before rendering, when the plan's predicted time exceeds :data:`LONG_PLAN_SECONDS`.

    Parameters
    ----------
    chosen_plan : volkit.Plan
        The planner's choice.
    scattering : str
        The ``scattering`` the plan was made with (the warning names ``"single"`` as a way out only when it
        was not asked for).

    Returns
    -------
    None
    """
    seconds = chosen_plan.predicted_seconds
    if not (seconds > LONG_PLAN_SECONDS):
        return
    ways = ["a looser tolerance", "a smaller image"]
    if chosen_plan.method == "path_trace" and scattering == "auto":
        ways.insert(0, "scattering='single' (the lit marcher's single-scattering model)")
    what = chosen_plan.method + (f", {chosen_plan.spp:,} samples per pixel" if chosen_plan.spp else "")
    warnings.warn(f"render: the plan ({what}) is predicted to take {seconds:,.0f} s; for less, ask for "
                  + " or ".join(ways), stacklevel=3)


def render(
    scene: Scene,
    width: int = 256,
    height: int = 256,
    *,
    step: float | None = None,
    reconstruct="trilinear",
    classify="post",
    march="auto",
    post=None,
    threshold: float = _march.DEFAULT_THRESHOLD,
    seed: int | None = None,
    chunk: int = 8192,
    progress=None,
    backend: str = "cpu",
    shadow=None,
    shadow_step: float | None = None,
    max_samples: float | None = None,
    clip=None,
    shading=None,
    surface_shade=None,
    tolerance: float | None = None,
    metric: str = "rmse",
    units: str = "linear",
    scattering: str = "auto",
    **gpu_options,
) -> Image:
    """Render a scene with the chosen pipeline stages, on the CPU (numpy reference) or the GPU.

    Parameters
    ----------
    scene : Scene
    width, height : int
        Image size in pixels.
    step : float, optional
        Sample distance along each ray in world units; default the scene's
        own (``scene.options["step"]``, e.g. from its file), else half the
        smallest voxel spacing, smaller under post-classification where the
        transfer function is sharp (:func:`volkit._render.default_step`).
    reconstruct : name or callable ``(volume, points) -> values``
        A ``reconstruct`` name of :mod:`volkit.registry` (``"nearest"``, ``"trilinear"``
        (default), ``"catmull_rom"``), or a function.
    classify : name or callable ``(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)``
        ``"post"`` (default), ``"pre"`` or ``"preintegrated"`` (:mod:`volkit.preintegrate`); ``"post2d"`` for a
        scene whose transfer function is a :class:`volkit.TransferFunction2D` (value x gradient magnitude).
    march : name, spec value or callable, see :mod:`volkit.march`
        ``"front_to_back"``, ``"left_riemann"``, ``"trapezoid"``, ``"closed_form"``, a spec
        value (``volkit.accel.adaptive(...)``, ``volkit.accel.stored_steps(...)``,
        ``volkit.iso.raycast_isosurface(...)``), or ``"auto"`` (default): the closed form for
        a homogeneous volume, where it is exact and takes one sample per ray, front-to-back otherwise.
    post : name or callable ``(radiance) -> display``
        Default the scene's own (``scene.options["post"]``), else sRGB encoding.
    threshold : float
        Early-termination threshold on transmittance (0 disables it).
    seed : int, optional
        Jitter each pixel's sample grid by a hashed offset (reproducible).
    chunk : int
        CPU: rays marched together; bounds the memory (about ``chunk * 32 * 200`` bytes).
    progress : bool, optional
        CPU: show a progress bar on stderr for renders longer than a second
        (default: only when stderr is a terminal).
    backend : "cpu" or "gpu"
        ``"gpu"`` renders with the moderngl fragment-shader twin (:mod:`volkit.gpu`).
    shadow : callable, optional
        CPU: shadow-ray stage of lit scenes (:func:`volkit.light.shadow_transmittance`).
    shadow_step : float, optional
        Sample distance of shadow rays (default: ``step``).
    max_samples : float, optional
        CPU budget: a render estimated (chord / step summed over the pixels) to take more samples is refused
        before it starts, with the fix named. Default ``VOLKIT_MAX_SAMPLES`` or 1e9; ``float('inf')`` lifts it.
    clip : list of planes ``(normal, offset)`` or :class:`volkit.clip.ClipPlane`, optional
        Cut-aways: keep the points with ``normal . x >= offset`` for every plane; each ray's interval is
        clipped in closed form before the marcher runs, on both engines (:mod:`volkit.clip`).
    shading : None, ``"phong"`` or a :class:`volkit.shade.Phong` value, optional
        Gradient (Blinn-Phong) shading of every sample instead of shadow rays (:mod:`volkit.shade`); None
        (default): emission-absorption, with single scattering where the scene has lights and an albedo.
    surface_shade : callable, optional
        CPU: the surface-shading stage of scenes with surfaces (:func:`volkit.surface.shade`, exercise 22).
    tolerance : float, optional
        Let the planner choose the marcher, step, acceleration, termination threshold and shadow step
        (:func:`volkit.plan`) so that the image's error against the converged answer stays under it;
        ``image.info["plan"]`` holds the plan. Not together with ``step``, ``march``, ``threshold`` or ``shadow_step``.
    metric, units : str
        The planner's error: ``"rmse"`` or ``"max"``, in ``"linear"`` radiance or ``"display"`` units.
    scattering : "auto", "single" or "multiple"
        With ``tolerance``: the model the converged answer is of (:func:`volkit.plan`); ``"auto"`` path traces a
        lit scene where multiple scattering adds more than half the tolerance, ``"single"`` plans the lit
        marcher's single-scattering model. A plan predicted to take longer than :data:`LONG_PLAN_SECONDS` warns
        before it renders, naming the cheaper choices.
    **gpu_options
        Only with ``backend="gpu"``: ``slots``, ``hardware_filter``,
        ``volume_format``, ``diagnostics``, ``skip_empty`` (see :func:`volkit.gpu.render`).

    Returns
    -------
    Image
        Linear ``radiance`` (H, W, 3), ``transmittance``, ``samples``, ``depth`` and ``info``.

    Examples
    --------
    >>> import volkit
    >>> image = volkit.render(volkit.load_scene("blobs"), 8, 8)
    >>> image.radiance.shape
    (8, 8, 3)
    """
    if tolerance is not None:
        chosen = [name for name, value, default in (("step", step, None), ("march", march, "auto"),
                                                    ("threshold", threshold, _march.DEFAULT_THRESHOLD),
                                                    ("shadow_step", shadow_step, None), ("shadow", shadow, None),
                                                    ("clip", clip, None), ("shading", shading, None),
                                                    ("surface_shade", surface_shade, None))
                  if not (value is default or value == default)]
        if chosen:
            raise VolkitError(f"render: tolerance= lets the planner choose {', '.join(chosen)}; pass either tolerance "
                              "or those settings, not both")
        if gpu_options:
            raise VolkitError(f"render: tolerance= plans the render itself; {sorted(gpu_options)} cannot be combined with it")
        import volkit._plan as _plan  # only now: planning renders previews

        chosen_plan = _plan.plan(scene, width, height, tolerance, metric=metric, units=units, backend=backend,
                                 reconstruct=reconstruct, classify=classify, scattering=scattering)
        _warn_long_plan(chosen_plan, scattering)
        return chosen_plan.render(scene, post=post, progress=progress, seed=0 if seed is None else seed)
    if scattering != "auto":
        raise VolkitError(f"render: scattering={scattering!r} chooses the planner's model; it needs tolerance=")
    if isinstance(scene, Scene):
        march = resolve_march(scene, march, reconstruct, classify)
        post = scene.options.get("post") if post is None else post  # a scene file's [render] post
    if backend == "gpu":
        import volkit.gpu as gpu  # only now: importing the GPU engine is not free

        if isinstance(scene, Scene):
            _oblique.require_axis_aligned(scene.volume, "the GPU renderer")
        if shadow is not None:
            raise VolkitError("a custom shadow stage is a Python function and runs on the CPU only; use backend='cpu'")
        if surface_shade is not None:
            raise VolkitError("a custom surface_shade stage is a Python function and runs on the CPU only; use backend='cpu'")
        unknown = set(gpu_options) - set(GPU_OPTIONS)
        if unknown:
            raise VolkitError(f"render: unknown option(s) {sorted(unknown)} for the GPU backend; valid: {sorted(GPU_OPTIONS)}")
        return gpu.render(scene, width, height, step=step, reconstruct=reconstruct, classify=classify, march=march,
                          post=post, threshold=threshold, seed=seed, shadow_step=shadow_step, clip=clip, shading=shading,
                          **gpu_options)
    if backend != "cpu":
        close = difflib.get_close_matches(str(backend), BACKENDS, 1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise VolkitError(f"unknown backend {backend!r}{hint}; choose 'cpu' or 'gpu'")
    if gpu_options:
        raise VolkitError(f"render: {sorted(gpu_options)} only apply to backend='gpu' (or the option name is misspelt)")
    return _cpu_render(scene, width, height, step=step, reconstruct=reconstruct, classify=classify, march=march,
                       post=post, threshold=threshold, seed=seed, chunk=chunk, progress=progress, shadow=shadow,
                       shadow_step=shadow_step, max_samples=max_samples, clip=clip, shading=shading,
                       surface_shade=surface_shade)
