"""The GPU twin of the pipeline: a moderngl fragment-shader ray marcher.

One fragment per pixel marches the pixel's ray through a 3-D texture with
exactly the sample positions of the numpy reference (:mod:`volkit.march`):
same camera rays (pixel centres, row 0 at the top), same slab intersection
(``t_enter`` clamped to 0), same interval edges
``e_k = min(t_enter + (k - u) * step, t_exit)``, same count
``n = ceil(len / step + u)``, midpoint samples, and the same per-pixel
jitter ``u`` (:func:`volkit._render.jitter_offsets`, the PCG hash in
32-bit integer arithmetic). It renders into float32 targets: radiance and
transmittance, plus diagnostics (samples taken per pixel, the depth where
marching stopped).

>>> import volkit
>>> ok, why = volkit.gpu.available()   # never raises
>>> img = volkit.render(scene, 256, 256, backend="gpu")          # doctest: +SKIP
>>> img = volkit.gpu.render(scene, 256, 256, reconstruct="nearest", classify="pre", seed=3)  # doctest: +SKIP

Context
    A headless OpenGL 3.3+ context through EGL (Mesa llvmpipe on a CPU-only
    machine, or an NVIDIA driver), created on first use and shared. When none
    can be made, :class:`GPUError` says what is missing; the CPU renderer is
    unaffected. ``VOLKIT_GL_BACKEND=default`` tries the windowing system.

Textures
    The scalar volume is a 3-D texture with texel ``(i, j, k)`` = node
    ``(i, j, k)`` (node ``i`` at texture coordinate ``(i + 0.5) / n``).
    ``volume_format="float32"`` (default) stores the values; ``"uint16"`` and
    ``"uint8"`` store normalised integers with the value scale
    ``value = lo + (hi - lo) * texel``, ``(lo, hi)`` the volume's range
    (:func:`quantize` gives the volume the GPU then sees, for CPU
    comparisons). The transfer function is ``transfer.table(256)`` in an
    ``256 x 1`` float32 texture (moderngl has no 1-D textures; a one-row 2-D
    texture is sampled the same way); looking it up by linear interpolation
    at texel centres is exactly ``transfer.tabulate(256)`` on the CPU.
    Pre-classification uploads the 4-channel ``(sigma_t, r, g, b)`` volume
    of :func:`volkit.classify.classified_volume` with the tabulated function.

Shader slots
    The fragment shader is ``glsl/raymarch.glsl``, a template whose
    ``//@slot NAME`` lines receive one snippet each (``glsl/*.glsl``, the
    contract in each file's header). ``render(..., slots={"NAME": source})``
    replaces one with your own GLSL (source text or a path to a ``.glsl``
    file); a compiler error names the slot and line.

    ``jitter``       ``float jitter_offset(uint pixel_index, uint seed)``:
                     the start offset ``u`` in [0, 1); ``pixel_index = y * W + x``,
                     ``y`` from the top. Default: the PCG hash, 24 bits.
    ``reconstruct``  ``vec4 reconstruct(sampler3D tex, vec3 g)``: the texel value
                     at the continuous grid coordinate ``g = (p - origin) / spacing``
                     (node ``i`` at ``g = i``), 0 outside ``[0, n - 1]``
                     (``inside_grid(g)``); optionally also
                     ``float reconstruct_volume(vec3 g)`` for the scalar volume with
                     ``#define VOLKIT_RECONSTRUCT_VOLUME`` (else the template defines it
                     as ``reconstruct(u_volume, g).r``). Shipped: ``nearest`` (cell-centred,
                     ``floor(g + 0.5)``), ``trilinear`` (manual: eight
                     ``texelFetch`` and lerps along x, y, z, no hardware weights; the
                     scalar volume through ``u_volume_quad``, whose texel holds a
                     2 x 2 block of nodes, so two fetches give the same bits),
                     ``hardware`` (one ``texture()`` call, GL_LINEAR), ``catmull_rom``
                     (64 fetches, clamp-to-edge).
    ``transfer``     ``vec4 transfer(float value)``: ``(sigma_t, r, g, b)`` of a data
                     value. Shipped: ``table`` (manual lerp of two ``texelFetch``),
                     ``hardware`` (linear texture filter).
    ``classify``     ``void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv)``
                     (the value from ``reconstruct_volume(g)``).
                     Shipped: ``post`` (reconstruct the value, then ``transfer``),
                     ``pre`` (reconstruct the classified 4-channel volume).
    ``composite``    ``void composite(inout vec3 L, inout float T, float sigma_t, vec3 Lv, float dt)``:
                     ``float b = exp(-sigma_t * dt); L += T * (1.0 - b) * Lv; T *= b;``
                     (slide 36). Nothing else: the template then asks ``terminate``.
    ``terminate``    ``bool terminate(float T)``: ``T < u_threshold`` by default; true
                     stops the ray with ``L`` as it is, no background added (the CPU
                     semantics of early ray termination).

    Uniforms every snippet may read are declared at the top of
    ``raymarch.glsl`` (``u_shape``, ``u_step``, ``u_threshold``, ``u_domain``, ...).

Empty-space skipping
    With the shipped stages and the midpoint rule, an 8^3-brick occupancy
    texture (1 where some voxel the filter can reach classifies to
    ``sigma_t > 0``) lets the loop jump over empty bricks, when at least
    20% of them are empty (``skip_empty=None``, the default). It is exact: an
    empty sample contributes ``T (1 - exp(0)) Lv = 0`` and leaves ``T``
    unchanged, and the skipped samples still count as taken, so the
    diagnostics equal the CPU's. ``skip_empty=False`` turns it off; a custom
    reconstruct, transfer, classify or composite slot turns it off too.

Explorer
    ``volkit explore SCENE`` or :func:`volkit.gpu.explore.explore` (an application above this engine):
    the GPU render in a matplotlib window; click a pixel for its ray's
    per-sample plots, step through the march, change step, filter,
    classification and transfer-function preset.

Marchers
    ``march="front_to_back"`` (midpoints), ``"left_riemann"``, ``"trapezoid"``
    (the two ends of each interval averaged) and ``"closed_form"`` (one
    interval over the chord) are compile-time variants of the same loop.
    For the midpoint rule, all intervals but the last are marched four per
    iteration without per-sample bookkeeping (``march_interior`` in the
    template; the same samples, termination at the same sample). The
    marchers of :mod:`volkit.accel` built by ``adaptive(...)`` and
    ``stored_steps(StepGrid(...))`` have twins too, and so do
    ``volkit.iso.raycast_isosurface`` and the path tracer. Other Python
    callables cannot run on the GPU: passing one raises an error that
    points to the slot mechanism.

Accuracy
    The manual paths compute in float32 what the CPU computes in float64.
    Trilinear and Catmull-Rom are continuous, so the rounding of sample
    positions (about 1e-6 relative) changes the image by far less than 1e-4.
    Nearest is discontinuous: a sample within 1e-3 voxel of a cell boundary
    is re-derived in double precision with the CPU's operations (GLSL 4.00
    ``double``), so the voxel chosen is the CPU's. ``hardware_filter=True``
    uses the texture unit's interpolation instead (fast, not exact: NVIDIA
    uses 8-bit fixed-point weights); lesson 06 and ``benchmarks/bench_gpu.py``
    measure its error.

References
----------
M. Jarzynski, M. Olano, "Hash Functions for GPU Rendering", JCGT 9(3), 2020.
J. Krueger, R. Westermann, "Acceleration Techniques for GPU-based Volume Rendering", IEEE Visualization 2003.
K. Engel et al., "Real-Time Volume Graphics", A K Peters, 2006, chapters 5 (ray casting on the GPU) and 9.
"""

import difflib
import inspect

import volkit.registry as registry
from .._errors import VolkitError
from .._scene import Scene
from ._context import GPUError, available, get_context, release_context
from ._renderer import TABLE_SIZE, VOLUME_FORMATS, Renderer, default_renderer, quantize
from ._renderer import _stage_name
from ._renderer import release as _release_renderer
from ._shaders import MARCH_RULES, SLOT_CHOICES, SLOTS, assemble, glsl, glsl_files, slot_source
from ._splat import splat

__all__ = [
    "render",
    "splat",
    "available",
    "get_context",
    "GPUError",
    "Renderer",
    "close",
    "quantize",
    "shader_source",
    "glsl",
    "glsl_files",
    "slot_source",
    "SLOTS",
    "SLOT_CHOICES",
    "MARCH_RULES",
    "VOLUME_FORMATS",
    "TABLE_SIZE",
    "cpu_twin",
]


def render(scene, width: int = 256, height: int = 256, *, step=None, reconstruct="trilinear", classify="post",
           march="auto", post=None, threshold: float = 1e-3, seed=None, slots=None,
           hardware_filter: bool = False, volume_format: str = "float32", diagnostics: bool = True,
           skip_empty=None, shadow_step=None, clip=None, shading=None, **ignored):
    """Render ``scene`` with the fragment-shader ray marcher; the GPU twin of :func:`volkit.render`.

    Parameters
    ----------
    scene : volkit.Scene
    width, height : int
    step : float, optional
        Sample distance in world units (default: the scene's ``step`` option, else half
        the smallest voxel spacing, as on the CPU).
    reconstruct : "nearest", "trilinear" (default) or "catmull_rom"
    classify : "post" (default) or "pre"
    march : "auto" (default), "front_to_back", "left_riemann", "trapezoid" or "closed_form"
        ``"auto"`` resolves as on the CPU: the closed form for a constant volume,
        front-to-back otherwise.
    post : post-processing name or callable (applied on the CPU to ``Image.display``)
    threshold : float
        Early-termination threshold on T (0 disables it).
    seed : int, optional
        Jitter each pixel's sample grid exactly as the CPU does.
    slots : dict, optional
        Slot name -> GLSL source (or ``.glsl`` path) replacing a shipped snippet;
        see the module notes for each slot's contract.
    hardware_filter : bool
        Use the texture unit's linear filtering for the volume (trilinear) and
        the transfer table instead of the exact manual interpolation.
    volume_format : "float32", "uint16" or "uint8"
        Texture format of the volume; see :func:`quantize` for the value scale.
    diagnostics : bool
        Also render the per-pixel sample count and termination depth (default True).
    skip_empty : bool or None
        Jump over bricks of 8^3 cells whose voxels all classify to ``sigma_t = 0``.
        Exact: such samples add nothing and leave T alone, and they still count in
        ``samples``; ``info["evaluated"]`` counts the samples computed. None
        (default): only when at least 20% of the bricks are empty (the occupancy
        lookup costs every sample a texture read); True: always; False: never.
        Only with the shipped stages, the midpoint rule, nearest and trilinear.
    shadow_step : float, optional
        Lit scenes: the sample distance of the shadow rays (default ``step``), the
        twin of :func:`volkit.light.shadow_transmittance`.
    clip : list of planes ``(normal, offset)``, optional
        Clipping planes, as on the CPU (:mod:`volkit.clip`; ``glsl/clip_planes.glsl``).
    shading : None, "phong" or a :class:`volkit.shade.Phong` value
        Gradient shading instead of shadow rays, as on the CPU (:mod:`volkit.shade`; ``glsl/shade_phong.glsl``).
    **ignored
        ``chunk`` and ``progress`` of the CPU renderer are accepted and ignored.

    Lit scenes (lights and an albedo, :mod:`volkit.light`) are rendered with
    single scattering exactly as on the CPU: at each sample with albedo and
    extinction, one ray-marched shadow ray per point, spot, projective or
    directional light (the closed form in a homogeneous volume),
    Henyey-Greenstein phase, ambient light; front-to-back midpoint marching
    with trilinear reconstruction, up to four lights, one of them projective.

    Scenes with surfaces (``Scene.surfaces``, :mod:`volkit.surface`) are shaded as
    on the CPU (``glsl/surfaces.glsl``): up to eight planes, spheres and triangle
    meshes (up to 4096 triangles in all, tested in blocks of 32 with their boxes: :mod:`volkit.gpu._meshes`)
    with Lambert or Blinn-Phong BRDFs, the chord of each ray clipped at its first hit;
    the path tracer sees them too (diffuse bounces); the projections refuse them.

    A coloured medium (sigma_t per RGB channel, :attr:`volkit.TransferFunction.rgb_extinction`)
    is marched as on the CPU with one transmittance per channel (``glsl/extinction_rgb.glsl``)
    by ``front_to_back``, ``left_riemann``, ``trapezoid`` and ``closed_form`` under post-classification, and lit
    (``front_to_back``, every light source) with one shadow transmittance per channel, surfaces included (seen
    through ``T`` per channel, lit through shadow rays with one transmittance per channel); ``transmittance`` is
    then (H, W, 3). What cannot carry it (gradient shading, an isosurface, ...) refuses it by name.

    Returns
    -------
    volkit.Image
        ``radiance`` (H, W, 3) and ``transmittance`` from the float32 target,
        ``samples``, ``depth``; ``info["backend"] == "gpu"`` with timings
        (``seconds`` in total, ``draw_seconds`` for the shader alone).

    Raises
    ------
    GPUError
        No OpenGL context, a slot that does not compile, a volume larger than the texture limit.
    """
    unknown = set(ignored) - {"chunk", "progress"}
    if unknown:
        known = [p for p in inspect.signature(render).parameters if p not in ("scene", "width", "height", "ignored")]
        hints = [f"{u!r} (did you mean {m[0]!r}?)" if (m := difflib.get_close_matches(u, known, 1)) else repr(u) for u in sorted(unknown)]
        raise VolkitError(f"gpu.render: unknown option(s) {', '.join(hints)}; options: {', '.join(known)}")
    return default_renderer().render(scene, width, height, step=step, reconstruct=reconstruct, classify=classify,
                                     march=march, post=post, threshold=threshold, seed=seed, slots=slots,
                                     hardware_filter=hardware_filter, volume_format=volume_format,
                                     diagnostics=diagnostics, skip_empty=skip_empty, shadow_step=shadow_step,
                                     clip=clip, shading=shading)


def shader_source(reconstruct="trilinear", classify="post", march="front_to_back", hardware_filter=False, slots=None) -> str:
    """The complete fragment shader a render with these choices compiles (for reading and lessons).

    Parameters
    ----------
    reconstruct, classify, march : str
        Stage names with a GPU twin (:func:`volkit.registry.names` with ``gpu=True``).
    hardware_filter : bool
    slots : dict, optional
        Slot name -> GLSL source, as for :func:`render`.

    Returns
    -------
    str
        The GLSL source.
    """
    march = _stage_name(march, "march")
    if march not in MARCH_RULES:
        raise VolkitError(registry.unknown("march", march, sorted(MARCH_RULES)) + " (for the GPU)")
    snippets = Renderer.snippets(reconstruct, classify, hardware_filter, slots)
    return assemble(snippets, MARCH_RULES[march])[0]


def cpu_twin(scene, volume_format: str = "float32"):
    """The scene the CPU must render to match the GPU sample for sample.

    Its transfer function is ``scene.transfer.tabulate(TABLE_SIZE)`` (what the
    lookup table computes) and its volume is :func:`quantize` d for 8/16-bit
    formats; everything else is shared.

    Parameters
    ----------
    scene : volkit.Scene
    volume_format : "float32", "uint16" or "uint8"

    Returns
    -------
    volkit.Scene
    """
    return Scene(quantize(scene.volume, volume_format), scene.transfer.tabulate(TABLE_SIZE), scene.camera,
                 scene.background, name=scene.name, options=dict(scene.options), lights=scene.lights, phase=scene.phase,
                 surfaces=scene.surfaces)


def close():
    """Release every GL object and the context (a later render creates them again).

    Returns
    -------
    None
    """
    _release_renderer()
    release_context()
