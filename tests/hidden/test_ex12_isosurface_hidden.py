"""Exercise 12, hidden tests (never shipped to students): a decreasing field and a level outside its range."""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex12_isosurface"


def field(p):  # value = 1 - x: decreasing along +x
    return 1.0 - p[:, 0], np.zeros(len(p)), np.zeros((len(p), 3))


@pytest.mark.points(1)
def test_crossing_from_above(load_impl):
    mod = load_impl(EX)
    o = np.array([[-1.0, 0.1, 0.2], [-1.0, -0.3, 0.0]])
    d = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    hit, t = mod.isosurface_hit(field, o, d, np.zeros(2), np.full(2, 2.0), 0.13, 0.7)
    # 1 - x = 0.7 at x = 0.3, t = 1.3 (the sign goes from + to -)
    assert np.asarray(hit, bool).all()
    assert_close(np.asarray(t), [1.3, 1.3], atol=1e-10, name="hit distance of a decreasing field")


@pytest.mark.points(1)
def test_no_crossing_means_no_hit(load_impl):
    mod = load_impl(EX)
    o = np.array([[-1.0, 0.0, 0.0]])
    d = np.array([[1.0, 0.0, 0.0]])
    hit, t = mod.isosurface_hit(field, o, d, np.zeros(1), np.full(1, 2.0), 0.1, 5.0)
    assert not np.asarray(hit, bool).any(), "the level 5 is never reached: no hit"
    assert_close(np.asarray(t), [2.0], atol=0, name="t of a miss (t_exit)")


@pytest.mark.points(1)
def test_bisection_starts_from_the_bracket(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(12)
    o = np.column_stack([np.full(40, -1.0), rng.uniform(-0.5, 0.5, 40), rng.uniform(-0.5, 0.5, 40)])
    d = np.tile([1.0, 0.0, 0.0], (40, 1))
    level = rng.uniform(0.2, 1.8, 40)  # crossings at x = 1 - level, t = 2 - level, spread over the chord
    hits, ts = [], []
    for i in range(40):
        h, t = mod.isosurface_hit(field, o[i:i + 1], d[i:i + 1], np.zeros(1), np.full(1, 2.0), 0.1, level[i], iterations=12)
        hits.append(bool(np.asarray(h)[0]))
        ts.append(float(np.asarray(t)[0]))
    # Bisection of the bracket [t_k, t_k + 0.1] 12 times leaves a half-width of 0.1 / 2^13 = 1.2e-5 around the midpoint;
    # bisecting from anywhere else (e.g. from t = 0) leaves up to 2 / 2^13 = 2.4e-4.
    assert all(hits)
    assert_close(np.asarray(ts), 2.0 - level, atol=0.1 / 2**13, name="hit after 12 bisection steps (error <= step / 2^13)")
