"""The ``volkit`` command line.

Sub-commands: ``render``, ``trace``, ``slices``, ``demo``, ``scenes``; other parts of
volkit register theirs (``explore``, ``lesson``, ``grade``, ``release``, ...)
through a ``register(subparsers)`` function in the modules listed in
``_PLUGINS``. Errors print one line and exit with status 2.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import warnings

import numpy as np

from . import demo, load_scene, registry, render, scene_names, trace_pixel
from ._dispatch import BACKENDS
from ._errors import VolkitError
from ._messages import one_line, show_warning
from ._io_util import atomic_path
from .acquire.ct import WINDOWS
from ._outputs import FIGURE_FORMATS, check_output, check_pixel, save_image, write_trace

__all__ = ["main", "build_parser", "parse_size", "parse_pixel", "save_image", "write_trace"]

_PLUGINS = ["volkit.gpu.cli", "volkit.course.cli", "volkit.course.site", "volkit.stability"]

#: ``--march`` of ``render``, ``trace`` and ``explore``: the registry's marchers a name alone builds, and ``auto``
MARCH_CHOICES = ("auto",) + registry.selectable("march", gpu=True)


def parse_size(text: str):
    """The ``--size`` argument: ``WxH`` as two positive integers.

    Parameters
    ----------
    text : str
        ``WxH``, e.g. ``256x256``.

    Returns
    -------
    (int, int)
    """
    try:
        w, h = text.lower().split("x")
        w, h = int(w), int(h)
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 256x256, got {text!r}") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size must be positive, got {text!r}")
    return w, h


def parse_pixel(text: str):
    """The ``--pixel`` argument: ``X,Y`` as two integers.

    Parameters
    ----------
    text : str
        ``X,Y``: column and row from the top.

    Returns
    -------
    (int, int)
    """
    try:
        x, y = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"pixel must look like X,Y (column,row), got {text!r}") from None
    return x, y


def parse_plane(text: str):
    """``NX,NY,NZ,OFFSET`` -> a clipping plane ``((nx, ny, nz), offset)`` (keeps ``n . x >= offset``).

    Parameters
    ----------
    text : str

    Returns
    -------
    tuple
    """
    try:
        nx, ny, nz, c = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"a clipping plane looks like NX,NY,NZ,OFFSET (keeps n . x >= offset), "
                                         f"got {text!r}") from None
    return (nx, ny, nz), c


def _stage_args(p, backend=True):
    p.add_argument("--step", type=float, default=None, help="sample distance in world units (default: scene's, else half a voxel)")
    p.add_argument("--reconstruct", default=None, choices=registry.names("reconstruct"), help="reconstruction filter")
    p.add_argument("--classify", default=None, choices=registry.names("classify"), help="pre- or post-classification")
    p.add_argument("--march", default=None, choices=MARCH_CHOICES,
                   help="integrator (default auto: closed form for a homogeneous volume, else front_to_back; "
                        "adaptive and stored_steps with the scene's default parameters)")
    p.add_argument("--threshold", type=float, default=None, help="early-termination threshold on T (0 = off, default 1e-3)")
    p.add_argument("--seed", type=int, default=None, help="jitter the sample grid per pixel with this seed")
    p.add_argument("--shading", default=None, choices=registry.names("shading"),
                   help="gradient shading of the samples instead of shadow rays (volkit.shade)")
    p.add_argument("--clip", default=None, action="append", type=parse_plane, metavar="NX,NY,NZ,OFFSET",
                   help="clipping plane keeping n . x >= offset (repeat for more; volkit.clip)")
    if backend:
        p.add_argument("--backend", default="cpu", choices=BACKENDS, help="numpy reference or moderngl shader")


def _stage_kwargs(args, scene):
    opts = dict(scene.options)
    kw = {}
    for key in ("step", "reconstruct", "classify", "march", "threshold", "seed", "shading", "clip"):
        val = getattr(args, key, None)
        if val is None:
            val = opts.get(key)
        if val is not None:
            kw[key] = val
    march = kw.get("march")
    if isinstance(march, str) and march != "auto" and registry.entry("march", march).factory:
        kw["march"] = registry.build("march", march, scene, kw.get("classify", "post"))  # the scene's defaults
    return kw


def _size(args, scene, default=(256, 256)):
    if getattr(args, "size", None):
        return args.size
    return int(scene.options.get("width", default[0])), int(scene.options.get("height", default[1]))


def cmd_render(args):
    """``volkit render``: render a scene and write the image files.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line of ``volkit render`` (:func:`build_parser`).

    Returns
    -------
    int
        The exit status, 0 (errors raise :class:`volkit.VolkitError`, which :func:`main` prints).
    """
    check_output(args.out)  # before the render: a wrong name must not cost a render
    scene = load_scene(args.scene)
    w, h = _size(args, scene)
    kw = _stage_kwargs(args, scene)
    if args.tolerance is not None:  # the planner chooses these; a scene file's own step gives way to it
        given = [f"--{k}" for k in ("step", "march", "threshold") if getattr(args, k, None) is not None]
        if given:
            raise VolkitError(f"--tolerance lets the planner choose the step, marcher and threshold; drop {', '.join(given)}")
        for k in ("step", "march", "threshold"):
            kw.pop(k, None)
        kw.update(tolerance=args.tolerance, metric=args.metric, units=args.units, scattering=args.scattering)
    elif args.scattering != "auto":
        raise VolkitError("--scattering chooses the planner's model; it needs --tolerance")
    image = render(scene, w, h, backend=args.backend, progress=True if not args.quiet else False, **kw)
    if args.tolerance is not None:
        print(image.info["plan"].table())
    for p in save_image(image, args.out):
        print(f"wrote {p}  ({w}x{h}, {image.info.get('samples', 0):,} samples, {image.info.get('seconds', 0):.2f} s, {args.backend})")
    return 0


def cmd_trace(args):
    """``volkit trace``: render a scene and write one pixel's ray record (samples, figure).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line of ``volkit trace`` (:func:`build_parser`).

    Returns
    -------
    int
        The exit status, 0 (errors raise :class:`volkit.VolkitError`, which :func:`main` prints).
    """
    check_output(args.out, FIGURE_FORMATS, "trace output")
    scene = load_scene(args.scene)
    w, h = _size(args, scene)
    kw = _stage_kwargs(args, scene)
    pixel = args.pixel or tuple(scene.options.get("pixel", (w // 2, h // 2)))
    check_pixel(pixel, w, h)  # before the render
    trace_kw = {k: v for k, v in kw.items()}
    image = render(scene, w, h, progress=not args.quiet, **kw)
    record, paths = write_trace(scene, image, pixel, args.out, trace_kw)
    for p in paths:
        print(f"wrote {p}")
    print(f"pixel {pixel}: {len(record)} samples, L = {np.array2string(record.L, precision=6)}, T = {record.T:.6f}")
    return 0


def cmd_demo(args):
    """Default lecture demo; the GPU module replaces the render with its shader when a context is available.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line of ``volkit demo`` (:func:`build_parser`).

    Returns
    -------
    int
        The exit status, 0 (errors raise :class:`volkit.VolkitError`, which :func:`main` prints).
    """
    for p in demo.run(args.out, scene=args.scene, size=args.size, backend=args.backend):
        print(f"wrote {p}")
    return 0


def cmd_scenes(args):
    """``volkit scenes``: list the preset scenes with their volume shape and transfer function.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line of ``volkit scenes`` (:func:`build_parser`).

    Returns
    -------
    int
        The exit status, 0 (errors raise :class:`volkit.VolkitError`, which :func:`main` prints).
    """
    for name in scene_names():
        s = load_scene(name)
        print(f"{name:16s} {s.volume.shape}  transfer={s.transfer.name}")
    return 0


def cmd_slices(args):
    """``volkit slices``: the axial, coronal and sagittal views of a scene's volume, a pixel's marched ray drawn on them.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line of ``volkit slices`` (:func:`build_parser`).

    Returns
    -------
    int
        The exit status, 0 (errors raise :class:`volkit.VolkitError`, which :func:`main` prints).
    """
    from . import slices

    out = check_output(args.out, FIGURE_FORMATS, "slices output")  # before the scene is built
    views = tuple(slices.VIEWS) if args.axis == "all" else (args.axis,)
    where = args.index if args.index is not None else args.position
    if where is not None and args.axis == "all":
        raise VolkitError("--index and --position place one plane: name its view with --axis axial|coronal|sagittal")
    if args.preset is not None and (args.window is not None or args.level is not None):
        raise VolkitError("--preset sets the window and level; drop --window/--level, or the preset")
    if (args.window is None) != (args.level is None):
        raise VolkitError("give both --window and --level (data units), or --preset NAME, or neither (the slices' range)")
    window, level = (args.window, args.level) if args.preset is None else slices.preset_window(args.preset, args.units)
    if window is not None:
        slices.window_level(0.0, window, level)  # a bad window fails before the scene is built
    scene = load_scene(args.scene)
    record = None
    reconstruct = args.reconstruct or scene.options.get("reconstruct", "trilinear")
    if not args.no_ray:
        w, h = _size(args, scene)
        pixel = args.pixel or (tuple(scene.options.get("pixel", (w // 2, h // 2))) if args.size is None else (w // 2, h // 2))
        check_pixel(pixel, w, h)
        record = trace_pixel(scene, *pixel, w, h, reconstruct=reconstruct)
    fig = slices.plot_slices(scene, ray=record, window=window, level=level, views=views,
                             positions=None if where is None else {args.axis: where}, reconstruct=reconstruct,
                             convention=args.convention, units={"hu": "HU", "mu": "1/cm"}[args.units] if args.preset else "data units")
    import matplotlib.pyplot as plt

    try:
        with atomic_path(out) as tmp:
            fig.savefig(tmp, dpi=110, format=out.suffix[1:])
    finally:
        plt.close(fig)
    titles = "; ".join(ax.get_title() for ax in fig.axes[:len(views)])
    ray = "" if record is None else f", ray of pixel {pixel}: {len(record)} samples"
    print(f"wrote {out}  ({titles}{ray})")
    return 0


def build_parser():
    """The ``volkit`` argument parser.

    Returns
    -------
    argparse.ArgumentParser
        With the sub-commands of this module and of the plugins in ``_PLUGINS``.
    """
    parser = argparse.ArgumentParser(prog="volkit", description="volkit: an interactive course toolkit for volume rendering")
    parser.add_argument("--version", action="version", version="volkit 0.1.0")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("render", help="render a scene to PNG / .npy / .npz", description="Render SCENE (a TOML file or preset name).")
    p.add_argument("scene", help="TOML scene file or preset name (see `volkit scenes`)")
    p.add_argument("--size", type=parse_size, default=None, help="WxH, e.g. 256x256 (default: the scene's)")
    p.add_argument("--out", required=True, help="output file: .png (display), .npy (linear radiance) or .npz (all buffers)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _stage_args(p)
    p.add_argument("--tolerance", type=float, default=None,
                   help="plan the cheapest render whose error stays under this (prints the planner's table)")
    p.add_argument("--metric", default="rmse", choices=("rmse", "max"), help="the planner's error measure")
    p.add_argument("--units", default="linear", choices=("linear", "display"), help="the planner's error units")
    p.add_argument("--scattering", default="auto", choices=("auto", "single", "multiple"),
                   help="the planner's model of a lit scene: auto path traces where multiple scattering exceeds "
                        "half the tolerance; single plans the lit marcher's single scattering")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("trace", help="per-sample record of one pixel's ray: figure + CSV + JSON",
                       description="Render SCENE on the CPU, trace one pixel's ray and plot sigma_t, T, contributions and L.")
    p.add_argument("scene", help="TOML scene file or preset name (see `volkit scenes`)")
    p.add_argument("--pixel", type=parse_pixel, default=None, help="X,Y column and row from the top (default: scene's or centre)")
    p.add_argument("--size", type=parse_size, default=None, help="WxH of the render the pixel belongs to (default: the scene's)")
    p.add_argument("--out", required=True, help="figure path (.png/.pdf/.svg); .csv and .json are written beside it")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    _stage_args(p, backend=False)
    p.set_defaults(func=cmd_trace)

    p = sub.add_parser("slices", help="axial, coronal and sagittal slices with window/level and a pixel's ray",
                       description="Draw the axial (z), coronal (y) and sagittal (x) planes of SCENE's volume "
                                   "(radiological convention: world x towards the patient's left, y posterior, "
                                   "z superior) under a display window, with the marched ray of one pixel and its "
                                   "samples drawn on each, into a figure.")
    p.add_argument("scene", help="TOML scene file or preset name (see `volkit scenes`)")
    p.add_argument("--axis", default="all", choices=("all", "axial", "coronal", "sagittal"),
                   help="the view to draw (default all three)")
    place = p.add_mutually_exclusive_group()
    place.add_argument("--index", type=int, default=None, help="node index of the plane along --axis's normal "
                       "(the exact array slice; default the node nearest the ray's middle, else the centre)")
    place.add_argument("--position", type=float, default=None,
                       help="world coordinate of the plane along --axis's normal (reconstructed there)")
    p.add_argument("--window", type=float, default=None, help="window width in data units (with --level)")
    p.add_argument("--level", type=float, default=None, help="window centre in data units (with --window)")
    p.add_argument("--preset", default=None, choices=sorted(WINDOWS),
                   help="a CT window preset in Hounsfield units (soft_tissue W400/L40, bone W1800/L400, lung W1500/L-600, ...)")
    p.add_argument("--units", default="hu", choices=("hu", "mu"),
                   help="units of the volume for --preset: hu (Hounsfield) or mu (attenuation in 1/cm, the ct_head scene)")
    p.add_argument("--convention", default="radiological", choices=("radiological", "neurological"),
                   help="radiological: the patient's right on the screen's left (default)")
    p.add_argument("--reconstruct", default=None, choices=registry.names("reconstruct"),
                   help="filter between nodes and of the traced ray (default: the scene's, else trilinear)")
    p.add_argument("--pixel", type=parse_pixel, default=None, help="X,Y of the traced pixel (default: scene's or centre)")
    p.add_argument("--size", type=parse_size, default=None, help="WxH of the render the pixel belongs to (default: the scene's)")
    p.add_argument("--no-ray", action="store_true", help="draw no ray")
    p.add_argument("--out", required=True, help="figure path (.png, .pdf or .svg)")
    p.set_defaults(func=cmd_slices)

    p = sub.add_parser("demo", help="the default lecture demo (render + per-ray figure) into a folder",
                       description="Render the lecture demo scene (on the GPU when an OpenGL context can be made) and "
                                   "write the image and one pixel's per-sample ray figure (sigma_t, T, contributions, L) "
                                   "into --out.")
    p.add_argument("--out", default="out", help="output folder (default out/)")
    p.add_argument("--scene", default="blobs", help="scene preset or TOML file (default blobs; see `volkit scenes`)")
    p.add_argument("--size", type=parse_size, default=None, help="WxH of the render (default: the demo's)")
    p.add_argument("--backend", default="auto", choices=("auto",) + BACKENDS, help="auto: GPU if an OpenGL context can be made")
    p.set_defaults(func=cmd_demo)

    p = sub.add_parser("scenes", help="list the scene presets",
                       description="List the scene presets that render, trace, demo and explore take by name: each "
                                   "with its volume's shape and transfer function.")
    p.set_defaults(func=cmd_scenes)

    for mod in _PLUGINS:
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as exc:
            if exc.name and (exc.name == mod or mod.startswith(exc.name + ".")):
                continue
            raise
        m.register(sub)
    return parser


def main(argv=None) -> int:
    """Run the ``volkit`` command line.

    Parameters
    ----------
    argv : list of str, optional (default ``sys.argv[1:]``)

    Returns
    -------
    int
        The exit status: 0, 2 for an error (one line on stderr), 130 when interrupted.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 0
    with warnings.catch_warnings():
        warnings.showwarning = show_warning  # one line each, no source line
        try:
            return int(args.func(args) or 0)
        except (VolkitError, OSError, MemoryError) as exc:
            print(f"volkit: error: {one_line(exc)}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("volkit: interrupted", file=sys.stderr)
            return 130
        except Exception as exc:  # an error no check anticipated: still one line (VOLKIT_TRACEBACK=1 shows it whole)
            if os.environ.get("VOLKIT_TRACEBACK"):
                raise
            print(f"volkit: error: {type(exc).__name__}: {one_line(exc)} (an unexpected error; VOLKIT_TRACEBACK=1 "
                  "shows the traceback)", file=sys.stderr)
            return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
