"""``volkit explore``: the interactive explorer on the command line (registered by :mod:`volkit.cli`)."""

from __future__ import annotations

import sys

from .. import load_scene
from .._errors import VolkitError
from .._io_util import atomic_path
from .._outputs import check_pixel
from .._render import resolve_march
from ..cli import MARCH_CHOICES, parse_pixel, parse_size
from ._context import get_context
from .explore import CLASSIFIERS, FILTERS, Explorer

__all__ = ["register", "cmd_explore"]


def cmd_explore(args):
    """``volkit explore``: open the explorer (or save a snapshot with ``--save``).

    Parameters
    ----------
    args : argparse.Namespace

    Returns
    -------
    int
        The exit status.
    """
    import matplotlib

    if args.save:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if args.save and not str(args.save).lower().endswith((".png", ".pdf", ".svg")):
        raise VolkitError(f"--save {args.save!r} must end in .png, .pdf or .svg")
    get_context()  # a clear GPUError before any window opens
    scene = load_scene(args.scene)
    w, h = args.size or (384, 384)
    if args.sample is not None and not args.pixel:
        raise VolkitError("--sample needs --pixel X,Y (the pixel whose ray's samples it counts)")
    if args.pixel:
        check_pixel(args.pixel, w, h)  # before the first render
    step = args.step if args.step is not None else scene.options.get("step")
    reconstruct = args.reconstruct or scene.options.get("reconstruct", "trilinear")
    classify = args.classify or scene.options.get("classify", "post")
    ex = Explorer(scene, w, h, step=step, reconstruct=reconstruct, classify=classify, hardware_filter=args.hardware_filter,
                  seed=args.seed, threshold=1e-3 if args.threshold is None else args.threshold,
                  march=resolve_march(scene, args.march, reconstruct, classify))
    if args.pixel:
        ex.select_pixel(*args.pixel)
        if args.sample is not None:
            n = len(ex.record)
            if not 0 <= args.sample < n:
                ex.close()
                where = f"the samples 0..{n - 1}" if n else "the samples (none: the ray misses the volume)"
                raise VolkitError(f"--sample {args.sample} is outside {where} of pixel {args.pixel[0]},{args.pixel[1]}'s "
                                  "ray (they count from 0)")
            ex.set_sample(args.sample)
    if args.save:
        with atomic_path(args.save) as tmp:
            ex.fig.savefig(tmp, dpi=100, format=str(args.save).rsplit(".", 1)[-1])
        print(f"wrote {args.save}")
        return 0
    if matplotlib.get_backend().lower() in ("agg", "pdf", "svg", "ps", "cairo", "template"):
        print("volkit explore: no interactive matplotlib backend (is DISPLAY set?); use --save FILE.png for a snapshot",
              file=sys.stderr)
        return 2
    plt.show()
    return 0


def register(subparsers):
    """Add the ``explore`` sub-command to the ``volkit`` parser.

    Parameters
    ----------
    subparsers : the ``add_subparsers()`` object of :func:`volkit.cli.build_parser`

    Returns
    -------
    argparse.ArgumentParser
        The ``explore`` sub-command.
    """
    p = subparsers.add_parser(
        "explore", help="interactive explorer: GPU render, click a pixel to see its ray sample by sample",
        description="Open a matplotlib window with the GPU render of SCENE; click a pixel for its per-sample plots, "
                    "step through the march with the arrow keys, change step, filter, classification and preset.")
    p.add_argument("scene", help="TOML scene file or preset name (see `volkit scenes`)")
    p.add_argument("--size", type=parse_size, default=None, help="WxH (default 384x384)")
    p.add_argument("--step", type=float, default=None, help="sample distance in world units (default half a voxel)")
    p.add_argument("--reconstruct", default=None, choices=FILTERS, help="reconstruction filter to start with (default: the scene's, else trilinear)")
    p.add_argument("--classify", default=None, choices=CLASSIFIERS, help="pre- or post-classification to start with (default: the scene's, else post)")
    p.add_argument("--march", default="front_to_back", choices=MARCH_CHOICES,
                   help="the marcher to start with, the same choices as `volkit render --march` (default front_to_back; "
                        "auto as in render)")
    p.add_argument("--threshold", type=float, default=None, help="early-termination threshold (default 1e-3)")
    p.add_argument("--seed", type=int, default=None, help="jitter seed (shared by render and traces)")
    p.add_argument("--hardware-filter", action="store_true", help="start with the texture unit's filtering instead of the exact manual one")
    p.add_argument("--pixel", type=parse_pixel, default=None, help="X,Y: select this pixel at start")
    p.add_argument("--sample", type=int, default=None, metavar="I", help="with --pixel: highlight sample I of that ray, counting from 0 as the screen does "
                        "('sample I of 0..N-1')")
    p.add_argument("--save", default=None, help="write a snapshot of the window to this file (.png/.pdf/.svg) and exit")
    p.set_defaults(func=cmd_explore)
    return p
