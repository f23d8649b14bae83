"""Clipping planes (volkit.clip): the render option clip=[(normal, offset), ...] on both engines.

A clipped homogeneous cube against Beer's law over the clipped chord computed by hand, every
marcher on the clipped interval, shadow rays that end at the cut, the refusals, and the GPU
twin (glsl/clip_planes.glsl) against the CPU. GPU tests fail, never skip, without a context.
"""

import numpy as np
import pytest

import volkit
from volkit import clip as C
from volkit import gpu
from volkit import light as Lt
from volkit.acquire import constant, gaussian_blobs

from gpu_parity import assert_gpu_parity

SIGMA, LV, BG = 1.7, np.array([0.8, 0.5, 0.2]), np.array([0.1, 0.2, 0.4])
W = H = 16
SQ2 = np.sqrt(2.0)
# keep x + y >= 0.3 (a diagonal cut; the half-space is the same for the unit normal) and -2 z >= -0.8
PLANES = [((1.0, 1.0, 0.0), 0.3), ((0.0, 0.0, -2.0), -0.8)]


def _cube(camera, lights=(), albedo=None):
    tf = volkit.TransferFunction.from_points([0.0, 2.0], [0.0, 2 * SIGMA], [[0, 0, 0], 2 * LV],
                                             albedo=albedo)
    return volkit.Scene(constant(shape=(6, 6, 6), value=1.0), tf, camera, background=tuple(BG), lights=lights)


@pytest.fixture(scope="module")
def side_view():
    """Orthographic rays along +x: the clipped chord has a closed form in each ray's (y, z)."""
    return _cube(volkit.Camera(eye=(-4, 0, 0), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=2.4))


def _chord(scene):
    o, _ = scene.camera.rays(W, H)
    y, z = o[..., 1], o[..., 2]
    # along +x through [-1, 1]^3: x >= 0.3 - y (the diagonal plane)
    start = np.maximum(-1.0, 0.3 - y)
    inside = (np.abs(y) <= 1) & (np.abs(z) <= 1) & (z <= 0.4)
    return np.where(inside, np.maximum(1.0 - start, 0.0), 0.0)


@pytest.mark.parametrize("march", ["front_to_back", "left_riemann", "trapezoid", "closed_form"])
def test_a_clipped_homogeneous_cube_is_beers_law_over_the_clipped_chord(side_view, march):
    """L = Lv (1 - exp(-sigma l)) + exp(-sigma l) L_bg with l the clipped chord: every rule is exact for a
    constant medium (the product of exp(-sigma dt_k) is exp(-sigma l) to rounding, ~1e-15 per sample)."""
    img = volkit.render(side_view, W, H, march=march, threshold=0.0, step=0.13, seed=3, clip=PLANES)
    ell = _chord(side_view)
    assert (ell > 0).sum() > 40 and (ell == 0).sum() > 40 and len(np.unique(np.round(ell, 9))) > 4
    T = np.exp(-SIGMA * ell)
    ref = LV * (1 - T)[..., None] + T[..., None] * BG
    assert np.abs(img.radiance - ref).max() < 1e-13
    assert np.abs(img.transmittance - T).max() < 1e-13
    if march != "closed_form":  # the samples cover the clipped chord, not the box's
        u = volkit._render.jitter_offsets(W, H, 3)
        assert np.array_equal(img.samples, volkit.march.interval_count(np.zeros_like(ell), ell, 0.13, u))
    assert img.info["clip"][0] == ((1 / SQ2, 1 / SQ2, 0.0), 0.3 / SQ2)


def test_clip_interval_by_hand_and_what_misses():
    """The interval rule of the module notes on single rays, and rays whose kept part is empty."""
    o = np.array([[-3.0, 0.2, 0.0], [-3.0, 0.0, 0.0], [0.0, 0.0, -3.0], [0.0, 0.5, -3.0]])
    d = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    te, tx = volkit.march.intersect_box(o, d, (-1, -1, -1), (1, 1, 1))
    planes = C.clip_planes([((1, 0, 0), -0.5), ((0, -1, 0), -0.3)])  # x >= -0.5 and y <= 0.3
    a, b = C.clip_interval(o, d, te, tx, planes)
    assert np.allclose(a, [2.5, 2.5, 2.0, 0.0]) and np.allclose(b, [4.0, 4.0, 4.0, 0.0])  # the last: y = 0.5 removed
    none = C.clip_interval(o, d, te, tx, C.clip_planes(((1, 0, 0), 2.0)))  # beyond the box
    assert np.all(none[0] == 0) and np.all(none[1] == 0)
    img = volkit.render(_cube(volkit.Camera()), 8, 8, march="mip", clip=((1, 0, 0), 2.0))
    assert np.all(img.samples == 0) and np.allclose(img.radiance, BG)


def test_shadow_rays_end_at_the_cut():
    """A lit sample at x = 0.3 under a light travelling along +x, the medium kept for x >= -0.2: its shadow
    ray crosses 0.5 of medium, not the 1.3 to the box face. Single scattering in closed form:
    Lv = albedo / (4 pi) E exp(-sigma 0.5) (isotropic phase), the midpoint-marched shadow ray exact in a
    constant medium to rounding."""
    scene = _cube(volkit.Camera(), lights=(Lt.DirectionalLight(direction=(1, 0, 0), irradiance=(2, 2, 2)),),
                  albedo=[[0.6] * 3] * 2)
    field = lambda p: volkit.classify.post(scene.volume, scene.transfer, p, volkit.reconstruct.trilinear)
    planes = C.clip_planes(((1, 0, 0), -0.2))
    p = np.array([[0.3, 0.1, -0.2], [0.9, -0.4, 0.5]])
    w = np.tile([0.0, 0.0, 1.0], (2, 1))
    for cut, depth in ((planes, np.array([0.5, 1.1])), ((), np.array([1.3, 1.9]))):
        lit = Lt.lit_field(field, scene.transfer, scene.lights, *scene.volume.bounds, shadow_step=0.05, clip=cut)
        _, _, Lv = lit(p, w)
        ref = LV + 0.6 / (4 * np.pi) * 2.0 * np.exp(-SIGMA * depth)[:, None]  # emission of value 1 is LV
        assert np.abs(Lv - ref).max() < 1e-13


def test_bad_planes_are_refused_by_name():
    with pytest.raises(volkit.VolkitError, match="normal"):
        C.clip_planes([((0, 0, 0), 1.0)])
    with pytest.raises(volkit.VolkitError, match="at most 8"):
        C.clip_planes([((1, 0, 0), 0.0)] * 9)
    with pytest.raises(volkit.VolkitError, match="list of planes"):
        volkit.render(_cube(volkit.Camera()), 4, 4, clip="x>0")


@pytest.mark.gpu
@pytest.mark.parametrize("march", ["front_to_back", "trapezoid", "mip"])
def test_gpu_clipping_matches_the_cpu(gpu_context, march):
    """The same clipped intervals on both engines: the parity tolerances of tests/test_gpu.py (float32)."""
    vol = gaussian_blobs(shape=(24, 24, 24), centers=[[0.0, 0.1, 0.0]], sigmas=[0.45])
    tf = volkit.TransferFunction.from_points([0.0, 0.1, 1.0], [0.0, 0.5, 9.0], [[0, 0, 0], [0.2, 0.3, 0.1], [1.0, 0.8, 0.5]])
    scene = volkit.Scene(vol, tf, volkit.Camera.orbit(distance=4.0, azimuth=35, elevation=25), background=(0.05, 0.05, 0.1))
    planes = [((1.0, 0.4, 0.0), 0.05), ((0.0, -0.3, 1.0), -0.2)]
    ref = volkit.render(gpu.cpu_twin(scene), W, H, march=march, seed=2, clip=planes)
    img = gpu.render(scene, W, H, march=march, seed=2, clip=planes)
    uncut = volkit.render(gpu.cpu_twin(scene), W, H, march=march, seed=2)
    assert np.abs(ref.radiance - uncut.radiance).max() > 0.1  # the cut shows
    assert_gpu_parity(img.radiance, ref.radiance)
    assert img.info["clip"] == ref.info["clip"]


@pytest.mark.gpu
def test_gpu_clipping_of_a_lit_scene_and_refusals(gpu_context):
    """Lit: the camera rays and the shadow rays are clipped alike on both engines; 'nearest' is refused."""
    scene = _cube(volkit.Camera.orbit(distance=4.0, azimuth=20, elevation=30),
                  lights=(Lt.DirectionalLight(direction=(1, -0.5, -0.3), irradiance=(3, 3, 3)),), albedo=[[0.7] * 3] * 2)
    planes = [((1.0, 0.0, 0.0), -0.2)]
    ref = volkit.render(gpu.cpu_twin(scene), W, H, step=0.05, threshold=0.0, clip=planes)
    img = gpu.render(scene, W, H, step=0.05, threshold=0.0, clip=planes)
    assert_gpu_parity(img.radiance, ref.radiance)
    with pytest.raises(volkit.VolkitError, match="nearest"):
        gpu.render(scene, 4, 4, reconstruct="nearest", clip=planes)


@pytest.mark.parametrize("backend", ["cpu", pytest.param("gpu", marks=pytest.mark.gpu)])
def test_the_path_tracer_clips_every_segment(side_view, backend, request):
    """Path tracing the clipped cube (no lights: emission and absorption only) is an unbiased estimate of
    Beer's law over the clipped chord. A path collides (and returns Lv) with probability 1 - T, else it
    returns the background: the sample variance is exactly T (1 - T) (Lv - L_bg)^2. Each pixel lies
    within 5 of those standard errors (256 pixels x 3 channels: a false alarm about once in 2000 runs,
    the seed fixes the run; 1e-5 for float32 on the GPU), and exactly on the background where the cut
    leaves nothing."""
    if backend == "gpu":
        request.getfixturevalue("gpu_context")
    import volkit.montecarlo as MC

    img = MC.path_trace(side_view, W, H, spp=64, max_bounces=1, seed=7, clip=PLANES, backend=backend)
    ell = _chord(side_view)
    T = np.exp(-SIGMA * ell)
    ref = LV * (1 - T)[..., None] + T[..., None] * BG
    sigma = np.sqrt(T * (1 - T) / 64)[..., None] * np.abs(LV - BG)
    empty = ell == 0
    assert np.abs(img.radiance[empty] - BG).max() < 1e-6  # float32 on the GPU
    assert np.all(np.abs(img.radiance - ref)[~empty] <= 5 * sigma[~empty] + 1e-5)
    assert (img.info["stderr"][~empty] > 0).mean() > 0.8  # the estimate is random where the medium is
