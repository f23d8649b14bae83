"""volkit: an interactive course toolkit for volume rendering.

The pipeline of the lecture, one swappable stage per module:

* :mod:`volkit.acquire` -- where volumes come from (procedural, simulated scanners)
* :mod:`volkit.reconstruct` -- nearest, trilinear, Catmull-Rom, gradients
* :mod:`volkit.classify` -- pre- and post-classification with a :class:`TransferFunction`
* :mod:`volkit.march` -- front-to-back ray marching and its variants
* :mod:`volkit.post` -- exposure, tone mapping, sRGB

:func:`render` runs the stages over an image, :func:`trace` over one ray.
"""

from . import acquire, classify, march, post, reconstruct
from ._camera import Camera
from ._errors import VolkitError
from ._render import Image, RayRecord, Scene, render, trace, trace_pixel
from ._transfer import PRESETS as TRANSFER_PRESETS
from ._transfer import TransferFunction
from ._volume import Volume
from .scenes import load_scene, scene_names

__version__ = "0.1.0"

__all__ = [
    "Volume",
    "TransferFunction",
    "TRANSFER_PRESETS",
    "Camera",
    "Scene",
    "Image",
    "RayRecord",
    "render",
    "trace",
    "trace_pixel",
    "load_scene",
    "scene_names",
    "VolkitError",
    "acquire",
    "reconstruct",
    "classify",
    "march",
    "post",
]
