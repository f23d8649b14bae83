"""Exercise 28: an isosurface inside the lit medium

An isosurface is rarely alone: it sits *inside* the fog (slides 32, 36). Each
ray marches the medium front to back from where it enters the volume up to
the first crossing of the level, ``t_hit``, and then sees the shaded surface
through what it crossed (slide 36's ``trace()``)::

    L = L_medium(t_enter, t_hit) + T(t_enter, t_hit) * L_surface

and the surface is opaque: such a pixel's transmittance becomes 0. A ray that
meets no crossing marches its whole chord and sees the background instead,
``L = L_medium + T * background``, its transmittance the medium's. A ray that
early termination stopped in the medium (``terminated``: ``T`` fell below the
threshold in front of the hit) sees nothing behind it, as the front-to-back
marcher drops the background then.

Write :func:`composite_hit`, that last step, with the signature of
:func:`volkit.iso_medium.composite_hit`. The rest is given: the marcher finds
the hit, shades it with the scene's lights through the medium, marches the
medium in front of it, and hands you the results. ``YourIsoInMedium`` (given)
is :class:`volkit.iso_medium.IsoInMedium` with your composite, so it renders::

    volkit.render(scene, 32, 32, march=YourIsoInMedium(0.3))
"""

import numpy as np

from volkit.iso_medium import IsoInMedium

LESSON = "lessons/09_isosurfaces.py"


def composite_hit(radiance, transmittance, terminated, found, surface, background):
    """The medium in front of each ray's hit composited over what lies behind it.

    Parameters
    ----------
    radiance : (N, 3) array_like
        ``L_medium``: the medium marched front to back up to the hit (or over the whole chord), on black.
    transmittance : (N,) array_like
        ``T`` over the same interval.
    terminated : (N,) array_like of bool
        The rays early termination stopped in the medium.
    found : (N,) array_like of bool
        The rays that meet the isosurface.
    surface : (N, 3) array_like
        ``L_surface``: the shaded hit's radiance towards the eye (0 where not ``found``).
    background : (3,) array_like
        The RGB radiance behind the volume, seen by the rays that meet no surface.

    Returns
    -------
    (L, T) : the pixels' radiance ``(N, 3)`` and transmittance ``(N,)``, float64 arrays
        ``T`` is 0 on the opaque surface and the medium's elsewhere.
    """
    radiance = np.asarray(radiance, dtype=np.float64).reshape(-1, 3)
    transmittance = np.asarray(transmittance, dtype=np.float64).reshape(-1)
    terminated = np.asarray(terminated, dtype=bool).reshape(-1)
    found = np.asarray(found, dtype=bool).reshape(-1)
    surface = np.asarray(surface, dtype=np.float64).reshape(-1, 3)
    background = np.broadcast_to(np.asarray(background, dtype=np.float64), (3,))
    # BEGIN SOLUTION
    behind = np.where(found[:, None], surface, background)
    seen = ~terminated  # the medium let the ray reach the surface (or the background)
    L = radiance + np.where(seen, transmittance, 0.0)[:, None] * behind
    T = np.where(found, 0.0, transmittance)
    return L, T
    # END SOLUTION


class YourIsoInMedium(IsoInMedium):
    """:class:`volkit.iso_medium.IsoInMedium` compositing with your :func:`composite_hit` (given code).

    ``YourIsoInMedium(level, material=..., gradient_step=...)`` takes the library marcher's arguments; its
    ``composite`` method (the step the marcher calls after marching the medium) is yours.
    """

    def composite(self, radiance, transmittance, terminated, found, surface, background):
        return composite_hit(radiance, transmittance, terminated, found, surface, background)
