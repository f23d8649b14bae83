"""Exercise 26, hidden tests (never shipped to students): HDR values over seven decades, random white points,
the sRGB threshold itself, shapes."""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex26_tone_mapping"


@pytest.mark.points(1)
def test_hdr_values_over_seven_decades(load_impl):
    mod = load_impl(EX)
    L = 10.0 ** np.random.default_rng(26).uniform(-4, 3, (5, 4, 3))
    # L / (1 + L) in another order: relative rounding 1e-16 of a value in [0, 1)
    assert_close(mod.reinhard(L), L / (1 + L), atol=1e-15, name="Reinhard of HDR radiance")
    x = np.random.default_rng(27).uniform(-0.2, 1.2, (5, 4, 3))
    c = np.clip(x, 0, 1)
    assert_close(mod.srgb(x), np.where(c <= 0.0031308, 12.92 * c, 1.055 * c ** (1 / 2.4) - 0.055), atol=1e-14,
                 name="sRGB of values around [0, 1]")


@pytest.mark.points(1)
def test_random_white_points(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(28)
    for w in rng.uniform(0.5, 20, 4):
        L = rng.uniform(0, 2 * w, 12)
        want = L * (1 + L / w**2) / (1 + L)
        assert_close(mod.reinhard(L, white=w), want, rtol=1e-14, atol=1e-15, name=f"extended Reinhard, white {w:.3g}")
        assert_close(mod.reinhard(np.array([w]), white=w), [1.0], atol=1e-14, name=f"the white point {w:.3g} itself")


@pytest.mark.points(1)
def test_the_threshold_belongs_to_the_linear_toe(load_impl):
    """At x = 0.0031308 the curve is 12.92 x (the two pieces differ there by ~1e-8, far above rounding)."""
    mod = load_impl(EX)
    x = np.array([0.0031308, 0.0031309, 1e-6])
    want = [12.92 * 0.0031308, 1.055 * 0.0031309 ** (1 / 2.4) - 0.055, 12.92e-6]
    assert abs(1.055 * 0.0031308 ** (1 / 2.4) - 0.055 - want[0]) > 1e-9  # the test can tell the two pieces apart
    assert_close(mod.srgb(x), want, atol=1e-15, name="sRGB at its threshold", inputs=x, input_names=["linear"])


@pytest.mark.points(1)
def test_post_chains_reinhard_and_srgb(load_impl):
    """Middle grey: L = 1 tone-maps to 0.5, which sRGB encodes as 1.055 * 0.5^(1/2.4) - 0.055 = 0.7354."""
    mod = load_impl(EX)
    out = mod.post(np.ones((2, 3, 3)))
    assert np.shape(out) == (2, 3, 3)
    assert_close(out, np.full((2, 3, 3), 1.055 * 0.5 ** (1 / 2.4) - 0.055), atol=1e-14, name="post(1)")
