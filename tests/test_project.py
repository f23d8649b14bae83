"""The intensity projections and the radiograph (volkit.project): march="mip", "minip", "average", "drr".

Each against an independent method or a closed form (a brute-force reduction of the reconstructed
samples, a Gaussian's analytic maximum, a linear field's line integral, volkit.acquire.ct.radon), and
the GPU twins against the CPU (llvmpipe in CI; GPU tests fail, never skip, without a context).
"""

import numpy as np
import pytest

import volkit
from volkit import gpu
from volkit import project as P
from volkit.acquire import gaussian_blobs, linear_ramp
from volkit.acquire.ct import radon
from volkit.march import intersect_box, interval_edges

W, H = 20, 16


def _scene(volume, **kw):
    tf = volkit.TransferFunction.from_points([0.0, 1.0], [0.0, 4.0], [[0, 0, 0], [1, 1, 1]])
    return volkit.Scene(volume, tf, volkit.Camera.orbit(distance=4.0, azimuth=30, elevation=20), **kw)


@pytest.fixture(scope="module")
def blobs():
    vol = gaussian_blobs(shape=(20, 20, 20), centers=[[-0.3, 0.1, 0.0], [0.35, -0.2, 0.2]], sigmas=[0.3, 0.2],
                         amplitudes=[1.0, 0.7])
    return _scene(vol, background=(0.1, 0.2, 0.3))


def _brute_force(scene, reduce, seed):
    """Per pixel: the trilinear values at the midpoints of volkit.march.interval_edges, reduced."""
    o, d = (a.reshape(-1, 3) for a in scene.camera.rays(W, H))
    te, tx = intersect_box(o, d, *scene.volume.bounds)
    u = volkit._render.jitter_offsets(W, H, seed).reshape(-1)
    out = np.zeros(len(o))
    for i in range(len(o)):
        edges = interval_edges(te[i], tx[i], 0.05, u[i])
        if len(edges) > 1:
            mid = 0.5 * (edges[:-1] + edges[1:])
            out[i] = reduce(volkit.reconstruct.trilinear(scene.volume, o[i] + mid[:, None] * d[i]))
    return out.reshape(H, W)


@pytest.mark.parametrize("march, reduce", [("mip", np.max), ("minip", np.min)])
def test_mip_and_minip_are_the_brute_force_extremes_of_the_samples(blobs, march, reduce):
    """The same sample positions (jittered), the same trilinear values: the extreme is the same number."""
    img = volkit.render(blobs, W, H, march=march, step=0.05, seed=4)
    ref = _brute_force(blobs, reduce, 4)
    assert np.array_equal(img.value, ref)
    assert img.value.max() > 0.5 if march == "mip" else img.value[img.samples > 0].min() < 0.05  # blobs seen
    # the colour: the window (the volume's range) in grey, the background where rays miss
    lo, hi = blobs.volume.range
    hit = img.samples > 0
    assert np.allclose(img.radiance[hit], np.clip((ref[hit, None] - lo) / (hi - lo), 0, 1) * np.ones(3), atol=1e-15)
    assert (~hit).any() and np.array_equal(img.radiance[~hit], np.broadcast_to(blobs.background, ((~hit).sum(), 3)))
    assert np.all(img.value[~hit] == 0) and np.all(img.transmittance == 1)


def test_mip_of_a_gaussian_blob_meets_the_analytic_maximum():
    """Along a ray at distance b from a Gaussian's centre the maximum is exp(-b^2 / (2 s^2)) (closest point).

    The MIP's sample lies within step / 2 of it: at most max|f''| (step/2)^2 / 2 below, with
    |f''| <= 1 / s^2 along any line. Trilinear reconstruction of f moves each value by at most
    (h^2 / 8) sum_a max|f_aa| <= 3 h^2 / (8 s^2) (Taylor, C^2 interpolation bound)."""
    s, n = 0.3, 33
    vol = gaussian_blobs(shape=(n, n, n), centers=[[0.0, 0.0, 0.0]], sigmas=[s])
    h = float(vol.spacing[0])
    step = 0.04
    b = np.linspace(0.0, 0.6, 7)
    o = np.stack([np.full_like(b, -1.5), b, 0.3 * b], axis=1)  # rays along x at distance |(b, 0.3 b)|
    d = np.tile([1.0, 0.0, 0.0], (len(b), 1))
    te, tx = intersect_box(o, d, *vol.bounds)
    field = lambda p: volkit.classify.post(vol, _scene(vol).transfer, p, volkit.reconstruct.trilinear)
    res = P.mip(field, o, d, te, tx, step, np.zeros(3), jitter=np.full(len(b), 0.37))
    exact = np.exp(-(b**2 + (0.3 * b) ** 2) / (2 * s**2))
    sampling = (step / 2) ** 2 / (2 * s**2)
    interp = 3 * h**2 / (8 * s**2)
    assert np.all(res.value <= exact + interp)
    assert np.all(res.value >= exact - sampling - interp), (exact - res.value, sampling + interp)


def test_average_of_a_linear_field_is_its_value_at_the_chord_midpoint():
    """f = g . p + c is reproduced by trilinear interpolation and integrated exactly by the midpoint rule,
    so the average over a chord is f at the chord's midpoint (to rounding, ~1e-15 x the values)."""
    g, c = np.array([0.7, -0.4, 0.25]), 1.5
    vol = linear_ramp(shape=(9, 9, 9), gradient=g, offset=c)
    scene = _scene(vol)
    img = volkit.render(scene, W, H, march="average", step=0.07, seed=1)
    o, d = (a.reshape(-1, 3) for a in scene.camera.rays(W, H))
    te, tx = intersect_box(o, d, *vol.bounds)
    mid = o + (0.5 * (te + tx))[:, None] * d
    hit = (tx > te).reshape(H, W)
    exact = (mid @ g + c).reshape(H, W)
    assert hit.sum() > 0.5 * W * H and np.array_equal(img.samples > 0, hit)
    assert np.abs(img.value - exact)[hit].max() < 1e-12
    # the DRR of the same rays: the line integral is the chord times the average
    drr = volkit.render(scene, W, H, march="drr", step=0.07, seed=1)
    chord = (tx - te).reshape(H, W)
    assert np.abs(drr.value - exact * chord)[hit].max() < 1e-12
    assert np.allclose(drr.transmittance, np.exp(-drr.value), rtol=1e-15, atol=0)
    assert np.allclose(drr.radiance[hit], drr.transmittance[hit][:, None], rtol=1e-15, atol=0)
    assert np.all(drr.radiance[~hit] == 0) and np.all(drr.transmittance[~hit] == 1)  # misses: the background


def test_the_radiograph_is_the_radon_transform_of_the_same_volume():
    """The DRR's line integral against volkit.acquire.ct.radon along the very same parallel lines.

    Both integrate g(t), the trilinear field along the line (bilinear in a node plane z = z_k):
    quadratic inside a cell, a kink where the line crosses a cell face. The DRR is the midpoint
    rule (step h1), radon a Riemann sum of a function that vanishes at both ends, the trapezoid
    rule (step h2). Per unit length a quadratic costs the midpoint rule |g''| h1^2 / 24 and the
    trapezoid rule |g''| h2^2 / 12, with |g''| <= 2 |d_x d_y| M_xy; a kink of slope jump Delta costs
    each rule at most |Delta| h^2 / 8, with |Delta| <= |d_a| h M_aa at a face normal to axis a
    (a second difference of the data over h). M_aa = 1 / s^2 and M_xy = exp(-1) / s^2 bound a
    unit Gaussian's second derivatives. At the box faces radon's samples drop to 0 outside the
    grid: at most 2 h2 times the largest value on the faces."""
    s, n = 0.25, 17
    vol = gaussian_blobs(shape=(n, n, n), centers=[[0.05, -0.1, 0.0]], sigmas=[s])
    h = float(vol.spacing[0])
    h1 = h2 = h / 2
    angles = np.array([0.0, 0.5, 1.1])
    sino = radon(vol, angles, step=h2)
    k = np.array([6, 8, 9])  # node planes
    z = vol.origin[2] + k * vol.spacing[2]
    field = lambda p: volkit.classify.post(vol, _scene(vol).transfer, p, volkit.reconstruct.trilinear)
    faces = max(np.abs(vol.data[[0, -1]]).max(), np.abs(vol.data[:, [0, -1]]).max())
    M_aa, M_xy = 1 / s**2, np.exp(-1) / s**2
    for a, th in enumerate(angles):
        e_s, e_t = np.array([np.cos(th), np.sin(th), 0.0]), np.array([-np.sin(th), np.cos(th), 0.0])
        sd = sino.detector_positions
        o = (np.array([*sino.center, 0.0]) + sd[:, None, None] * e_s - 3.0 * e_t) + z[None, :, None] * [0, 0, 1]
        o = o.reshape(-1, 3)
        d = np.broadcast_to(e_t, o.shape)
        te, tx = intersect_box(o, d, *vol.bounds)
        res = P.drr(field, o, d, te, tx, h1, np.zeros(3))
        L = tx - te
        dx, dy = abs(e_t[0]), abs(e_t[1])
        quad = L * 2 * dx * dy * M_xy * (h1**2 / 24 + h2**2 / 12)
        kinks = sum((L * da / h + 1) * da * h * M_aa for da in (dx, dy)) * (h1**2 + h2**2) / 8
        bound = quad + kinks + 2 * h2 * faces
        ref = sino.data[a][:, k].reshape(-1)
        assert ref.max() > 0.5  # the lines cross the blob (its integral through the centre is s sqrt(2 pi) = 0.63)
        err = np.abs(res.value - ref)
        assert np.all(err <= bound + 1e-12), (err.max(), bound.max())


def test_projections_by_value_bind_a_window_and_refuse_bad_ones(blobs):
    """A window given by value shows lo black and hi white; a bad window or mu_scale is refused by name."""
    img = volkit.render(blobs, W, H, march=P.MaximumIntensity(window=(0.2, 0.6)), step=0.05)
    ref = volkit.render(blobs, W, H, march="mip", step=0.05)
    hit = img.samples > 0
    assert np.array_equal(img.value, ref.value)
    assert np.allclose(img.radiance[hit, 0], np.clip((ref.value[hit] - 0.2) / 0.4, 0, 1), atol=1e-15)
    assert img.info["march"] == "mip(window=(0.2, 0.6))"
    with pytest.raises(volkit.VolkitError, match="window"):
        P.MaximumIntensity(window=(1.0, 0.0))
    with pytest.raises(volkit.VolkitError, match="mu_scale"):
        P.Radiograph(mu_scale=-1.0)
    assert volkit.render(blobs, 8, 8).value is None  # only projections carry a value
    with pytest.raises(volkit.VolkitError, match="did you mean 'mip'"):
        volkit.render(blobs, 8, 8, march="mipp")


def test_trace_records_the_projected_samples(blobs):
    """trace() marches the pixel's ray with the render's samples: the record's values reduce to the pixel's."""
    img = volkit.render(blobs, W, H, march="mip", step=0.05, seed=2)
    rec = volkit.trace_pixel(blobs, 7, 9, W, H, march="mip", step=0.05, seed=2)
    assert rec.value.max() == img.value[9, 7] and np.array_equal(rec.L, img.radiance[9, 7])


@pytest.mark.gpu
@pytest.mark.parametrize("march", ["mip", "minip", "average", "drr"])
def test_gpu_projections_match_the_cpu(gpu_context, blobs, march):
    """The GLSL twins against the CPU on the same samples (jittered).

    float32 sample positions are off by ~1e-5 voxel, which moves a trilinear value by at most that
    times the largest neighbour difference D; the lerps round by a few ulps. A maximum or minimum
    moves by no more than each value; a sum of n values times dt by at most chord (1e-4 D + 1e-5 vmax)
    (dt itself rounds by ~1e-7 of the chord)."""
    img = gpu.render(blobs, W, H, march=march, step=0.05, seed=5)
    ref = volkit.render(blobs, W, H, march=march, step=0.05, seed=5)
    assert img.info["march"] == march and img.value is not None
    assert np.array_equal(img.samples, ref.samples)
    data = blobs.volume.data
    D = max(np.abs(np.diff(data, axis=a)).max() for a in range(3))
    vmax = np.abs(data).max()
    chord = float(np.linalg.norm(blobs.volume.extent))
    tol = 1e-4 * D + 1e-6 if march in ("mip", "minip") else chord * (1e-4 * D + 1e-5 * vmax)
    assert np.abs(img.value - ref.value).max() <= tol, np.abs(img.value - ref.value).max()
    lo, hi = blobs.volume.range
    scale = 1.0 if march == "drr" else 1.0 / (hi - lo)  # the grey's slope in the value
    assert np.abs(img.radiance - ref.radiance).max() <= tol * scale + 1e-6
    assert np.abs(img.transmittance - ref.transmittance).max() <= tol + 1e-6


@pytest.mark.gpu
def test_gpu_projection_by_value_and_refusals(gpu_context, blobs):
    """A projection value dispatches on its kind with its window; 'nearest' is refused with the fix named."""
    img = gpu.render(blobs, W, H, march=P.Radiograph(mu_scale=2.0), step=0.05)
    ref = volkit.render(blobs, W, H, march=P.Radiograph(mu_scale=2.0), step=0.05)
    assert np.abs(img.transmittance - ref.transmittance).max() <= 1e-5
    assert np.allclose(ref.transmittance, np.exp(-2.0 * ref.value), rtol=1e-15, atol=0)
    with pytest.raises(volkit.VolkitError, match="nearest"):
        gpu.render(blobs, 8, 8, march="mip", reconstruct="nearest")
    plain = gpu.render(blobs, W, H, march="mip", step=0.05, diagnostics=False)  # the value needs no diagnostics
    assert np.array_equal(plain.value, gpu.render(blobs, W, H, march="mip", step=0.05).value)
