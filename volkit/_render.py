"""Scene and pipeline: the choices a render makes before either engine runs.

The default step (:func:`default_step`), the ``march="auto"`` rule
(:func:`resolve_march`), the per-pixel jitter (:func:`jitter_offsets`) and the
construction of the classified (and lit) field from the stage names
(``_stages``). Both engines, :mod:`volkit._cpu` and :mod:`volkit.gpu`, import
these; neither imports the other. The core types are re-exported here for
older imports (``volkit._render.Scene``).
"""

from __future__ import annotations

import warnings
import weakref

import numpy as np

import volkit.classify as _classify
import volkit.light as _light
import volkit.surface as _surface
import volkit._validate as _validate
import volkit.registry as registry
from ._budget import Progress
from ._errors import VolkitError, check_positive, check_seed
from ._majorant import majorant
from ._scene import Image, RayRecord, Scene
from ._transfer import rgb_extinction_error
from ._volume import Volume

__all__ = ["Scene", "Image", "RayRecord", "jitter_offsets", "pcg_hash", "default_step", "resolve_step", "resolve_march",
           "resolve_shading", "is_homogeneous", "surface_stage", "steepest_gradient", "feature_width"]

_Progress = Progress  # the progress bar (volkit._budget), under its former name


def pcg_hash(x):
    """The PCG-RXS-M-XS 32-bit hash (Jarzynski and Olano, "Hash Functions for GPU Rendering", JCGT 2020).

    GPU twin: ``glsl/jitter_pcg.glsl``.

    Integer arithmetic modulo 2**32, so the GLSL twin produces identical bits.

    Parameters
    ----------
    x : integer array (taken modulo 2**32)

    Returns
    -------
    uint32 array
    """
    x = np.asarray(x, dtype=np.uint32)
    with np.errstate(over="ignore"):
        state = x * np.uint32(747796405) + np.uint32(2891336453)
        word = ((state >> ((state >> np.uint32(28)) + np.uint32(4))) ^ state) * np.uint32(277803737)
        return (word >> np.uint32(22)) ^ word


def jitter_offsets(width: int, height: int, seed: int) -> np.ndarray:
    """Per-pixel start offsets ``u`` in [0, 1) for jittered sampling, shape ``(H, W)``.

    GPU twin: ``glsl/jitter_pcg.glsl`` (bit for bit).

    ``u = (pcg(pixel_index + pcg(seed)) >> 8) / 2**24`` with
    ``pixel_index = y * W + x``: 24-bit values, exact in float32, so the GPU
    renderer reproduces them bit for bit.

    Parameters
    ----------
    width, height : int
    seed : int

    Returns
    -------
    (height, width) float64 array
    """
    seed = check_seed(seed)
    idx = np.arange(width * height, dtype=np.uint64).astype(np.uint32)
    with np.errstate(over="ignore"):
        h = pcg_hash(idx + pcg_hash(np.uint32(seed % 2**32)))
    return ((h >> np.uint32(8)).astype(np.float64) / float(1 << 24)).reshape(height, width)


#: The transfer-function rule never asks for more than this many times the grid rule's samples (cost cap).
MAX_REFINEMENT = 8
#: The percentile of the voxels' gradient magnitude taken as the data's steepest gradient.
GRADIENT_PERCENTILE = 99.0

_GRADIENTS: "weakref.WeakKeyDictionary[Volume, float]" = weakref.WeakKeyDictionary()


def steepest_gradient(volume: Volume) -> float:
    """The data's steepest gradient magnitude: the 99th percentile of ``|grad v|`` over the nodes (central differences).

    A percentile, not the maximum, so a few voxels on a noisy edge do not set the step of the whole image (1% of the
    voxels may see a coarser step than the rule below asks for). Cached per volume.

    Parameters
    ----------
    volume : Volume (scalar)

    Returns
    -------
    float
        In data value per world unit (0 for a constant volume).
    """
    hit = _GRADIENTS.get(volume)
    if hit is None:
        d = volume.data
        axes = [a for a in range(3) if d.shape[a] > 1]
        parts = np.gradient(d, *[volume.spacing[a] for a in axes], axis=axes) if axes else []
        parts = parts if isinstance(parts, (list, tuple)) else [parts]
        magnitude = np.sqrt(sum(p * p for p in parts)) if parts else np.zeros(1)
        hit = _GRADIENTS[volume] = float(np.percentile(magnitude, GRADIENT_PERCENTILE))
    return hit


def feature_width(transfer, n: int = 256) -> float:
    """The transfer function's narrowest feature in data value: ``range(sigma_t) / max |d sigma_t / dv|``.

    Read on its ``n``-entry table (:meth:`TransferFunction.table`, the GPU's), so a function and its tabulation
    give the same width and both engines the same default step. A feature (a rise and a fall) is at least
    twice this wide; for a spike of half width ``w`` at full height it is ``w``. Extinction only: the
    colour's changes show where ``sigma_t`` makes them visible. ``inf`` for a constant ``sigma_t``; an RGB
    extinction's narrowest channel.
    A 2D function (:class:`volkit.TransferFunction2D`) is read along its value axis, on each
    gradient-magnitude row of its table, and the narrowest row counts (the gradient axis is not read).

    Parameters
    ----------
    transfer : TransferFunction
    n : int
        Table entries.

    Returns
    -------
    float
    """
    return float(_row_widths(transfer, n).min())


def _row_widths(transfer, n: int = 256) -> np.ndarray:
    """:func:`feature_width` per gradient-magnitude row of the table (one row for a 1D function)."""
    v = np.linspace(*transfer.domain, n)
    table = transfer.table(n)
    rgb = table.ndim == 2 and table.shape[1] == 6  # an RGB extinction: (sigma_r, sigma_g, sigma_b, r, g, b)
    sigma = table[:, :3] if rgb else table[..., 0].reshape(n, -1)  # (n, rows), or (n, channels)
    slope = np.max(np.abs(np.diff(sigma, axis=0)), axis=0) / (v[1] - v[0])
    spread = sigma.max(axis=0) - sigma.min(axis=0)
    widths = np.divide(spread, slope, out=np.full(slope.shape, np.inf), where=slope > 0)
    return widths.min(keepdims=True) if rgb else widths  # the narrowest channel


def _feature_step(transfer, G: float, n: int = 256) -> float:
    """The transfer function's step ``w / G`` (:func:`default_step`); for a 2D function the narrowest of its rows.

    A 2D function's row at gradient magnitude ``g_j`` is read only where ``|grad| <= g_(j+1)`` (its cells
    reach the next row), so its features are crossed at most that fast: ``w_j / min(g_(j+1), G)``; the last
    row is read at every larger gradient (clamped), up to ``G``.
    """
    widths = _row_widths(transfer, n)
    if widths.size == 1:
        return float(widths[0]) / G
    g = np.linspace(*transfer.gradient_range, widths.size)
    reach = np.minimum(np.append(g[1:], np.inf), G)
    return float(np.min(widths / reach))


def default_step(volume: Volume, transfer=None, classify="post", stacklevel: int = 3) -> float:
    """The default sample distance: the grid's rule, and where points are classified the transfer function's too.

    *The grid*: half the smallest voxel spacing, two samples per cell, the Nyquist rate of trilinear
    reconstruction along any direction (its pieces are one cell long).

    *The transfer function* (every classification that samples points; not pre-integration, which
    integrates whole segments; pre-classification would need only the grid's rate, but takes the same
    step so that a classifier of one's own, which volkit cannot inspect, renders like the library's): the
    classified signal
    ``sigma_t(v(t))`` holds the transfer function's features squeezed by the data's gradient. A feature
    spans at least ``2 w`` in value (:func:`feature_width`, from ``sigma_t``), at most ``2 w / G`` along a ray where the
    gradient is ``G`` (:func:`steepest_gradient`); two samples across it, as the grid rule takes two per
    cell, give ``step = w / G``. At that step a hat of half width ``w`` crossed at gradient ``G`` in a
    linear field is integrated exactly by the midpoint rule whatever the samples' offset (hats at the
    spacing of their half width sum to one), so its optical depth is exact. This is the aliasing argument of Engel, Kraus and Ertl (2001) and of
    Kraus's sampling analysis of classified signals (the transfer function raises the Nyquist rate of the
    data by its own bandwidth); the constants are volkit's. Smooth transfer functions leave the grid's
    step unchanged on every preset scene; a spike of width 0.02 shrinks it. A 2D transfer function
    (``classify="post2d"``) reads each gradient row's features at that row's gradient, not the data's
    steepest (a sharp widget over small gradients is crossed slowly).

    The rule never asks for more than :data:`MAX_REFINEMENT` times the grid's samples: capped there with a
    warning that names the reason (pre-integration, ``classify="preintegrated"``, is exact for such
    functions at the grid's step).

    Parameters
    ----------
    volume : Volume
    transfer : TransferFunction, optional
        None: the grid's rule alone (also for multi-channel volumes).
    classify : str, callable or None
        The render's classification: the transfer-function rule applies to all but ``"preintegrated"`` and
        ``"labels"`` (which reads the transfer function at integer labels only);
        None: a render that does not integrate the transfer function along a continuous value (an
        isosurface, a projection, nearest reconstruction: constant per voxel).
    stacklevel : int
        For the cap's warning.

    Returns
    -------
    float

    References
    ----------
    K. Engel, M. Kraus, T. Ertl, "High-Quality Pre-Integrated Volume Rendering Using Hardware-Accelerated Pixel
    Shading", Graphics Hardware 2001 (section 2: the Nyquist frequency of the classified signal).
    """
    grid = 0.5 * float(volume.spacing.min())
    if (transfer is None or classify is None or volume.data.ndim != 3 or classify in ("preintegrated", "labels")
            or registry.kind_of(classify) in ("preintegrated", "labels")):  # labels: the function is read at integers
        return grid
    G = steepest_gradient(volume)
    w = feature_width(transfer)
    if not (G > 0 and np.isfinite(w)):
        return grid
    step = _feature_step(transfer, G)  # w / G (a 2D function: the narrowest of its rows at their gradients)
    if step >= grid:
        return grid
    floor = grid / MAX_REFINEMENT
    if step < floor:
        warnings.warn(f"the transfer function's narrowest feature ({w:.3g} in value, over the data's steepest gradient "
                      f"{G:.3g}) asks for step {step:.3g}, {grid / step:.0f} times the grid's samples; capped at "
                      f"{floor:.3g} ({MAX_REFINEMENT} times): pass step= to choose, or classify='preintegrated' "
                      "(exact for sharp transfer functions at the grid's step)", stacklevel=stacklevel)
        return floor
    return step


def resolve_step(scene: Scene, step=None, classify="post", transfer=None) -> float:
    """The render's sample distance: ``step``, else the scene file's ``step`` option, else :func:`default_step`.

    Parameters
    ----------
    scene : Scene
    step : float, optional
    classify : str or callable
        The render's classification (the default step depends on it).
    transfer : TransferFunction, optional
        The transfer function the engine renders (default ``scene.transfer``; the GPU passes its 256-entry table).

    Returns
    -------
    float
        A positive step in world units (shared by the CPU and the GPU engine).
    """
    if step is None:
        step = scene.options.get("step") or default_step(scene.volume, scene.transfer if transfer is None else transfer,
                                                         classify, stacklevel=6)
    return check_positive(step, "step", "the sample distance in world units, e.g. 0.5 * voxel spacing")


def is_homogeneous(scene: Scene) -> bool:
    """True when every voxel has the same optical properties, so Beer's law holds in closed form.

    Parameters
    ----------
    scene : Scene

    Returns
    -------
    bool
    """
    d = scene.volume.data
    return d.ndim == 3 and d.min() == d.max()


def resolve_march(scene: Scene, march, reconstruct, classify):
    """``march="auto"``: the closed form where it is exact, front-to-back otherwise.

    The closed form is chosen only when the volume is constant and the
    reconstruction and classification are library references (any of them
    reproduces a constant), so the shortcut cannot change the image.

    Parameters
    ----------
    scene : Scene
    march : name, spec value or callable
    reconstruct, classify : names or callables

    Returns
    -------
    The marcher to use: ``march`` itself unless it is ``"auto"``.
    """
    if march != "auto":
        return march
    refs = isinstance(reconstruct, str) and isinstance(classify, str)
    # A lit medium has a varying volume radiance (shadowing), even when homogeneous.
    return "closed_form" if refs and is_homogeneous(scene) and not scene.lit else "front_to_back"


def _thickest(scene, classify="post", reconstruct="trilinear") -> float:
    """The scene's largest extinction, for the thick-step warning.

    The majorant (:func:`volkit.montecarlo.majorant`) where it is known: a scalar
    volume under the reference classifiers. Otherwise (a multi-channel volume,
    a classifier of the user's) the largest ``sigma_t`` the field takes at the
    voxel nodes, at most about 32^3 of them: an estimate, enough for a warning.
    """
    volume = scene.volume
    classify_fn = registry.get("classify", classify)
    reconstruct_fn = registry.get("reconstruct", reconstruct)
    reference = (classify_fn in (registry.get("classify", n) for n in ("post", "pre"))
                 and reconstruct_fn in (registry.get("reconstruct", n) for n in ("nearest", "trilinear", "catmull_rom")))
    if volume.data.ndim == 3 and reference:
        return majorant(scene, classify_fn, reconstruct_fn)
    stride = max(1, int(np.ceil(max(volume.shape) / 32)))
    nodes = volume.grid_points()[::stride, ::stride, ::stride].reshape(-1, 3)
    sigma_t = np.asarray(classify_fn(volume, scene.transfer, nodes, reconstruct_fn)[1], dtype=np.float64)
    return float(np.max(sigma_t, initial=0.0))


def resolve_shading(shading):
    """The render's ``shading=``: None (the lights scatter, :mod:`volkit.light`), a ``shading`` name or value.

    Parameters
    ----------
    shading : None, str or a shading value (:class:`volkit.shade.Phong`)

    Returns
    -------
    None or a shading stage ``f(field, scene, reconstruct) -> field``
    """
    if shading is None:
        return None
    if not (isinstance(shading, str) or callable(shading)):
        raise VolkitError(f"shading must be None, a name ({', '.join(registry.names('shading'))}) or a "
                          f"volkit.shade.Phong(...) value, got {type(shading).__name__}")
    return registry.get("shading", shading)


def _stages(scene, step, reconstruct, classify, march, shadow=None, shadow_step=None, threshold=0.0, stacklevel=4, clip=(),
            shading=None):
    march = resolve_march(scene, march, reconstruct, classify)
    homogeneous = isinstance(reconstruct, str) and isinstance(classify, str) and is_homogeneous(scene)
    classify_arg, reconstruct_arg = classify, reconstruct
    reconstruct = registry.get("reconstruct", reconstruct)
    classify = registry.get("classify", classify)
    march = registry.get("march", march)
    if callable(getattr(march, "bind", None)):  # a marcher value that takes defaults from the scene (volkit.project)
        march = march.bind(scene)
    _classify.check_transfer(scene.transfer, classify)  # a 2D transfer function takes post2d, and post2d only it
    rgb = _rgb_transfer(scene)
    if rgb:  # refused before the probe: pre-integration's table would fail there less clearly
        check_rgb_extinction(scene, _march_name(march), classify_arg, shading)
    if _validate.check_stages(scene.volume, scene.transfer, reconstruct, classify, march, classify_arg=classify_arg):
        rgb = True  # a classifier of one's own that gives an RGB extinction
        check_rgb_extinction(scene, _march_name(march), classify_arg, shading)
    # the transfer function's rule where the marcher integrates it (not an isosurface's hit, not a projection)
    # along a continuous value (nearest reconstruction is constant per voxel: the grid's rule resolves it)
    integrates = (getattr(march, "composites", True) and registry.kind_of(march) != "isosurface"
                  and reconstruct_arg != "nearest")
    step = resolve_step(scene, step, classify_arg if integrates else None)
    volume, transfer = scene.volume, scene.transfer

    def field(points):
        return classify(volume, transfer, points, reconstruct)

    samples = field  # classified points (the shadow rays of a lit pre-integrated render march these)
    if registry.kind_of(classify) == "preintegrated":  # whole segments from a table (volkit.preintegrate)
        field = classify.field(volume, transfer, reconstruct, step, march=march)
    if rgb:
        field.rgb_extinction = True  # the marcher keeps one transmittance per channel (volkit.march)
    shading = resolve_shading(shading)
    if shading is not None and not getattr(march, "composites", True):
        raise VolkitError(f"march={getattr(march, '__name__', march)!r} projects data values and does not shade samples; "
                          "gradient shading takes a compositing marcher (front_to_back, trapezoid, adaptive, ...)")
    if shading is not None and registry.kind_of(classify) == "preintegrated":
        raise VolkitError("gradient shading shades samples, pre-integration whole segments: use classify='post' or 'pre'")
    if shading is not None:  # gradient shading instead of shadow rays (volkit.shade)
        field = shading(field, scene, reconstruct)
    elif scene.lit:  # only then: no shadow rays without lights, no scattering without albedo
        shadow_step = step if shadow_step is None else check_positive(shadow_step, "shadow_step")
        _light.warn_thick_steps(_thickest(scene, classify_arg, reconstruct_arg), step, shadow_step, stacklevel=stacklevel)
        segments = field if registry.kind_of(classify) == "preintegrated" else None
        field = _light.lit_field(field if segments is None else samples, transfer, scene.lights, *volume.bounds,
                                 phase=scene.phase or _light.isotropic, shadow=shadow or _light.shadow_transmittance,
                                 shadow_step=shadow_step, threshold=threshold, homogeneous=homogeneous and shadow is None,
                                 occluders=scene.surfaces, clip=clip)
        if segments is not None:  # the albedo pre-integrated, the lights at segment ends
            field = classify.lit_field(field, segments, step)
    if callable(getattr(march, "bind_shadows", None)):  # a marcher that shades a surface of its own (volkit.iso_medium)
        march = march.bind_shadows(shadow, step if shadow_step is None else check_positive(shadow_step, "shadow_step"),
                                   threshold, clip, homogeneous and shadow is None)
    return field, march, step


def _rgb_transfer(scene) -> bool:
    """Whether the scene's transfer function gives an RGB extinction (a multi-channel volume's classifier decides)."""
    transfer = scene.transfer
    return scene.volume.channels == 1 and bool(getattr(transfer, "rgb_extinction", False))


def _march_name(march) -> str:
    kind = registry.kind_of(march)
    if kind is not None:
        return kind
    for name in registry.names("march", rgb=True):  # the reference functions, by identity
        if march is registry.get("march", name):
            return name
    return getattr(march, "__name__", type(march).__name__)


def check_rgb_extinction(scene, march, classify, shading=None) -> None:
    """Refuse, by name, what cannot carry an RGB extinction (one transmittance per channel); both engines call it.

    The marchers of :data:`volkit.march.RGB_MARCHERS` under ``classify="post"`` (or a classifier function) carry
    it, unlit or lit (single scattering, :class:`volkit.light.LitField`: each light's shadow ray has one
    transmittance per channel, for every light source and phase function), with surfaces too
    (:class:`volkit.surface.SurfaceShader`: the camera ray's ``T`` per channel over the surface, whose shadow rays
    carry one transmittance per channel); the other classifications (pre-classification, pre-integration, labels,
    2D) and gradient shading are refused, never averaged.

    Parameters
    ----------
    scene : Scene
    march : str
        The marcher's name (a registry name or a spec value's ``kind``).
    classify : str or callable
        The render's classification, as passed.
    shading : optional
        The render's gradient shading.

    Raises
    ------
    VolkitError
        Naming the stage and the fix.
    """
    carriers = registry.names("march", rgb=True)
    if (isinstance(classify, str) and classify != "post") or registry.kind_of(classify) is not None:
        reason = (f"classify={classify!r} classifies with one extinction per voxel, segment or label: use "
                  "classify='post' (or a classifier of one's own)")
    elif march not in carriers:
        reason = (f"march={march!r} carries one transmittance per ray: use march= one of "
                  f"{', '.join(repr(m) for m in carriers)}, or a scalar sigma_t")
    elif shading is not None:
        reason = ("gradient shading (shading=) is not carried with it: light the medium with Scene.lights and an albedo "
                  "instead (single scattering carries it, every light source, one shadow transmittance per channel), "
                  "render without shading=, or give it a scalar sigma_t")
    else:
        return
    raise rgb_extinction_error(scene.transfer if _rgb_transfer(scene) else None, reason)


def surface_stage(scene, field, step, reconstruct, classify, shadow=None, shadow_step=None, threshold=0.0, march=None,
                  shade=None):
    """The surfaces of a render and what shading them needs (:class:`volkit.surface.SurfaceShader`), or None.

    The shadow rays from the surfaces take the lit medium's choices: the
    render's shadow stage and step (default ``step``), its early-termination
    threshold, Beer's law in closed form where the medium is homogeneous.

    Parameters
    ----------
    scene : Scene
    field : callable
        The render's field (``_stages``); a lit field's ``base`` is what shadow rays cross.
    step : float
    reconstruct, classify : names or callables
    shadow : callable, optional
    shadow_step : float, optional
    threshold : float
    march : marcher, optional
        Refused when it does not composite ``L + T * background`` (``march.composites`` False: a projection).
    shade : callable, optional
        The surface-shading stage (default :func:`volkit.surface.shade`; exercise 22 writes one).

    Returns
    -------
    SurfaceShader or None
        None when the scene has no surfaces.
    """
    if not scene.surfaces:
        return None
    if not getattr(march, "composites", True):
        raise VolkitError(f"march={getattr(march, '__name__', march)!r} projects values and sees no surfaces; render a "
                          "scene with surfaces with a compositing marcher (front_to_back) or without its surfaces")
    shadow_step = step if shadow_step is None else check_positive(shadow_step, "shadow_step")
    homogeneous = isinstance(reconstruct, str) and isinstance(classify, str) and is_homogeneous(scene)
    if shadow is None:
        shadow = _light._closed_form_shadow if homogeneous else _light.shadow_transmittance
    # a marcher that puts an opaque shape of its own into the medium (volkit.iso_medium): it shadows the surfaces too
    occluders = tuple(march.occluders(field, step)) if callable(getattr(march, "occluders", None)) else ()
    medium = getattr(field, "base", field)
    if getattr(medium, "needs_segment", False):  # shadow rays march samples, pre-integration or not (as on the GPU)
        segments = medium
        medium = lambda points: segments(points)  # noqa: E731 - the classified points alone
    return _surface.SurfaceShader(scene.surfaces, scene.lights, medium, *scene.volume.bounds,
                                  shadow, float(shadow_step), float(threshold), shade or _surface.shade, occluders)
