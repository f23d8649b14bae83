"""Exercise 29, hidden tests (never shipped to students): random segments, every channel its own numbers; shapes
and lists. (The public tests render through the student's function.)"""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex29_lit_preintegration"


@pytest.mark.points(1)
def test_random_segments(load_impl):
    """30 segments, every channel its own numbers, against the formula written segment by segment: a sum, a halving
    and a product-sum of numbers below 4, a few ulps (1e-15 relative to at most 10)."""
    mod = load_impl(EX)
    rng = np.random.default_rng(29)
    Le, a = rng.uniform(0, 1, (30, 3)), rng.uniform(0, 1, (30, 3))
    Sf, Sb = rng.uniform(0, 4, (30, 3)), rng.uniform(0, 4, (30, 3))
    want = np.array([[Le[i, c] + a[i, c] * (Sf[i, c] + Sb[i, c]) / 2 for c in range(3)] for i in range(30)])
    assert_close(mod.lit_emission(Le, a, Sf, Sb), want, atol=1e-14, name="Lv_eff of random segments")


@pytest.mark.points(1)
def test_shapes_and_lists(load_impl):
    """Lists in, an (M, 3) float64 array out; one segment."""
    mod = load_impl(EX)
    out = np.asarray(mod.lit_emission([[0.0, 0.5, 1.0]], [[1.0, 0.5, 0.25]], [[2.0, 2.0, 2.0]], [[0.0, 2.0, 4.0]]))
    assert out.shape == (1, 3) and out.dtype == np.float64, f"an (1, 3) float64 array, got {out.shape} {out.dtype}"
    assert_close(out, [[1.0, 1.5, 1.75]], atol=0.0, name="one segment from lists")
