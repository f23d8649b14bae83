"""Exercise 08, hidden tests (never shipped to students): outside points, a scaled and translated tetrahedron."""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex08_barycentric"


@pytest.mark.points(1)
def test_unit_tetrahedron_closed_form(load_impl):
    mod = load_impl(EX)
    # For v0 = 0, v1 = e_x, v2 = e_y, v3 = e_z the weights are (1 - x - y - z, x, y, z),
    # also for points outside (some weights negative); translating and scaling the
    # tetrahedron with the points leaves them unchanged.
    tet = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]])
    p = np.array([[0.1, 0.2, 0.3], [0.5, 0.5, 0.5], [-0.2, 0.1, 0.0]])
    expect = np.column_stack([1 - p.sum(axis=1), p])
    assert_close(mod.barycentric(np.broadcast_to(tet, (3, 4, 3)), p), expect, atol=1e-12, name="unit tetrahedron")
    tet2 = 3.0 * tet + np.array([1.0, -2.0, 0.5])
    p2 = 3.0 * p + np.array([1.0, -2.0, 0.5])
    assert_close(mod.barycentric(np.broadcast_to(tet2, (3, 4, 3)), p2), expect, atol=1e-12,
                 name="scaled and translated tetrahedron")
