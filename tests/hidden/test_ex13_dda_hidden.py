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


@pytest.mark.points(1)
def test_start_on_the_far_faces_is_clipped_into_the_grid(load_impl):
    mod = load_impl(EX)
    # Entering through the upper x face (x = 4 exactly) going -x: floor(4) = 4 is no cell; the start cell is 3.
    # Then cells 2, 1, 0, one unit of t each.
    cells, t0, t1 = (np.asarray(a) for a in mod.dda([6.0, 0.5, 0.5], [-1.0, 0.0, 0.0], [0, 0, 0], [1, 1, 1],
                                                      (4, 1, 1), 2.0, 6.0))
    assert cells.reshape(-1, 3).tolist() == [[3, 0, 0], [2, 0, 0], [1, 0, 0], [0, 0, 0]], cells.tolist()
    assert_close(t0, [2.0, 3.0, 4.0, 5.0], atol=1e-12, name="t0")
    # Entering through the upper y face at y = 2 going -y and +x, from a point that rounding puts a hair outside.
    d = np.array([0.6, -0.8, 0.0])
    o = np.array([0.1, 2.0, 0.5]) - 0.7 * d  # o + 0.7 d is (0.1, 2, 0.5) up to rounding
    cells, t0, t1 = (np.asarray(a) for a in mod.dda(o, d, [0, 0, 0], [1, 1, 1], (2, 2, 1), 0.7, 0.7 + 2.0 / 0.8))
    mid = o + (0.5 * (t0 + t1))[:, None] * d
    assert len(cells) and cells.reshape(-1, 3)[0].tolist() == [0, 1, 0], cells.tolist()
    assert np.array_equal(np.floor(mid).astype(int), cells.reshape(-1, 3)), (cells.tolist(), mid.tolist())


@pytest.mark.points(1)
def test_through_an_exact_grid_vertex(load_impl):
    mod = load_impl(EX)
    # The diagonal from the centre of cell (0, 0) crosses x = 1 and y = 1 at the same t (the vertex (1, 1)):
    # it goes straight to cell (1, 1); a cell touched for a zero length (1, 0) or (0, 1) is no visit.
    s = np.sqrt(2.0)
    d = np.array([1.0, 1.0, 0.0]) / s
    cells, t0, t1 = (np.asarray(a) for a in mod.dda([0.5, 0.5, 0.5], d, [0, 0, 0], [1, 1, 1], (3, 3, 1), 0.0, 2.5 * s))
    assert cells.reshape(-1, 3).tolist() == [[0, 0, 0], [1, 1, 0], [2, 2, 0]], cells.tolist()
    assert_close(t0, [0.0, 0.5 * s, 1.5 * s], atol=1e-12, name="t0 along the diagonal through the vertices")
    assert_close(t1, [0.5 * s, 1.5 * s, 2.5 * s], atol=1e-12, name="t1 along the diagonal through the vertices")
