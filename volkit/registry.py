"""The one registry of swappable stages: every method's name is written here once.

Each :class:`Entry` names a stage by ``(kind, name)`` and points at its CPU
reference by address (``"module:attribute"``), resolved on first use, so this
module sits below every stage and imports none of them. Everything that lists
stage names derives the list from here: the command line's ``choices``, the
explorer's buttons, the GPU engine's supported set and the "unknown ...; did
you mean ...?" errors of :func:`get`.

Kinds (the stage signatures are in ``docs/ARCHITECTURE.md``):

``reconstruct``  ``f(volume, points) -> values`` (:mod:`volkit.reconstruct`)
``classify``     ``f(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)``
``march``        ``f(field, origins, directions, t_enter, t_exit, step, background, *, threshold, jitter, record)``
``light``        light sources (:mod:`volkit.light`)
``phase``        ``f(cos_theta) -> density`` per steradian
``shadow``       ``f(field, points, to_light, distance, lower, upper, step, threshold) -> T``
``surface``      opaque shapes in the scene (:mod:`volkit.surface`)
``brdf``         surface materials ``f(normal, to_light, to_eye) -> BRDF``
``post``         ``f(radiance) -> display`` (:mod:`volkit.post`)
``shading``      ``f(field, scene, reconstruct) -> field``: a shaded field, gradient shading (:mod:`volkit.shade`)
``generator``    volume generators of scene files (:mod:`volkit.acquire`)

A *plain* entry is the stage itself (``march="front_to_back"``). A *factory*
entry takes parameters and returns a stage value, a small frozen dataclass
(:class:`MarchSpec`: ``volkit.accel.adaptive(power=1)`` is an
``Adaptive(power=1.0, ...)``); its ``preset`` is the builder of a default
instance for a scene, which the explorer uses.

Adding a method: its CPU module (a function, or a spec class with ``kind``
and ``__call__``), its GLSL file, one line below, its tests.

Examples
--------
>>> from volkit import registry
>>> registry.names("reconstruct")
('nearest', 'trilinear', 'catmull_rom')
>>> registry.get("reconstruct", "trilinear").__name__
'trilinear'
>>> registry.get("march", "front_to_bak")
Traceback (most recent call last):
...
volkit._errors.VolkitError: unknown marcher 'front_to_bak' (did you mean 'front_to_back'?); choose one of ...
"""

from __future__ import annotations

import difflib
import importlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from ._errors import VolkitError

__all__ = ["Entry", "MarchSpec", "KINDS", "ENTRIES", "ENGINES", "entry", "entries", "names", "get", "table", "build",
           "kind_of", "unknown", "engine"]

#: The stage kinds and how an error names each.
KINDS = {
    "reconstruct": "reconstruction filter",
    "classify": "classification",
    "march": "marcher",
    "light": "light",
    "phase": "phase function",
    "shadow": "shadow-ray stage",
    "surface": "surface",
    "brdf": "BRDF",
    "post": "post-processing",
    "generator": "volume generator",
    "shading": "shading",
}


@dataclass(frozen=True)
class Entry:
    """One registered stage.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    name : str
        The name a user writes (``render(march=name)``, a scene file, a CLI option).
    target : str
        ``"module:attribute"`` of the CPU reference (a stage, or a factory of stage values).
    glsl : str or None
        The GPU twin (file in ``volkit/gpu/glsl``), None where there is none.
    factory : bool
        True when ``target`` builds stage values from parameters (not a stage itself).
    preset : str or None
        ``"module:attribute"`` of ``f(scene, classify) -> stage``: a default instance for a scene.
    explore : bool
        Offered as a button in the explorer (:mod:`volkit.gpu.explore`; a GPU twin and, for a factory, a preset).
    summary : str
        One line for help texts.
    rgb : bool
        A marcher that carries an RGB extinction (one transmittance per channel, :mod:`volkit.march`), on both
        engines; the others refuse it (:func:`volkit._render.check_rgb_extinction`).
    """

    kind: str
    name: str
    target: str
    glsl: str | None = None
    factory: bool = False
    preset: str | None = None
    explore: bool = False
    summary: str = ""
    rgb: bool = False

    def load(self):
        """The object at :attr:`target` (imported on first use).

        Returns
        -------
        object
            The stage function, or the factory for factory entries.
        """
        return _resolve(self.target)


class MarchSpec:
    """Base of marcher values: a frozen dataclass with the parameters, callable as a marcher.

    Subclasses set ``kind`` (their registry name, which the GPU engine dispatches on)
    and implement ``__call__`` with the marcher signature. ``jitters`` says whether
    the marcher honours per-pixel jitter offsets; ``composites`` whether its
    radiance is ``L + T * background`` (what a surface behind the medium needs,
    :mod:`volkit.surface`); a projection's is not.
    """

    kind: ClassVar[str] = ""
    jitters: ClassVar[bool] = True
    composites: ClassVar[bool] = True

    @property
    def __name__(self) -> str:  # what Image.info["march"] shows
        args = ", ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v!r}" for k, v in self._label().items())
        return f"{self.kind}({args})"

    def _label(self) -> dict:
        return {}


def kind_of(stage) -> str | None:
    """The registry name of a stage value's family (``"adaptive"`` for ``accel.adaptive(...)``), else None.

    Parameters
    ----------
    stage : object
        A stage name, function or spec value.

    Returns
    -------
    str or None
    """
    kind = getattr(type(stage), "kind", None)
    return kind if isinstance(kind, str) and kind else None


def _e(kind, name, target, glsl=None, **kw):
    return Entry(kind, name, target, glsl, **kw)


#: Every swappable stage, in the order lists show them.
ENTRIES = (
    _e("reconstruct", "nearest", "volkit.reconstruct:nearest", "reconstruct_nearest.glsl", summary="nearest node"),
    _e("reconstruct", "trilinear", "volkit.reconstruct:trilinear", "reconstruct_trilinear.glsl", summary="trilinear interpolation"),
    _e("reconstruct", "catmull_rom", "volkit.reconstruct:catmull_rom", "reconstruct_catmull_rom.glsl", summary="Catmull-Rom cubic"),
    _e("classify", "post", "volkit.classify:post", "classify_post.glsl", summary="reconstruct, then classify"),
    _e("classify", "pre", "volkit.classify:pre", "classify_pre.glsl", summary="classify the voxels, then reconstruct"),
    _e("classify", "preintegrated", "volkit.preintegrate:preintegrated", "classify_preintegrated.glsl",
       summary="pre-integrated segments (Engel et al. 2001)"),
    _e("classify", "post2d", "volkit.classify:post2d", "classify_post2d.glsl",
       summary="2D transfer function of value and gradient magnitude (Kniss et al. 2001)"),
    _e("classify", "labels", "volkit.labels:labels", "classify_labels.glsl", summary="label volumes: the label of the largest interpolated indicator"),
    _e("march", "front_to_back", "volkit.march:front_to_back", "march_midpoint.glsl", explore=True, summary="midpoint rule (slide 36)",
       rgb=True),
    _e("march", "left_riemann", "volkit.march:left_riemann", "march_left_riemann.glsl", summary="left Riemann sum", rgb=True),
    _e("march", "trapezoid", "volkit.march:trapezoid", "march_trapezoid.glsl", summary="trapezoid rule", rgb=True),
    _e("march", "closed_form", "volkit.march:closed_form", "march_closed_form.glsl", summary="Beer's law over the chord",
       rgb=True),
    _e("march", "adaptive", "volkit.accel:Adaptive", "march_adaptive.glsl", factory=True, preset="volkit.accel:Adaptive.preset", explore=True,
       summary="step grows as T falls"),
    _e("march", "stored_steps", "volkit.accel:StoredSteps", "march_stored.glsl", factory=True,
       preset="volkit.accel:StoredSteps.preset", explore=True, summary="per-brick stored steps"),
    _e("march", "skip_empty", "volkit.accel:SkipEmpty", "skip_empty.glsl", factory=True, summary="front-to-back, empty bricks skipped"),
    _e("march", "isosurface", "volkit.iso:Isosurface", "march_isosurface.glsl", factory=True, summary="ray-cast isosurface"),
    _e("march", "iso_medium", "volkit.iso_medium:IsoInMedium", "march_iso_medium.glsl", factory=True,
       summary="isosurface inside the medium, lit by the scene's lights"),
    _e("march", "mip", "volkit.project:mip", "march_mip.glsl", explore=True, summary="maximum intensity projection"),
    _e("march", "minip", "volkit.project:minip", "march_minip.glsl", summary="minimum intensity projection"),
    _e("march", "average", "volkit.project:average", "march_average.glsl", summary="average intensity projection"),
    _e("march", "drr", "volkit.project:drr", "march_drr.glsl", explore=True, summary="X-ray radiograph, exp(-line integral)"),
    _e("march", "path_trace", "volkit.montecarlo:PathTracePass", "march_path.glsl", factory=True,
       summary="one pass of the GPU path tracer (volkit.montecarlo.path_trace)"),
    _e("light", "point", "volkit._lights:PointLight", "lights.glsl", factory=True, preset="volkit._lights:PointLight.preset", summary="inverse-square point light"),
    _e("light", "directional", "volkit._lights:DirectionalLight", "lights.glsl", factory=True, preset="volkit._lights:DirectionalLight.preset", summary="parallel light"),
    _e("light", "ambient", "volkit._lights:AmbientLight", "lights.glsl", factory=True, preset="volkit._lights:AmbientLight.preset", summary="constant in-scattered radiance"),
    _e("phase", "isotropic", "volkit.light:isotropic", "lights.glsl", summary="1 / (4 pi)"),
    _e("phase", "henyey_greenstein", "volkit.light:HenyeyGreenstein", "lights.glsl", factory=True, summary="Henyey-Greenstein, parameter g"),
    _e("shadow", "ray_march", "volkit.light:shadow_transmittance", "lights.glsl", summary="midpoint-marched shadow ray"),
    _e("light", "spot", "volkit._lights:SpotLight", "lights.glsl", factory=True, preset="volkit._lights:SpotLight.preset", summary="cone with a smooth edge, inverse square"),
    _e("light", "projective", "volkit._lights:ProjectiveLight", "lights.glsl", factory=True, preset="volkit._lights:ProjectiveLight.preset", summary="projected texture (slide 39)"),
    _e("surface", "plane", "volkit._surfaces:Plane", "surfaces.glsl", factory=True, summary="infinite plane"),
    _e("surface", "sphere", "volkit._surfaces:Sphere", "surfaces.glsl", factory=True, summary="sphere"),
    _e("surface", "mesh", "volkit._surfaces:Mesh", factory=True, summary="triangle mesh"),
    _e("brdf", "lambert", "volkit._surfaces:Lambert", "surfaces.glsl", factory=True, summary="diffuse, albedo / pi"),
    _e("brdf", "blinn_phong", "volkit._surfaces:BlinnPhong", "surfaces.glsl", factory=True, summary="diffuse plus a normalised Blinn-Phong lobe"),
    _e("shading", "phong", "volkit.shade:phong", "shade_phong.glsl", summary="gradient Blinn-Phong, no shadow rays"),
    _e("post", "srgb", "volkit.post:srgb", summary="sRGB encoding (default)"),
    _e("post", "reinhard", "volkit.post:reinhard_srgb", summary="Reinhard tone map, then sRGB"),
    _e("post", "clamp", "volkit.post:clamp", summary="clip to [0, 1]"),
    _e("post", "gamma", "volkit.post:gamma22", summary="gamma 2.2"),
    _e("post", "linear", "volkit.post:identity", summary="linear radiance"),
    _e("generator", "constant", "volkit.acquire.procedural:constant"),
    _e("generator", "linear_ramp", "volkit.acquire.procedural:linear_ramp"),
    _e("generator", "gaussian_blobs", "volkit.acquire.procedural:gaussian_blobs"),
    _e("generator", "exponential_fog", "volkit.acquire.procedural:exponential_fog"),
    _e("generator", "marschner_lobb", "volkit.acquire.procedural:marschner_lobb"),
    _e("generator", "perlin_fog", "volkit.acquire.procedural:perlin_fog"),
    _e("generator", "shepp_logan", "volkit.acquire.ct:shepp_logan"),
    _e("generator", "ct_scan", "volkit.acquire.ct:ct_scan"),
    _e("generator", "mri_spin_echo", "volkit.acquire.mri:mri_spin_echo"),
    _e("generator", "pet_mlem", "volkit.acquire.pet:pet_mlem"),
    _e("generator", "bmode", "volkit.acquire.ultrasound:bmode"),
    _e("generator", "confocal_beads", "volkit.acquire.microscopy:confocal_beads"),
    _e("generator", "smoke_plume", "volkit.acquire.simulation:smoke_plume"),
)

_BY_KEY = {(e.kind, e.name): e for e in ENTRIES}
assert len(_BY_KEY) == len(ENTRIES), "a registry name is written twice"


def _resolve(address: str):
    module, _, attr = address.partition(":")
    obj = importlib.import_module(module)
    for part in attr.split("."):
        obj = getattr(obj, part)
    return obj


def _check_kind(kind: str):
    if kind not in KINDS:
        raise VolkitError(f"unknown stage kind {kind!r}; choose one of {', '.join(KINDS)}")


def entries(kind: str, *, gpu: bool | None = None, **match) -> tuple:
    """The entries of one kind, in registry order.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    gpu : bool, optional
        True: only entries with a GLSL twin; False: only those without.
    **match
        Entry fields and the values they must have, e.g. ``factory=False``, ``explore=True``.

    Returns
    -------
    tuple of Entry
    """
    _check_kind(kind)
    fields = set(Entry.__dataclass_fields__)
    bad = set(match) - fields
    if bad:
        raise VolkitError(f"registry.entries: unknown field(s) {sorted(bad)}; fields: {sorted(fields)}")
    return tuple(e for e in ENTRIES if e.kind == kind and (gpu is None or (e.glsl is not None) == gpu)
                 and all(getattr(e, k) == v for k, v in match.items()))


def names(kind: str, **filters) -> tuple:
    """The registered names of one kind (filters as in :func:`entries`).

    Parameters
    ----------
    kind : str
    **filters
        ``gpu=`` and the field matches of :func:`entries`.

    Returns
    -------
    tuple of str
    """
    return tuple(e.name for e in entries(kind, **filters))


def selectable(kind: str, **filters) -> tuple:
    """The names a stage can be chosen by alone: plain entries, and factory entries with default parameters.

    What the command line offers (``volkit render --march``, ``volkit explore --march``): a factory entry
    without a ``preset`` (``skip_empty``, ``isosurface``) needs parameters only Python can give.

    Parameters
    ----------
    kind : str
    **filters
        As for :func:`entries` (``gpu=True``: only those with a GLSL twin).

    Returns
    -------
    tuple of str
    """
    return tuple(e.name for e in entries(kind, **filters) if not e.factory or e.preset is not None)


def entry(kind: str, name: str) -> Entry:
    """The entry ``(kind, name)``; an unknown name raises an error with the closest names.

    Parameters
    ----------
    kind, name : str

    Returns
    -------
    Entry

    Raises
    ------
    VolkitError
        Unknown name: says which names exist and the closest match.
    """
    _check_kind(kind)
    hit = _BY_KEY.get((kind, name)) if isinstance(name, str) else None
    if hit is None:
        raise VolkitError(unknown(kind, name))
    return hit


def unknown(kind: str, name, valid=None) -> str:
    """The message for an unknown stage name: the valid names and the closest one.

    Parameters
    ----------
    kind : str
    name : object
        What the user passed.
    valid : sequence of str, optional
        The names valid here (default: every name of ``kind``).

    Returns
    -------
    str
    """
    valid = list(names(kind) if valid is None else valid)
    close = difflib.get_close_matches(str(name), valid, 1) if isinstance(name, str) else []
    hint = f" (did you mean {close[0]!r}?)" if close else ""
    return f"unknown {KINDS[kind]} {name!r}{hint}; choose one of {', '.join(valid)} or pass a function"


def get(kind: str, name_or_stage):
    """The stage for a name, or a stage (function or spec value) passed through.

    Parameters
    ----------
    kind : str
        One of :data:`KINDS`.
    name_or_stage : str or callable
        A registered plain name, or the stage itself.

    Returns
    -------
    callable

    Raises
    ------
    VolkitError
        An unknown name (with the closest valid one), or a factory's name (it needs parameters).
    """
    if callable(name_or_stage):
        return name_or_stage
    e = entry(kind, name_or_stage)
    if e.factory:
        raise VolkitError(f"{KINDS[kind]} {e.name!r} takes parameters: build it with {e.target.replace(':', '.')}(...) "
                          f"and pass the value")
    return e.load()


def build(kind: str, name: str, scene, classify: str = "post"):
    """A default instance of a stage for ``scene``: the plain stage, or the factory entry's ``preset``.

    Parameters
    ----------
    kind, name : str
    scene : volkit.Scene
        The scene a preset may bound (stored steps read its volume and transfer function).
    classify : str
        The classification the render uses (a preset may depend on it).

    Returns
    -------
    callable
    """
    e = entry(kind, name)
    if not e.factory:
        return e.load()
    if e.preset is None:
        raise VolkitError(f"{KINDS[kind]} {name!r} has no default parameters; build it with {e.target.replace(':', '.')}(...)")
    return _resolve(e.preset)(scene, classify)


class _Table(Mapping):
    """A read-only name -> stage view of one kind's plain entries (the legacy ``MARCHERS``-style dicts)."""

    def __init__(self, kind: str):
        self.kind = kind

    def __getitem__(self, name):
        e = _BY_KEY.get((self.kind, name))
        if e is None or e.factory:
            raise KeyError(name)
        return e.load()

    def __iter__(self):
        return iter(names(self.kind, factory=False))

    def __len__(self):
        return len(names(self.kind, factory=False))

    def __repr__(self):
        return f"registry.table({self.kind!r}): {list(self)}"


def table(kind: str) -> Mapping:
    """Name -> stage for the plain entries of ``kind`` (resolved on access).

    Parameters
    ----------
    kind : str

    Returns
    -------
    Mapping
    """
    _check_kind(kind)
    return _Table(kind)


#: The engines by backend name. A stage function that offers ``backend="gpu"``
#: (``montecarlo.path_trace``, ``splat.render``) reaches the GPU engine through
#: :func:`engine`, by name, so no stage module imports an engine.
ENGINES = {"cpu": "volkit._cpu", "gpu": "volkit.gpu"}


def engine(backend: str):
    """The engine module for a backend name (imported on first use).

    Parameters
    ----------
    backend : "cpu" or "gpu"

    Returns
    -------
    module
        :mod:`volkit._cpu` or :mod:`volkit.gpu`.
    """
    if backend not in ENGINES:
        close = difflib.get_close_matches(str(backend), list(ENGINES), 1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise VolkitError(f"unknown backend {backend!r}{hint}; choose 'cpu' or 'gpu'")
    return importlib.import_module(ENGINES[backend])
