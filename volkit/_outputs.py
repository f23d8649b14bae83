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

__all__ = ["save_image", "write_trace"]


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
    path = Path(path)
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
                np.savez(f, radiance=image.radiance, transmittance=image.transmittance, samples=image.samples, depth=image.depth)
    else:
        raise VolkitError(f"output {str(path)!r}: unknown format {suffix or '(none)'}; use .png, .npy or .npz")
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
    x, y = pixel
    h, w = image.radiance.shape[:2]
    if not (0 <= x < w and 0 <= y < h):
        raise VolkitError(f"--pixel {x},{y} is outside the {w}x{h} image")
    record = trace_pixel(scene, x, y, w, h, **stages)
    out = Path(out)
    if out.suffix.lower() not in (".png", ".pdf", ".svg"):
        raise VolkitError(f"trace output {str(out)!r} must end in .png, .pdf or .svg")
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
