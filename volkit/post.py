"""Post-processing stage: from linear radiance to displayable colours (slide 8).

A post-processing function maps linear radiance ``(H, W, 3)`` to display
values in ``[0, 1]`` of the same shape. The renderer keeps the linear
radiance (``Image.radiance``); post-processing only produces
``Image.display``. Stages compose with :func:`chain`::

    post = chain(exposure(2.0), reinhard, srgb)
"""

from __future__ import annotations

from typing import Callable

import numpy as np

import volkit.registry as registry
from ._errors import VolkitError

__all__ = ["exposure", "reinhard", "clamp", "gamma", "srgb", "chain", "default", "to_uint8", "POSTS", "get_post"]


def exposure(stops_or_scale: float = 1.0, *, stops: bool = False) -> Callable:
    """Multiply radiance by a scale (or by ``2 ** stops`` with ``stops=True``).

    Parameters
    ----------
    stops_or_scale : float
    stops : bool
        Read the number as photographic stops.

    Returns
    -------
    callable
        A post-processing stage.
    """
    scale = 2.0 ** float(stops_or_scale) if stops else float(stops_or_scale)
    if not np.isfinite(scale) or scale < 0:
        raise VolkitError(f"exposure scale must be a finite number >= 0, got {stops_or_scale!r}")

    def apply(radiance):
        return np.asarray(radiance, dtype=np.float64) * scale

    apply.__name__ = f"exposure({scale:g})"
    return apply


def reinhard(radiance, white: float | None = None):
    """Reinhard tone mapping ``L / (1 + L)`` per channel, or the extended form with a white point.

    Reference: E. Reinhard et al., "Photographic tone reproduction for digital
    images", SIGGRAPH 2002, eq. 3 and 4.

    Parameters
    ----------
    radiance : array (..., 3), linear

    Returns
    -------
    array of the same shape
    """
    x = np.maximum(np.asarray(radiance, dtype=np.float64), 0.0)
    if white is None:
        return x / (1.0 + x)
    return x * (1.0 + x / (white * white)) / (1.0 + x)


def clamp(radiance):
    """Clip to ``[0, 1]``.

    Parameters
    ----------
    radiance : array (..., 3), linear

    Returns
    -------
    array of the same shape
    """
    return np.clip(np.asarray(radiance, dtype=np.float64), 0.0, 1.0)


def gamma(g: float = 2.2) -> Callable:
    """Plain power-law encoding ``x ** (1 / g)`` after clipping to ``[0, 1]``.

    Parameters
    ----------
    g : float > 0

    Returns
    -------
    callable
        A post-processing stage.
    """
    g = float(g)
    if not g > 0:
        raise VolkitError(f"gamma must be > 0, got {g!r}")

    def apply(radiance):
        return clamp(radiance) ** (1.0 / g)

    apply.__name__ = f"gamma({g:g})"
    return apply


def srgb(radiance):
    """The sRGB transfer curve (IEC 61966-2-1) after clipping to ``[0, 1]``.

    Parameters
    ----------
    radiance : array (..., 3), linear

    Returns
    -------
    array of the same shape
    """
    x = clamp(radiance)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)


def chain(*stages: Callable) -> Callable:
    """Compose post-processing stages left to right.

    Parameters
    ----------
    *stages : callables ``f(radiance) -> radiance``

    Returns
    -------
    callable
        Their composition, named ``"a -> b"``.
    """

    def apply(radiance):
        for stage in stages:
            radiance = stage(radiance)
        return radiance

    apply.__name__ = " -> ".join(getattr(s, "__name__", "stage") for s in stages)
    return apply


def identity(radiance):
    """Linear radiance unchanged (as float64): ``post="linear"``.

    Parameters
    ----------
    radiance : array (..., 3), linear

    Returns
    -------
    array of the same shape
    """
    return np.asarray(radiance, dtype=np.float64)


default = srgb

reinhard_srgb = chain(reinhard, srgb)
gamma22 = gamma(2.2)

#: Name -> post-processing, derived from :mod:`volkit.registry` (kind ``post``).
POSTS = registry.table("post")


def get_post(name_or_func):
    """Look a post-processing stage up by name, pass a callable through; None gives :data:`default`.

    Parameters
    ----------
    name_or_func : str, callable or None

    Returns
    -------
    callable
        ``f(radiance) -> display``.
    """
    if name_or_func is None:
        return default
    return registry.get("post", name_or_func)


def to_uint8(display) -> np.ndarray:
    """Quantise display values in ``[0, 1]`` to 8-bit (round half up); NaN becomes 0.

    Parameters
    ----------
    display : array, values in [0, 1]

    Returns
    -------
    uint8 array of the same shape
    """
    x = np.nan_to_num(np.asarray(display, dtype=np.float64), nan=0.0)
    return np.clip(np.floor(x * 255.0 + 0.5), 0, 255).astype(np.uint8)
