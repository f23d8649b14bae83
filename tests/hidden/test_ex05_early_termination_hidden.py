"""Exercise 05, hidden tests (never shipped to students): the fog scene, and no background after termination."""

import numpy as np
import pytest

import volkit
from volkit.course.feedback import assert_images_close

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
