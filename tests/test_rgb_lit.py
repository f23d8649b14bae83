"""A coloured medium under lights: single scattering with one shadow transmittance per RGB channel, both engines.

The closed form (slides 31, 37, 40 per channel c). A homogeneous slab of thickness ``D`` (faces ``z = +-D/2``, wide
in x and y), extinction ``sigma_c``, albedo ``a_c``, emission ``Le_c``, seen by orthographic camera rays travelling
along ``-z`` in front of a background ``B_c``, lit by a directional light of irradiance ``E_c`` that travels along
``-(sin th, 0, cos th)`` (so the shadow ray from depth ``s`` behind the front face runs towards the camera's side
and leaves the slab after ``l(s) = s / mu``, ``mu = cos th``). With the isotropic phase ``p = 1 / (4 pi)`` the
source term is ``Lv_c(s) = Le_c + a_c p E_c exp(-sigma_c s / mu)`` and

    L_c = int_0^D sigma_c exp(-sigma_c s) Lv_c(s) ds + exp(-sigma_c D) B_c
        = Le_c (1 - e^{-sigma_c D}) + a_c p E_c (1 - e^{-sigma_c D (1 + 1/mu)}) / (1 + 1/mu) + e^{-sigma_c D} B_c

(the in-scattered term is ``int sigma e^{-sigma s (1 + 1/mu)} ds``). The shadow chords of a homogeneous slab are
exact (Beer's law in closed form, or the midpoint shadow march, whose product of ``exp(-sigma dt)`` is
``exp(-sigma l)`` to rounding), so the marchers' only error is the camera rule's. With equal intervals ``h`` it
is known exactly: interval ``k`` starting at ``t_k`` weighs ``f(t) = a p E exp(-kappa t)``, ``kappa = sigma / mu``,
by ``T(t_k) (1 - e^{-sigma h}) q`` with ``q = f(t_k + h/2) / f(t_k) = e^{-kappa h / 2}`` (midpoint), ``1`` (left
Riemann), ``(1 + e^{-kappa h}) / 2`` (trapezoid), where the exact interval holds
``T(t_k) f(t_k) sigma / (sigma + kappa) (1 - e^{-(sigma + kappa) h})``. The ratio is the same for every interval,
so each marcher's in-scattered term is the closed form times
``rho(h) = (1 - e^{-sigma h}) q / (sigma / (sigma + kappa) (1 - e^{-(sigma + kappa) h}))``: to rounding (a few
ulp per interval, 1e-12 relative), while ``rho - 1`` is the rule's error, O(h^2) for the midpoint and trapezoid
rules and O(h) for the left sum (halving h divides it by ~4 or ~2).
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, gpu
from volkit import light as Lt
from volkit.acquire import constant, gaussian_blobs

from gpu_parity import assert_gpu_parity

SIG = np.array([0.3, 1.1, 2.5])
ALBEDO = np.array([0.9, 0.6, 0.3])
LE = np.array([0.01, 0.02, 0.03])
E = np.array([8.0, 7.0, 6.0])
BG = np.array([0.02, 0.03, 0.04])
D = 0.8  # the slab's thickness along the camera rays
MU = 0.8  # cos th of the light's direction (sin th = 0.6): shadow chords s / mu
P = 1.0 / (4.0 * np.pi)  # isotropic phase


def _slab(sigma=SIG, lights=None, **kw):
    # wide in x (+-2): a shadow chord from |x| <= 0.5 shifts by at most D tan th = 0.6 and leaves by the front face
    vol = constant(shape=(5, 5, 5), bounds=((-2.0, -2.0, -0.5 * D), (2.0, 2.0, 0.5 * D)))
    tf = TransferFunction.from_points([0, 2], [sigma, sigma], [LE, LE], albedo=[ALBEDO, ALBEDO])
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.0)
    if lights is None:
        lights = (Lt.DirectionalLight((-0.6, 0.0, -MU), E),)
    return Scene(vol, tf, cam, background=tuple(BG), lights=lights, **kw)


def _closed_form(sigma=SIG):
    """``(emission and background part, in-scattered part)`` of L per channel (module notes)."""
    T = np.exp(-sigma * D)
    k = 1.0 + 1.0 / MU
    return LE * (1 - T) + T * BG, ALBEDO * P * E * (1 - np.exp(-sigma * D * k)) / k


def _rule_factor(rule, h, sigma=SIG):
    """rho(h): the marcher's in-scattered term over the closed form's (module notes)."""
    kappa = sigma / MU
    q = {"front_to_back": np.exp(-0.5 * kappa * h), "left_riemann": 1.0,
         "trapezoid": 0.5 * (1 + np.exp(-kappa * h)), "closed_form": np.exp(-0.5 * kappa * h)}[rule]
    return (1 - np.exp(-sigma * h)) * q / (sigma / (sigma + kappa) * (1 - np.exp(-(sigma + kappa) * h)))


@pytest.fixture(scope="module")
def slab_renders():
    """Every carrying marcher at steps D/8 and D/16 (the closed form's one interval is h = D), 4x4 pixels."""
    scene = _slab()
    out = {}
    for march in volkit.march.RGB_MARCHERS:
        for n in ((1,) if march == "closed_form" else (8, 16)):  # (the closed form ignores step, D / 8 for the
            out[march, n] = volkit.render(scene, 4, 4, march=march, step=D / max(n, 8), threshold=0.0)  # warning)
    return out


def test_a_lit_tinting_slab_scatters_the_closed_form_per_channel(slab_renders):
    base, scatter = _closed_form()
    errors = {}
    for (march, n), img in slab_renders.items():
        assert img.transmittance.shape == (4, 4, 3)
        np.testing.assert_allclose(img.transmittance, np.broadcast_to(np.exp(-SIG * D), (4, 4, 3)), rtol=1e-12)
        rho = _rule_factor(march, D / n)  # (h = D for the closed form's one interval)
        # each marcher's sum, known exactly (module notes): to rounding
        np.testing.assert_allclose(img.radiance, np.broadcast_to(base + rho * scatter, (4, 4, 3)), rtol=1e-12,
                                   err_msg=f"{march} n={n}")
        errors[march, n] = np.abs(img.radiance[0, 0] - (base + scatter)) / (base + scatter)
    # the shadow rays marched (midpoint, shadow_step 0.07: the product of exp(-sigma dt) is Beer's law to rounding)
    # instead of Beer's law in closed form: the same image
    marched = volkit.render(_slab(), 4, 4, step=D / 8, threshold=0.0, shadow=Lt.shadow_transmittance, shadow_step=0.07)
    np.testing.assert_allclose(marched.radiance, slab_renders["front_to_back", 8].radiance, rtol=1e-12)
    # against the continuum: the rule's order, per channel (blue, sigma D = 2, has the largest error)
    for march, order in (("front_to_back", 2), ("trapezoid", 2), ("left_riemann", 1)):
        ratio = errors[march, 8] / errors[march, 16]
        np.testing.assert_allclose(ratio, 2.0**order, rtol=0.15, err_msg=march)
    # the in-scattered light is most of the signal in every channel (the comparison tests the lighting)
    assert np.all(scatter > base)


# A heterogeneous medium under every light source kind, Henyey-Greenstein scattering and shadow rays that terminate
# early: a point, a directional light, a spot light whose cone cuts the volume, a projector with a 2x2 picture and
# ambient light.
LIGHTS = (Lt.PointLight((1.5, 1.0, 2.0), (6.0, 5.0, 4.0)), Lt.DirectionalLight((-1.0, -0.5, -0.3), (0.8, 0.9, 1.0)),
          Lt.SpotLight((0.0, 2.5, 0.5), (0.0, -1.0, -0.2), (9.0, 9.0, 9.0), inner_angle=10.0, outer_angle=25.0),
          Lt.ProjectiveLight((-2.0, 0.5, 1.5), texture=((1.0, 0.2), (0.3, 1.0)), fov=50.0, intensity=(5.0, 5.0, 5.0)),
          Lt.AmbientLight((0.05, 0.04, 0.03)))


def _lit_blobs(sigma, lights=LIGHTS, **kw):
    vol = gaussian_blobs(shape=(12, 12, 12), centers=[[-0.2, 0.1, 0.0], [0.3, -0.2, 0.1]], sigmas=[0.25, 0.2])
    tf = TransferFunction.from_points([0, 0.1, 1], sigma, [[0, 0, 0], [0.03, 0.02, 0.01], [0.09, 0.06, 0.02]],
                                      albedo=[[0.0, 0.0, 0.0], [0.8, 0.7, 0.5], [0.9, 0.9, 0.6]])
    return Scene(vol, tf, Camera.orbit(distance=3.5, azimuth=30, elevation=20), background=(0.02, 0.03, 0.04),
                 lights=lights, phase=Lt.henyey_greenstein(0.4), **kw)


TINT = [[0, 0, 0], [0.2, 0.5, 1.0], [2.0, 4.0, 8.0]]
GREY = [0.0, 0.5, 6.0]


def test_an_rgb_extinction_s_s_s_under_lights_renders_as_the_scalar_s():
    # the same float64 operations per channel: exp(-s dt) products along camera and shadow rays, the in-scattered
    # (phase T) E, composited T (1 - b) Lv; only the order of the per-channel sums differs (the scalar path sums
    # sample contributions with a matrix product), a few ulp of the radiance (1e-12 relative)
    # (the spot light and the projector only shape E, the same in both: the GPU test below lights with them)
    two = (LIGHTS[0], LIGHTS[1], LIGHTS[4])
    scalar, rgb = _lit_blobs(GREY, two), _lit_blobs(np.repeat(np.asarray(GREY)[:, None], 3, axis=1), two)
    assert not scalar.transfer.rgb_extinction and rgb.transfer.rgb_extinction
    for kw, size in ((dict(seed=3, threshold=0.05, shadow_step=0.12), 16),
                     (dict(march="trapezoid", threshold=0.0, shadow_step=0.12), 8)):
        a, b = volkit.render(scalar, size, size, **kw), volkit.render(rgb, size, size, **kw)
        assert a.radiance.max() > 0.05  # lit: the scattered light is the image
        np.testing.assert_allclose(b.radiance, a.radiance, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(b.transmittance, np.repeat(a.transmittance[..., None], 3, axis=-1), rtol=1e-12,
                                   atol=1e-15)
        np.testing.assert_array_equal(b.samples, a.samples)
    # a traced lit pixel of a tinting medium is the rendered one, L and T per channel
    img = volkit.render(_lit_blobs(TINT, two), 8, 8, shadow_step=0.12)
    rec = volkit.trace_pixel(_lit_blobs(TINT, two), 4, 3, 8, 8, shadow_step=0.12)
    np.testing.assert_allclose(rec.L, img.radiance[3, 4], rtol=1e-12)
    np.testing.assert_allclose(rec.T, img.transmittance[3, 4], rtol=1e-12)


def test_a_shadow_stage_with_one_transmittance_is_refused_for_a_coloured_medium():
    def grey_shadow(field, points, to_light, distance, lower, upper, step, threshold):
        return np.ones(len(points))

    with pytest.raises(VolkitError, match=r"^shadow='grey_shadow' returned transmittances of shape \(\d+,\); .* "
                                          r"shape \(\d+, 3\), one per RGB channel"):
        volkit.render(_lit_blobs(TINT), 4, 4, shadow=grey_shadow)


def test_what_a_lit_coloured_medium_cannot_carry_is_refused_by_name():
    from volkit.gpu.explore import Explorer

    lit = _lit_blobs(TINT, lights=LIGHTS[:2])
    cases = [
        (lambda: volkit.render(lit, 4, 4, shading="phong"), r"gradient shading \(shading=\)"),
        (lambda: volkit.render(lit, 4, 4, classify="preintegrated"), r"classify='preintegrated' classifies with one"),
        (lambda: volkit.render(lit, 4, 4, march=volkit.iso_medium.isosurface_in_medium(0.5)),
         r"march='iso_medium' carries one transmittance per ray"),
        (lambda: volkit.render(lit, 4, 4, march=volkit.accel.adaptive()), r"march='adaptive' carries one"),
        (lambda: volkit.montecarlo.path_trace(lit, 2, 2, spp=1), r"the path tracer samples free flights"),
    ]
    for call, message in cases:
        with pytest.raises(VolkitError, match=r"gives one extinction per RGB channel .*" + message):
            call()
    with pytest.raises(VolkitError, match=r"this scene's sigma_t is per RGB channel"):
        Explorer(lit, 16, 16)


@pytest.mark.gpu
@pytest.mark.usefixtures("gpu_context")
def test_the_gpu_lights_a_coloured_medium_like_the_closed_form_and_its_cpu_twin():
    # the slab (module notes) at h = D / 8: the GPU against the float64 render, which is the closed form times rho.
    # float32 per channel: each of the n = 8 camera intervals adds ~6e-7 relative to T (extinction_rgb tests), the
    # lit Lv ~1e-6 (Beer's law on the shadow chord, its length from float32 positions, phase, albedo and E products,
    # a few ulp each): (n + 4) * 6e-7 relative
    scene = _slab()
    ref = volkit.render(scene, 4, 4, step=D / 8, threshold=0.0)
    img = volkit.render(scene, 4, 4, step=D / 8, threshold=0.0, backend="gpu")
    np.testing.assert_allclose(img.radiance, ref.radiance, rtol=12 * 6e-7)
    np.testing.assert_allclose(img.transmittance, ref.transmittance, rtol=12 * 6e-7)
    # the heterogeneous medium under every light kind, shadow rays marched: the parity bounds of docs/ARCHITECTURE.md
    # against the CPU twin (the transfer function as its 256-entry table)
    rgb = _lit_blobs(TINT)
    ref = volkit.render(gpu.cpu_twin(rgb), 16, 16)
    img = volkit.render(rgb, 16, 16, backend="gpu")
    for got, cpu in ((img.radiance, ref.radiance), (img.transmittance, ref.transmittance)):
        assert_gpu_parity(got, cpu)
    assert ref.radiance.max() > 0.05 and (ref.transmittance[..., 0] - ref.transmittance[..., 2]).max() > 0.1
    # what the GPU does not light refuses by name: its other rules (surfaces in it: tests/test_rgb_surfaces.py)
    with pytest.raises(VolkitError, match=r"GPU lighting supports front_to_back marching .* march='trapezoid'"):
        volkit.render(rgb, 4, 4, march="trapezoid", backend="gpu")
