"""Monte Carlo estimators, checked statistically (chi-square, t-tests) against closed forms and the marcher.

Images are compared with tests/mc_stats.py's ``pooled_pvalue`` (t-tests over independent seeded renders of
tile means; its docstring says why): a per-pixel chi-square on sample standard errors fails correct but
heavy-tailed estimators (a peaked phase function, a light inside the medium).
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
from volkit.acquire import gaussian_blobs
from volkit.acquire.procedural import gaussian_optical_depth

sys.path.insert(0, str(Path(__file__).parent))
from mc_stats import pooled_pvalue  # noqa: E402

ALPHA = 1e-3  # significance of each statistical test: a correct estimator fails one run in a thousand


def _blob(k=3.0, a=1.0, s=0.3):
    def field(p):
        v = a * np.exp(-np.sum(p**2, axis=1) / (2 * s * s))
        return v, k * v, np.zeros((len(p), 3))

    def tau(o, d, ta, tb):  # optical depth between ray parameters ta and tb (erf closed form)
        return gaussian_optical_depth(o, d, ta, tb, sigma=s, amplitude=a, density=k)

    return field, tau, k * a


def _one_ray(n):
    o = np.array([-2.0, 0.1, -0.05])
    d = np.array([1.0, 0.0, 0.0])
    te, tx = volkit.march.intersect_box(o, d, -np.ones(3), np.ones(3))
    return np.tile(o, (n, 1)), np.tile(d, (n, 1)), np.full(n, te), np.full(n, tx), o, d, float(te), float(tx)


def test_free_flight_distribution_chi_square():
    # The first real collision has CDF P(t_c <= t) = 1 - exp(-tau(t_enter, t)), and
    # escapes have probability T(t_enter, t_exit). Bin the samples and chi-square them.
    field, tau, smax = _blob()
    n = 40000
    O, D, TE, TX, o, d, te, tx = _one_ray(n)
    hit, t, *_ = MC.free_flight(field, O, D, TE, TX, smax, np.random.default_rng(1))
    edges = np.linspace(te, tx, 21)
    cdf = 1 - np.exp(-np.array([tau(o, d, te, e) for e in edges]))
    probs = np.append(np.diff(cdf), 1 - cdf[-1])  # 20 bins + escape
    counts = np.append(np.histogram(t[hit], bins=edges)[0], np.count_nonzero(~hit))
    assert stats.chisquare(counts, probs * n).pvalue > ALPHA


def test_transmittance_estimators_are_unbiased_and_ratio_tracking_has_less_variance():
    field, tau, smax = _blob()
    n = 20000
    O, D, TE, TX, o, d, te, tx = _one_ray(n)
    T = np.exp(-tau(o, d, te, tx))
    dt = MC.delta_tracking_transmittance(field, O, D, TE, TX, smax, np.random.default_rng(2))
    rt = MC.ratio_tracking_transmittance(field, O, D, TE, TX, smax, np.random.default_rng(3))
    for est in (dt, rt):  # one-sample t-test of the mean against the closed form
        assert stats.ttest_1samp(est, T).pvalue > ALPHA
    assert set(np.unique(dt)) <= {0.0, 1.0}
    assert rt.var() < 0.5 * dt.var()  # delta: T(1-T); ratio tracking is far lower here


def test_a_too_small_majorant_is_refused():
    field, _, smax = _blob()
    O, D, TE, TX, *_ = _one_ray(100)
    with pytest.raises(VolkitError, match="exceeds the majorant"):
        MC.free_flight(field, O, D, TE, TX, 0.5 * smax, np.random.default_rng(0))
    with pytest.raises(VolkitError, match="seeded"):
        MC.free_flight(field, O, D, TE, TX, smax, None)


@pytest.mark.parametrize("g", [0.0, 0.6, -0.4])
def test_henyey_greenstein_sampling_chi_square(g):
    rng = np.random.default_rng(4)
    d = np.tile([0.0, 0.0, 1.0], (30000, 1))
    w = MC.sample_henyey_greenstein(d, g, rng)
    np.testing.assert_allclose(np.linalg.norm(w, axis=1), 1.0, atol=1e-12)
    cos = w[:, 2]
    edges = np.linspace(-1, 1, 21)
    p = Lt.henyey_greenstein(g)
    from scipy.integrate import quad

    probs = np.array([quad(lambda c: 2 * np.pi * p(c), a, b)[0] for a, b in zip(edges[:-1], edges[1:])])
    assert stats.chisquare(np.histogram(cos, bins=edges)[0], probs * len(cos) / probs.sum()).pvalue > ALPHA
    # azimuth uniform: the x-y direction is isotropic
    phi = np.arctan2(w[:, 1], w[:, 0])
    assert stats.chisquare(np.histogram(phi, bins=12, range=(-np.pi, np.pi))[0]).pvalue > ALPHA


def _small_scene(lit):
    vol = gaussian_blobs(shape=(16, 16, 16), sigmas=(0.4,))
    if lit:
        tf = TransferFunction.from_points([0, 1], [0, 4.0], [[0.05, 0.02, 0.0], [0.3, 0.15, 0.05]], albedo=[[0.8] * 3] * 2)
        lights = (Lt.PointLight(position=(1.5, 1.0, 2.0), intensity=(6, 6, 6)), Lt.AmbientLight(radiance=(0.1, 0.1, 0.1)))
    else:
        tf = TransferFunction.preset("fire", density=4.0)
        lights = ()
    cam = Camera(eye=(0, -3.5, 0.3), target=(0, 0, 0), up=(0, 0, 1), fov=35)
    return Scene(vol, tf, cam, background=(0.2, 0.3, 0.4), lights=lights, phase=Lt.henyey_greenstein(0.3) if lit else None)


def seeded_renders(render, seeds):
    """Independent renders (one per seed) stacked: (n, H, W, 3) radiance."""
    return np.stack([render(seed).radiance for seed in seeds])


@pytest.mark.parametrize("lit, factor", [(False, None), (True, None), (True, 3.0)])
def test_path_tracer_agrees_with_the_ray_marcher(lit, factor):
    # With one bounce, the path tracer estimates exactly what the lit marcher
    # integrates. The marcher at a fine step (threshold 0) has a bias far below
    # the Monte Carlo standard error; 8 seeds x 75 spp against it (pooled_pvalue).
    # factor None: the local majorants (the default); 3: a constant 3 x the global majorant,
    # which only adds null collisions, the mean is the same.
    scene = _small_scene(lit)
    w = h = 6
    smax = None if factor is None else factor * MC.majorant(scene)
    ims = seeded_renders(lambda s: MC.path_trace(scene, w, h, spp=75, max_bounces=1, seed=s, sigma_max=smax), range(5, 13))
    ref = volkit.render(scene, w, h, step=0.005, threshold=0.0, shadow_step=0.005)
    assert pooled_pvalue(ims, ref.radiance) > ALPHA


def _peaked_scene():
    """A heavy-tailed estimator: Henyey-Greenstein g = 0.95 and a point light inside the medium.

    Next-event estimation weighs a collision at distance r from the light by 1 / r^2, of infinite
    variance (the collision density is bounded near the light), and the phase function peaks at
    p(1) = 62 / (4 pi) in the forward direction. The light sits 0.1 or more from every camera ray of
    a 6 x 6 image, so the marcher's integrand (width ~0.1 along the ray) is resolved at step 0.01.
    """
    vol = gaussian_blobs(shape=(16, 16, 16), sigmas=(0.4,))
    tf = TransferFunction.from_points([0, 1], [0, 4.0], [[0.0, 0.0, 0.0], [0.05, 0.03, 0.01]], albedo=[[0.8] * 3] * 2)
    cam = Camera(eye=(0, -3.5, 0.3), target=(0, 0, 0), up=(0, 0, 1), fov=35)
    return Scene(vol, tf, cam, background=(0.2, 0.3, 0.4), lights=(Lt.PointLight(position=(0.13, 0.0, 0.1), intensity=(0.5,) * 3),),
                 phase=Lt.henyey_greenstein(0.95))


def test_a_peaked_phase_and_a_light_inside_agree_with_the_marcher():
    # The case the per-pixel chi-square failed falsely (rms z 1.15, mean z -0.5 at <= 2048 spp).
    # 8 seeds x 128 spp x 6 x 6 pixels, one bounce, against the marcher at step 0.01 (its relative
    # error against step 0.0025 is 3e-5, far below the ~0.7 % standard error of a tile mean).
    # Measured size of this test on this scene (tests/mc_stats.py): near alpha, see its docstring.
    scene = _peaked_scene()
    ims = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=128, max_bounces=1, seed=s), range(40, 48))
    ref = volkit.render(scene, 6, 6, step=0.01, threshold=0.0, shadow_step=0.01).radiance
    assert pooled_pvalue(ims, ref) > ALPHA
    # Power: a 6 % bias is ~8 standard errors of a tile's mean over the seeds (~0.7 % each), t = 8 with
    # 7 degrees of freedom: p ~ 1e-4 per tile, found at ALPHA.
    assert pooled_pvalue(ims, 0.94 * ref) < ALPHA


def test_multiple_scattering_adds_light_and_is_deterministic():
    scene = _small_scene(True)
    one = MC.path_trace(scene, 4, 4, spp=200, max_bounces=1, seed=7)
    many = MC.path_trace(scene, 4, 4, spp=200, max_bounces=8, seed=7)
    again = MC.path_trace(scene, 4, 4, spp=200, max_bounces=8, seed=7)
    np.testing.assert_array_equal(many.radiance, again.radiance)
    # more bounces can only add (non-negative) light: compare the image means with their errors
    diff = many.radiance.mean() - one.radiance.mean()
    assert diff > 3 * np.sqrt(np.mean(many.info["stderr"] ** 2) / many.radiance.size)


def test_majorant_bounds_the_field():
    scene = volkit.load_scene("blobs")
    pts = np.random.default_rng(0).uniform(-1, 1, (20000, 3))
    for recon in ("trilinear", "catmull_rom"):
        smax = MC.majorant(scene, reconstruct=recon)
        _, s, _ = volkit.classify.post(scene.volume, scene.transfer, pts, volkit.reconstruct.get_filter(recon))
        assert s.max() <= smax
    with pytest.raises(VolkitError, match="no bound"):
        MC.majorant(scene, reconstruct=lambda v, p: volkit.reconstruct.trilinear(v, p))


def test_reconstructed_range_bounds_catmull_rom_overshoot():
    # White noise makes Catmull-Rom's negative lobes overshoot the voxel range
    # (the 'filter overshoot'). The Bezier-hull bound must contain every
    # reconstructed value, here 200000 random points plus the centres of all cells
    # (where the 1-D overshoot peaks, at t = 1/2), and exceed the voxel range.
    data = np.random.default_rng(3).uniform(0, 1, (9, 8, 7))
    vol = volkit.Volume(data)
    lo, hi = MC.reconstructed_range(data, "catmull_rom", chunk=3)  # chunk 3: blocks must join without a gap
    g = np.random.default_rng(4).uniform(0, 1, (200000, 3)) * (np.array(data.shape) - 1)
    centres = np.stack(np.meshgrid(*[np.arange(n - 1) + 0.5 for n in data.shape], indexing="ij"), -1).reshape(-1, 3)
    pts = vol.origin + np.concatenate([g, centres]) * vol.spacing
    v = volkit.reconstruct.catmull_rom(vol, pts)
    assert lo <= v.min() and v.max() <= hi
    assert v.max() > data.max() and v.min() < data.min()  # the overshoot is real: the voxel range is no bound
    assert MC.reconstructed_range(data, "catmull_rom", chunk=100) == (lo, hi)  # blocks change nothing
    assert MC.reconstructed_range(data, "trilinear") == (data.min(), data.max())  # convex weights: the range is exact


@pytest.mark.parametrize("factor", [0.25, 0.5])
@pytest.mark.parametrize("classify", ["post", "pre"])
def test_an_under_estimated_majorant_is_refused_by_the_path_tracer(factor, classify):
    # Tracking with sigma_max below sigma_t is biased (acceptance clamped at 1,
    # ratio-tracking weights < 0): the path tracer refuses it and says to RAISE it.
    scene = _small_scene(True)
    smax = MC.majorant(scene, classify)
    with pytest.raises(VolkitError, match="raise sigma_max to at least"):
        MC.path_trace(scene, 3, 3, spp=2, max_bounces=2, seed=0, classify=classify, sigma_max=factor * smax)
    MC.path_trace(scene, 3, 3, spp=2, max_bounces=2, seed=0, classify=classify, sigma_max=smax)  # the majorant itself is fine


def test_path_tracer_needs_a_seed():
    from volkit import montecarlo

    with pytest.raises(volkit.VolkitError, match="every random choice takes a seed"):
        montecarlo.path_trace(volkit.load_scene("smoke_lit"), 4, 4, spp=1, seed=None)


# ---- local majorants (volkit.montecarlo.majorant_grid, the trackers' brick walk) ------------------------------------
def _noisy_scene():
    """Smoothed noise (its range varies from brick to brick; Catmull-Rom overshoots it) and a peaked extinction."""
    from scipy.ndimage import gaussian_filter

    data = gaussian_filter(np.random.default_rng(5).uniform(0, 1, (13, 11, 9)), 1.2)
    data = (data - data.min()) / np.ptp(data)
    tf = TransferFunction.from_points([0, 0.5, 0.8, 1], [0, 0.5, 5.0, 1.0], [[0.0] * 3] * 4)
    return Scene(volkit.Volume(data, spacing=(0.1, 0.12, 0.15)), tf, Camera(eye=(0, -3, 0), target=(0, 0, 0), up=(0, 0, 1)))


def _brick_face_points(grid, rng, n):
    """Random points of the volume, half of them moved onto a brick face (where two bricks meet)."""
    vol = grid.volume
    g = rng.uniform(0, 1, (n, 3)) * (np.asarray(vol.shape) - 1)
    axis = rng.integers(0, 3, n // 2)
    faces = np.round(g[: n // 2, :] / grid.brick) * grid.brick
    g[np.arange(n // 2), axis] = np.minimum(faces[np.arange(n // 2), axis], np.asarray(vol.shape)[axis] - 1)
    return vol.index_to_world(g)


@pytest.mark.parametrize("classify", ["post", "pre"])
@pytest.mark.parametrize("recon", ["nearest", "trilinear", "catmull_rom"])
def test_a_brick_majorant_bounds_the_reconstructed_extinction_in_its_brick(classify, recon):
    # Every sampled point, on brick faces too, has sigma_t at most its brick's majorant (the filter's
    # overshoot included: catmull_rom on noise leaves the voxel range); the grid's maximum is the global
    # majorant, and the bricks are local: their mean is well below it.
    scene = _noisy_scene()
    f = volkit.reconstruct.get_filter(recon)
    cls = volkit.classify.get_classifier(classify)
    for brick in (1, 3):
        grid = MC.majorant_grid(scene, classify, recon, brick=brick)
        pts = _brick_face_points(grid, np.random.default_rng(brick), 10000)
        s = cls(scene.volume, scene.transfer, pts, f)[1]
        assert np.all(s <= grid.at(pts) * (1 + 1e-12))
        assert grid.maximum == pytest.approx(MC.majorant(scene, classify, recon), rel=1e-12)
        # with an apron (the GPU's), a point a little across a face is covered by the brick it came from
        apron = MC.majorant_grid(scene, classify, recon, brick=brick, apron=1)
        assert np.all(apron.sigma >= grid.sigma)
        nudged = pts + np.random.default_rng(9).normal(0, 1e-4, pts.shape) * scene.volume.spacing
        assert np.all(cls(scene.volume, scene.transfer, nudged, f)[1] <= apron.at(pts) * (1 + 1e-12))
    assert MC.majorant_grid(scene, classify, recon, brick=1).sigma.mean() < 0.8 * grid.maximum


def test_the_brick_walk_cuts_rays_at_every_brick_face():
    # Segments of one ray are contiguous from t_enter to t_exit, each inside one brick (its midpoint's brick
    # carries its majorant), on random rays and on the hard cases: axis-parallel rays, a ray starting on a
    # brick face moving backwards (it belongs to the brick behind the face), empty segments.
    scene = _noisy_scene()
    grid = MC.majorant_grid(scene, brick=3)
    rng = np.random.default_rng(2)
    n = 3000
    o = scene.volume.index_to_world(rng.uniform(0, 1, (n, 3)) * (np.asarray(scene.volume.shape) - 1))
    d = rng.normal(size=(n, 3))
    d[:300, 1:] = 0.0  # along x only
    d[300:600, 0] = 0.0
    o[600:700, 0] = scene.volume.origin[0] + 3 * grid.brick * scene.volume.spacing[0]  # on a brick face ...
    d[600:700, 0] = -np.abs(d[600:700, 0])  # ... moving to the brick below it
    d /= np.linalg.norm(d, axis=1)[:, None]
    te, tx = volkit.march.intersect_box(o, d, *scene.volume.bounds)
    te[:50] = tx[:50]  # empty segments
    edges, sigma = MC._brick_segments(grid, o, d, te, tx)
    starts, ends = edges[:, :-1], edges[:, 1:]
    np.testing.assert_array_equal(starts[:, 0], te)
    np.testing.assert_array_equal(ends >= starts, True)
    np.testing.assert_array_equal(ends[:, -1], tx)
    real = ends > starts + 1e-9
    mid = 0.5 * (starts + ends)
    at = grid.at(o[:, None, :] + mid[..., None] * d[:, None, :])
    np.testing.assert_array_equal(at[real], sigma[real])
    assert real[600:700].sum(axis=1).min() >= 1 and not real[:50].any()


def _box_grid(field_max, brick_world=0.25):
    """A MajorantGrid over [-1, 1]^3 whose bricks hold exact maxima of an analytic field (field_max(lo, hi))."""
    n = int(round(2 / brick_world))
    vol = volkit.Volume(np.zeros((n + 1,) * 3), spacing=brick_world, origin=(-1, -1, -1))
    e = np.linspace(-1, 1, n + 1)
    lo = np.stack(np.meshgrid(e[:-1], e[:-1], e[:-1], indexing="ij"), -1)
    return MC.MajorantGrid(field_max(lo, lo + brick_world), 1, vol)


def _blob_brick_max(k=3.0, a=1.0, s=0.3):
    def field_max(lo, hi):  # the Gaussian's maximum over a box: at the box's point closest to the centre
        c = np.clip(0.0, lo, hi)
        return k * a * np.exp(-np.sum(c * c, axis=-1) / (2 * s * s))
    return field_max


def test_local_majorant_tracking_is_unbiased_and_needs_fewer_field_evaluations():
    # The same closed forms as with one majorant (free-flight CDF by chi-square, T by t-tests) with a
    # majorant per brick that is exactly the blob's maximum over the brick (independent of the code under test).
    field, tau, smax = _blob()
    grid = _box_grid(_blob_brick_max())
    assert grid.maximum <= smax and grid.sigma.mean() < 0.2 * smax
    n = 40000
    O, D, TE, TX, o, d, te, tx = _one_ray(n)
    calls = []

    def counted(p):
        calls.append(len(p))
        return field(p)

    hit, t, *_ = MC.free_flight(counted, O, D, TE, TX, grid, np.random.default_rng(1))
    edges = np.linspace(te, tx, 21)
    cdf = 1 - np.exp(-np.array([tau(o, d, te, e) for e in edges]))
    probs = np.append(np.diff(cdf), 1 - cdf[-1])
    counts = np.append(np.histogram(t[hit], bins=edges)[0], np.count_nonzero(~hit))
    assert stats.chisquare(counts, probs * n).pvalue > ALPHA
    local_calls = sum(calls)
    calls.clear()
    MC.free_flight(counted, O, D, TE, TX, smax, np.random.default_rng(1))
    assert local_calls < 0.7 * sum(calls)  # fewer null collisions: the point of local majorants
    T = np.exp(-tau(o, d, te, tx))
    m = 20000
    dt = MC.delta_tracking_transmittance(field, O[:m], D[:m], TE[:m], TX[:m], grid, np.random.default_rng(2))
    rt = MC.ratio_tracking_transmittance(field, O[:m], D[:m], TE[:m], TX[:m], grid, np.random.default_rng(3))
    for est in (dt, rt):
        assert stats.ttest_1samp(est, T).pvalue > ALPHA
    assert set(np.unique(dt)) <= {0.0, 1.0} and rt.var() < dt.var()  # ratio tracking: delta tracking Rao-Blackwellized


def test_a_too_small_brick_majorant_is_refused():
    # Half the exact brick maxima: some tentative collision meets sigma_t above its brick's bound.
    field, _, _ = _blob()
    grid = _box_grid(_blob_brick_max())
    low = MC.MajorantGrid(0.5 * grid.sigma, grid.brick, grid.volume)
    O, D, TE, TX, *_ = _one_ray(200)
    for track in (MC.free_flight, MC.ratio_tracking_transmittance):
        with pytest.raises(VolkitError, match="exceeds the majorant of its brick"):
            track(field, O, D, TE, TX, low, np.random.default_rng(0))


def test_local_and_global_majorants_give_the_same_image():
    # Multiple scattering (8 bounces) on a scene whose bricks differ (smoke_lit: three puffs), 8 seeds each
    # (Welch per tile, pooled_pvalue); the local tracker evaluates the field far less often.
    scene = volkit.load_scene("smoke_lit")
    loc = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=40, max_bounces=8, seed=s), range(20, 28))
    glo = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=40, max_bounces=8, seed=s, majorants="global"),
                         range(30, 38))
    assert pooled_pvalue(loc, glo) > ALPHA
    with pytest.raises(VolkitError, match="majorants must be one of 'local', 'global'"):
        MC.path_trace(scene, 2, 2, spp=1, majorants="brick")
