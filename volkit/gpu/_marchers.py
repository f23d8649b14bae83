"""The GPU dispatch table: how each marcher runs in the fragment shader.

One :class:`GPUMarcher` row per method: the ``.glsl`` file pasted into the
template's ``march`` slot, the defines it needs, the uniforms and textures it
reads, the llvmpipe loop budget it must respect, and the render options it
cannot honour. The renderer (:mod:`volkit.gpu._renderer`) looks a render's
marcher up here and runs the row; it has no branch per marcher. Adding a GPU
marcher is one ``glsl/march_NAME.glsl`` file (an interval rule's ``rule_*``
hooks, or its own ``march_ray``, see ``raymarch.glsl``) and one row.

The rows are keyed by the marcher's registry name (:mod:`volkit.registry`: a
plain entry's name, or the ``kind`` of a spec value such as
``volkit.accel.adaptive(...)``); the registry entry's ``glsl`` is the row's file
(tests/test_gpu_marchers.py checks both ways). :func:`marcher_spec` is the one
place that reads a ``march=`` value into its row and parameters.
"""

from __future__ import annotations

import difflib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np

import volkit.registry as registry
from .._errors import VolkitError
from .._majorant import MajorantGrid

__all__ = ["GPUMarcher", "MARCHERS", "CLASSIFY_ROWS", "classify_row", "marcher_spec", "string_marchers", "param",
           "chord_budget", "LOOP_LIMIT"]

LOOP_LIMIT = 65535  # llvmpipe stops a shader loop after this many iterations per pixel


def _no_uniforms(renderer, scene, params, step):
    return {}, {}


def _no_check(params, options):
    return None


def chord_budget(scene, step):
    """Refuse a render whose camera-ray loop could pass llvmpipe's cap: the longest chord's samples.

    Parameters
    ----------
    scene : volkit.Scene
    step : float
        The render's sample distance.

    Raises
    ------
    VolkitError
        When the volume's diagonal holds more than :data:`LOOP_LIMIT` samples.
    """
    n_max = float(np.linalg.norm(scene.volume.extent)) / step + 2  # samples of the longest possible chord
    if n_max > LOOP_LIMIT:
        raise VolkitError(f"step {step:g} gives up to {n_max:.0f} samples per ray, more than llvmpipe's loop "
                          f"limit of {LOOP_LIMIT} per pixel; use a larger step or backend='cpu'")


@dataclass(frozen=True)
class GPUMarcher:
    """One row of the GPU dispatch table.

    Parameters
    ----------
    name : str
        The marcher's name (``info["march"]`` of its renders).
    glsl : str or Path
        The file pasted into the template's ``march`` slot: a shipped file name
        (``volkit/gpu/glsl``) or a path.
    cpu_twin : str
        The Python function the GLSL mirrors (documentation and messages).
    defines : tuple of str
        Names ``#define``-d for it.
    lights : str
        How it meets a lit scene: ``"medium"`` single scattering in the medium
        (``VOLKIT_LIGHTS``, with the lit loop's restrictions), ``"own"`` it uses the
        lights itself (path tracing, ``VOLKIT_LIGHTS``), ``"ignored"`` it is shaded
        its own way (isosurface), ``"refused"`` lit scenes are refused.
    skip_empty : bool or "always"
        Empty-space skipping applies (rules that sample interval midpoints); ``"always"``:
        on unless the render says ``skip_empty=False`` (the marcher asks for it).
    uniforms : callable
        ``(renderer, scene, params, step) -> (values, textures)``: its uniforms and textures.
    check : callable
        ``(params, options) -> None``, raising :class:`volkit.VolkitError` for options it
        cannot honour (``options``: reconstruct, classify, seed, hardware_filter, lit: the scene has
        lights and an albedo).
    budget : callable or None
        ``(scene, step)``, raising when llvmpipe's loop cap could cut its rays short;
        None when the caller sizes the work (the path tracer's passes).
    moments : bool
        The second render target holds per-pixel second moments (path tracing), not the
        sample diagnostics.
    named : bool
        Chosen by its name alone (``march="trapezoid"``); False for marchers that come with
        parameters (a spec value).
    value : bool
        The second target's third channel holds the projected data value (``Image.value``,
        the projections of :mod:`volkit.project`) instead of the termination flag.
    light_sources : bool
        It reads the scene's light sources (``lights.glsl``'s uniforms) in every render, lit
        medium or not: it shades a surface of its own (``march_iso_medium.glsl``).
    """

    name: str
    glsl: str | Path
    cpu_twin: str
    defines: tuple = ()
    lights: str = "refused"
    skip_empty: bool | str = False
    uniforms: Callable = field(default=_no_uniforms, compare=False)
    check: Callable = field(default=_no_check, compare=False)
    budget: Callable | None = field(default=chord_budget, compare=False)
    moments: bool = False
    named: bool = True
    value: bool = False
    light_sources: bool = False

    def source(self, load) -> str:
        """The GLSL of the ``march`` slot (``load``: shipped file name -> text)."""
        if isinstance(self.glsl, Path):
            return self.glsl.read_text()
        return load(self.glsl)


# ---- the rows' uniforms and checks ---------------------------------------------------------------------------
def _smooth_filters_only(label):
    def check(params, options):
        if options["reconstruct"] == "nearest":
            raise VolkitError(f"the GPU {label} marcher supports trilinear and catmull_rom reconstruction "
                              "(also with hardware_filter=True), not 'nearest'")
    return check


def _check_stored(params, options):
    _smooth_filters_only("stored-steps")(params, options)
    if options["lit"] and np.any(param(params, "grid").bulk):
        # the CPU's rule (volkit.accel.StepGrid): a bulk brick is exact for Beer's law only
        raise VolkitError("bulk integration (StepGrid(bulk=True)) is exact only in an unlit scene: shadowing makes "
                          "the in-scattered light vary inside a homogeneous brick; build the grid with bulk=False")
    if options["seed"] is not None:
        raise VolkitError("stored_steps does not jitter: its intervals follow the bricks (render without seed=)")


def _check_isosurface(params, options):
    if not param(params, "default_hit"):
        raise VolkitError("a custom isosurface hit function is Python and runs on the CPU only; use backend='cpu'")


def _isosurface_uniforms(renderer, scene, iso, step):
    light = param(iso, "light_dir")
    return {"u_iso_level": param(iso, "level"), "u_iso_color": param(iso, "color"), "u_iso_ambient": param(iso, "ambient"),
            "u_iso_headlight": int(light is None),
            "u_iso_light": (0.0, 0.0, 1.0) if light is None else tuple(np.asarray(light) / np.linalg.norm(light)),
            "u_grad_step": float(param(iso, "gradient_step") or 2.0 * step)}, {}


def _iso_medium_uniforms(renderer, scene, iso, step):  # march_iso_medium.glsl (the lights: Renderer.light_inputs)
    m = param(iso, "material")
    return {"u_iso_level": param(iso, "level"), "u_iso_albedo": tuple(m.albedo),
            "u_iso_spec": tuple(getattr(m, "specular", (0.0, 0.0, 0.0))), "u_iso_shine": float(getattr(m, "shininess", 1.0)),
            "u_grad_step": float(param(iso, "gradient_step") or 2.0 * step)}, {}


def _iso_medium_budget(scene, step):
    """The camera chord twice (the search, the medium), 40 bisections, and per light source the shading's shadow ray
    (unrolled four times, at the step) and the isosurface's visibility along it (sampled at the step); in a lit
    medium also that visibility along every sample's shadow ray (the medium's own shadow rays count in
    Renderer.check_loop_budget), and with surfaces along the shadow rays of the surface a ray hits."""
    n = float(np.linalg.norm(scene.volume.extent)) / step + 2
    sources = sum(1 for l in scene.lights if getattr(l, "kind", "") != "ambient")
    surfaces = getattr(scene, "surfaces", ())  # each visibility test loops over the surfaces and the meshes' triangles
    worst = 2 * n + 40 + sources * (n / 4 + 1 + n + sum(len(getattr(s, "faces", (0,))) for s in surfaces))
    worst += n * sources * n if getattr(scene, "lit", False) else 0
    worst += sources * n if surfaces else 0  # the visibility of the surface a ray hits (surfaces.glsl)
    if worst > LOOP_LIMIT:
        raise VolkitError(f"step {step:g} gives the isosurface in the medium up to {worst:.0f} loop iterations per pixel, "
                          f"more than llvmpipe's loop limit of {LOOP_LIMIT}; use a larger step or backend='cpu'")


def _path_uniforms(renderer, scene, path, step):  # one pass of volkit.montecarlo's GPU loop (march_path.glsl)
    grid = param(path, "majorants")
    if grid is None:  # the global majorant: a grid of one brick
        grid = MajorantGrid.constant(scene.volume, float(param(path, "sigma_max")))
    scale = 1.0 / (grid.volume.spacing * grid.brick)  # world -> brick coordinates (axis-aligned on the GPU)
    residuals = param(path, "residuals")  # the shadow rays' (control, residual) grids: residual ratio tracking
    majorant = renderer.majorant_texture(grid)
    return ({"u_spp": int(param(path, "spp")), "u_max_bounces": int(param(path, "max_bounces")),
             "u_seed": int(param(path, "seed")) % 2**32, "u_iter_budget": int(param(path, "budget")),
             "u_maj_bricks": tuple(int(b) for b in grid.sigma.shape), "u_maj_scale": tuple(float(x) for x in scale),
             "u_residual": int(residuals is not None)},
            {"u_first": renderer.first_sample_texture(param(path, "first")), "u_majorant": majorant,
             "u_control": majorant if residuals is None else renderer.control_texture(*residuals)})


def _adaptive_uniforms(renderer, scene, adaptive, step):
    return {"u_ad_power": param(adaptive, "power"), "u_ad_max": param(adaptive, "max_factor"),
            "u_ad_block": int(param(adaptive, "block"))}, {}


def _stored_uniforms(renderer, scene, stored, step):
    grid = param(stored, "grid")
    values = {"u_ss_bricks": tuple(int(b) for b in grid.steps.shape), "u_ss_origin": tuple(grid.macro.origin),
              "u_ss_inv_size": tuple(1.0 / grid.macro.spacing), "u_ss_cap": float(param(stored, "max_factor") * step)}
    return values, {"u_ss_steps": renderer.step_texture(grid)}


def _projection_uniforms(name, scene, spec):  # projection_loop.glsl
    if registry.kind_of(spec) is None:  # march="mip" by name: the registry's default instance
        spec = registry.get("march", name)
    spec = spec.bind(scene)  # the window defaults to the volume's range, as on the CPU
    lo, hi = spec.window if spec.window is not None else (0.0, 1.0)  # the radiograph has no window
    return {"u_window": (lo, 1.0 / (hi - lo)), "u_mu_scale": float(getattr(spec, "mu_scale", 1.0))}, {}


def _projection_check(params, options):
    if options["reconstruct"] == "nearest":
        raise VolkitError("the GPU projections support trilinear and catmull_rom reconstruction, not 'nearest' "
                          "(use backend='cpu')")


def _projection(name):
    return GPUMarcher(name, f"march_{name}.glsl", f"volkit.project.{name}", lights="ignored",
                      uniforms=lambda renderer, scene, spec, step: _projection_uniforms(name, scene, spec),
                      check=_projection_check, value=True)


def _preintegrated_uniforms(renderer, scene, params, step):  # classify_preintegrated.glsl's table
    n = 256  # the transfer table's texels (the CPU twin's transfer.tabulate(256))
    lit = bool(getattr(scene, "lit", False))  # the albedo table too (volkit.preintegrate.albedo_table)
    return {"u_pi_n": n, "u_pi_step": float(step)}, {"u_preintegrated": renderer.preintegration_texture(scene.transfer, step, n,
                                                                                                        lit)}


def _rows(*rows):
    return {row.name: row for row in rows}


#: The GPU's marchers by name; :func:`volkit.gpu.render` runs exactly these.
MARCHERS = _rows(
    GPUMarcher("front_to_back", "march_midpoint.glsl", "volkit.march.front_to_back", lights="medium", skip_empty=True),
    # the GPU skips with its own exact 8^3-brick occupancy (skip_empty.glsl), the image is the same as without
    GPUMarcher("skip_empty", "march_midpoint.glsl", "volkit.accel.skip_empty", lights="medium", skip_empty="always",
               named=False),
    GPUMarcher("left_riemann", "march_left_riemann.glsl", "volkit.march.left_riemann"),
    GPUMarcher("trapezoid", "march_trapezoid.glsl", "volkit.march.trapezoid"),
    GPUMarcher("closed_form", "march_closed_form.glsl", "volkit.march.closed_form"),
    GPUMarcher("isosurface", "march_isosurface.glsl", "volkit.iso.raycast_isosurface", lights="ignored",
               uniforms=_isosurface_uniforms, check=_check_isosurface, named=False),
    GPUMarcher("iso_medium", "march_iso_medium.glsl", "volkit.iso_medium.IsoInMedium",
               defines=("VOLKIT_LIGHT_SOURCES", "VOLKIT_ISO_OCCLUDES"),
               lights="medium", skip_empty=True, uniforms=_iso_medium_uniforms, check=_smooth_filters_only("iso_medium"),
               budget=_iso_medium_budget, named=False, light_sources=True),
    GPUMarcher("path_trace", "march_path.glsl", "volkit.montecarlo.path_trace", lights="own",
               uniforms=_path_uniforms, budget=None, moments=True, named=False),
    GPUMarcher("adaptive", "march_adaptive.glsl", "volkit.accel.adaptive",
               uniforms=_adaptive_uniforms, check=_smooth_filters_only("adaptive"), named=False),
    GPUMarcher("stored_steps", "march_stored.glsl", "volkit.accel.stored_steps",
               uniforms=_stored_uniforms, check=_check_stored, named=False),
    # the intensity projections and the radiograph (volkit.project): projection_loop.glsl with each one's hooks
    *(_projection(name) for name in ("mip", "minip", "average", "drr")),
    # classify="preintegrated" (classify_row): the midpoint rule's intervals, each looked up whole
    GPUMarcher("preintegrated", "march_preintegrated.glsl", "volkit.preintegrate.PreintegratedField", lights="medium",
               uniforms=_preintegrated_uniforms, named=False),
)

#: Classifications that bring a rule of their own: classify -> {row they replace: their row}. A row not listed
#: cannot run under that classification (pre-integration composites whole intervals; the closed form of a
#: constant volume needs no segments).
CLASSIFY_ROWS = {"preintegrated": {"front_to_back": "preintegrated", "closed_form": "closed_form"}}


def classify_row(row, classify):
    """The row that runs ``row``'s marcher under ``classify`` (itself, unless :data:`CLASSIFY_ROWS` says otherwise).

    Parameters
    ----------
    row : GPUMarcher
    classify : str

    Returns
    -------
    GPUMarcher

    Raises
    ------
    VolkitError
        A marcher the classification cannot run with.
    """
    swap = CLASSIFY_ROWS.get(classify) if isinstance(classify, str) else None
    if swap is None:
        return row
    if row.name not in swap:
        raise VolkitError(f"classify={classify!r} composites whole intervals with march='front_to_back' (or the closed "
                          f"form); got march={row.name!r}: use march='front_to_back'")
    return MARCHERS[swap[row.name]]


def string_marchers() -> list[str]:
    """The ``march=`` names the GPU takes as plain strings (besides ``"auto"``).

    Returns
    -------
    list of str
        The rows of :data:`MARCHERS` without parameters (``named=True``).
    """
    return [name for name, row in MARCHERS.items() if row.named]


def param(params, key):
    """A marcher parameter: a spec value's attribute."""
    return getattr(params, key)


def marcher_spec(march):
    """The table row and parameters of a ``march=`` value.

    Parameters
    ----------
    march : str, spec or callable
        A name (``"auto"`` resolved by the caller), a marcher spec value (its registry
        ``kind`` names the row: :func:`volkit.iso.raycast_isosurface`,
        :func:`volkit.accel.adaptive`, :func:`volkit.accel.stored_steps`, the path tracer's
        pass :class:`volkit.montecarlo.PathTracePass`).

    Returns
    -------
    row : GPUMarcher or None
        None for a Python function (the caller explains the slot mechanism).
    params : dict or spec
        The marcher's parameters (the spec value itself; empty for a plain rule).
    """
    kind = registry.kind_of(march)  # a spec value names its family
    if kind is not None:
        if kind not in MARCHERS:
            raise VolkitError(f"the GPU has no twin of the {kind!r} marcher; GPU marchers: {', '.join(MARCHERS)} "
                              "(or use backend='cpu')")
        return MARCHERS[kind], march
    if callable(march):
        return None, None  # a Python marcher: the caller explains the slot mechanism
    if not isinstance(march, str) or march not in string_marchers():
        close = difflib.get_close_matches(march, string_marchers(), 1) if isinstance(march, str) else []
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise VolkitError(f"unknown marcher {march!r}{hint} for the GPU; choose one of {', '.join(string_marchers())} "
                          "or a marcher value such as volkit.iso.raycast_isosurface(level)")
    return MARCHERS[march], {}
