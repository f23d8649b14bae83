"""Exercise 13, hidden tests (never shipped to students): negative directions and a start inside the grid."""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex13_dda"


@pytest.mark.points(1)
def test_negative_direction_from_inside(load_impl):
    mod = load_impl(EX)
    # From (2.5, 0.5, 0.5) going -x in unit cells: cells 2, 1, 0, leaving at x = 0 (t = 2.5).
    cells, t0, t1 = (np.asarray(a) for a in mod.dda([2.5, 0.5, 0.5], [-1.0, 0.0, 0.0], [0, 0, 0], [1, 1, 1],
                                                      (4, 1, 1), 0.0, 2.5))
    assert cells.reshape(-1, 3).tolist() == [[2, 0, 0], [1, 0, 0], [0, 0, 0]]
    assert_close(t0, [0.0, 0.5, 1.5], atol=1e-12, name="t0")
    assert_close(t1, [0.5, 1.5, 2.5], atol=1e-12, name="t1")


@pytest.mark.points(1)
def test_segment_inside_one_cell(load_impl):
    mod = load_impl(EX)
    cells, t0, t1 = (np.asarray(a) for a in mod.dda([0.2, 0.2, 0.2], [0.6, 0.0, 0.8], [0, 0, 0], [1, 1, 1],
                                                      (2, 2, 2), 0.1, 0.5))
    assert cells.reshape(-1, 3).tolist() == [[0, 0, 0]]
    assert_close(t0, [0.1], atol=1e-12, name="t0")
    assert_close(t1, [0.5], atol=1e-12, name="t1")
