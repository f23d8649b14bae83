"""The default lecture demo (``volkit demo`` / ``make demo``).

Renders the default scene, traces one pixel's ray and writes the signature
figure: the render beside the per-sample plots of that ray. The render comes
from the GPU fragment shader when an OpenGL context can be created
(``backend="auto"``), otherwise from the numpy reference, with a note saying so.
"""

from __future__ import annotations

import sys
from pathlib import Path

from . import load_scene, render
from ._outputs import save_image, write_trace

__all__ = ["run", "gpu_status"]


def gpu_status():
    """``(available, reason)`` for the GPU renderer.

    Returns
    -------
    available : bool
    reason : str
    """
    try:
        from . import gpu
    except ImportError as exc:  # the GPU module itself is missing
        return False, f"volkit.gpu not importable: {exc}"
    return gpu.available()


def run(out="out", scene="blobs", size=None, backend="auto"):
    """Render ``scene``, trace one pixel's ray and write the render and the per-ray figure into ``out``.

    Parameters
    ----------
    out : folder
    scene : preset name or TOML path
    size : (width, height), optional
    backend : "auto", "cpu" or "gpu"

    Returns
    -------
    list of Path
        The files written.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    sc = load_scene(scene)
    w, h = size or (int(sc.options.get("width", 256)), int(sc.options.get("height", 256)))
    x, y = sc.options.get("pixel", (w // 2, h // 2))
    x, y = min(int(x), w - 1), min(int(y), h - 1)
    use_gpu = backend == "gpu"
    if backend == "auto":
        use_gpu, reason = gpu_status()
        if not use_gpu:
            print(f"note: GPU renderer unavailable ({reason}); showing the CPU reference render", file=sys.stderr)
    image = render(sc, w, h, backend="gpu" if use_gpu else "cpu", progress=True)
    label = "GPU fragment shader" if use_gpu else "CPU reference"
    paths = save_image(image, out / "demo_render.png")
    traced = sc
    if use_gpu:  # trace what the shader computes: the transfer function as its 256-texel lookup table
        from .gpu import cpu_twin

        traced = cpu_twin(sc)
    record, more = write_trace(traced, image, (x, y), out / "demo_ray.png", {}, label=label)
    paths += more
    print(f"pixel ({x}, {y}): {label} = {image.radiance[y, x].round(6).tolist()}, traced L = {record.L.round(6).tolist()}",
          file=sys.stderr)
    return paths
