"""Writing what the applications produce: images (PNG / .npy / .npz) and per-ray traces (figure, CSV, JSON).

Shared by the command line (:mod:`volkit.cli`) and the demo (:mod:`volkit.demo`); every file is written atomically.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ._dispatch import trace_pixel
from ._errors import VolkitError
from ._io_util import atomic_path, atomic_write_text
from .figures import ray_figure

__all__ = ["save_image", "write_trace", "check_output", "check_pixel", "IMAGE_FORMATS", "FIGURE_FORMATS"]

IMAGE_FORMATS = (".png", ".npy", ".npz")
FIGURE_FORMATS = (".png", ".pdf", ".svg")


def check_output(path, formats=IMAGE_FORMATS, what: str = "output") -> Path:
    """Refuse an output path whose format is not one of ``formats`` (called before rendering).

    Parameters
    ----------
    path : str or Path
    formats : suffixes accepted (default :data:`IMAGE_FORMATS`, what :func:`save_image` writes;
        :data:`FIGURE_FORMATS` for a figure)
    what : how the message names the path

    Returns
    -------
    Path
    """
    path = Path(path)
    if path.suffix.lower() not in formats:
        raise VolkitError(f"{what} {str(path)!r}: unknown format {path.suffix or '(none)'}; use "
                          f"{', '.join(formats[:-1])} or {formats[-1]}")
    return path


def check_pixel(pixel, width: int, height: int):
    """Refuse a pixel outside a ``width`` x ``height`` image (called before rendering).

    Parameters
    ----------
    pixel : (x, y)
    width, height : int

    Returns
    -------
    (int, int)
    """
    x, y = pixel
    if not (0 <= x < width and 0 <= y < height):
        raise VolkitError(f"--pixel {x},{y} is outside the {width}x{height} image")
    return x, y


def save_image(image, path) -> list[Path]:
    """Write an image: ``.png`` (post-processed), ``.npy`` (linear radiance), ``.npz`` (all buffers). Atomic.

    Parameters
    ----------
    image : Image
    path : str or Path

    Returns
    -------
    list of Path
        The files written.
    """
    path = check_output(path)
    suffix = path.suffix.lower()
    if suffix == ".png":
        import matplotlib.image as mpimg

        with atomic_path(path) as tmp:
            mpimg.imsave(tmp, image.to_uint8(), format="png")
    elif suffix == ".npy":
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                np.save(f, image.radiance)
    elif suffix == ".npz":
        with atomic_path(path) as tmp:
            with open(tmp, "wb") as f:
                extra = {} if image.value is None else {"value": image.value}  # a projection's data values
                np.savez(f, radiance=image.radiance, transmittance=image.transmittance, samples=image.samples, depth=image.depth,
                         **extra)
    return [path]


def write_trace(scene, image, pixel, out, stages, label="render", pixel_value=None):
    """Trace ``pixel``, write the per-ray figure to ``out`` plus ``.csv`` and ``.json`` beside it.

    Parameters
    ----------
    scene : Scene
    image : Image
        The render the pixel belongs to.
    pixel : (x, y)
    out : str or Path
        The figure (.png, .pdf or .svg).
    stages : dict
        Stage keyword arguments of the trace.
    label : str
    pixel_value : (3,), optional
        The pixel's radiance to show (default the image's).

    Returns
    -------
    record : RayRecord
    paths : list of Path
    """
    h, w = image.radiance.shape[:2]
    x, y = check_pixel(pixel, w, h)
    out = check_output(out, FIGURE_FORMATS, "trace output")
    record = trace_pixel(scene, x, y, w, h, **stages)
    fig = ray_figure(image, record, (x, y), title=scene.name, label=label, pixel_value=pixel_value)
    with atomic_path(out) as tmp:
        fig.savefig(tmp, dpi=110, format=out.suffix[1:])
    import matplotlib.pyplot as plt

    plt.close(fig)
    csv, js = out.with_suffix(".csv"), out.with_suffix(".json")
    atomic_write_text(csv, record.to_csv())
    data = record.to_json()
    data["pixel"] = [x, y]
    data["pixel_radiance"] = np.asarray(image.radiance[y, x] if pixel_value is None else pixel_value).tolist()
    atomic_write_text(js, json.dumps(data, indent=1))
    return record, [out, csv, js]
