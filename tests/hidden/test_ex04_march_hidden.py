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
    res = run(mod, scene, [-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], step=0.1)  # chord 2 = 20 steps of 0.1 in floating point
    # Floating-point t += 0.1 ends a hair below t_exit; that remainder is rounding, not an interval.
    assert int(res.samples[0]) == 20, f"{int(res.samples[0])} samples for a chord of exactly 20 steps, expected 20"


@pytest.mark.points(1)
def test_step_longer_than_the_chord(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("constant")
    res = run(mod, scene, [-3.0, 0.0, 0.0], [1.0, 0.0, 0.0], step=10.0)
    T = np.exp(-1.5 * 2.0)
    # One interval over the whole chord: Beer's law exactly.
    assert_close(res.radiance[0], 0.8 * (1 - T) + T * np.array([0.1, 0.2, 0.4]), atol=1e-12, name="L with one interval")
