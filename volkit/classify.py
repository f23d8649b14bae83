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
    reconstruct the optical properties at the point: ``sigma_t`` and the
    opacity-weighted radiance ``sigma_t Lv``, whose ratio is the sample's
    ``Lv`` (Wittenbrink, Malzbender and Goss 1998). Interpolating ``Lv`` on its
    own would give a transparent voxel's colour the weight of its opaque
    neighbour: a blue object in invisible red surroundings would render red at
    its edges.

The two agree in ``sigma_t`` when ``sigma_t`` is affine in the value and the
reconstruction filter is linear in the samples (trilinear, nearest), and in
``Lv`` too when ``sigma_t`` is constant. For a transfer function with a narrow
feature (the ``band`` preset) pre-classification blurs or misses it, because
the feature lives between the voxel values.

References
----------
C. M. Wittenbrink, T. Malzbender, M. E. Goss, "Opacity-Weighted Color Interpolation for
Volume Sampling", IEEE Symposium on Volume Visualization, 1998.
"""

from __future__ import annotations

import weakref

import numpy as np

import volkit.registry as registry
from ._transfer import TransferFunction
from ._volume import Volume

__all__ = ["pre", "post", "classified_volume", "weighted_volume", "emission_bound", "CLASSIFIERS", "get_classifier"]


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


def weighted_volume(volume: Volume, transfer: TransferFunction) -> Volume:
    """The opacity-weighted classified voxels: a 4-channel volume ``(sigma_t, sigma_t r, sigma_t g, sigma_t b)``.

    What :func:`pre` reconstructs, cached beside the :func:`classified_volume` it weights.

    Parameters
    ----------
    volume : Volume
        The scalar data.
    transfer : TransferFunction
        Classifies each node.

    Returns
    -------
    Volume
        Extinction, then extinction times radiance, per node.
    """
    optical = classified_volume(volume, transfer)
    per_volume = _CLASSIFIED.setdefault(optical, {})
    hit = per_volume.get("weighted")
    if hit is None:
        d = optical.data
        hit = per_volume["weighted"] = optical.with_data(np.concatenate([d[..., :1], d[..., :1] * d[..., 1:]], axis=-1),
                                                         name=f"weighted({volume.name})")
    return hit


def pre(volume: Volume, transfer: TransferFunction, points, reconstruct):
    """Pre-classification: classify the voxels, then interpolate ``sigma_t`` and ``sigma_t Lv``; ``Lv`` is their ratio.

    GPU twin: ``glsl/classify_pre.glsl`` (the weighted 4-channel texture of :func:`weighted_volume`).

    Opacity-weighted colour (Wittenbrink, Malzbender and Goss 1998): each voxel's
    radiance counts with its extinction, so a transparent voxel adds no colour
    (``Lv = 0`` where every voxel in reach is transparent; that sample emits nothing).
    Both are clipped at 0 after reconstruction: a filter with negative lobes
    (Catmull-Rom) overshoots below the smallest voxel value, and a negative
    sigma_t would make the transmittance grow above 1; the ratio is then capped
    at the voxels' largest ``Lv`` per channel, which a linear filter (nearest,
    trilinear: a convex combination) never exceeds.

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
    weighted = weighted_volume(volume, transfer)
    optical = np.maximum(reconstruct(weighted, points), 0.0)
    sigma = optical[..., 0]
    top = emission_bound(volume, transfer)
    emission = np.minimum(optical[..., 1:4] / np.where(sigma > 0, sigma, 1.0)[..., None], top)
    value = reconstruct(volume, points)
    return value, sigma, np.where((sigma > 0)[..., None], emission, 0.0)


def emission_bound(volume: Volume, transfer: TransferFunction) -> np.ndarray:
    """The voxels' largest radiance ``Lv`` per channel (3,): the cap of :func:`pre`'s ratio.

    Parameters
    ----------
    volume : Volume (scalar)
    transfer : TransferFunction

    Returns
    -------
    (3,) ndarray
    """
    optical = classified_volume(volume, transfer)
    per_volume = _CLASSIFIED.setdefault(optical, {})
    if "bound" not in per_volume:
        per_volume["bound"] = optical.data[..., 1:4].reshape(-1, 3).max(axis=0)
    return per_volume["bound"]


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
