"""Exercise 05, hidden tests (never shipped to students): the fog scene, and no background after termination."""

import numpy as np
import pytest

import volkit
from volkit.course.feedback import assert_close, assert_images_close

EX = "ex05_early_termination"


@pytest.mark.points(2)
def test_fog_render_with_a_high_threshold(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("fog")
    ref = volkit.render(scene, 16, 16, step=0.08, threshold=0.5, march="front_to_back", progress=False)
    got = volkit.render(scene, 16, 16, step=0.08, threshold=0.5, march=mod.front_to_back, progress=False)
    # Same samples and formulas: rounding only.
    assert_images_close(got.radiance, ref.radiance, atol=1e-9, name="fog, threshold 0.5")
    assert np.array_equal(got.samples, ref.samples), "samples per pixel differ from the reference"


@pytest.mark.points(1)
def test_a_short_last_interval_is_kept(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("constant")  # sigma_t = 1.5, Lv = 0.8 in [-1, 1]^3
    field = lambda p: volkit.classify.post(scene.volume, scene.transfer, p, volkit.reconstruct.trilinear)
    o, d = np.array([[-3.0, 0.0, 0.0]]), np.array([[1.0, 0.0, 0.0]])
    # A chord of 20 steps of 0.05 plus 1e-8: more than 1e-9 * step (5e-11) is left after 20 steps, so a 21st
    # interval of 1e-8 ends exactly at t_exit (only remainders below 1e-9 * step are rounding to skip).
    res = mod.front_to_back(field, o, d, np.array([2.0]), np.array([3.0 + 1e-8]), 0.05, np.asarray(scene.background),
                            threshold=0.0, record=True)
    assert int(res.samples[0]) == 21, f"{int(res.samples[0])} samples, expected 21 (20 of 0.05 and one of 1e-8)"
    # the last interval: t_exit - (2 + 20 * 0.05) = 1e-8 up to the rounding of t (~1e-15)
    assert_close(np.asarray(res.record["dt"])[-1], 1e-8, atol=1e-13, name="the last, short interval dt")
