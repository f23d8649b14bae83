"""Exercise 29: lit pre-integration, the light a segment scatters

Pre-integration (lesson 04, exercise 21) looks each ray interval up whole: a
segment whose value runs linearly from its front to its back has the optical
depth ``tau`` and sends ``(1 - exp(-tau)) Le_eff`` of emitted light, ``Le_eff``
its radiance per opacity. With lights (lesson 07) every point of it also
scatters ``a S``: its albedo ``a`` times the light ``S`` arriving through its
shadow rays (per unit albedo: the ambient light and each light's
``phase E T_shadow``). The segment then sends ``int T sigma_t (Le + a S) ds``.

Pre-integration keeps a second table for the albedo
(:func:`volkit.preintegrate.albedo_table`: ``a_eff``, the segment's
extinction-weighted, self-attenuated mean albedo), and takes ``S`` only at the
segment's two ends (one shadow ray per interval edge), averaged::

    Lv_eff = Le_eff + a_eff (S(front) + S(back)) / 2

Exact where ``S`` is constant along the segment, and also for light coming from
behind the eye (``S`` then fades with the segment's own ``T``, and the mean of
the ends telescopes along the ray); second order in the step where ``S`` changes
smoothly.

Write :func:`lit_emission`, that formula, with the signature of
:func:`volkit.preintegrate.lit_emission`; the lookups and the shadow rays are
given. ``YourPreintegrated`` (given) is ``classify="preintegrated"`` with your
scattering, so it renders a lit scene::

    volkit.render(scene, 32, 32, classify=YourPreintegrated())
"""

import numpy as np

from volkit.preintegrate import LitPreintegratedField, Preintegrated

LESSON = "lessons/04_classification.py"


def lit_emission(emission, albedo, S_front, S_back):
    """A lit segment's radiance per opacity, ``Le_eff + a_eff (S(front) + S(back)) / 2`` (formula above).

    Parameters
    ----------
    emission : (M, 3) array_like
        ``Le_eff``: each segment's emitted radiance per opacity (the pre-integration table's).
    albedo : (M, 3) array_like
        ``a_eff``: its pre-integrated albedo, per RGB channel.
    S_front, S_back : (M, 3) array_like
        The light scattered per unit albedo at the segment's front end and at its back end.

    Returns
    -------
    (M, 3) ndarray
        ``Lv_eff``, the radiance per opacity the marcher composites (``L += T (1 - exp(-tau)) Lv_eff``).
    """
    emission = np.asarray(emission, dtype=np.float64).reshape(-1, 3)
    albedo = np.asarray(albedo, dtype=np.float64).reshape(-1, 3)
    S_front = np.asarray(S_front, dtype=np.float64).reshape(-1, 3)
    S_back = np.asarray(S_back, dtype=np.float64).reshape(-1, 3)
    # BEGIN SOLUTION
    S = 0.5 * (S_front + S_back)  # the in-scattered light, the mean of the segment's two ends
    return emission + albedo * S
    # END SOLUTION


class YourLitPreintegratedField(LitPreintegratedField):
    """:class:`volkit.preintegrate.LitPreintegratedField` scattering with your :func:`lit_emission` (given code)."""

    def scatter(self, emission, albedo, S_front, S_back):
        return lit_emission(emission, albedo, S_front, S_back)


class YourPreintegrated(Preintegrated):
    """``classify="preintegrated"`` whose lit segments scatter with your :func:`lit_emission` (given code)."""

    def lit_field(self, lit, segments, step):
        f = super().lit_field(lit, segments, step)
        return YourLitPreintegratedField(f.lit, f.segments, f.albedo)
