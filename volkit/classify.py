"""Classification stage: from the volume to optical properties at sample points.

A classification function has the signature::

    classify(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)

with ``value`` and ``sigma_t`` of shape ``points.shape[:-1]`` and ``emission``
of shape ``points.shape[:-1] + (3,)``. Two references (slide 25):

``post``
    Post-classification: reconstruct the data value at the point, then
    apply the transfer function to it.
``pre``
    Pre-classification: apply the transfer function to every voxel, then
    reconstruct the optical properties (sigma_t and the RGB radiance,
    interpolated separately) at the point.

The two agree exactly when the transfer function is affine in the value and
the reconstruction filter is linear in the samples (trilinear, nearest). For
a transfer function with a narrow feature (the ``band`` preset) pre-classification
blurs or misses it, because the feature lives between the voxel values.
"""

from __future__ import annotations

import weakref

import numpy as np

import volkit.registry as registry
from ._transfer import TransferFunction
from ._volume import Volume

__all__ = ["pre", "post", "classified_volume", "CLASSIFIERS", "get_classifier"]


def post(volume: Volume, transfer: TransferFunction, points, reconstruct):
    """Post-classification: interpolate the value, then classify it.

    GPU twin: ``glsl/classify_post.glsl`` with ``glsl/transfer_table.glsl`` (the 256-entry table, :func:`volkit.gpu.cpu_twin`).

    Parameters
    ----------
    volume : Volume
    transfer : TransferFunction
    points : (M, 3) world coordinates
    reconstruct : callable ``f(volume, points)``

    Returns
    -------
    value : (M,) reconstructed data value
    sigma_t : (M,) extinction
    emission : (M, 3) volume radiance ``Lv``
    """
    value = reconstruct(volume, points)
    sigma_t, emission = transfer(value)
    return value, sigma_t, emission


_CLASSIFIED: "weakref.WeakKeyDictionary[Volume, dict]" = weakref.WeakKeyDictionary()


def classified_volume(volume: Volume, transfer: TransferFunction) -> Volume:
    """The transfer function applied to every voxel: a 4-channel volume ``(sigma_t, r, g, b)``.

    Cached per (volume, transfer function) pair, so a render classifies the
    voxels once, not once per chunk of rays.

    Parameters
    ----------
    volume : Volume (scalar)
    transfer : TransferFunction

    Returns
    -------
    Volume
        Four channels ``(sigma_t, r, g, b)`` per node (cached per volume and transfer function).
    """
    per_volume = _CLASSIFIED.setdefault(volume, {})
    key = id(transfer)
    hit = per_volume.get(key)
    if hit is not None and hit[0]() is transfer:
        return hit[1]
    sigma_t, emission = transfer(volume.data)
    optical = volume.with_data(np.concatenate([sigma_t[..., None], emission], axis=-1), name=f"classified({volume.name})")
    per_volume[key] = (weakref.ref(transfer), optical)
    return optical


def pre(volume: Volume, transfer: TransferFunction, points, reconstruct):
    """Pre-classification: classify the voxels, then interpolate optical properties.

    GPU twin: ``glsl/classify_pre.glsl`` (the classified 4-channel texture).

    Extinction and radiance are clipped at 0 after reconstruction: a filter with
    negative lobes (Catmull-Rom) overshoots below the smallest voxel value, and a
    negative sigma_t would make the transmittance grow above 1. Linear filters
    (nearest, trilinear) never need the clip.

    Parameters
    ----------
    volume : Volume
    transfer : TransferFunction
    points : (M, 3) world coordinates
    reconstruct : callable ``f(volume, points)``

    Returns
    -------
    value : (M,) reconstructed data value
    sigma_t : (M,) extinction
    emission : (M, 3) volume radiance ``Lv``
    """
    optical = np.maximum(reconstruct(classified_volume(volume, transfer), points), 0.0)
    value = reconstruct(volume, points)
    return value, optical[..., 0], optical[..., 1:4]


#: Name -> classifier, derived from :mod:`volkit.registry` (kind ``classify``).
CLASSIFIERS = registry.table("classify")


def get_classifier(name_or_func):
    """Look a classification up by name, or pass a callable through.

    Parameters
    ----------
    name_or_func : str or callable
        ``"post"``, ``"pre"`` or a classifier ``f(volume, transfer, points, reconstruct)``.

    Returns
    -------
    callable
    """
    return registry.get("classify", name_or_func)
