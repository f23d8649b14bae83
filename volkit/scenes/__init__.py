"""Scene files (TOML) and the presets shipped with volkit.

A scene file has four tables::

    name = "blobs"
    background = [0.0, 0.0, 0.0]

    [volume]                 # either a generator ...
    generator = "gaussian_blobs"
    shape = [64, 64, 64]
    [volume.params]          # ... with its keyword arguments
    sigmas = [0.3, 0.2]
    # or a data file: file = "head.nii.gz" (relative to the scene file), spacing = [1, 1, 2]

    [transfer]               # either a preset ...
    preset = "fire"
    domain = [0.0, 1.0]      # optional; default: the volume's value range
    density = 4.0            # multiplies sigma_t
    albedo = 0.8             # optional: scattering albedo (number or RGB), needed for lights
    # ... or control points: values = [...], sigma_t = [...], emission = [[r, g, b], ...]
    # (sigma_t = [[r, g, b], ...]: one extinction per channel, a medium that tints what lies behind it)

    # [transfer2d] instead of [transfer]: a 2D transfer function of the value and the gradient
    # magnitude (volkit.TransferFunction2D, rendered with classify = "post2d", the default then)
    # [transfer2d]
    # domain = [0.0, 1.0]            # optional; default: the volume's value range
    # gradient_range = [0.0, 4.0]    # optional; default: 0 to the volume's largest |grad| (value per world unit)
    # [[transfer2d.widgets]]         # widgets (volkit.BoxWidget, volkit.TriangleWidget) ...
    # type = "box"                   #   box: value = [lo, hi], gradient = [lo, hi]
    # value = [0.4, 0.6]             #   triangle: center, half_width, gradient = [lo, hi]
    # gradient = [0.0, 0.5]          #   both: sigma_t, emission (a number or RGB)
    # sigma_t = 3.0
    # emission = [1.0, 0.8, 0.2]
    # ... or table = [[[sigma_t, r, g, b], ...], ...]: n x m nodes over domain x gradient_range

    [camera]                 # no eye and no orbit: an orbit framing the volume's bounds
    eye = [3, 2, 1.5]
    target = [0, 0, 0]
    up = [0, 0, 1]
    fov = 35
    projection = "perspective"

    phase_g = 0.3            # optional Henyey-Greenstein phase function (default isotropic)
    [[lights]]               # optional light sources (the medium needs an albedo, or the scene surfaces)
    type = "point"           # or "directional" (direction, irradiance), "ambient" (radiance),
    position = [2, 0, 2]     #   "spot" (position, direction, intensity, inner_angle, outer_angle) or
    intensity = [4, 4, 4]    #   "projective" (position, target, texture, up, fov, intensity)

    [[surfaces]]             # optional opaque surfaces: "plane" (point, normal), "sphere" (center, radius)
    type = "plane"           #   or "mesh" (vertices, faces), each with a material (volkit.surface)
    point = [0, 0, -1]
    normal = [0, 0, 1]
    material = { type = "lambert", albedo = 0.7 }   # or blinn_phong (albedo, specular, shininess)

    [render]                 # optional defaults for the CLI and lessons
    width = 256
    height = 256
    step = 0.02

A key with the wrong type, an unknown key or a missing required key raises
:class:`volkit.VolkitError` naming the key and what was expected; every key
is either honoured or refused (``[volume.options]`` are the keyword arguments
of :func:`volkit.io.load`, ``[render]`` values are checked here, ``[render]
post`` chooses the post-processing, ``[[lights]]`` need a ``[transfer]
albedo`` or ``[[surfaces]]``).
"""

from __future__ import annotations

import inspect
import sys
from importlib import resources
from pathlib import Path

import numpy as np

import volkit.acquire as acquire
import volkit.classify as _classify
import volkit.light as _light
import volkit.march as _march
import volkit.post as _post
import volkit.reconstruct as _reconstruct
import volkit.surface as _surface
from .._camera import Camera
from .._errors import VolkitError
from .._scene import Scene
from .._transfer import TransferFunction
from .._transfer2d import BoxWidget, TransferFunction2D, TriangleWidget
from .._volume import Volume
from ..io import load

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover
    import tomli as tomllib

__all__ = ["load_scene", "scene_names", "parse_scene", "scene_path"]

_TOP = {"name", "background", "volume", "transfer", "transfer2d", "camera", "render", "description", "lights", "surfaces", "phase_g"}
_VOLUME = {"generator", "shape", "bounds", "params", "file", "spacing", "origin", "options"}
_TRANSFER = {"preset", "domain", "density", "values", "sigma_t", "emission", "albedo"}
_TRANSFER2D = {"domain", "gradient_range", "widgets", "table"}
_WIDGETS = {"box": (BoxWidget, {"value", "gradient", "sigma_t", "emission"}, {"value", "gradient", "sigma_t"}),
            "triangle": (TriangleWidget, {"center", "half_width", "gradient", "sigma_t", "emission"},
                         {"center", "half_width", "gradient", "sigma_t"})}
_CAMERA = {"eye", "target", "up", "fov", "projection", "ortho_height", "orbit"}
_RENDER = {"width", "height", "step", "threshold", "reconstruct", "classify", "march", "post", "seed", "pixel"}


def scene_names() -> list[str]:
    """Names of the scene presets shipped with volkit.

    Returns
    -------
    list of str
    """
    return sorted(p.name[:-5] for p in resources.files(__name__).iterdir() if p.name.endswith(".toml"))


def scene_path(name_or_path) -> Path:
    """The TOML file of a preset name, or ``name_or_path`` itself when it is a file.

    Parameters
    ----------
    name_or_path : str or Path

    Returns
    -------
    Path
    """
    p = Path(name_or_path)
    if p.suffix == ".toml" or p.exists():
        if not p.exists():
            raise VolkitError(f"scene file {str(p)!r} does not exist")
        return p
    names = scene_names()
    if str(name_or_path) not in names:
        raise VolkitError(f"unknown scene {str(name_or_path)!r}: not a file and not a preset; presets: {', '.join(names)}")
    return Path(str(resources.files(__name__).joinpath(f"{name_or_path}.toml")))


def load_scene(name_or_path):
    """Load a :class:`volkit.Scene` from a TOML file or a preset name (see :func:`scene_names`).

    Parameters
    ----------
    name_or_path : str or Path
        A preset name (:func:`scene_names`) or a TOML scene file.

    Returns
    -------
    Scene
    """
    path = scene_path(name_or_path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise VolkitError(f"cannot read scene file {str(path)!r}: {exc.strerror}") from None
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise VolkitError(f"scene file {str(path)!r} is not valid TOML: {exc}") from None
    return parse_scene(doc, base=path.parent, source=str(path))


def _check_keys(table, allowed, where, source):
    if not isinstance(table, dict):
        raise VolkitError(f"{source}: [{where}] must be a table")
    unknown = set(table) - allowed
    if unknown:
        raise VolkitError(f"{source}: unknown key(s) {sorted(unknown)} in [{where}]; allowed: {sorted(allowed)}")


def _num_list(value, key, n, source):
    if not isinstance(value, (list, tuple)) or len(value) != n or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
        raise VolkitError(f"{source}: {key} must be a list of {n} numbers, got {value!r}")
    return [float(v) for v in value]


def _number(value, key, source):
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        raise VolkitError(f"{source}: {key} must be a number, got {value!r}")
    return float(value)


def _integer(value, key, source, minimum=None):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or value != int(value):
        raise VolkitError(f"{source}: {key} must be a whole number, got {value!r}")
    if minimum is not None and value < minimum:
        raise VolkitError(f"{source}: {key} must be >= {minimum}, got {value!r}")
    return int(value)


def _positive(value, key, source, hint=""):
    v = _number(value, key, source)
    if not (0 < v < float("inf")):
        raise VolkitError(f"{source}: {key} must be a positive finite number, got {value!r}" + (f"; {hint}" if hint else ""))
    return v


def _load_options(table, source):
    """``[volume.options]``: keyword arguments of :func:`volkit.io.load`, checked against its signature."""
    options = table.get("options", {})
    if not isinstance(options, dict):
        raise VolkitError(f"{source}: volume.options must be a table of volkit.io.load arguments")
    allowed = set(inspect.signature(load).parameters) - {"path", "return_info", "spacing", "origin"}
    unknown = set(options) - allowed
    if unknown:
        raise VolkitError(f"{source}: unknown key(s) {sorted(unknown)} in [volume.options]; allowed (volkit.io.load "
                          f"arguments): {sorted(allowed)} (spacing and origin go in [volume])")
    return dict(options)


def _volume(table, base, source):
    _check_keys(table, _VOLUME, "volume", source)
    if ("generator" in table) == ("file" in table):
        raise VolkitError(f"{source}: [volume] needs exactly one of 'generator' (a procedural volume) or 'file' (a data file)")
    if "generator" in table:
        params = table.get("params", {})
        if not isinstance(params, dict):
            raise VolkitError(f"{source}: volume.params must be a table of generator arguments, got {params!r}")
        params = dict(params)
        if "shape" in table:
            params["shape"] = tuple(_integer(v, "volume.shape", source, 2) for v in _num_list(table["shape"], "volume.shape", 3, source))
        if "bounds" in table:
            b = table["bounds"]
            if not (isinstance(b, list) and len(b) == 2):
                raise VolkitError(f"{source}: volume.bounds must be [[x0, y0, z0], [x1, y1, z1]]")
            params["bounds"] = tuple(tuple(_num_list(c, "volume.bounds corner", 3, source)) for c in b)
        try:
            return acquire.generate(str(table["generator"]), **params)
        except VolkitError as exc:
            raise VolkitError(f"{source}: [volume] {exc}") from None
        except TypeError as exc:
            raise VolkitError(f"{source}: [volume] bad generator parameters: {exc}") from None
    path = Path(table["file"])
    if not path.is_absolute():
        path = base / path
    kwargs = _load_options(table, source)
    for key in ("spacing", "origin"):
        if key in table:
            kwargs[key] = _num_list(table[key], f"volume.{key}", 3, source)
    try:
        vol = load(path, **kwargs)
    except VolkitError as exc:
        raise VolkitError(f"{source}: [volume] {exc}") from None
    if not isinstance(vol, Volume):
        raise VolkitError(f"{source}: volume.file did not load as a Volume")
    return vol


def _transfer(table, volume, source):
    _check_keys(table, _TRANSFER, "transfer", source)
    domain = table.get("domain")
    if domain is None:
        lo, hi = volume.range
        domain = (lo, hi if hi > lo else lo + 1.0)
    else:
        domain = _num_list(domain, "transfer.domain", 2, source)
    if "preset" in table:
        extra = set(table) & {"values", "sigma_t", "emission"}
        if extra:
            raise VolkitError(f"{source}: [transfer] has both 'preset' and control points {sorted(extra)}; use one")
        density = _number(table.get("density", 1.0), "transfer.density", source)
        albedo = table.get("albedo")
        if albedo is not None and not isinstance(albedo, (int, float)):
            albedo = _num_list(albedo, "transfer.albedo", 3, source)
        try:
            return TransferFunction.preset(str(table["preset"]), domain=domain, density=density, albedo=albedo)
        except VolkitError as exc:
            raise VolkitError(f"{source}: [transfer] {exc}") from None
    missing = {"values", "sigma_t", "emission"} - set(table)
    if missing:
        raise VolkitError(f"{source}: [transfer] needs 'preset' or all of values, sigma_t, emission (missing {sorted(missing)})")
    try:
        tf = TransferFunction.from_points(table["values"], table["sigma_t"], table["emission"], albedo=table.get("albedo"))
        if "density" in table:
            d = _number(table["density"], "transfer.density", source)
            v, s, e = tf.points
            tf = TransferFunction.from_points(v, s * d, e, albedo=table.get("albedo"))
        return tf
    except VolkitError as exc:
        raise VolkitError(f"{source}: [transfer] {exc}") from None


def _widget(table, i, source):
    where = f"transfer2d.widgets[{i}]"
    if not isinstance(table, dict) or table.get("type") not in _WIDGETS:
        raise VolkitError(f"{source}: {where} must be a table with type = one of {sorted(_WIDGETS)}")
    cls, allowed, required = _WIDGETS[table["type"]]
    fields = {k: v for k, v in table.items() if k != "type"}
    _check_keys(fields, allowed, where, source)
    missing = required - set(fields)
    if missing:
        raise VolkitError(f"{source}: {where} ({table['type']}) needs {sorted(missing)}")
    for key in ("value", "gradient"):
        if key in fields:
            fields[key] = _num_list(fields[key], f"{where}.{key}", 2, source)
    for key in ("center", "half_width", "sigma_t"):
        if key in fields:
            fields[key] = _number(fields[key], f"{where}.{key}", source)
    if "emission" in fields and not isinstance(fields["emission"], (int, float)):
        fields["emission"] = _num_list(fields["emission"], f"{where}.emission", 3, source)
    try:
        return cls(**fields)
    except VolkitError as exc:
        raise VolkitError(f"{source}: {where}: {exc}") from None


def _transfer2d(table, volume, source):
    """``[transfer2d]``: a :class:`volkit.TransferFunction2D` from widgets or a table of nodes."""
    _check_keys(table, _TRANSFER2D, "transfer2d", source)
    if ("widgets" in table) == ("table" in table):
        raise VolkitError(f"{source}: [transfer2d] needs exactly one of [[transfer2d.widgets]] or table = [...]")
    lo, hi = volume.range
    domain = _num_list(table["domain"], "transfer2d.domain", 2, source) if "domain" in table else (lo, hi if hi > lo else lo + 1.0)
    if "gradient_range" in table:
        g_range = _num_list(table["gradient_range"], "transfer2d.gradient_range", 2, source)
    else:
        if volume.channels != 1:
            raise VolkitError(f"{source}: [transfer2d] needs a scalar volume, got {volume.channels} channels")
        top = float(np.linalg.norm(_reconstruct.gradient_volume(volume).data, axis=-1).max())
        if not top > 0:
            raise VolkitError(f"{source}: [transfer2d] the volume is constant (|grad| = 0 everywhere): give "
                              "gradient_range = [lo, hi] with lo < hi, or use a 1D [transfer]")
        g_range = (0.0, top)
    try:
        if "table" in table:
            return TransferFunction2D.from_table(table["table"], domain, g_range)
        widgets = table["widgets"]
        if not isinstance(widgets, list):
            raise VolkitError("widgets must be an array of tables ([[transfer2d.widgets]])")
        return TransferFunction2D.from_widgets([_widget(w, i, source) for i, w in enumerate(widgets)], domain, g_range)
    except VolkitError as exc:
        if str(exc).startswith(source):
            raise
        raise VolkitError(f"{source}: [transfer2d] {exc}") from None


_ORBIT = {"distance", "azimuth", "elevation"}


def framing_orbit(volume, fov=40.0, projection="perspective", up=(0.0, 0.0, 1.0), target=None, **kwargs):
    """A camera on an orbit (azimuth 30, elevation 20 degrees) whose view holds the volume's bounding sphere.

    Parameters
    ----------
    volume : Volume
    fov : float
        Vertical field of view in degrees (perspective).
    projection, up, target, **kwargs
        As for :class:`volkit.Camera` (target defaults to the volume's centre).

    Returns
    -------
    Camera
    """
    radius = 0.5 * float(np.linalg.norm(volume.extent))
    target = volume.center if target is None else target
    if projection == "orthographic":
        kwargs.setdefault("ortho_height", 2.2 * radius)
        distance = 3.0 * radius
    else:  # the sphere of radius r fills the view at distance r / sin(fov / 2); 10 % margin
        distance = 1.1 * radius / np.sin(np.radians(float(fov)) / 2.0)
    return Camera.orbit(target=target, distance=distance, azimuth=30.0, elevation=20.0, up=up, fov=fov,
                        projection=projection, **kwargs)


def _camera(table, volume, source):
    _check_keys(table, _CAMERA, "camera", source)
    kwargs = {}
    for key in ("eye", "target", "up"):
        if key in table:
            kwargs[key] = _num_list(table[key], f"camera.{key}", 3, source)
    for key in ("fov", "ortho_height"):
        if key in table:
            kwargs[key] = _number(table[key], f"camera.{key}", source)
    if "projection" in table:
        kwargs["projection"] = str(table["projection"])
    try:
        if "orbit" in table:
            orbit = table["orbit"]
            _check_keys(orbit, _ORBIT, "camera.orbit", source)
            if "eye" in kwargs:
                raise VolkitError("give either camera.eye or [camera.orbit], not both")
            kwargs.setdefault("target", volume.center.tolist())
            return Camera.orbit(**{k: _number(v, f"camera.orbit.{k}", source) for k, v in orbit.items()}, **kwargs)
        if "eye" not in kwargs:  # no eye: frame the volume (a fixed default eye may sit inside a large volume)
            kwargs.setdefault("up", (0.0, 0.0, 1.0))
            return framing_orbit(volume, **kwargs)
        kwargs.setdefault("target", volume.center.tolist())
        return Camera(**kwargs)
    except VolkitError as exc:
        if str(exc).startswith(source):
            raise
        raise VolkitError(f"{source}: [camera] {exc}") from None
    except TypeError as exc:
        raise VolkitError(f"{source}: [camera] {exc}") from None


def _render_options(options, source):
    """``[render]``: every value checked here, so a bad one is refused by its key, not ignored or truncated."""
    _check_keys(options, _RENDER, "render", source)
    out = dict(options)
    for key in ("width", "height"):
        if key in out:
            out[key] = _integer(out[key], f"render.{key}", source, 1)
    if "step" in out:
        out["step"] = _positive(out["step"], "render.step", source, "the sample distance in world units; leave it out "
                                "for half the voxel spacing")
    if "threshold" in out:
        t = _number(out["threshold"], "render.threshold", source)
        if not 0.0 <= t < 1.0:
            raise VolkitError(f"{source}: render.threshold must be in [0, 1) (0 disables early termination), got {t!r}")
        out["threshold"] = t
    if "seed" in out:
        out["seed"] = _integer(out["seed"], "render.seed", source, 0)
    if "pixel" in out:
        out["pixel"] = tuple(_integer(v, "render.pixel", source, 0) for v in _num_list(out["pixel"], "render.pixel", 2, source))
    lookups = {"reconstruct": _reconstruct.get_filter, "classify": _classify.get_classifier, "post": _post.get_post,
               "march": lambda name: name == "auto" or _march.get_marcher(name)}
    for key, lookup in lookups.items():
        if key in out:
            if not isinstance(out[key], str):
                raise VolkitError(f"{source}: render.{key} must be a name (a string), got {out[key]!r}")
            try:
                lookup(out[key])
            except VolkitError as exc:
                raise VolkitError(f"{source}: render.{key}: {exc}") from None
    return out


def parse_scene(doc: dict, base=Path("."), source: str = "<scene>"):
    """Build a :class:`volkit.Scene` from a parsed TOML document.

    Parameters
    ----------
    doc : dict
        The parsed TOML document.
    base : Path
        Folder that relative data-file paths start from.
    source : str
        Where the document came from, for error messages.

    Returns
    -------
    Scene
    """
    _check_keys(doc, _TOP, "top level", source)
    for key in ("volume", "camera"):
        if key not in doc:
            raise VolkitError(f"{source}: missing table [{key}]")
    if ("transfer" in doc) == ("transfer2d" in doc):
        raise VolkitError(f"{source}: a scene needs exactly one of [transfer] (value -> optics) or [transfer2d] "
                          "(value x gradient magnitude -> optics)" + (", not both" if "transfer" in doc else ""))
    volume = _volume(doc["volume"], base, source)
    if "transfer" in doc:
        transfer = _transfer(doc["transfer"], volume, source)
    else:
        transfer = _transfer2d(doc["transfer2d"], volume, source)
    camera = _camera(doc["camera"], volume, source)
    options = _render_options(doc.get("render", {}), source)
    if "transfer2d" in doc:  # a 2D function is classified by post2d (volkit.classify.check_transfer)
        if options.setdefault("classify", "post2d") != "post2d":
            raise VolkitError(f"{source}: render.classify = {options['classify']!r} reads the value alone; a "
                              "[transfer2d] scene is rendered with classify = \"post2d\" (leave it out)")
    bg = doc.get("background", [0.0, 0.0, 0.0])
    bg = _num_list(bg, "background", 3, source)
    lights_doc = doc.get("lights", [])
    if not isinstance(lights_doc, list):
        raise VolkitError(f"{source}: lights must be an array of tables ([[lights]])")
    lights = []
    for i, table in enumerate(lights_doc):
        if not isinstance(table, dict):
            raise VolkitError(f"{source}: lights[{i}] must be a table")
        try:
            lights.append(_light.parse_light(table, where=f"lights[{i}]"))
        except VolkitError as exc:
            raise VolkitError(f"{source}: {exc}") from None
    surfaces_doc = doc.get("surfaces", [])
    if not isinstance(surfaces_doc, list):
        raise VolkitError(f"{source}: surfaces must be an array of tables ([[surfaces]])")
    surfaces = []
    for i, table in enumerate(surfaces_doc):
        try:
            surfaces.append(_surface.parse_surface(table, where=f"surfaces[{i}]"))
        except VolkitError as exc:
            raise VolkitError(f"{source}: {exc}") from None
    if lights and not transfer.scatters and not surfaces:
        raise VolkitError(f"{source}: [[lights]] light a scattering medium or [[surfaces]], and [transfer] has no "
                          "albedo and there are no surfaces, so the lights would be ignored; add albedo = 0.8 (a number "
                          "or RGB) to [transfer], or remove the lights")
    phase = None
    if "phase_g" in doc:
        try:
            phase = _light.henyey_greenstein(_number(doc["phase_g"], "phase_g", source))
        except VolkitError as exc:
            raise VolkitError(f"{source}: phase_g: {exc}") from None
    try:
        return Scene(volume, transfer, camera, background=tuple(bg), name=str(doc.get("name", Path(source).stem)),
                     options=options, lights=tuple(lights), phase=phase, surfaces=tuple(surfaces))
    except VolkitError as exc:
        raise VolkitError(f"{source}: {exc}") from None
