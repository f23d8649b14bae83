"""Residual ratio tracking (Novak, Selle, Jarosz 2014), checked against closed forms and ratio tracking.

``T = exp(-tau_c) E[prod (1 - (sigma_t - sigma_c) / sigma_r)]`` over tentative collisions at rate ``sigma_r``.
The media here have closed-form optical depths: a linear ramp (trilinear reconstruction of linear data is
exact, so ``tau`` along any chord is ``sigma(midpoint) x length``) and a constant. Its moments are closed
forms too: tentative collisions are a Poisson process of rate ``sigma_r``, each multiplying by
``w = 1 - (sigma_t - sigma_c) / sigma_r``, so ``E[prod w^p] = exp(-int sigma_r (1 - w^p) dt)``.
"""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError
from volkit import light as Lt
from volkit import montecarlo as MC

sys.path.insert(0, str(Path(__file__).parent))
from mc_stats import pooled_pvalue  # noqa: E402
from test_montecarlo import ALPHA, seeded_renders  # noqa: E402

Z = stats.norm.isf(ALPHA / 2)  # two-sided z bound at ALPHA: 3.29


def _ramp(n=9, a=0.5, b=0.5, k=6.0):
    """sigma_t(x) = k (a + b (x + 1) / 2) on [-1, 1]^3: from k a to k (a + b) along x, linear (trilinear is exact)."""
    x = np.linspace(0.0, 1.0, n)
    data = np.broadcast_to((a + b * x)[:, None, None], (n, n, n)).copy()
    vol = volkit.Volume(data, spacing=2.0 / (n - 1), origin=(-1, -1, -1))
    tf = TransferFunction.from_points([0, 1], [0, k], [[0.0] * 3] * 2)
    scene = Scene(vol, tf, Camera(eye=(0, -3, 0), target=(0, 0, 0), up=(0, 0, 1)))
    recon = volkit.reconstruct.get_filter("trilinear")

    def field(p):
        return volkit.classify.post(vol, tf, p, recon)

    def sigma(p):  # the closed form
        return k * (a + b * (p[..., 0] + 1) / 2)

    return scene, field, sigma


def _random_chords(n, rng):
    """Chords from random points of the box to its boundary, in random directions."""
    o = rng.uniform(-0.95, 0.95, (n, 3))
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1)[:, None]
    _, tx = volkit.march.intersect_box(o, d, -np.ones(3), np.ones(3))
    return o, d, np.zeros(n), tx


def test_residual_tracking_is_unbiased_on_a_linear_ramp():
    # On random chords through the ramp (sigma_t from 3 to 6: tau up to ~12), each estimate divided by its
    # chord's exact T = exp(-sigma(midpoint) length) has mean 1: a z-test at ALPHA (|z| < 3.29) with the
    # sample standard deviation (finite variance: weights in [0, 1]). Both controls: per-brick minorants
    # (residual_grid, bricks of 2 cells: 4 along x) and one constant (the global minimum 3, sigma_r = 3).
    scene, field, sigma = _ramp()
    rng = np.random.default_rng(11)
    n = 20000
    o, d, te, tx = _random_chords(n, rng)
    T = np.exp(-sigma(o + 0.5 * tx[:, None] * d) * tx)
    control, residual = MC.residual_grid(scene, brick=2)
    assert control.sigma.shape == (4, 4, 4)
    np.testing.assert_allclose(control.sigma[:, 0, 0], 3.0 + 0.75 * np.arange(4), rtol=1e-12)  # each brick's minimum
    np.testing.assert_allclose(residual.sigma, 0.75, rtol=1e-12)  # and its maximum minus it
    for c, r, seed in ((control, residual, 1), (3.0, 3.0, 2)):
        ratio = MC.residual_ratio_tracking_transmittance(field, o, d, te, tx, c, r, np.random.default_rng(seed)) / T
        z = (ratio.mean() - 1.0) / (ratio.std(ddof=1) / np.sqrt(n))
        assert abs(z) < Z, (c, z)


def test_residual_tracking_is_exact_where_the_control_is_the_extinction():
    # A homogeneous medium: sigma_c = sigma_t. With sigma_r = 0 there is no tentative collision (no field
    # evaluation) and the estimate is exp(-sigma_t length) itself; with sigma_r > 0 every collision weighs
    # exactly 1 - 0 / sigma_r = 1. Zero variance both ways, so exact to rounding (1e-12).
    n = 5
    vol = volkit.Volume(np.full((n, n, n), 0.6), spacing=0.5, origin=(-1, -1, -1))
    tf = TransferFunction.from_points([0, 1], [0, 10.0], [[0.0] * 3] * 2)
    scene = Scene(vol, tf, Camera(eye=(0, -3, 0), target=(0, 0, 0), up=(0, 0, 1)))
    calls = []

    def field(p):
        calls.append(len(p))
        return volkit.classify.post(vol, tf, p, volkit.reconstruct.get_filter("trilinear"))

    o, d, te, tx = _random_chords(2000, np.random.default_rng(3))
    exact = np.exp(-6.0 * tx)
    control, residual = MC.residual_grid(scene, brick=2)
    np.testing.assert_array_equal(residual.sigma, 0.0)  # constant bricks: no residual
    est = MC.residual_ratio_tracking_transmittance(field, o, d, te, tx, control, residual, np.random.default_rng(0))
    np.testing.assert_allclose(est, exact, rtol=1e-12)
    assert not calls
    est = MC.residual_ratio_tracking_transmittance(field, o, d, te, tx, 6.0, 0.5, np.random.default_rng(0))
    np.testing.assert_allclose(est, exact, rtol=1e-12)
    assert sum(calls) > 500  # 0.5 x the chords' ~1.7 mean length x 2000 rays: ~1700 collisions, all of weight 1
    assert MC.ratio_tracking_transmittance(field, o, d, te, tx, 6.0 * 1.5, np.random.default_rng(0)).std() > 0.01


def _moment(w, rate, length, p):
    """E[prod w^p] = exp(-int sigma_r (1 - w^p)): ``w`` and ``sigma_r`` sampled at equally spaced points of the chord."""
    return np.exp(-length * np.mean(rate * (1.0 - w**p)))


def test_residual_tracking_has_less_variance_than_ratio_tracking_in_a_thick_medium():
    # The ramp along x (length 2, tau = 4.5, sigma_t from 1.5 to 3: +-33% about its mean), one chord repeated.
    # Moments in closed form (module docstring), on the midpoints of 20000 cells of the chord (rounding far
    # below the noise):
    #   ratio tracking at the global majorant 3: E[T^2] / T^2 - 1 = exp(int sigma_t^2 / 3) - 1 = 32;
    #   residual, per-brick minorants (bricks of 0.5, sigma_r = 0.375): exp(int r^2 / 0.375) - 1 = 0.28.
    # Each sample second moment is checked against its closed form within Z standard errors (from the
    # closed-form fourth moments: relative standard error 0.063 for ratio tracking at n = 40000, 0.003 for
    # residual). Within those bounds var_ratio >= (1 - 3.29 x 0.063) 33 T^2 - T^2 = 25 T^2 and
    # var_residual <= 0.29 T^2: a ratio above 85; asserting > 30 leaves a margin and cannot pass by chance
    # if the residual estimator were no better. Field evaluations are Poisson counts of mean n int sigma_r:
    # 2 x 3 = 6 per ray against 2 x 0.375 = 0.75.
    scene, field, sigma = _ramp(n=5, k=3.0)
    n = 40000
    o, d = np.tile([-1.0, 0.2, -0.1], (n, 1)), np.tile([1.0, 0.0, 0.0], (n, 1))
    te, tx = np.zeros(n), np.full(n, 2.0)
    T = np.exp(-4.5)
    xs = -1.0 + (np.arange(20000) + 0.5) / 10000.0
    s = sigma(np.stack([xs, 0 * xs, 0 * xs], axis=1))
    control, residual = MC.residual_grid(scene, brick=1)
    np.testing.assert_allclose(residual.sigma, 0.375, rtol=1e-12)
    c = 1.5 + 0.375 * np.floor((xs + 1) / 0.5)
    theory = {"ratio": (1 - s / 3.0, 3.0, 0.0), "residual": (1 - (s - c) / 0.375, 0.375, np.mean(c) * 2.0)}
    calls = []

    def counted(p):
        calls.append(len(p))
        return field(p)

    est = {"ratio": MC.ratio_tracking_transmittance(counted, o, d, te, tx, 3.0, np.random.default_rng(5))}
    counts = {"ratio": sum(calls)}
    calls.clear()
    est["residual"] = MC.residual_ratio_tracking_transmittance(counted, o, d, te, tx, control, residual,
                                                               np.random.default_rng(6))
    counts["residual"] = sum(calls)
    for name, (w, rate, tau_c) in theory.items():
        assert _moment(w, rate, 2.0, 1) * np.exp(-tau_c) == pytest.approx(T, rel=1e-6)  # the closed forms agree
        m2 = np.exp(-2 * tau_c) * _moment(w, rate, 2.0, 2)
        m4 = np.exp(-4 * tau_c) * _moment(w, rate, 2.0, 4)
        assert abs(np.mean(est[name] ** 2) - m2) < Z * np.sqrt((m4 - m2**2) / n), name
        evals = 2.0 * rate
        assert abs(counts[name] - n * evals) < Z * np.sqrt(n * evals), name
    assert np.var(est["ratio"]) > 30 * np.var(est["residual"])


def test_a_too_small_residual_majorant_is_refused():
    # Half of each brick's residual: tentative collisions meet |sigma_t - sigma_c| above sigma_r (the weight
    # would go negative); refused by name, per brick and as a constant. A negative control is refused up front.
    scene, field, _ = _ramp()
    control, residual = MC.residual_grid(scene, brick=2)
    o, d, te, tx = _random_chords(500, np.random.default_rng(4))
    low = MC.MajorantGrid(0.5 * residual.sigma, residual.brick, residual.volume)
    with pytest.raises(VolkitError, match="exceeds the residual majorant of its brick"):
        MC.residual_ratio_tracking_transmittance(field, o, d, te, tx, control, low, np.random.default_rng(0))
    with pytest.raises(VolkitError, match=r"exceeds the residual majorant sigma_r = 1\.5"):
        MC.residual_ratio_tracking_transmittance(field, o, d, te, tx, 3.0, 1.5, np.random.default_rng(0))
    with pytest.raises(VolkitError, match="control extinction must be finite and >= 0"):
        MC.residual_ratio_tracking_transmittance(field, o, d, te, tx, -1.0, 9.0, np.random.default_rng(0))
    other = MC.residual_grid(scene, brick=1)[1]
    with pytest.raises(VolkitError, match="must share their bricks"):
        MC.residual_ratio_tracking_transmittance(field, o, d, te, tx, control, other, np.random.default_rng(0))
    with pytest.raises(VolkitError, match="transmittance must be one of 'ratio', 'residual'"):
        MC.path_trace(scene, 2, 2, spp=1, transmittance="residul")


def thick_smoke(k=6.0, n=13):
    """Dense smoke with small relative variation: sigma_t = k (0.7 + 0.3 noise), lit from outside (tau ~ 15 across)."""
    from scipy.ndimage import gaussian_filter

    noise = gaussian_filter(np.random.default_rng(8).uniform(0, 1, (n, n, n)), 1.5)
    data = 0.7 + 0.3 * (noise - noise.min()) / np.ptp(noise)
    vol = volkit.Volume(data, spacing=2.0 / (n - 1), origin=(-1, -1, -1))
    tf = TransferFunction.from_points([0, 1], [0, k], [[0.0] * 3] * 2, albedo=[[0.9] * 3] * 2)
    lights = (Lt.PointLight(position=(1.5, 1.0, 2.0), intensity=(8, 8, 8)), Lt.AmbientLight(radiance=(0.05,) * 3))
    cam = Camera(eye=(0, -3.5, 0.3), target=(0, 0, 0), up=(0, 0, 1), fov=35)
    return Scene(vol, tf, cam, background=(0.2, 0.3, 0.4), lights=lights, phase=Lt.henyey_greenstein(0.3))


def test_residual_and_ratio_tracked_shadow_rays_give_the_same_image():
    # The thick smoke, 4 bounces, 6 seeds each (Welch per tile, pooled_pvalue): only the shadow rays'
    # estimator differs, so the expectations are equal. Also with a global majorant (one brick: the
    # volume's minimum as the control).
    scene = thick_smoke()
    res = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=24, max_bounces=4, seed=s, transmittance="residual"),
                         range(50, 56))
    rat = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=24, max_bounces=4, seed=s), range(60, 66))
    assert pooled_pvalue(res, rat) > ALPHA
    glo = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=24, max_bounces=4, seed=s, transmittance="residual",
                                                 majorants="global"), range(70, 76))
    assert pooled_pvalue(glo, rat) > ALPHA
    img = MC.path_trace(scene, 2, 2, spp=1, seed=1, transmittance="residual")
    assert img.info["transmittance"] == "residual"


@pytest.mark.parametrize("classify, recon", [("post", "trilinear"), ("pre", "trilinear"), ("post", "catmull_rom")])
def test_the_gpu_residuals_bound_the_deviation_from_the_control(classify, recon):
    # What the GPU's shadow rays need of gpu_tracking_residuals (the twin's tabulated classification, a
    # one-voxel apron): at random points, on brick faces and nudged across them, sigma_c <= sigma_t and
    # sigma_t - sigma_c <= sigma_r in the point's brick, for the twin's classification and (pre) the scene's
    # own one on the twin's volume; the float32 margin of 1e-5 sigma_max covers the GPU's rounding on top.
    from test_montecarlo import _brick_face_points
    from volkit import gpu

    scene = thick_smoke()
    twin = gpu.cpu_twin(scene)
    grid = MC.gpu_majorant_grid(scene, twin, classify, recon)
    control, residual = MC.gpu_tracking_residuals(scene, twin, grid, classify, recon)
    f = volkit.reconstruct.get_filter(recon)
    cls = volkit.classify.get_classifier(classify)
    pts = _brick_face_points(grid, np.random.default_rng(1), 4000)
    nudged = np.clip(pts + np.random.default_rng(2).normal(0, 1e-4, pts.shape) * scene.volume.spacing,
                     *scene.volume.bounds)  # the medium ends at the box (sigma_t = 0 outside, never tracked)
    c, r = control.at(pts), residual.at(pts)
    for tf in (twin.transfer, scene.transfer) if classify == "pre" else (twin.transfer,):
        for p in (pts, nudged):
            s = cls(twin.volume, tf, p, f)[1]
            assert np.all(c <= s * (1 + 1e-12)) and np.all(s - c <= r)
    assert np.all(residual.sigma < 0.5 * grid.sigma)  # the thick smoke: the controls carry most of the extinction


def test_residual_shadow_rays_over_a_surface_meet_the_closed_form_with_less_noise():
    # test_surfaces_montecarlo's lit slab over a Lambert plane (one bounce: single scattering plus the plane's
    # direct light through the slab, in closed form). The slab is homogeneous, so every brick's control is
    # sigma_t and its residual 0: the shadow rays (the medium's and the surface's)
    # are exact, where ratio tracking at the majorant sigma_t scores 0 or 1. The pooled mean of the 16
    # pixels meets the closed form within 4.5 standard errors (as there) and its standard error is smaller.
    from test_surfaces_montecarlo import RHO, _slab, _top
    from volkit import surface as Sf

    sigma, a, E, th = 1.5, 0.8, 2.0, np.radians(30.0)
    vol, tf = _slab(sigma, a)
    scene = Scene(vol, tf, _top(), lights=(Lt.DirectionalLight((np.sin(th), 0, -np.cos(th)), E),),
                  surfaces=(Sf.Plane((0, 0, 0), (0, 0, 1), Sf.Lambert(RHO)),))
    h, c = 0.4, np.cos(th)
    k = sigma / c
    want = (a * E / (4 * np.pi) * (1 - np.exp(-(sigma + k) * h)) * sigma / (sigma + k)
            + np.exp(-sigma * h) * RHO / np.pi * E * c * np.exp(-k * h))
    se = {}
    for tr in ("residual", "ratio"):
        img = MC.path_trace(scene, 4, 4, spp=1000, max_bounces=1, seed=3, transmittance=tr)
        se[tr] = np.sqrt(np.sum(img.info["stderr"][..., 0] ** 2)) / 16
        assert abs(img.radiance[..., 0].mean() - want) < 4.5 * se[tr], (tr, img.radiance[..., 0].mean(), want)
    # the surface's direct light carries most of the variance of ratio tracking's 0-or-1 shadow rays: with them
    # exact the standard error falls by more than half (measured 0.28x here, and 0.28x on the GPU twin, whose
    # surface variant costs a ~4 s llvmpipe compile, so it is not rendered here); 0.7 leaves room for the noise
    # of the standard errors themselves (16000 paths: a few per cent)
    assert se["residual"] < 0.7 * se["ratio"]
