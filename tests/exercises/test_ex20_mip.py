"""Exercise 20: maximum intensity projection along a ray (public tests).

Expected values: a closed form (a linear field, whose maximum along a ray sits at the last
midpoint) and volkit's reference projection (:func:`volkit.project.mip`, itself tested against a
brute-force maximum and a Gaussian's analytic one) on the same samples.
"""

import numpy as np
import pytest

import volkit
from volkit import project
from volkit.acquire import linear_ramp
from volkit.course.feedback import assert_close
from volkit.march import intersect_box

EX = "ex20_mip"


def field_of(scene):
    return lambda points: volkit.classify.post(scene.volume, scene.transfer, points, volkit.reconstruct.trilinear)


def ray(scene, origin, direction):
    o, d = np.asarray(origin, float), np.asarray(direction, float)
    d = d / np.linalg.norm(d)
    te, tx = intersect_box(o[None], d[None], *scene.volume.bounds)
    return o, d, float(te[0]), float(tx[0])


@pytest.mark.points(2)
def test_one_ray_through_the_blobs_against_the_reference(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    o, d, te, tx = ray(scene, *scene.camera.ray(12, 11, 24, 24))
    value, samples = mod.mip_ray(field_of(scene), o, d, te, tx, 0.05)
    ref = project.mip(field_of(scene), o[None], d[None], [te], [tx], 0.05, np.zeros(3))
    assert samples == ref.samples[0], f"{samples} midpoints taken, the chord of {tx - te:.4f} at step 0.05 has {ref.samples[0]}"
    # the same midpoints up to the rounding of t += step (~1e-15 of t), the same trilinear values
    assert_close(value, ref.value[0], atol=1e-12, name="mip_ray through the blobs (the data value, not sigma_t)")


@pytest.mark.points(1)
def test_a_linear_field_peaks_at_the_last_midpoint(load_impl):
    """f = 2 x + 1 along +x through [-1, 1]: intervals of 0.3 from x = -1, the last one [0.8, 1] is shorter, so the
    largest sample is f(0.9) = 2.8 (trilinear reproduces a linear field exactly)."""
    mod = load_impl(EX)
    vol = linear_ramp(shape=(5, 5, 5), gradient=(2.0, 0.0, 0.0), offset=1.0)
    scene = volkit.Scene(vol, volkit.load_scene("blobs").transfer, volkit.Camera())
    o, d, te, tx = ray(scene, [-3.0, 0.1, -0.2], [1.0, 0.0, 0.0])
    value, samples = mod.mip_ray(field_of(scene), o, d, te, tx, 0.3)
    assert samples == 7, f"a chord of 2 at step 0.3 has 7 intervals (the last 0.2 long), you took {samples}"
    assert_close(value, 2.8, atol=1e-12, name="MIP of f = 2 x + 1 (the last interval's midpoint is x = 0.9)")


@pytest.mark.points(1)
def test_a_ray_that_misses_takes_no_sample(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    value, samples = mod.mip_ray(field_of(scene), np.array([0.0, 5.0, 5.0]), np.array([1.0, 0.0, 0.0]), 0.0, 0.0, 0.05)
    assert samples == 0 and value == 0.0, f"a miss (t_exit <= t_enter) takes no sample and projects 0.0, got {value}, {samples}"


@pytest.mark.points(1)
def test_the_image_of_your_mip(load_impl):
    """Through the given marcher, the rendered Image.value is the reference projection's, pixel by pixel."""
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    img = volkit.render(scene, 8, 6, march=mod.mip, step=0.1)
    ref = volkit.render(scene, 8, 6, march="mip", step=0.1)
    assert_close(img.value, ref.value, atol=1e-12, name="Image.value of volkit.render(..., march=mip)")
