"""Exercise 04, hidden tests (never shipped to students): chords that are whole steps, single-interval rays."""

import numpy as np
import pytest

import volkit
from volkit.course.feedback import assert_close
from volkit.march import intersect_box

EX = "ex04_march"


def run(mod, scene, o, d, step):
    o, d = np.asarray(o, float)[None], np.asarray(d, float)[None]
    te, tx = intersect_box(o, d, *scene.volume.bounds)
    field = lambda p: volkit.classify.post(scene.volume, scene.transfer, p, volkit.reconstruct.trilinear)
    return mod.front_to_back(field, o, d, te, tx, step, np.asarray(scene.background), threshold=0.0, record=True)


@pytest.mark.points(1)
def test_chord_of_whole_steps_has_no_sliver_interval(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("constant")
    # The chord from t = 2 to 4 is 2 / step whole steps. In floating point, t += step from 2.0 ends a hair
    # above 4 for step 0.1 (4.000000000000002) but a hair below it for 0.05 and 0.025: a loop without the
    # 1e-9 * step guard then adds a sliver interval (41 samples instead of 40). That remainder is rounding.
    for step in (0.1, 0.05, 0.025):
        res = run(mod, scene, [-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], step=step)
        n = round(2.0 / step)
        assert int(res.samples[0]) == n, f"step {step}: {int(res.samples[0])} samples for a chord of exactly {n} steps"
        dt = np.asarray(res.record["dt"])
        assert_close(dt, np.full(n, step), atol=1e-12, name=f"interval lengths for step {step} (no sliver at the end)")


@pytest.mark.points(1)
def test_step_longer_than_the_chord(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("constant")
    res = run(mod, scene, [-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], step=10.0)
    T = np.exp(-1.5 * 2.0)
    # One interval over the whole chord: Beer's law exactly.
    assert_close(res.radiance[0], 0.8 * (1 - T) + T * np.array([0.1, 0.2, 0.4]), atol=1e-12, name="L with one interval")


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
