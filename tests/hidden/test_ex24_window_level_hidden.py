"""Exercise 24, hidden tests (never shipped to students): the window's width, the ends, lists and scalars."""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex24_window_level"


@pytest.mark.points(1)
def test_random_windows_against_the_closed_form(load_impl):
    """Random levels and widths (not centred at 0, widths from 0.01 to 100): display = (v - lo) / W in [0, 1]."""
    mod = load_impl(EX)
    rng = np.random.default_rng(24)
    for _ in range(5):
        level, window = rng.uniform(-50, 50), 10.0 ** rng.uniform(-2, 2)
        v = level + window * rng.uniform(-1.0, 1.0, (4, 5))  # half inside, the rest clipped
        want = np.clip((v - level + window / 2) / window, 0.0, 1.0)
        # one subtraction and one division of numbers of size ~|level| / window: relative rounding 1e-16 of that
        tol = 1e-13 * (1 + abs(level) / window)
        assert_close(mod.window_level(v, window, level), want, atol=tol, name=f"window W{window:.4g}/L{level:.4g}")


@pytest.mark.points(1)
def test_exactly_at_the_ends(load_impl):
    """level -/+ window/2 themselves are 0 and 1 (the ends are in the window), a hair inside them is not."""
    mod = load_impl(EX)
    out = mod.window_level([-2.0, -2.0 + 1 / 64, 6.0 - 1 / 64, 6.0], 8.0, 2.0)
    assert_close(out, [0.0, 1 / 512, 1 - 1 / 512, 1.0], atol=0.0, name="the window's ends, W8/L2")


@pytest.mark.points(1)
def test_a_list_and_a_scalar(load_impl):
    """Array-likes in, float64 arrays out: a list of ints, and a 0-d value."""
    mod = load_impl(EX)
    out = mod.window_level([0, 1, 2, 3, 4], 2, 2)
    assert_close(np.asarray(out, dtype=np.float64), [0.0, 0.0, 0.5, 1.0, 1.0], atol=0.0, name="ints W2/L2")
    assert np.asarray(out).dtype == np.float64, f"float64 display values, got {np.asarray(out).dtype}"
    assert_close(float(mod.window_level(3.5, 4.0, 3.0)), 0.625, atol=0.0, name="one value, W4/L3")
