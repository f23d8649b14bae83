"""Multiple scattering against a closed form: an infinite homogeneous medium under uniform illumination.

In a homogeneous medium filling all space, lit by uniform (ambient) radiance E and glowing with volume
radiance Lv, the radiance is the same at every point and in every direction, so the radiative transfer
equation of lesson 08 (in volkit's convention, ``dL/ds = -sigma_t L + sigma_t Lv + sigma_s (E + L_in)``,
with an isotropic phase function ``L_in = L``) reduces to ``0 = -sigma_t L + sigma_t Lv + sigma_s (E + L)``:

    L = (Lv + a E) / (1 - a) = (Lv + a E) * sum_k a^k,      a = sigma_s / sigma_t,

the geometric series of the collision orders (Chandrasekhar, *Radiative Transfer*, 1950, ch. I; Novak et
al., "Monte Carlo methods for volumetric light transport simulation", CGF 2018, sec. 2). A path tracer
with at most K collisions per path estimates the partial sum ``(Lv + a E) (1 - a^K) / (1 - a)``: each
collision scores ``Lv + a E`` (emission, and the uniform light scattered once) and the path goes on with
probability a.

"Infinite" here: a box of optical half-width sigma_t * 1 = 400 around the camera. A path of K = 60
collisions random-walks about sqrt(K) mean free paths, 0.02 units, so no path (and no camera ray: its
transmittance to the wall is exp(-400)) ever reaches the walls; the background is never seen.
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume
from volkit import light as Lt
from volkit.montecarlo import path_trace

SIGMA_T = 400.0
LV = np.array([0.05, 0.02, 0.01])
E = np.array([0.3, 0.5, 0.7])


def infinite_medium(albedo):
    vol = Volume(np.full((4, 4, 4), 0.5), spacing=2 / 3, origin=(-1, -1, -1))  # the box [-1, 1]^3
    tf = TransferFunction.from_points([0.0, 1.0], [SIGMA_T, SIGMA_T], [LV, LV], albedo=[albedo, albedo])
    cam = Camera(eye=(0.0, 0.0, 0.0), target=(0.0, 0.0, -1.0), fov=60.0)  # inside the medium
    return Scene(vol, tf, cam, background=(9.0, 9.0, 9.0), lights=(Lt.AmbientLight(radiance=tuple(E)),))


def batch_z(image, expected):
    """z-score of the image mean against ``expected``, from the spread of the pixel means.

    Every pixel has the same expectation, and its paths are independent of other pixels' (one generator,
    disjoint draws), so the W*H pixel means are i.i.d. batch means: their sample standard deviation over
    sqrt(W*H) is the standard error of their mean (no assumption on the distribution of one path).
    """
    batches = image.radiance.reshape(-1, 3)
    se = batches.std(axis=0, ddof=1) / np.sqrt(len(batches))
    return (batches.mean(axis=0) - expected) / se, se


# Russian roulette continues a path with probability q = the largest channel of its throughput times the
# albedo (pbrt's rule) and divides the throughput by q, so no channel's weight exceeds 1 after a collision:
# each channel's second moment is at most its first, finite at any albedo.
@pytest.mark.parametrize("albedo", [(0.9, 0.9, 0.9), (0.7, 0.6, 0.5), (0.9, 0.6, 0.3)])
def test_infinite_medium_sums_the_geometric_series(albedo):
    a = np.asarray(albedo)
    K = 60
    image = path_trace(infinite_medium(albedo), 24, 24, spp=12, max_bounces=K, seed=11)
    expected = (LV + a * E) * (1 - a**K) / (1 - a)  # a^60 <= 2e-3 of the sum for a = 0.9, 1e-18 for 0.5
    z, se = batch_z(image, expected)
    # 6912 paths: the standard error is about 1.1 % of L for a = 0.9 (the collision count is geometric,
    # sd sqrt(a) / (1 - a) ~ 9.5 around a mean of 10; / sqrt(6912)). |z| < 4 per channel: a false alarm has
    # probability 6e-5 per channel; a 5 % error (one collision order too few is a 10 % error for a = 0.9)
    # gives |z| > 4.
    assert np.all(np.abs(z) < 4), (image.radiance.reshape(-1, 3).mean(axis=0), expected, z)
    assert np.all(se < 0.02 * expected)  # the test has the power the comment claims
    # Regression for (0.9, 0.6, 0.3): roulette on the mean albedo (q = 0.6) weighted red by (0.9 / 0.6)^k,
    # a second moment growing like (0.81 / 0.6)^k = 1.35^k: red came out 2.43 against 3.19 (z = -6).
    # The truncation is visible: the infinite sum (Lv + aE) / (1 - a) is the limit, approached from below.
    limit = (LV + a * E) / (1 - a)
    assert np.all(expected <= limit)


@pytest.mark.gpu
@pytest.mark.usefixtures("gpu_context")
def test_coloured_albedo_on_the_gpu_sums_the_geometric_series():
    """The GPU twin's roulette (glsl/march_path.glsl) against the same closed form, albedo (0.9, 0.6, 0.3).

    Roulette on the mean albedo made red's variance infinite there too (regression). 16 x 16 pixels x 24
    paths = 6144 paths: red's standard error is ~1.2 % of L (as above), so |z| < 4 per channel has false-alarm
    probability 6e-5 and a 5 % bias is found.
    """
    a = np.array([0.9, 0.6, 0.3])
    K = 60
    image = path_trace(infinite_medium(tuple(a)), 16, 16, spp=24, max_bounces=K, seed=13, backend="gpu")
    expected = (LV + a * E) * (1 - a**K) / (1 - a)
    z, se = batch_z(image, expected)
    assert np.all(np.abs(z) < 4), (image.radiance.reshape(-1, 3).mean(axis=0), expected, z)
    assert np.all(se < 0.02 * expected)


def test_each_collision_order_adds_a_power_of_the_albedo():
    """K = 1, 2, 3 collisions: the partial sums 1, 1 + a, 1 + a + a^2 (times Lv + a E), against the same
    statistical test -- single scattering alone is (Lv + a E), a tenth of the a = 0.9 limit."""
    albedo = (0.9, 0.6, 0.3)  # few collision orders: the variance stays finite for any albedo
    a = np.asarray(albedo)
    for K in (2, 3):
        image = path_trace(infinite_medium(albedo), 16, 16, spp=8, max_bounces=K, seed=20 + K)
        expected = (LV + a * E) * sum(a**k for k in range(K))
        z, _ = batch_z(image, expected)
        assert np.all(np.abs(z) < 4), (K, z)
    # With one collision each path scores exactly Lv + a E: no variance at all.
    one = path_trace(infinite_medium(albedo), 4, 4, spp=4, max_bounces=1, seed=1)
    np.testing.assert_allclose(one.radiance, np.broadcast_to(LV + a * E, one.radiance.shape), rtol=1e-12)
