"""Exercise 28, hidden tests (never shipped to students): random rays in every case, shapes, and a lit scene in
which early termination stops rays in front of the surface."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import light as Lt
from volkit.acquire import gaussian_blobs
from volkit.course.feedback import assert_close
from volkit.iso_medium import IsoInMedium, isosurface_in_medium

EX = "ex28_iso_in_medium"


@pytest.mark.points(1)
def test_random_rays_in_every_case(load_impl):
    """40 rays, every combination of terminated and found, random radiance, T, surface and background, against the
    composite written ray by ray: one product and one sum of numbers below 2, so a few ulps (1e-15)."""
    mod = load_impl(EX)
    rng = np.random.default_rng(28)
    n = 40
    radiance, T = rng.uniform(0, 1, (n, 3)), rng.uniform(0, 1, n)
    terminated, found = np.arange(n) % 2 == 1, np.arange(n) % 4 >= 2
    surface = np.where(found[:, None], rng.uniform(0, 1, (n, 3)), 0.0)
    bg = rng.uniform(0, 1, 3)
    want_L, want_T = radiance.copy(), T.copy()
    for i in range(n):
        if not terminated[i]:
            want_L[i] += T[i] * (surface[i] if found[i] else bg)
        if found[i]:
            want_T[i] = 0.0
    L, T_out = mod.composite_hit(radiance, T, terminated, found, surface, bg)
    inputs = np.stack([terminated, found], axis=1).astype(float)
    assert_close(L, want_L, atol=1e-15, name="L on random rays", inputs=inputs, input_names=["terminated", "found"])
    assert_close(T_out, want_T, atol=0.0, name="T on random rays", inputs=inputs, input_names=["terminated", "found"])


@pytest.mark.points(1)
def test_shapes_and_one_ray(load_impl):
    """(N, 3) radiance and (N,) transmittance out, float64; one ray in, one out."""
    mod = load_impl(EX)
    L, T = mod.composite_hit(np.full((3, 3), 0.5), np.full(3, 0.5), np.zeros(3, bool), np.array([True, False, True]),
                             np.ones((3, 3)) * [[1], [0], [1]], np.zeros(3))
    L, T = np.asarray(L), np.asarray(T)
    assert L.shape == (3, 3) and T.shape == (3,), f"L (3, 3) and T (3,) for 3 rays, got {L.shape} and {T.shape}"
    assert L.dtype == np.float64 and T.dtype == np.float64, f"float64 out, got {L.dtype} and {T.dtype}"
    assert_close(L, [[1.0] * 3, [0.5] * 3, [1.0] * 3], atol=0.0, name="three rays, two hits")
    L, T = mod.composite_hit([[0.0, 0.0, 0.0]], [0.75], [False], [False], [[0.0, 0.0, 0.0]], [1.0, 0.5, 0.25])
    assert_close(np.asarray(L).reshape(-1), [0.75, 0.375, 0.1875], atol=0.0, name="one ray that misses")
    assert_close(np.asarray(T).reshape(-1), [0.75], atol=0.0, name="its transmittance")


@pytest.mark.points(1)
def test_a_lit_scene_with_early_termination(load_impl):
    """Dense blobs under a point light, early termination at T < 0.2: some rays stop in front of the surface and some
    reach it (checked). Rendered through your composite, the image and its transmittance equal
    march=isosurface_in_medium (the same samples and shading: exact)."""
    mod = load_impl(EX)

    cases = []

    class Yours(IsoInMedium):
        def composite(self, radiance, transmittance, terminated, found, surface, background):
            cases.extend(zip(terminated, found))
            return mod.composite_hit(radiance, transmittance, terminated, found, surface, background)

    vol = gaussian_blobs(shape=(12, 12, 12), centers=[[-0.3, 0, 0], [0.35, 0.2, 0.1]], sigmas=[0.25, 0.2])
    tf = TransferFunction.from_points([0, 0.05, 0.4, 1], [0, 3, 8, 8],
                                      [[0, 0, 0], [0.2, 0.1, 0], [0.1, 0.5, 0], [0.1, 0.05, 0]],
                                      albedo=[[0.9, 0.8, 0.7]] * 4)
    scene = Scene(vol, tf, Camera.orbit(distance=3, azimuth=25, elevation=15, fov=35), background=(0.3, 0.2, 0.1),
                  lights=(Lt.PointLight((1.5, -1.5, 2.0), (30, 25, 20)),))
    kw = dict(step=0.08, shadow_step=0.08, threshold=0.2, seed=1)
    ref = volkit.render(scene, 8, 8, march=isosurface_in_medium(0.3), **kw)
    mine = volkit.render(scene, 8, 8, march=Yours(0.3), **kw)
    # every case occurs: stopped in front of the surface, reaching it, stopped on a miss, the background seen
    assert {(bool(t), bool(f)) for t, f in cases} == {(True, True), (False, True), (True, False), (False, False)}
    assert_close(mine.radiance, ref.radiance, atol=1e-15, name="the lit blobs through your composite")
    assert_close(mine.transmittance, ref.transmittance, atol=0.0, name="their transmittance")
