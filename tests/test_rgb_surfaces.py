"""Surfaces inside a coloured medium: one transmittance per RGB channel in front of the hit and on its shadow rays.

The closed form (slides 31, 36, 40 per channel c). A homogeneous slab ``|z| <= Z`` (``Z = 0.5``, wide in x and y),
extinction ``sigma_c``, emission ``Le_c``, holds an opaque Lambert plane ``z = ZP`` (``ZP = -0.25``, albedo
``rho_c``, normal ``+z``). Orthographic camera rays travel along ``-z`` from ``z = 4``: they enter the slab at
``z = Z`` and stop at the plane after the chord ``d = Z - ZP = 0.75``. A directional light of irradiance ``E_c``
travels along ``-(sin th, 0, cos th)`` (``mu = cos th = 0.8``); the plane's shadow ray runs from the plane towards
it and leaves the slab by its top face after ``l = d / mu``, crossing the medium only; ambient light ``A_c`` reaches
the plane unshadowed. The surface sends towards the eye (Lambert, ``cos theta_i = mu``)

    S_c = rho_c A_c + rho_c / pi * E_c * mu * exp(-sigma_c l)

and the camera ray sees the unlit slab in front of it:

    L_c = int_0^d sigma_c e^{-sigma_c s} Le_c ds + e^{-sigma_c d} S_c = Le_c (1 - e^{-sigma_c d}) + e^{-sigma_c d} S_c.

Every carrying marcher sums ``Le (1 - e^{-sigma dt_k}) T_k`` over the chord, which telescopes to the first term to
rounding; the shadow ray is Beer's law in closed form (a homogeneous medium) or the midpoint shadow march, whose
product of ``exp(-sigma dt)`` is ``exp(-sigma l)`` to rounding: the render is the closed form to a few ulp per
interval (1e-12 relative). Lit (an albedo ``a_c``, isotropic phase ``p = 1 / (4 pi)``), the slab in front of the
plane adds the scattered ambient light ``a_c A_c (1 - e^{-sigma_c d})`` (exact per interval: it is constant) and
``a_c p E_c (1 - e^{-sigma_c d k}) / k`` (``k = 1 + 1 / mu``; its shadow rays go up, away from the plane) times the
midpoint rule's factor ``rho(h)`` at the step ``h``, exact per interval (tests/test_rgb_lit.py's notes derive both).
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, gpu
from volkit import light as Lt
from volkit import surface as S
from volkit.acquire import constant, gaussian_blobs

from gpu_parity import assert_gpu_parity

SIG = np.array([0.3, 1.1, 2.5])
LE = np.array([0.01, 0.02, 0.03])
E = np.array([8.0, 7.0, 6.0])
AMB = np.array([0.05, 0.04, 0.03])
RHO = np.array([0.7, 0.5, 0.3])
ALBEDO = np.array([0.9, 0.6, 0.3])
BG = (0.02, 0.03, 0.04)
Z, ZP = 0.5, -0.25
D = Z - ZP  # the camera chord, 0.75 (its eighth 0.09375 is a binary fraction: equal intervals)
MU = 0.8
L_SHADOW = D / MU  # the plane's shadow chord
P = 1.0 / (4.0 * np.pi)
PLANE = S.Plane((0, 0, ZP), (0, 0, 1), S.Lambert(tuple(RHO)))


def _slab(sigma=SIG, albedo=None, lights=None, surfaces=(PLANE,)):
    # wide in x (+-2): the plane's shadow ray from |x| <= 0.5 shifts by d tan th = 0.5625 and leaves by the top face
    vol = constant(shape=(5, 5, 5), bounds=((-2.0, -2.0, -Z), (2.0, 2.0, Z)))
    kw = {} if albedo is None else dict(albedo=[albedo, albedo])
    tf = TransferFunction.from_points([0, 2], [sigma, sigma], [LE, LE], **kw)
    cam = Camera(eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.0)
    if lights is None:
        lights = (Lt.DirectionalLight((-0.6, 0.0, -MU), E), Lt.AmbientLight(AMB))
    return Scene(vol, tf, cam, background=BG, lights=lights, surfaces=surfaces)


def _closed_form(sigma=SIG):
    """``(L, T)`` per channel: the unlit slab in front of the lit plane (module notes)."""
    T = np.exp(-sigma * D)
    surface = RHO * AMB + RHO / np.pi * E * MU * np.exp(-sigma * L_SHADOW)
    return LE * (1 - T) + T * surface, T


def _lit_slab_term(h, sigma=SIG):
    """The lit slab's in-scattered light in front of the plane, as the midpoint rule at step h sums it."""
    k, kappa = 1.0 + 1.0 / MU, sigma / MU
    rho = (1 - np.exp(-sigma * h)) * np.exp(-0.5 * kappa * h) / (sigma / (sigma + kappa) * (1 - np.exp(-(sigma + kappa) * h)))
    return rho * ALBEDO * P * E * (1 - np.exp(-sigma * D * k)) / k


def test_a_plane_in_a_tinting_slab_is_the_closed_form_per_channel():
    scene = _slab()
    want, T = _closed_form()
    for march in volkit.march.RGB_MARCHERS:
        img = volkit.render(scene, 4, 4, march=march, threshold=0.0)
        assert img.transmittance.shape == (4, 4, 3)
        np.testing.assert_allclose(img.transmittance, np.broadcast_to(T, (4, 4, 3)), rtol=1e-12, err_msg=march)
        np.testing.assert_allclose(img.radiance, np.broadcast_to(want, (4, 4, 3)), rtol=1e-12, err_msg=march)
    # the shadow rays marched (midpoint, shadow_step 0.07) instead of Beer's law in closed form: the same
    marched = volkit.render(scene, 4, 4, threshold=0.0, shadow=Lt.shadow_transmittance, shadow_step=0.07)
    np.testing.assert_allclose(marched.radiance, np.broadcast_to(want, (4, 4, 3)), rtol=1e-12)
    # the tint is on both paths: the plane's light reaches the eye through e^{-sigma d} after e^{-sigma l}, red
    # keeps 60 % of it, blue 1.5 % (a grey average of the extinctions would give every channel 11 %)
    through = np.exp(-SIG * (D + L_SHADOW))
    assert through[0] > 0.6 and through[2] < 0.02
    # the surface is most of red's signal (the comparison tests the surface's shading)
    assert T[0] * RHO[0] / np.pi * E[0] * MU * np.exp(-SIG[0] * L_SHADOW) > 0.5 * want[0]
    # a traced pixel is the rendered one, L and T per channel
    rec = volkit.trace_pixel(scene, 1, 2, 4, 4, threshold=0.0)
    np.testing.assert_allclose(rec.L, want, rtol=1e-12)
    np.testing.assert_allclose(rec.T, T, rtol=1e-12)


def test_a_lit_tinting_slab_in_front_of_the_plane_adds_its_in_scattered_light():
    # the lit slab's shadow rays see the plane as an occluder (LitField.occluders): they go up and miss it
    h = D / 8
    want, T = _closed_form()
    img = volkit.render(_slab(albedo=ALBEDO), 4, 4, step=h, threshold=0.0)
    ambient = ALBEDO * AMB * (1 - T)  # the scattered ambient light, constant along the chord: exact per interval
    np.testing.assert_allclose(img.radiance, np.broadcast_to(want + ambient + _lit_slab_term(h), (4, 4, 3)),
                               rtol=1e-12)
    np.testing.assert_allclose(img.transmittance, np.broadcast_to(T, (4, 4, 3)), rtol=1e-12)
    # the in-scattered light and the surface are each over 5 % of every channel (the comparison tests both)
    total = want + ambient + _lit_slab_term(h)
    assert np.all(_lit_slab_term(h) > 0.05 * total) and np.all(want - LE * (1 - T) > 0.05 * total)


# A heterogeneous lit medium with a plane under it and a sphere in it, under a point light, a directional light and
# ambient light; shadow rays marched and early termination.
LIGHTS = (Lt.PointLight((1.5, 1.0, 2.0), (6.0, 5.0, 4.0)), Lt.DirectionalLight((-1.0, -0.5, -0.8), (0.8, 0.9, 1.0)),
          Lt.AmbientLight((0.05, 0.04, 0.03)))
SURFACES = (S.Plane((0, 0, -0.45), (0, 0, 1), S.Lambert((0.6, 0.5, 0.4))),
            S.Sphere((0.15, -0.1, -0.1), 0.2, S.BlinnPhong((0.5, 0.3, 0.2), 0.3, 16)))


def _blobs(sigma, albedo=((0.0, 0.0, 0.0), (0.8, 0.7, 0.5), (0.9, 0.9, 0.6))):
    vol = gaussian_blobs(shape=(12, 12, 12), centers=[[-0.2, 0.1, 0.0], [0.3, -0.2, 0.1]], sigmas=[0.25, 0.2])
    tf = TransferFunction.from_points([0, 0.1, 1], sigma, [[0, 0, 0], [0.03, 0.02, 0.01], [0.09, 0.06, 0.02]],
                                      albedo=albedo)
    return Scene(vol, tf, Camera.orbit(distance=3.5, azimuth=30, elevation=35), background=(0.02, 0.03, 0.04),
                 lights=LIGHTS, phase=Lt.henyey_greenstein(0.4), surfaces=SURFACES)


TINT = [[0, 0, 0], [0.2, 0.5, 1.0], [2.0, 4.0, 8.0]]
GREY = [0.0, 0.5, 6.0]


def test_an_rgb_extinction_s_s_s_with_surfaces_renders_as_the_scalar_s():
    # the same float64 operations per channel on the camera rays, the medium's and the surfaces' shadow rays
    # (exp(-s dt) products, T * V, the BRDF times E cos T V, L + T * L_surface); only the order of the per-channel
    # sums of the medium differs (the scalar path sums with a matrix product): a few ulp, 1e-12 relative
    rgb_sigma = np.repeat(np.asarray(GREY)[:, None], 3, axis=1)
    for albedo, kw, size in ((None, dict(seed=3, threshold=0.05, shadow_step=0.12), 12),  # lit medium
                             ([[0, 0, 0]] * 3, dict(march="trapezoid", threshold=0.0, shadow_step=0.12), 8)):  # unlit
        extra = {} if albedo is None else dict(albedo=albedo)
        scalar, rgb = _blobs(GREY, **extra), _blobs(rgb_sigma, **extra)
        assert not scalar.transfer.rgb_extinction and rgb.transfer.rgb_extinction
        a, b = volkit.render(scalar, size, size, **kw), volkit.render(rgb, size, size, **kw)
        np.testing.assert_allclose(b.radiance, a.radiance, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(b.transmittance, np.repeat(a.transmittance[..., None], 3, axis=-1), rtol=1e-12,
                                   atol=1e-15)
        np.testing.assert_array_equal(b.samples, a.samples)
    # both surfaces are in the picture and shade it: the image without them differs
    bare = volkit.render(Scene(scalar.volume, scalar.transfer, scalar.camera, background=scalar.background,
                               lights=LIGHTS), size, size, **kw)
    assert np.abs(bare.radiance - a.radiance).max() > 0.05


def test_stages_with_one_transmittance_are_refused_by_name_on_a_coloured_medium():
    scene = _slab()

    def grey_shade(surfaces, index, points, normals, to_eye, lights, transmittance=None):
        L = np.zeros((len(points), 3))
        for light in lights[:1]:
            to_light, dist, E_ = light.incident(points)
            L += E_ * transmittance(points, to_light, dist)[:, None]  # (M, 1, 3) against (M, 3): numpy refuses
        return L

    with pytest.raises(VolkitError, match=r"^surface_shade='grey_shade' failed on a coloured medium \(.*\): there "
                                          r"transmittance\(points, to_light, distance\) returns shape \(M, 3\)"):
        volkit.render(scene, 4, 4, surface_shade=grey_shade)

    def flat_shade(surfaces, index, points, normals, to_eye, lights, transmittance=None):
        return np.zeros(len(points))

    with pytest.raises(VolkitError, match=r"^surface_shade='flat_shade' returned radiance of shape \(16,\); .* "
                                          r"shape \(16, 3\)"):
        volkit.render(scene, 4, 4, surface_shade=flat_shade)

    def grey_shadow(field, points, to_light, distance, lower, upper, step, threshold):
        return np.ones(len(points))

    # the unlit slab: only the plane's shadow rays call it
    with pytest.raises(VolkitError, match=r"^shadow='grey_shadow' returned transmittances of shape \(16,\); .* "
                                          r"shape \(16, 3\), one per RGB channel"):
        volkit.render(scene, 4, 4, shadow=grey_shadow)
    # what still cannot carry it, with surfaces, is refused by the stage's own name
    lit = _blobs(TINT)
    cases = [
        (lambda: volkit.render(lit, 4, 4, march=volkit.iso_medium.isosurface_in_medium(0.5)),
         r"march='iso_medium' carries one transmittance per ray"),
        (lambda: volkit.render(lit, 4, 4, shading="phong"), r"gradient shading \(shading=\)"),
        (lambda: volkit.montecarlo.path_trace(lit, 2, 2, spp=1), r"the path tracer samples free flights"),
    ]
    for call, message in cases:
        with pytest.raises(VolkitError, match=r"gives one extinction per RGB channel .*" + message):
            call()


@pytest.mark.gpu
@pytest.mark.usefixtures("gpu_context")
def test_the_gpu_sees_surfaces_through_a_coloured_medium_like_the_closed_form_and_its_cpu_twin():
    # the lit slab (module notes) at h = d / 8 against the float64 render (the closed form with rho): the medium in
    # front of the plane and the plane's shading, one program (the lit shader; the surfaces' shading is the same
    # code without the medium's lights). float32 per channel: each of the n = 8 camera intervals adds ~6e-7
    # relative to T (test_rgb_extinction's notes), the surface's radiance ~1e-6 (Beer's law on its shadow chord,
    # the chord from float32 positions, sigma l ~ 2.3 times 6e-8; BRDF, E and cos products, a few ulp each), the
    # lit Lv as much: (n + 4) * 6e-7 relative
    scene = _slab(albedo=ALBEDO)
    ref = volkit.render(scene, 4, 4, step=D / 8, threshold=0.0)
    img = volkit.render(scene, 4, 4, step=D / 8, threshold=0.0, backend="gpu")
    np.testing.assert_allclose(img.radiance, ref.radiance, rtol=12 * 6e-7)
    np.testing.assert_allclose(img.transmittance, ref.transmittance, rtol=12 * 6e-7)
    # the heterogeneous lit medium with a plane and a sphere, shadow rays marched (the same program): the parity
    # bounds of docs/ARCHITECTURE.md against the CPU twin (the transfer function as its 256-entry table)
    rgb = _blobs(TINT)
    ref = volkit.render(gpu.cpu_twin(rgb), 12, 12)
    img = volkit.render(rgb, 12, 12, backend="gpu")
    for got, cpu in ((img.radiance, ref.radiance), (img.transmittance, ref.transmittance)):
        assert_gpu_parity(got, cpu)
    assert (ref.transmittance[..., 0] - ref.transmittance[..., 2]).max() > 0.1
    # a custom surface-shading stage is a Python function: refused on the GPU as for a scalar medium
    with pytest.raises(VolkitError, match=r"a custom surface_shade stage is a Python function"):
        volkit.render(rgb, 4, 4, surface_shade=S.shade, backend="gpu")
