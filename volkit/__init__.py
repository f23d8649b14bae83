"""volkit: an interactive course toolkit for volume rendering.

The pipeline of the lecture, one swappable stage per module:

* :mod:`volkit.acquire` -- where volumes come from (procedural, CT, MRI, microscopy, simulation)
* :mod:`volkit.io` -- :func:`load` and :func:`save` for NIfTI, DICOM, NRRD, VTK, raw, npy/npz
* :mod:`volkit.grids` -- curvilinear grids, tetrahedral meshes, point clouds, resampling, pyvista
* :mod:`volkit.filters` -- denoising, window/level, cleaning, resampling, cropping
* :mod:`volkit.reconstruct` -- nearest, trilinear, Catmull-Rom, gradients
* :mod:`volkit.classify` -- pre- and post-classification with a :class:`TransferFunction`, and with a
  :class:`TransferFunction2D` of value and gradient magnitude (``classify="post2d"``)
* :mod:`volkit.preintegrate` -- pre-integrated classification (a table of whole ray segments)
* :mod:`volkit.labels` -- label (segmentation) volumes with smooth boundaries (``classify="labels"``)
* :mod:`volkit.slices` -- axial, coronal and sagittal slice views, window/level, the marched ray on them
* :mod:`volkit.march` -- front-to-back ray marching and its variants
* :mod:`volkit.light` -- lights (point, directional, spot, projective), shadow rays, phase functions
* :mod:`volkit.surface` -- opaque surfaces in the medium (planes, spheres, meshes; Lambert, Blinn-Phong)
* :mod:`volkit.montecarlo` -- delta tracking, ratio tracking, volumetric path tracing
* :mod:`volkit.accel` -- 3D DDA, empty-space skipping, adaptive marching
* :mod:`volkit.iso` -- isosurfaces: marching cubes, ray casting
* :mod:`volkit.iso_medium` -- a ray-cast isosurface inside the medium, lit by the scene's lights
* :mod:`volkit.physical` -- physical mapping: soot optics, blackbody emission
* :mod:`volkit.post` -- exposure, tone mapping, sRGB
* :mod:`volkit.gpu` -- the moderngl fragment-shader twin of the renderer
* :mod:`volkit.registry` -- the one table of stage names

:func:`render` runs the stages over an image (on the CPU or the GPU), :func:`trace` over one ray;
:func:`plan` chooses the cheapest stages that meet an error tolerance (``render(..., tolerance=1e-3)``).
``volkit.accel``, ``volkit.montecarlo``, ``volkit.iso``, ``volkit.gpu``, ``volkit.physical``,
``volkit.splat`` and ``volkit.multi`` are imported on first access, so ``import volkit`` never
loads the GPU engine or optional extras.
"""

import importlib

from . import acquire, classify, filters, grids, io, light, march, post, reconstruct, registry, surface
from ._camera import Camera
from ._dispatch import render, trace, trace_pixel
from ._plan import Plan, plan
from ._errors import VolkitError
from ._scene import Image, RayRecord, Scene
from ._transfer import PRESETS as TRANSFER_PRESETS
from ._transfer import TransferFunction
from ._transfer2d import BoxWidget, TransferFunction2D, TriangleWidget
from ._volume import Volume
from .io import load, save
from .scenes import load_scene, scene_names

__version__ = "0.1.0"

#: Sub-modules imported on first attribute access (``volkit.gpu`` loads the GPU engine only then).
LAZY_MODULES = ("accel", "montecarlo", "iso", "iso_medium", "gpu", "physical", "splat", "multi", "preintegrate", "labels",
                "slices")

__all__ = [
    "Volume",
    "TransferFunction",
    "TransferFunction2D",
    "BoxWidget",
    "TriangleWidget",
    "TRANSFER_PRESETS",
    "Camera",
    "Scene",
    "Image",
    "RayRecord",
    "render",
    "plan",
    "Plan",
    "trace",
    "trace_pixel",
    "load_scene",
    "scene_names",
    "VolkitError",
    "load",
    "save",
    "acquire",
    "io",
    "grids",
    "filters",
    "light",
    "surface",
    "reconstruct",
    "classify",
    "march",
    "post",
    "registry",
]


def __getattr__(name):
    """``volkit.accel`` and the other :data:`LAZY_MODULES`: imported on first access."""
    if name in LAZY_MODULES:
        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module 'volkit' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(LAZY_MODULES))
