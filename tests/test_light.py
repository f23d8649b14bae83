"""Lighting stage: single scattering, shadow rays, phase functions (slides 32-41)."""

import numpy as np
import pytest
from scipy.integrate import quad

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, render, trace
from volkit import light as Lt
from volkit.acquire import constant, gaussian_blobs


def _slab_scene(sigma=2.0, albedo=0.8, lights=None):
    vol = constant(shape=(4, 4, 4), value=1.0)
    tf = TransferFunction.from_points([0, 2], [sigma, sigma], [[0, 0, 0]] * 2, albedo=[[albedo] * 3] * 2)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.0)
    lights = lights if lights is not None else [Lt.DirectionalLight(direction=(0, 0, -1), irradiance=(1, 1, 1))]
    return Scene(vol, tf, cam, lights=tuple(lights))


def test_directional_light_in_a_homogeneous_box_matches_closed_form():
    # Light enters the top face z = 1 going down, the camera looks down too. At depth
    # s both the shadow ray and the camera ray have transmittance exp(-sigma s), so
    #   L = int_0^l sigma e^{-sigma s} a E/(4 pi) e^{-sigma s} ds = a E/(4 pi) (1 - e^{-2 sigma l}) / 2.
    # The marcher takes Lv at each interval midpoint: its error is below
    # l h^2 Lv0 sigma^3 (1/12 + 1/8) (first- and second-derivative terms of the
    # midpoint expansion of each interval), about 1.3e-4 for the values below.
    sigma, a, l, h = 2.0, 0.8, 2.0, 0.01
    scene = _slab_scene(sigma, a)
    img = render(scene, 4, 4, step=h, threshold=0)
    exact = a / (4 * np.pi) * (1 - np.exp(-2 * sigma * l)) / 2
    bound = l * h * h * (a / (4 * np.pi)) * sigma**3 * (1 / 12 + 1 / 8)
    assert img.info["march"] == "front_to_back"  # lit media are not homogeneous in Lv
    np.testing.assert_allclose(img.radiance, exact, rtol=0, atol=bound)
    # and the error really is second order: a 4x coarser step is ~16x worse
    coarse = render(scene, 1, 1, step=4 * h, threshold=0).radiance[0, 0, 0]
    ratio = abs(coarse - exact) / abs(img.radiance[0, 0, 0] - exact)
    assert 12 < ratio < 20


def test_point_light_samples_follow_the_inverse_square_law():
    # Each sample's Lv must equal a I p / d^2 T_shadow with the closed-form shadow
    # transmittance exp(-sigma * chord-to-light) of the homogeneous box.
    pos = np.array([0.3, 0.2, 3.0])
    scene = _slab_scene(0.7, 0.5, [Lt.PointLight(position=pos, intensity=(2.0, 1.0, 0.5))])
    rec = trace(scene, (0.1, -0.2, 4.0), (0, 0, -1), step=0.1, threshold=0)
    p = rec.position
    d = np.linalg.norm(pos - p, axis=1)
    w = (pos - p) / d[:, None]
    t_exit = (1.0 - p[:, 2]) / w[:, 2]  # the light is above the top face z = 1
    T = np.exp(-0.7 * t_exit)
    expect = 0.5 / (4 * np.pi) * np.array([2.0, 1.0, 0.5]) / (d * d)[:, None] * T[:, None]
    np.testing.assert_allclose(rec.emission, expect, rtol=1e-12)


def test_ray_marched_shadow_matches_erf_closed_form():
    # Shadow rays through a Gaussian blob: the optical depth has an erf closed
    # form (see test_march); midpoint error bound l h^2 k a / (24 s^2).
    from volkit.acquire.procedural import gaussian_optical_depth

    k, a, s, c = 3.0, 1.0, 0.3, np.zeros(3)

    def field(p):
        v = a * np.exp(-np.sum((p - c) ** 2, axis=1) / (2 * s * s))
        return v, k * v, np.zeros((len(p), 3))

    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.9, 0.9, (50, 3))
    w = rng.normal(size=(50, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    h = 0.01
    T = Lt.shadow_transmittance(field, pts, w, np.full(50, np.inf), -np.ones(3), np.ones(3), h)
    te, tx = volkit.march.intersect_box(pts, w, -np.ones(3), np.ones(3))
    taus = gaussian_optical_depth(pts, w, te, tx, center=c, sigma=s, amplitude=a, density=k)
    for i in range(50):
        tau = taus[i]
        assert abs(T[i] - np.exp(-tau)) <= (tx[i] - te[i]) * h * h * k * a / (24 * s * s) + 1e-13


def test_no_shadow_rays_without_lights_or_albedo():
    calls = []

    def counting_shadow(*args):
        calls.append(len(args[1]))
        return Lt.shadow_transmittance(*args)

    vol = gaussian_blobs(shape=(12, 12, 12))
    cam = Camera(eye=(0, 0, 4), up=(0, 1, 0))
    lights = (Lt.PointLight(position=(0, 0, 3), intensity=(1, 1, 1)),)
    dark = TransferFunction.preset("ramp", density=2)  # no albedo: emission-absorption only
    render(Scene(vol, dark, cam, lights=lights), 8, 8, shadow=counting_shadow)
    render(Scene(vol, TransferFunction.preset("ramp", albedo=0.5), cam), 8, 8, shadow=counting_shadow)
    assert calls == []
    # zero-albedo samples get no shadow rays either
    partial = TransferFunction.from_points([0, 0.5, 1], [0, 1, 2], [[0, 0, 0]] * 3, albedo=[[0] * 3, [0] * 3, [0.9] * 3])
    render(Scene(vol, partial, cam, lights=lights), 8, 8, shadow=counting_shadow)
    full = render(Scene(vol, TransferFunction.preset("ramp", albedo=0.9), cam, lights=lights), 8, 8)
    assert 0 < sum(calls) < full.info["samples"]


def test_ambient_light_is_unshadowed_albedo_times_radiance():
    # Slide 32: Lv = L_a rho_v everywhere, so L = a L_a (1 - T) like an emissive medium.
    scene = _slab_scene(1.5, 0.6, [Lt.AmbientLight(radiance=(0.5, 0.25, 1.0))])
    img = render(scene, 3, 3, threshold=0)
    T = np.exp(-1.5 * 2.0)
    np.testing.assert_allclose(img.radiance, np.broadcast_to(0.6 * np.array([0.5, 0.25, 1.0]) * (1 - T), (3, 3, 3)), rtol=1e-12)


@pytest.mark.parametrize("g", [-0.7, 0.0, 0.4, 0.9])
def test_henyey_greenstein_normalised_with_mean_cosine_g(g):
    p = Lt.henyey_greenstein(g)
    norm = quad(lambda c: 2 * np.pi * p(c), -1, 1, points=[1.0])[0]
    mean = quad(lambda c: 2 * np.pi * c * p(c), -1, 1, points=[1.0])[0]
    assert norm == pytest.approx(1.0, abs=1e-8) and mean == pytest.approx(g, abs=1e-8)
    if g == 0.0:
        assert p(0.3) == pytest.approx(Lt.isotropic(0.3))


def test_forward_scattering_brightens_a_backlit_medium():
    # Camera looking towards the light: g > 0 sends more light to the eye than g < 0.
    base = _slab_scene(1.0, 0.9, [Lt.DirectionalLight(direction=(0, 0, 1), irradiance=(1, 1, 1))])
    fwd = Scene(base.volume, base.transfer, base.camera, lights=base.lights, phase=Lt.henyey_greenstein(0.6))
    back = Scene(base.volume, base.transfer, base.camera, lights=base.lights, phase=Lt.henyey_greenstein(-0.6))
    assert render(fwd, 2, 2).radiance.mean() > 3 * render(back, 2, 2).radiance.mean()


def test_lit_scene_file_and_errors(tmp_path):
    s = volkit.load_scene("smoke_lit")
    assert s.lit and len(s.lights) == 2
    with pytest.raises(VolkitError, match="type must be one of"):
        Lt.parse_light({"type": "laser"})
    with pytest.raises(VolkitError, match="unknown key"):
        Lt.parse_light({"type": "point", "position": [0, 0, 0], "colour": 1})
    with pytest.raises(VolkitError, match="g must lie"):
        Lt.henyey_greenstein(1.0)
    with pytest.raises(VolkitError, match="runs on the CPU only"):
        render(s, 4, 4, backend="gpu", shadow=Lt.shadow_transmittance)
