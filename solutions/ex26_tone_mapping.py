"""Exercise 26: tone mapping and gamma, the post-processing stage

The renderer computes *linear radiance*: any value >= 0, where twice the light
is twice the number. A screen shows values in [0, 1] that are not linear: the
last stage of the pipeline (slide 8, post-processing) maps one to the other.

1. :func:`reinhard`, the tone map of Reinhard et al. (2002, eq. 3 and 4): each
   channel ``L >= 0`` becomes ``L / (1 + L)``, which squeezes [0, inf) into
   [0, 1) (negative radiance counts as 0); with a white point ``w`` the extended
   form ``L (1 + L / w^2) / (1 + L)`` maps ``L = w`` to exactly 1.
2. :func:`srgb`, the sRGB transfer curve (IEC 61966-2-1) after clipping to
   [0, 1]: ``12.92 x`` for ``x <= 0.0031308``, else ``1.055 x^(1/2.4) - 0.055``
   (close to a gamma of 2.2, with a linear toe near black).

``post`` below (given) chains them with the signature of a post-processing stage
of :mod:`volkit.post`, so the renderer uses yours for ``Image.display``::

    image = volkit.render(scene, 32, 32, post=post)
    image.display  # your display values; image.radiance stays linear
"""

import numpy as np

LESSON = "lessons/05_ray_marching.py"


def reinhard(radiance, white=None):
    """Reinhard tone mapping ``L / (1 + L)`` per channel, or the extended form with a white point.

    Parameters
    ----------
    radiance : array_like (..., 3)
        Linear radiance (values below 0 count as 0).
    white : float or None
        The white point ``w > 0``: radiance ``w`` maps to 1 (``L (1 + L / w^2) / (1 + L)``); None for
        ``L / (1 + L)``.

    Returns
    -------
    ndarray of float64, the shape of ``radiance``
    """
    x = np.asarray(radiance, dtype=np.float64)
    # BEGIN SOLUTION
    x = np.maximum(x, 0.0)
    if white is None:
        return x / (1.0 + x)
    return x * (1.0 + x / (white * white)) / (1.0 + x)
    # END SOLUTION


def srgb(radiance):
    """The sRGB transfer curve after clipping to ``[0, 1]``.

    Parameters
    ----------
    radiance : array_like (..., 3)
        Linear values.

    Returns
    -------
    ndarray of float64, the shape of ``radiance``
        ``12.92 x`` for ``x <= 0.0031308``, ``1.055 x ** (1 / 2.4) - 0.055`` above, ``x`` clipped to [0, 1].
    """
    x = np.asarray(radiance, dtype=np.float64)
    # BEGIN SOLUTION
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1.0 / 2.4) - 0.055)
    # END SOLUTION


def post(radiance):
    """The post-processing stage ``srgb(reinhard(radiance))`` (given code): ``volkit.render(..., post=post)``."""
    return srgb(reinhard(radiance))
