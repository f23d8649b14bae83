"""Several, possibly overlapping volumes in one scene (slide 11).

Where volumes overlap, their media mix: extinction coefficients add, and the
volume radiance is the extinction-weighted mean of the parts,

    sigma_t = sum_i sigma_i,        Lv = sum_i sigma_i Lv_i / sigma_t,

so that ``sigma_t Lv`` (the emitted power per unit length) also adds. Each
volume keeps its own grid, spacing and transfer function.

:func:`scene` builds a :class:`volkit.Scene` whose box spans all of them, and
:func:`classifier` the classification stage that evaluates every layer::

    layers = [(ct, ct_tf), (pet, pet_tf)]
    volkit.render(multi.scene(layers, camera), 256, 256, classify=multi.classifier(layers))
"""

from __future__ import annotations

import numpy as np

from ._errors import VolkitError
from ._oblique import require_axis_aligned as _require_axis_aligned
from ._scene import Scene
from ._transfer import TransferFunction
from ._volume import Volume
from .classify import get_classifier

__all__ = ["scene", "classifier", "union_bounds"]


def _check(layers):
    layers = list(layers)
    if not layers:
        raise VolkitError("multi: give at least one (volume, transfer function) layer")
    for i, layer in enumerate(layers):
        if not (isinstance(layer, (tuple, list)) and len(layer) == 2 and isinstance(layer[0], Volume)
                and isinstance(layer[1], TransferFunction)):
            raise VolkitError(f"multi: layer {i} must be a (Volume, TransferFunction) pair")
        _require_axis_aligned(layer[0], f"multi layer {i}")
    return layers


def union_bounds(layers):
    """The box holding every layer's volume: ``(lower, upper)`` corners, each ``(3,)``.

    Parameters
    ----------
    layers : sequence of (Volume, TransferFunction)

    Returns
    -------
    lower, upper : (3,) arrays
    """
    lows = np.array([v.origin for v, _ in _check(layers)])
    highs = np.array([v.upper for v, _ in layers])
    return lows.min(axis=0), highs.max(axis=0)


def scene(layers, camera, background=(0.0, 0.0, 0.0), name="multi-volume"):
    """A scene whose (placeholder) volume spans the union of the layers' boxes; render it with :func:`classifier`.

    Its default step is half the finest spacing of any layer.

    Parameters
    ----------
    layers : sequence of (Volume, TransferFunction)
    camera : Camera
    background : RGB
    name : str

    Returns
    -------
    Scene
    """
    lo, hi = union_bounds(layers)
    box = Volume(np.zeros((2, 2, 2)), spacing=hi - lo, origin=lo, name="bounds of the layers")
    step = 0.5 * min(float(v.spacing.min()) for v, _ in layers)  # the finest layer's default step
    return Scene(box, layers[0][1], camera, background=background, name=name, options={"step": step})


def classifier(layers, classify="post"):
    """Classification stage mixing all layers at each point (the module formula).

    ``classify`` ("post" or "pre") is applied per layer with the render's
    reconstruction filter; points outside a layer's box get nothing from it.
    The returned ``value`` is the total extinction (the layers' values have
    different meanings, their sum would not).

    Parameters
    ----------
    layers : sequence of (Volume, TransferFunction)
    classify : "post" or "pre"

    Returns
    -------
    callable
        A classification stage ``f(volume, transfer, points, reconstruct)``.
    """
    layers = _check(layers)
    per_layer = get_classifier(classify)

    def mix(volume, transfer, points, reconstruct):
        points = np.asarray(points, dtype=np.float64)
        sigma = np.zeros(points.shape[:-1])
        power = np.zeros(points.shape[:-1] + (3,))
        for vol, tf in layers:
            lo, hi = vol.bounds
            inside = np.all((points >= lo - 1e-9 * vol.spacing) & (points <= hi + 1e-9 * vol.spacing), axis=-1)
            _, s, e = per_layer(vol, tf, points, reconstruct)
            s = np.where(inside, s, 0.0)
            sigma += s
            power += s[..., None] * e
        emission = np.where(sigma[..., None] > 0, power / np.where(sigma > 0, sigma, 1.0)[..., None], 0.0)
        return sigma.copy(), sigma, emission

    mix.__name__ = f"multi({len(layers)} layers, {classify})"
    return mix
