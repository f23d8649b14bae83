"""Exercise 05: early ray termination (public tests).

Expected values: volkit's reference marcher with the same threshold (slide
42 semantics, see :mod:`volkit.march`), and the bias bound of early
termination checked against the untruncated march.
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit.course.feedback import assert_close, assert_images_close, assert_march_matches
from volkit.march import intersect_box

EX = "ex05_early_termination"


def field_of(scene):
    return lambda points: volkit.classify.post(scene.volume, scene.transfer, points, volkit.reconstruct.trilinear)


def march_one(mod, scene, origin, direction, step, threshold):
    o, d = np.asarray(origin, float)[None], np.asarray(direction, float)[None]
    d = d / np.linalg.norm(d)
    te, tx = intersect_box(o, d, *scene.volume.bounds)
    return mod.front_to_back(field_of(scene), o, d, te, tx, step, np.asarray(scene.background), threshold=threshold, record=True)


def dense_scene():
    # A dense homogeneous cube: T falls by exp(-8 * 0.1) = 0.449 per step of 0.1.
    vol = volkit.acquire.generate("constant", shape=(4, 4, 4))
    tf = TransferFunction.from_points([0.0, 2.0], [8.0, 8.0], [[0.9, 0.6, 0.3], [0.9, 0.6, 0.3]])
    return Scene(vol, tf, Camera(eye=(-4, 0, 0), target=(0, 0, 0), up=(0, 0, 1)), background=(0.2, 0.3, 1.0))


@pytest.mark.points(2)
def test_terminates_where_T_drops_below_the_threshold(load_impl):
    mod = load_impl(EX)
    scene = dense_scene()
    res = march_one(mod, scene, [-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], step=0.1, threshold=0.01)
    # T after k steps is exp(-0.8 k): 0.449, 0.202, 0.0907, 0.0408, 0.0183, 0.00823 < 0.01
    # at k = 6, so the ray stops after the sixth interval, at t = 2 + 0.6, without the background.
    k = 6
    T = np.exp(-0.8 * k)
    L = np.array([0.9, 0.6, 0.3]) * (1 - T)
    assert bool(res.terminated[0]), "the ray must report terminated=True when T falls below the threshold"
    assert int(res.samples[0]) == k, f"{int(res.samples[0])} samples, expected {k} (stop right after T < threshold)"
    assert_close(res.transmittance[0], T, atol=1e-12, name="T where marching stopped")
    assert_close(res.depth[0], 2.6, atol=1e-12, name="depth (end of the terminating interval)")
    assert_close(res.radiance[0], L, atol=1e-12, name="L of a terminated ray (no background)")


@pytest.mark.points(1)
def test_terminates_on_the_last_interval(load_impl):
    mod = load_impl(EX)
    scene = dense_scene()
    # 20 intervals of 0.1 cross the cube (t from 2 to 4); T after k of them is exp(-0.8 k): exp(-15.2) = 2.5e-7
    # after 19, exp(-16) = 1.1e-7 after 20. With threshold 2e-7 the ray terminates on its very last sample:
    # terminated, no background, depth 4. Testing T before compositing (at the top of the loop) never sees it.
    res = march_one(mod, scene, [-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], step=0.1, threshold=2e-7)
    T = np.exp(-16.0)
    assert bool(res.terminated[0]), "T fell below the threshold on the last interval: the ray is terminated"
    assert int(res.samples[0]) == 20, f"{int(res.samples[0])} samples, expected 20"
    assert_close(res.depth[0], 4.0, atol=1e-12, name="depth (end of the terminating, last interval)")
    assert_close(res.radiance[0], np.array([0.9, 0.6, 0.3]) * (1 - T), atol=1e-12,
                 name="L of a ray terminated on its last interval (no background)")


@pytest.mark.points(2)
def test_one_ray_sample_by_sample(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    origin, direction = scene.camera.ray(10, 12, 24, 24)
    for threshold in (0.0, 0.3):
        expected = volkit.trace(scene, origin, direction, step=0.04, threshold=threshold)
        res = march_one(mod, scene, origin, direction, step=0.04, threshold=threshold)
        rec = dict(res.record)
        rec["L"], rec["T"] = res.radiance[0], res.transmittance[0]
        # Same intervals and formulas as the reference: rounding only.
        assert_march_matches(expected, rec, atol=1e-10, rtol=1e-10, name=f"march_ray, threshold={threshold}")
        assert bool(res.terminated[0]) == expected.terminated, f"threshold={threshold}: terminated={bool(res.terminated[0])}, expected {expected.terminated}"


@pytest.mark.points(1)
def test_bias_is_bounded_by_the_threshold(load_impl):
    mod = load_impl(EX)
    scene = dense_scene()
    full = march_one(mod, scene, [-3.0, 0.1, 0.0], [1.0, 0.0, 0.0], step=0.05, threshold=0.0)
    for threshold in (1e-1, 1e-2, 1e-3):
        cut = march_one(mod, scene, [-3.0, 0.1, 0.0], [1.0, 0.0, 0.0], step=0.05, threshold=threshold)
        # Slide 42 / volkit.march: the radiance dropped is T_stop * (radiance behind),
        # at most threshold * max(Lv, background) = threshold * 1.0.
        gap = full.radiance[0] - cut.radiance[0]
        assert np.all(gap >= -1e-12) and np.all(gap <= threshold * 1.0 + 1e-12), (
            f"threshold={threshold}: the terminated ray differs from the full march by {gap}, "
            f"but must be within [0, {threshold}]")


@pytest.mark.points(2)
def test_in_the_renderer(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    ref = volkit.render(scene, 24, 24, step=0.06, threshold=0.05, march="front_to_back", progress=False)
    got = volkit.render(scene, 24, 24, step=0.06, threshold=0.05, march=mod.front_to_back, progress=False)
    assert_images_close(got.radiance, ref.radiance, atol=1e-9, name="render(blobs, march=your front_to_back, threshold=0.05)")
    assert_images_close(got.samples.astype(float), ref.samples.astype(float), atol=0,
                        name="samples per pixel (early termination saves work)")
