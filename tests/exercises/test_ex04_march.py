"""Exercise 04: front-to-back ray marching of one ray (public tests).

Expected values: Beer's law in closed form for a homogeneous medium (slides
30-31), and volkit's reference marcher (:func:`volkit.march.front_to_back`,
itself tested against closed forms) sample by sample. On a mismatch the
message shows the first sample where your march diverges.
"""

import numpy as np
import pytest

import volkit
from volkit.course.feedback import assert_close, assert_images_close, assert_march_matches
from volkit.march import intersect_box

EX = "ex04_march"


def field_of(scene):
    return lambda points: volkit.classify.post(scene.volume, scene.transfer, points, volkit.reconstruct.trilinear)


def march_one(mod, scene, origin, direction, step):
    o, d = np.asarray(origin, float)[None], np.asarray(direction, float)[None]
    d = d / np.linalg.norm(d)
    te, tx = intersect_box(o, d, *scene.volume.bounds)
    return mod.front_to_back(field_of(scene), o, d, te, tx, step, np.asarray(scene.background), threshold=0.0, record=True)


@pytest.mark.points(2)
def test_homogeneous_medium_matches_beers_law(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("constant")  # sigma_t = 1.5, Lv = 0.8 in [-1, 1]^3, background (0.1, 0.2, 0.4)
    res = march_one(mod, scene, [-3.0, 0.1, 0.2], [1.0, 0.0, 0.0], step=0.15)
    length = 2.0
    T = np.exp(-1.5 * length)
    L = 0.8 * (1 - T) + T * np.array([0.1, 0.2, 0.4])
    # For a constant medium the product of exp(-sigma dt) over the intervals is
    # exp(-sigma * length) exactly, up to ~14 roundings (error < 1e-14).
    assert_close(res.radiance[0], L, atol=1e-12, name="L of a homogeneous slab (Beer's law, slide 31)")
    assert_close(res.transmittance[0], T, atol=1e-12, name="T of a homogeneous slab")


@pytest.mark.points(3)
def test_one_ray_through_the_blobs_sample_by_sample(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    origin, direction = scene.camera.ray(12, 11, 24, 24)
    expected = volkit.trace(scene, origin, direction, step=0.05, threshold=0.0)
    res = march_one(mod, scene, origin, direction, step=0.05)
    rec = dict(res.record)
    rec["L"], rec["T"] = res.radiance[0], res.transmittance[0]
    # Same intervals and formulas as the reference: every quantity agrees to
    # rounding (t < 10, L < 2; ~40 operations per sample -> < 1e-12).
    assert_march_matches(expected, rec, atol=1e-10, rtol=1e-10, name="march_ray through the blobs")


@pytest.mark.points(1)
def test_last_interval_ends_at_the_exit(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("constant")
    res = march_one(mod, scene, [-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], step=0.3)  # chord 2 = 6 * 0.3 + 0.2
    dt = np.asarray(res.record["dt"])
    t = np.asarray(res.record["t"])
    # Slide 36: dt = min(t_step, t_exit - t): six full steps and a last one of 0.2,
    # sampled at the interval midpoints t_enter + 0.15, 0.45, ..., and 1.9.
    assert_close(dt, [0.3] * 6 + [0.2], atol=1e-12, name="interval lengths dt")
    assert_close(t, 2.0 + np.array([0.15, 0.45, 0.75, 1.05, 1.35, 1.65, 1.9]), atol=1e-12, name="sample positions t (midpoints)")


@pytest.mark.points(1)
def test_a_missing_ray_sees_the_background(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("constant")
    res = march_one(mod, scene, [-3.0, 5.0, 0.0], [1.0, 0.0, 0.0], step=0.1)
    assert_close(res.radiance[0], scene.background, atol=0, name="L of a ray that misses the volume")
    assert_close(res.transmittance[0], 1.0, atol=0, name="T of a ray that misses the volume")


@pytest.mark.points(2)
def test_in_the_renderer(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    expected = volkit.render(scene, 24, 24, step=0.06, threshold=0.0, march="front_to_back", progress=False).radiance
    actual = volkit.render(scene, 24, 24, step=0.06, threshold=0.0, march=mod.front_to_back, progress=False).radiance
    # Same samples, same formulas: rounding only (< 1e-12 per pixel).
    assert_images_close(actual, expected, atol=1e-9, name="render(blobs, march=your front_to_back)")
