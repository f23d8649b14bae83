"""The path tracer with surfaces (issue 12): diffuse bounces, checked against closed forms and the marcher.

Statistical tests: each compares a Monte Carlo mean with an exact expectation through its standard error (z-scores,
or a chi-square over pixels); the seeds are fixed, so each test is deterministic, and the thresholds (|z| < 4.5 per
pixel over 16 pixels, a chi-square p-value above 1e-4) make a false failure of a correct estimator unlikely
(below ~1e-4 per test).
"""

import numpy as np
import pytest
from scipy import stats

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import light as Lt
from volkit import surface as S
from volkit.acquire import constant, gaussian_blobs
from volkit.montecarlo import path_trace, sample_cosine

RHO = 0.6


def _slab(sigma, albedo=None):
    kw = {} if albedo is None else dict(albedo=[[albedo] * 3] * 2)
    return (constant(shape=(5, 5, 5), bounds=((-1.0, -1.0, 0.2), (1.0, 1.0, 0.6))),
            TransferFunction.from_points([0, 2], [sigma, sigma], [[0, 0, 0]] * 2, **kw))


def _top(height=1.0, z=5.0):
    return Camera(eye=(0, 0, z), target=(0, 0, z - 1), up=(0, 1, 0), projection="orthographic", ortho_height=height)


def test_one_bounce_over_a_lambert_plane_under_a_lit_slab_is_the_closed_form():
    # max_bounces = 1: emission, single scattering and the surface's direct light, the marcher's quantity, whose
    # closed form is exact here (test_surfaces.py): L = L_in + T_view rho / pi E cos(theta) T_light.
    sigma, a, E, th = 1.5, 0.8, 2.0, np.radians(30.0)
    vol, tf = _slab(sigma, a)
    scene = Scene(vol, tf, _top(), lights=(Lt.DirectionalLight((np.sin(th), 0, -np.cos(th)), E),),
                  surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),))
    img = path_trace(scene, 4, 4, spp=1500, max_bounces=1, seed=1)
    h, c = 0.4, np.cos(th)
    k = sigma / c
    want = (a * E / (4 * np.pi) * (1 - np.exp(-(sigma + k) * h)) * sigma / (sigma + k)
            + np.exp(-sigma * h) * RHO / np.pi * E * c * np.exp(-k * h))
    z = (img.radiance - want) / img.info["stderr"]
    assert np.all(np.abs(z) < 4.5), z[..., 0]
    pooled = np.sqrt(np.sum(img.info["stderr"][..., 0] ** 2)) / 16  # the 16 pixels' mean: independent paths
    assert abs(img.radiance[..., 0].mean() - want) < 4.5 * pooled and pooled < 0.01 * want  # resolves 1 % of it


@pytest.mark.parametrize("bounces", [1, 3])
def test_diffuse_bounces_between_two_parallel_planes_sum_the_geometric_series(bounces):
    # Two infinite Lambert planes face each other; ambient light L_a reaches every surface point unshadowed and is
    # reflected as rho L_a, and every diffuse bounce lands on the other plane: with N collisions a camera ray gathers
    # rho L_a (1 + rho + ... + rho^(N-1)) = rho L_a (1 - rho^N) / (1 - rho). Russian roulette makes it random.
    rho, La = 0.5, 0.3
    vol, tf = _slab(0.0)
    scene = Scene(vol, tf, _top(z=0.5), lights=(Lt.AmbientLight(La),),
                  surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(rho)), S.Plane((0, 0, 1), (0, 0, 1), S.Lambert(rho))))
    img = path_trace(scene, 4, 4, spp=1000, max_bounces=bounces, seed=2)
    want = rho * La * (1 - rho**bounces) / (1 - rho)
    se = np.sqrt(np.sum(img.info["stderr"][..., 0] ** 2)) / 16
    if bounces == 1:  # no roulette yet: exact
        np.testing.assert_allclose(img.radiance, want, rtol=1e-12)
    else:
        assert se > 0 and abs(img.radiance[..., 0].mean() - want) < 4.5 * se, (img.radiance[..., 0].mean(), want, se)


def test_one_bounce_path_tracing_of_smoke_over_a_floor_matches_the_marcher():
    # A heterogeneous scene with all the pieces: lit smoke, a floor and a sphere (V for the floor and the smoke), a
    # spot light and ambient light. The marcher at a fine step is the reference (its midpoint error, O(step^2), is
    # far below the standard errors here); sum over pixels of z^2 follows chi-square with one degree per pixel.
    vol = gaussian_blobs(shape=(16, 16, 16), centers=[[-0.2, 0.0, 0.2]], sigmas=[0.3])
    tf = TransferFunction.from_points([0, 0.05, 1], [0, 0, 4], [[0, 0, 0]] * 3, albedo=[[0.8, 0.7, 0.6]] * 3)
    scene = Scene(vol, tf, Camera.orbit(distance=3.5, azimuth=-50, elevation=30, fov=45), background=(0.1, 0.1, 0.1),
                  lights=(Lt.SpotLight((0.2, 0.1, 2.0), (0, 0, -1), 12.0, 20, 40), Lt.AmbientLight(0.05)),
                  surfaces=(S.Plane((0, 0, -1.0), (0, 0, 1), S.Lambert(RHO)), S.Sphere((0.5, 0.3, -0.6), 0.3)))
    ref = volkit.render(scene, 8, 8, step=0.01, threshold=0.0)
    img = path_trace(scene, 8, 8, spp=400, max_bounces=1, seed=5)
    se = img.info["stderr"]
    noisy = se > 0
    z2 = ((img.radiance - ref.radiance)[noisy] / se[noisy]) ** 2
    assert noisy.sum() > 100 and stats.chi2.sf(z2.sum(), noisy.sum()) > 1e-4, (z2.sum(), noisy.sum())
    np.testing.assert_allclose(img.radiance[~noisy], ref.radiance[~noisy], rtol=1e-9, atol=1e-12)  # deterministic


def test_cosine_sampling_has_the_cosine_density():
    # chi-square of cos(theta) in 10 bins against the density 2 cos(theta) of cos(theta) under cos/pi sampling
    rng = np.random.default_rng(3)
    n = np.tile([0.3, -0.2, 0.9], (20000, 1)) / np.linalg.norm([0.3, -0.2, 0.9])
    w = sample_cosine(n, rng)
    np.testing.assert_allclose(np.linalg.norm(w, axis=1), 1.0, rtol=1e-12)
    c = np.sum(w * n, axis=1)
    edges = np.linspace(0, 1, 11)
    expected = len(c) * np.diff(edges**2)
    observed, _ = np.histogram(c, edges)
    assert stats.chisquare(observed, expected).pvalue > 1e-4


@pytest.mark.gpu
@pytest.mark.usefixtures("gpu_context")
def test_the_gpu_path_tracer_sums_the_same_series_and_closed_form():
    # The GLSL twin (march_path.glsl with VOLKIT_SURFACES) draws its own random numbers: it must agree with the
    # same exact expectations in distribution: the two facing planes over 3 bounces, and one bounce over the lit slab.
    rho, La = 0.5, 0.3
    vol, tf = _slab(0.0, albedo=0.5)  # an empty medium that "scatters": the lit slab's shader, compiled once
    planes = Scene(vol, tf, _top(z=0.5), lights=(Lt.AmbientLight(La),),
                   surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(rho)), S.Plane((0, 0, 1), (0, 0, 1), S.Lambert(rho))))
    assert planes.lit
    img = path_trace(planes, 4, 4, spp=1000, max_bounces=3, seed=2, backend="gpu")
    want = rho * La * (1 - rho**3) / (1 - rho)
    se = np.sqrt(np.sum(img.info["stderr"][..., 0] ** 2)) / 16
    assert se > 0 and abs(img.radiance[..., 0].mean() - want) < 4.5 * se, (img.radiance[..., 0].mean(), want, se)
    sigma, a, E, th = 1.5, 0.8, 2.0, np.radians(30.0)
    vol, tf = _slab(sigma, a)
    slab = Scene(vol, tf, _top(), lights=(Lt.DirectionalLight((np.sin(th), 0, -np.cos(th)), E),),
                 surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),))
    img = path_trace(slab, 4, 4, spp=1500, max_bounces=1, seed=1, backend="gpu")
    h, c = 0.4, np.cos(th)
    k = sigma / c
    want = (a * E / (4 * np.pi) * (1 - np.exp(-(sigma + k) * h)) * sigma / (sigma + k)
            + np.exp(-sigma * h) * RHO / np.pi * E * c * np.exp(-k * h))
    se = np.sqrt(np.sum(img.info["stderr"][..., 0] ** 2)) / 16
    assert abs(img.radiance[..., 0].mean() - want) < 4.5 * se and se < 0.01 * want, (img.radiance[..., 0].mean(), want)


@pytest.mark.gpu
@pytest.mark.usefixtures("gpu_context")
def test_the_gpu_path_tracer_bounces_between_two_triangle_meshes_as_between_the_planes():
    # The facing planes of the series above, each now a square of two triangles 200 wide (surfaces.glsl's
    # Moller-Trumbore): a path escapes between them with probability ~1 / (1 + 100^2) per bounce, a bias of ~1e-4
    # relative, far below the standard error (~0.4 % here; the test allows 4.5 of them).
    rho, La = 0.5, 0.3
    vol, tf = _slab(0.0, albedo=0.5)

    def square(z):
        return S.Mesh([[-100, -100, z], [100, -100, z], [100, 100, z], [-100, 100, z]], [[0, 1, 2], [0, 2, 3]],
                      S.Lambert(rho))

    planes = Scene(vol, tf, _top(z=0.5), lights=(Lt.AmbientLight(La),), surfaces=(square(0.0), square(1.0)))
    img = path_trace(planes, 4, 4, spp=1000, max_bounces=3, seed=2, backend="gpu")
    want = rho * La * (1 - rho**3) / (1 - rho)
    se = np.sqrt(np.sum(img.info["stderr"][..., 0] ** 2)) / 16
    assert se > 0 and abs(img.radiance[..., 0].mean() - want) < 4.5 * se, (img.radiance[..., 0].mean(), want, se)
