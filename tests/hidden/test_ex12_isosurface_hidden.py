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
