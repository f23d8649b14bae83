"""Exercise 15: marching with stored maximum step sizes (public tests).

Expected values: :func:`volkit.accel.stored_steps` (the vectorized reference
with the same intervals, so rounding only), Beer's law in a constant medium
(midpoint rules are exact there), and the optical-depth bound that defines
the stored steps.
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import accel as A
from volkit.course.feedback import assert_close, assert_march_matches
from volkit.march import intersect_box

EX = "ex15_stored_steps"


def field_of(scene):
    return lambda points: volkit.classify.post(scene.volume, scene.transfer, points, volkit.reconstruct.trilinear)


def sparse_scene():
    # Two blobs whose tails are exactly transparent below 0.05: empty, thin and dense bricks.
    vol = volkit.acquire.gaussian_blobs(shape=(33, 33, 33), centers=[[-0.4, -0.3, 0.0], [0.45, 0.3, 0.2]], sigmas=[0.18, 0.15])
    tf = TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 12.0], [[0, 0, 0], [0.2, 0.1, 0.0], [1.0, 0.7, 0.3]])
    return Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=30, elevation=20), background=(0.1, 0.1, 0.2))


def march_one(mod, scene, origin, direction, step, **kw):
    o, d = np.asarray(origin, float)[None], np.asarray(direction, float)[None]
    d = d / np.linalg.norm(d)
    te, tx = intersect_box(o, d, *scene.volume.bounds)
    return mod.stored_steps(field_of(scene), o, d, te, tx, step, np.asarray(scene.background), scene=scene, record=True, **kw)


@pytest.mark.points(3)
def test_one_ray_sample_by_sample(load_impl):
    mod = load_impl(EX)
    scene = sparse_scene()
    for (x, y), tau in (((12, 12), 0.1), ((9, 14), 0.02)):
        origin, direction = scene.camera.ray(x, y, 24, 24)
        march = A.stored_steps(A.StepGrid(scene, tau_max=tau, brick=4), max_factor=4.0)
        expected = volkit.trace(scene, origin, direction, step=0.02, threshold=0, march=march)
        res = march_one(mod, scene, origin, direction, 0.02, tau_max=tau, brick=4, max_factor=4.0)
        rec = dict(res.record)
        rec["L"], rec["T"] = res.radiance[0], res.transmittance[0]
        # Same intervals and formulas as the reference: rounding only.
        assert_march_matches(expected, rec, atol=1e-10, rtol=1e-10, name=f"march_ray, pixel ({x}, {y}), tau_max={tau}")


@pytest.mark.points(2)
def test_constant_medium_obeys_beers_law(load_impl):
    mod = load_impl(EX)
    vol = volkit.acquire.constant(shape=(9, 9, 9), value=1.0)
    tf = TransferFunction.from_points([0, 2], [2.5, 2.5], [[0.6, 0.4, 0.2]] * 2)
    scene = Scene(vol, tf, Camera(eye=(0, 0, 4), up=(0, 1, 0)), background=(0.1, 0.2, 0.3))
    # Along x through the cube [-1, 1]^3: chord 2, T = exp(-5). Constant sigma_t and Lv: every
    # midpoint rule is exact, whatever the steps, so only rounding separates L from the closed form.
    res = march_one(mod, scene, [-3.0, 0.1, -0.2], [1.0, 0.0, 0.0], 0.05, tau_max=0.3, brick=2)
    T = np.exp(-5.0)
    assert_close(res.transmittance[0], T, rtol=1e-12, name="T through a constant medium (Beer's law)")
    assert_close(res.radiance[0], 0.6 * 0 + np.array([0.6, 0.4, 0.2]) * (1 - T) + T * np.array([0.1, 0.2, 0.3]), rtol=1e-12,
                 name="L through a constant medium")
    dt = np.asarray(res.record["dt"])
    assert np.all(dt <= 0.3 / 2.5 * (1 + 1e-12)), f"an interval of {dt.max():.4g} is longer than the stored step 0.12"


@pytest.mark.points(2)
def test_empty_bricks_take_no_sample_and_depth_per_interval_is_bounded(load_impl):
    mod = load_impl(EX)
    scene = sparse_scene()
    grid = A.StepGrid(scene, tau_max=0.05, brick=4)
    origin, direction = scene.camera.ray(11, 13, 24, 24)
    res = march_one(mod, scene, origin, direction, 0.02, tau_max=0.05, brick=4, max_factor=8.0)
    r = res.record
    assert len(r["t"]) > 0, "no samples were recorded"
    idx = grid.macro.brick_index(np.asarray(r["position"]))
    in_empty = np.isinf(grid.steps[idx[:, 0], idx[:, 1], idx[:, 2]])
    assert not in_empty.any(), f"{int(in_empty.sum())} sample(s) lie in empty bricks: skip those bricks without sampling"
    depth = np.asarray(r["sigma_t"]) * np.asarray(r["dt"])
    assert depth.max() <= 0.05 * (1 + 1e-12), f"an interval has optical depth {depth.max():.4g} > tau_max 0.05"
