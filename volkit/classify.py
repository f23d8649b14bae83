"""Classification stage: from the volume to optical properties at sample points.

A classification function has the signature::

    classify(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)

with ``value`` and ``sigma_t`` of shape ``points.shape[:-1]`` and ``emission``
of shape ``points.shape[:-1] + (3,)``; a coloured medium's ``sigma_t`` may have
one value per RGB channel, shape ``points.shape[:-1] + (3,)``
(:attr:`volkit.TransferFunction.rgb_extinction`: ``post`` passes it through,
``pre`` refuses it). Two references (slide 25):

``post``
    Post-classification: reconstruct the data value at the point, then
    apply the transfer function to it.
``post2d``
    Post-classification with a 2D transfer function (:class:`volkit.TransferFunction2D`, Kniss, Kindlmann
    and Hansen 2001): the value and the gradient magnitude at the point, then the function of both.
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
J. Kniss, G. Kindlmann, C. Hansen, "Interactive Volume Rendering Using Multi-Dimensional Transfer
Functions and Direct Manipulation Widgets", IEEE Visualization 2001.
"""

from __future__ import annotations

import weakref

import numpy as np

import volkit.registry as registry
from ._errors import VolkitError
from ._transfer import TransferFunction, rgb_extinction_error
from ._transfer2d import TransferFunction2D
from ._volume import Volume
from .reconstruct import gradient_volume

__all__ = ["pre", "post", "post2d", "check_transfer", "classified_volume", "weighted_volume", "emission_bound", "CLASSIFIERS", "get_classifier"]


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
    sigma_t : (M,) extinction, or (M, 3) for an RGB extinction (:attr:`TransferFunction.rgb_extinction`)
    emission : (M, 3) volume radiance ``Lv``
    """
    value = reconstruct(volume, points)
    sigma_t, emission = transfer(value)
    return value, sigma_t, emission


def post2d(volume: Volume, transfer: TransferFunction2D, points, reconstruct):
    """Post-classification with a 2D transfer function: the value and the gradient magnitude, then ``transfer`` of both.

    GPU twin: ``glsl/classify_post2d.glsl`` (the 2D table ``transfer.tabulate()``, :func:`volkit.gpu.cpu_twin`).

    The gradient is the *reconstructed gradient volume*: central differences at the nodes
    (:func:`volkit.reconstruct.gradient_volume`; the step ``h`` is the voxel spacing along each axis,
    ``(f[i+1] - f[i-1]) / 2h`` inside, one-sided at the faces), reconstructed at the points with the
    render's filter; its length is taken there (the length of the interpolated vector, not an
    interpolated length). Exact for a linear field, and with trilinear reconstruction for a quadratic
    one away from the faces (central differences are exact for quadratics, whose gradient is linear);
    second order in ``h`` otherwise (``h^2 f_xxx / 6`` per component).

    Parameters
    ----------
    volume : Volume (scalar)
    transfer : TransferFunction2D
        ``transfer(value, gradient) -> (sigma_t, emission)``.
    points : (M, 3) world coordinates
    reconstruct : callable ``f(volume, points)``
        Reconstructs the value and the gradient volume's three channels.

    Returns
    -------
    value : (M,) reconstructed data value
    sigma_t : (M,) extinction
    emission : (M, 3) volume radiance ``Lv``

    References
    ----------
    J. Kniss, G. Kindlmann, C. Hansen, "Multidimensional Transfer Functions for Interactive Volume
    Rendering", IEEE TVCG 8(3), 2002.
    """
    if volume.channels != 1:
        raise VolkitError(f"classify='post2d' needs a scalar volume (its gradient is the second axis), got "
                          f"{volume.channels} channels")
    value = reconstruct(volume, points)
    gradient = np.linalg.norm(reconstruct(gradient_volume(volume), points), axis=-1)
    sigma_t, emission = transfer(value, gradient)
    return value, sigma_t, emission


def check_transfer(transfer, classify) -> None:
    """Refuse a transfer function the classification cannot read: 2D functions take ``post2d``, and ``post2d`` only them.

    Parameters
    ----------
    transfer : TransferFunction or TransferFunction2D
    classify : str, stage value or callable
        A classification of one's own (a function) is not checked: it may read either kind.

    Raises
    ------
    VolkitError
        Naming the classification and the fix.
    """
    name = classify if isinstance(classify, str) else registry.kind_of(classify)
    if name is None:
        name = next((n for n in registry.names("classify", factory=False) if registry.get("classify", n) is classify), None)
    if name is None:
        return
    if isinstance(transfer, TransferFunction2D) and name != "post2d":
        raise VolkitError(f"the scene's transfer function {transfer.name!r} is 2D (value x gradient magnitude); "
                          f"classify={name!r} reads the value alone: render it with classify='post2d'")
    if name == "post2d" and not isinstance(transfer, TransferFunction2D):
        raise VolkitError(f"classify='post2d' reads a volkit.TransferFunction2D (value x gradient magnitude), the scene's "
                          f"is a 1D {type(transfer).__name__}: use classify='post', or build a TransferFunction2D "
                          "(TransferFunction2D.from_widgets or .from_table)")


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
    if transfer.rgb_extinction:
        raise rgb_extinction_error(transfer, "pre-classification (classify='pre') stores one extinction per voxel: "
                                   "use classify='post'")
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
