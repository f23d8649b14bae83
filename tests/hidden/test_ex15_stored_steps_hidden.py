"""Exercise 15: hidden tests (never shipped to students).

A miss, a ray starting inside the volume, an axis-parallel ray along brick
faces, a ray that crosses a brick face at a grazing angle, the same volume in
micrometres, and a whole image against the reference marcher.
"""

import functools

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import accel as A
from volkit.course.feedback import assert_close, assert_images_close, assert_march_matches
from volkit.march import intersect_box

EX = "ex15_stored_steps"


def scene_ct():
    vol = volkit.acquire.gaussian_blobs(shape=(25, 25, 25), centers=[[0.0, 0.1, -0.1]], sigmas=[0.35])
    tf = TransferFunction.preset("ct_bone", density=6.0)
    return Scene(vol, tf, Camera.orbit(distance=3.5, azimuth=-20, elevation=35), background=(0.0, 0.1, 0.2))


def record(mod, scene, o, d, step, **kw):
    o, d = np.asarray(o, float)[None], np.asarray(d, float)[None]
    d = d / np.linalg.norm(d)
    te, tx = intersect_box(o, d, *scene.volume.bounds)
    field = lambda p: volkit.classify.post(scene.volume, scene.transfer, p, volkit.reconstruct.trilinear)
    res = mod.stored_steps(field, o, d, te, tx, step, np.asarray(scene.background), scene=scene, record=True, **kw)
    rec = dict(res.record)
    rec["L"], rec["T"] = res.radiance[0], res.transmittance[0]
    return rec, d[0]


@pytest.mark.points(1)
def test_a_miss_sees_the_background(load_impl):
    mod = load_impl(EX)
    scene = scene_ct()
    rec, _ = record(mod, scene, [0.0, 0.0, 5.0], [1.0, 0.0, 0.0], 0.05)
    assert len(rec["t"]) == 0, "a ray that misses the volume takes no samples"
    assert_close(rec["L"], scene.background, atol=0, name="L of a miss")
    assert_close(rec["T"], 1.0, atol=0, name="T of a miss")


@pytest.mark.points(2)
@pytest.mark.parametrize("o,d", [([0.1, -0.2, 0.05], [0.3, 1.0, -0.4]), ([-3.0, 0.0, 0.0], [1.0, 0.0, 0.0])],
                         ids=["starts-inside", "along-brick-faces"])
def test_hard_rays_sample_by_sample(load_impl, o, d):
    mod = load_impl(EX)
    scene = scene_ct()
    rec, dn = record(mod, scene, o, d, 0.03, tau_max=0.05, brick=4, max_factor=4.0)
    march = A.stored_steps(A.StepGrid(scene, tau_max=0.05, brick=4), max_factor=4.0)
    expected = volkit.trace(scene, np.asarray(o, float), dn, step=0.03, threshold=0, march=march)
    assert_march_matches(expected, rec, atol=1e-10, rtol=1e-10, name="march_ray")


def assert_matches_the_reference(mod, scene, o, d, step, tau_max=0.5):
    rec, dn = record(mod, scene, o, d, step, tau_max=tau_max, brick=4, max_factor=4.0)
    march = A.stored_steps(A.StepGrid(scene, tau_max=tau_max, brick=4), max_factor=4.0)
    expected = volkit.trace(scene, np.asarray(o, float), dn, step=step, threshold=0, march=march)
    assert len(expected.t) > 10  # the ray crosses the blob: a march worth comparing
    assert_march_matches(expected, rec, atol=1e-10 * step, rtol=1e-10, name="march_ray")


@pytest.mark.points(1)
def test_a_ray_grazing_a_brick_face_moves_on(load_impl):
    """The ray crosses the face x = 1/3 of the bricks with a direction component of -1e-10: there the step of
    ``nudge`` along the ray moves the point by 1e-29 in x, below float resolution, so the point a hair ahead is
    still in the brick the ray leaves and its exit is ``t`` itself. Only the guard ``t_b >= t + nudge`` moves on
    (a march without it, or with ``t - nudge``, takes intervals of length 0 forever)."""
    mod = load_impl(EX)
    scene = scene_ct()
    grid = A.StepGrid(scene, tau_max=0.5, brick=4)
    face = grid.macro.origin[0] + 4 * grid.macro.spacing[0]
    assert_matches_the_reference(mod, scene, [face + 1e-10, -1.5, -0.1], [-1e-10, 1.0, 0.05], 0.03)


@pytest.mark.points(1)
def test_a_volume_in_micrometres(load_impl):
    """The same blob with 1e-5 times the size and 1e5 times the extinction (so the same optical depths): the
    tolerances of the docstring are relative to the brick spacing and the step (``1e-9 * spacing``,
    ``1e-9 * step``), so the march must take the same samples, scaled."""
    mod = load_impl(EX)
    base = scene_ct()
    vol = base.volume.replace(spacing=np.asarray(base.volume.spacing) * 1e-5, origin=np.asarray(base.volume.origin) * 1e-5)
    scene = Scene(vol, TransferFunction.preset("ct_bone", density=6.0e5), Camera.orbit(distance=3.5e-5),
                  background=base.background)
    assert_matches_the_reference(mod, scene, [0.1e-5, -0.2e-5, 0.05e-5], [0.3, 1.0, -0.4], 0.03e-5)  # starts inside


@pytest.mark.points(2)
def test_image_matches_the_reference(load_impl):
    mod = load_impl(EX)
    scene = scene_ct()
    kw = dict(tau_max=0.1, brick=4, max_factor=4.0)
    expected = volkit.render(scene, 12, 12, step=0.04, threshold=0, march=A.stored_steps(A.StepGrid(scene, tau_max=0.1, brick=4), max_factor=4.0))
    actual = volkit.render(scene, 12, 12, step=0.04, threshold=0, march=functools.partial(mod.stored_steps, scene=scene, **kw))
    assert_images_close(expected.radiance, actual.radiance, atol=1e-10, name="image marched with stored steps")
