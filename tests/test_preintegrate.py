"""Pre-integrated classification (volkit.preintegrate): closed forms, an independent integrator, the spike
transfer function where post-classification aliases, and the GPU twin."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import volkit
from volkit import Camera, Scene, TransferFunction, Volume, VolkitError
from volkit.preintegrate import Preintegrated, preintegration_table

from gpu_parity import assert_gpu_parity

BLUE, YELLOW = [0.2, 0.5, 1.0], [1.0, 0.8, 0.3]


def _ramp_scene(transfer, nx=17):
    """Data value x / (nx - 1) on nodes x = 0 .. nx - 1 (spacing 1): linear along x, so along rays parallel to x."""
    x = np.arange(nx) / (nx - 1.0)
    vol = Volume(np.broadcast_to(x[:, None, None], (nx, 5, 5)).copy())
    cam = Camera(eye=(-10, 2, 2), target=(8, 2, 2), projection="orthographic", ortho_height=2.0)
    return Scene(vol, transfer, cam, background=(0.1, 0.2, 0.3))


def test_a_linear_ramp_through_a_spike_matches_the_closed_form():
    """Rays along x through the ramp see the value run from 0 to 1 linearly over 16 world units.

    Closed form: tau = 16 * integral of sigma_t over [0, 1] (the triangle's area, peak * half width), and with one
    colour Lv the radiance is Lv (1 - T) + T * background. The spike's control points and the interval ends (values
    k / 32 at the default step 0.5) lie on the 65 table nodes, where the table is exact: only rounding remains.
    Post-classification at the same step has its own closed form, the midpoint sum: it misses most of the spike.
    """
    peak, half = 8.0, 1.0 / 64.0
    tf = TransferFunction.from_points([0, 0.5 - half, 0.5, 0.5 + half, 1], [0, 0, peak, 0, 0], [YELLOW] * 5)
    scene = _ramp_scene(tf)
    tau = 16.0 * peak * half
    bg = np.array(scene.background)
    expected = np.array(YELLOW) * (1 - np.exp(-tau)) + np.exp(-tau) * bg
    pre = volkit.render(scene, 4, 4, classify=Preintegrated(n=65), threshold=0, progress=False)
    assert pre.info["step"] == 0.5
    assert np.allclose(pre.radiance, expected, rtol=0, atol=1e-12)
    assert np.allclose(pre.transmittance, np.exp(-tau), rtol=0, atol=1e-12)
    mids = (np.arange(32) + 0.5) / 32.0
    tau_post = 0.5 * tf(mids)[0].sum()
    post = volkit.render(scene, 4, 4, step=0.5, threshold=0, progress=False)  # the grid's step, not the TF's
    assert np.allclose(post.transmittance, np.exp(-tau_post), rtol=0, atol=1e-12)
    assert abs(np.exp(-tau_post) - np.exp(-tau)) > 0.2  # 0.37 against the true 0.14: the midpoints straddle the peak


def test_a_lit_ramp_through_a_spike_matches_the_closed_form():
    """The ramp above, lit by a directional light travelling along +x (from the eye's side), albedo A: a point at
    depth x scatters S(x) = E / (4 pi) e^{-tau(x)} (its shadow ray runs back along the camera ray, tau(x) the optical
    depth from the entry), and the camera sees it through the same e^{-tau(x)}, so the scattered radiance is
    A E / (4 pi) int sigma e^{-2 tau} dx = A E / (4 pi) (1 - e^{-2 tau}) / 2 in closed form. Lit pre-integration
    (the albedo pre-integrated like the emission, S averaged over each segment's two ends) is exact for this S:
    e^{-tau_f} (1 - e^{-dtau}) (S_f + S_b) / 2 = E / (8 pi) (e^{-2 tau_f} - e^{-2 tau_b}), which telescopes. What remains
    is the shadow rays' midpoint rule across the spike's three kinks (slope jumps 32, 64, 32 per world unit): at most
    |jump| h^2 / 8 each, 16 h^2 = 2.6e-4 in optical depth at h = 0.004, so S and the scattered radiance (at most
    A E / (4 pi)) are off by at most 2.6e-4 relative (here the kinks sit alike on the shadow rays' grid, so their
    errors cancel: measured 6e-17). Post-classification at the same step misses the spike. Both
    warn that the step is optically thick (the warning's bound is for samples, not segments)."""
    peak, half, A, E = 8.0, 1.0 / 64.0, 0.7, 3.0
    tf = TransferFunction.from_points([0, 0.5 - half, 0.5, 0.5 + half, 1], [0, 0, peak, 0, 0], [YELLOW] * 5,
                                      albedo=[[A] * 3] * 5)
    base = _ramp_scene(tf)
    scene = Scene(base.volume, tf, base.camera, background=base.background,
                  lights=(volkit.light.DirectionalLight((1, 0, 0), E),))
    tau, c, h = 16.0 * peak * half, E / (4 * np.pi), 0.004
    bg = np.array(scene.background)
    expected = np.array(YELLOW) * (1 - np.exp(-tau)) + A * c * (1 - np.exp(-2 * tau)) / 2 + np.exp(-tau) * bg
    kw = dict(threshold=0, progress=False, shadow_step=h)
    with pytest.warns(UserWarning, match="optically thick"):
        pre = volkit.render(scene, 2, 2, classify=Preintegrated(n=65), **kw)
    tol = A * c * np.expm1(16 * h * h) + 1e-12
    assert np.abs(pre.radiance - expected).max() <= tol, (np.abs(pre.radiance - expected).max(), tol)
    assert np.allclose(pre.transmittance, np.exp(-tau), rtol=0, atol=1e-12)
    with pytest.warns(UserWarning, match="optically thick"):
        post = volkit.render(scene, 2, 2, step=0.5, **kw)
    assert np.abs(post.radiance - expected).max() > 100 * tol


def _exact_segment(tf, front, back, length):
    """The segment's emitted radiance C and optical depth by an independent ODE integrator (DOP853, rtol 1e-11)."""
    def rhs(t, y):
        sigma, emission = tf(np.array([front + (back - front) * t / length]))
        return [sigma[0], *(sigma[0] * emission[0] * np.exp(-y[0]))]

    sol = solve_ivp(rhs, (0.0, length), [0.0, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13)
    return sol.y[1:, -1], sol.y[0, -1]


def test_the_table_is_exact_in_opacity_and_second_order_in_colour():
    """Table entries against an ODE integration of emission-absorption along the linear segment.

    The optical depth is exact (the integral of a piecewise-linear sigma_t). The colour integral takes sigma_t
    constant within each of ``substeps`` pieces per cell: second order, so doubling the pieces divides the error by
    about 4 (3 to 6 allowed: the pairs with tau ~ 10 per step are not yet asymptotic at 2 pieces), and the error of
    the finest table is below twice its Richardson estimate |C_4 - C_8| / 3.
    """
    tf = TransferFunction.from_points([0, 0.4, 0.5, 0.6, 1], [0, 0, 30, 0, 0], [BLUE, BLUE, YELLOW, BLUE, BLUE]).tabulate(33)
    step, pairs = 0.5, [(10, 22), (22, 10), (16, 18)]  # across the spike both ways, and an opaque pair (tau 10)
    tables = {k: preintegration_table(tf, step, 33, k) for k in (2, 4, 8)}
    for i, j in pairs:
        C, tau = _exact_segment(tf, i / 32, j / 32, step)
        got = {}
        for k, t in tables.items():
            assert t.sigma[i, j] * step == pytest.approx(tau, rel=1e-9)
            got[k] = -np.expm1(-t.sigma[i, j] * step) * t.emission[i, j, 1]
        e2, e4, e8 = (np.abs(got[k] - C).max() for k in (2, 4, 8))
        assert 3 < e2 / e4 < 6 and 3 < e4 / e8 < 6, (i, j, e2, e4, e8)
        assert e8 <= 2 * np.abs(got[4] - got[8]).max() / 3, (i, j)


def test_a_constant_value_is_post_classification():
    """A zero-length or constant-value segment is the transfer function itself, and points classify as post."""
    tf = TransferFunction.preset("fire")
    t = preintegration_table(tf, 0.25, 64)
    v = np.array([0.0, 0.31, 0.5, 0.77, 1.0])
    sigma, emission = t.lookup(v, v, np.full(5, 0.25))
    s_ref, e_ref = tf.tabulate(64)(v)
    assert np.allclose(sigma, s_ref, rtol=1e-12, atol=1e-12) and np.allclose(emission, e_ref, rtol=1e-12, atol=1e-12)
    vol = volkit.load_scene("blobs").volume
    pts = vol.grid_points()[::5, ::5, ::5].reshape(-1, 3)
    a = volkit.preintegrate.preintegrated(vol, tf, pts, volkit.reconstruct.trilinear)
    b = volkit.classify.post(vol, tf, pts, volkit.reconstruct.trilinear)
    assert all(np.array_equal(x, y) for x, y in zip(a, b))


@pytest.fixture(scope="module")
def spike_scene():
    """A smooth blob seen through a spike of width 0.02 (value units of the unit range), tabulated on 128 nodes."""
    n = 24
    g = np.linspace(-1, 1, n)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    vol = Volume(np.exp(-(X**2 + Y**2 + Z**2) / 0.5) + 0.1 * np.sin(3 * X), spacing=2 / (n - 1), origin=(-1, -1, -1))
    lo, hi = vol.range
    c, w = 0.5 * (lo + hi), 0.01 * (hi - lo)
    tf = TransferFunction.from_points([lo, c - w, c, c + w, hi], [0, 0, 20, 0, 0], [BLUE, BLUE, YELLOW, BLUE, BLUE])
    return Scene(vol, tf.tabulate(128), Camera(eye=(0.3, 0.4, 3.5), target=(0, 0, 0)), background=(0, 0, 0))


def test_a_spike_aliases_under_post_classification_but_not_pre_integration(spike_scene):
    """RMSE against post-classification at step / 32 (converged to ~1e-4, second order), all at 16 x 16.

    Measured: post at the default step 0.049, at step / 4 0.0030; pre-integration at the default step 0.0022, at
    step / 2 0.0008. Claims: pre-integration is over 10 times more accurate than post-classification at the same
    step, beats post-classification at a 4 times finer step, and what error remains comes from the value not being
    linear between samples (it shrinks at second order with the step, at least halving when the step halves).
    """
    step = volkit._render.default_step(spike_scene.volume)
    kw = dict(threshold=0, progress=False)
    ref = volkit.render(spike_scene, 16, 16, step=step / 32, **kw).radiance
    rmse = lambda img: float(np.sqrt(np.mean((img.radiance - ref) ** 2)))  # noqa: E731
    classify = Preintegrated(n=128)
    post = rmse(volkit.render(spike_scene, 16, 16, step=step, **kw))  # the grid's step (the old default)
    post4 = rmse(volkit.render(spike_scene, 16, 16, step=step / 4, **kw))
    pre, pre2 = (rmse(volkit.render(spike_scene, 16, 16, step=s, classify=classify, **kw)) for s in (step, step / 2))
    assert post > 10 * pre and pre < post4 and pre2 < pre / 2, (post, post4, pre, pre2)


def test_lit_pre_integration_converges_to_the_post_classified_lit_render(spike_scene):
    """The spike scene lit (albedo 0.9, no emission: all its light is scattered) by a directional and an ambient
    light, at 8 x 8, against post-classification at step / 16. The shadow rays are post-classified marches in both
    methods (pre-integration takes them at the segment ends), so all renders share a fine shadow step (step / 8),
    leaving the camera rays' treatment of the spike as the difference.

    Measured (10 x 10): post at the default step 0.022, at step / 2 0.0046; lit pre-integration at the default step
    0.0024, at step / 2 0.0006. Claims: pre-integration is over 5 times more accurate than post-classification at the
    same step and beats it at a 2 times finer step (what error remains falls at second order: the value is not
    linear between samples, and S is averaged over each segment's ends)."""
    vol, tf = spike_scene.volume, spike_scene.transfer
    x = np.linspace(*tf.domain, 128)
    lit_tf = TransferFunction.from_points(x, tf.table(128)[:, 0], np.zeros((128, 3)), albedo=[[0.9, 0.8, 0.7]] * 128)
    scene = Scene(vol, lit_tf, spike_scene.camera, background=(0, 0, 0),
                  lights=(volkit.light.DirectionalLight((0.3, -0.5, -1), 4.0), volkit.light.AmbientLight(0.05)))
    step = volkit._render.default_step(vol)
    kw = dict(threshold=0, progress=False, shadow_step=step / 8)
    ref = volkit.render(scene, 8, 8, step=step / 16, **kw).radiance
    rmse = lambda img: float(np.sqrt(np.mean((img.radiance - ref) ** 2)))  # noqa: E731
    classify = Preintegrated(n=128)
    post, post2 = (rmse(volkit.render(scene, 8, 8, step=s, **kw)) for s in (step, step / 2))
    pre = rmse(volkit.render(scene, 8, 8, step=step, classify=classify, **kw))
    assert post > 5 * pre and pre < post2, (post, post2, pre)


def test_what_it_cannot_preintegrate_is_refused(spike_scene):
    with pytest.raises(VolkitError, match="march='front_to_back'"):
        volkit.render(spike_scene, 4, 4, classify="preintegrated", march="trapezoid", progress=False)
    with pytest.raises(VolkitError, match="n must be >= 2"):
        preintegration_table(spike_scene.transfer, 0.1, n=1)


@pytest.mark.parametrize("kw", [dict(), dict(seed=3)], ids=["no-jitter", "jitter"])
def test_gpu_parity(gpu_context, spike_scene, kw):
    """The GPU's texture lookup against the CPU's on the GPU's own tabulated transfer function (gpu.cpu_twin).

    Tolerances of the project's parity tests (max 2e-3, mean 1e-4): float32 arithmetic of the same reads.
    """
    from volkit import gpu

    img = gpu.render(spike_scene, 16, 16, classify="preintegrated", **kw)
    ref = volkit.render(gpu.cpu_twin(spike_scene), 16, 16, classify="preintegrated", progress=False, **kw)
    assert img.info["march"] == "preintegrated" and img.info["classify"] == "preintegrated"
    assert_gpu_parity(img.radiance, ref.radiance)
    assert np.array_equal(img.samples, ref.samples)
    with pytest.raises(VolkitError, match="march='front_to_back'"):
        gpu.render(spike_scene, 4, 4, classify="preintegrated", march="trapezoid")


def test_gpu_parity_lit(gpu_context, spike_scene):
    """Lit pre-integration on the GPU (the albedo table in layers 2-3 of the texture, the in-scattered light at the
    interval edges) against its CPU twin, with jitter: a directional, a point and an ambient light, emission and
    albedo both. Tolerances of the parity tests of tests/test_gpu_light.py (max 2e-3, mean 1e-4); the light must
    matter (the lit render differs from the unlit one by more than 0.05)."""
    from volkit import gpu

    vol, tf = spike_scene.volume, spike_scene.transfer
    x = np.linspace(*tf.domain, 128)
    table = tf.table(128)
    lit_tf = TransferFunction.from_points(x, table[:, 0], 0.3 * table[:, 1:], albedo=[[0.9, 0.8, 0.7]] * 128)
    lights = (volkit.light.DirectionalLight((0.3, -0.5, -1), 4.0), volkit.light.PointLight((1, 1, 2), (5, 5, 5)),
              volkit.light.AmbientLight(0.05))
    scene = Scene(vol, lit_tf, spike_scene.camera, background=(0.05, 0, 0), lights=lights)
    img = gpu.render(scene, 16, 16, classify="preintegrated", seed=3)
    ref = volkit.render(gpu.cpu_twin(scene), 16, 16, classify="preintegrated", progress=False, seed=3)
    unlit = volkit.render(gpu.cpu_twin(Scene(vol, lit_tf, scene.camera, background=scene.background)), 16, 16,
                          classify="preintegrated", progress=False, seed=3)
    assert np.abs(ref.radiance - unlit.radiance).max() > 0.05
    assert_gpu_parity(img.radiance, ref.radiance)


def test_the_surfaces_shadow_rays_march_samples_under_pre_integration(spike_scene):
    """A floor below the box, lit from above through the spike: the floor's shadow rays are marched samples of the
    classified field under every classification (as on the GPU, whose shadow loop samples; the CPU marched the
    pre-integrated segments before, 0.14 off the GPU twin on this scene). Where the camera sees the floor beside the
    box (no medium on the camera ray), pre-integration and post-classification render the same floor, to rounding."""
    floor = volkit.surface.Plane((0, 0, -1.5), (0, 0, 1), volkit.surface.Lambert(0.7))
    scene = Scene(spike_scene.volume, spike_scene.transfer, Camera(eye=(0.5, -4.0, 1.5), target=(0, 0, -1.2)),
                  lights=(volkit.light.DirectionalLight((0.2, 0.1, -1), 3.0),), surfaces=(floor,))
    kw = dict(threshold=0, progress=False, shadow_step=0.05)
    pre = volkit.render(scene, 12, 12, classify=Preintegrated(n=128), **kw)
    post = volkit.render(scene, 12, 12, **kw)
    beside = (pre.samples == 0) & (pre.radiance.max(axis=-1) > 0)  # the floor, seen past the box
    shaded = beside & (pre.radiance.max(axis=-1) < 0.95 * pre.radiance.max())  # in the spike's shadow, partly
    assert beside.sum() > 20 and shaded.sum() > 3
    np.testing.assert_allclose(pre.radiance[beside], post.radiance[beside], rtol=1e-12, atol=1e-15)
