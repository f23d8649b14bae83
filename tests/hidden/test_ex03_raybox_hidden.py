"""Exercise 03, hidden tests (never shipped to students): negative directions and diagonals."""

import numpy as np
import pytest

from volkit.course.feedback import assert_close

EX = "ex03_raybox"


@pytest.mark.points(1)
def test_diagonal_through_the_corners(load_impl):
    mod = load_impl(EX)
    d = -np.ones(3) / np.sqrt(3.0)
    te, tx = mod.intersect_box(np.array([[3.0, 3.0, 3.0]]), d[None], np.zeros(3), np.ones(3))
    # Enters at the corner (1, 1, 1), leaves at (0, 0, 0): t = 2 sqrt(3) and 3 sqrt(3).
    assert_close(np.asarray(te), [2 * np.sqrt(3)], atol=1e-12, name="t_enter along the diagonal")
    assert_close(np.asarray(tx), [3 * np.sqrt(3)], atol=1e-12, name="t_exit along the diagonal")


@pytest.mark.points(1)
def test_box_behind_the_ray_is_missed(load_impl):
    mod = load_impl(EX)
    te, tx = mod.intersect_box(np.array([[5.0, 0.5, 0.5]]), np.array([[1.0, 0.0, 0.0]]), np.zeros(3), np.ones(3))
    assert float(np.asarray(tx)[0]) <= float(np.asarray(te)[0]), (
        f"a box behind the ray must be a miss (t_exit <= t_enter), got t_enter {te}, t_exit {tx}")


@pytest.mark.points(1)
def test_rays_grazing_the_lower_and_upper_faces_hit(load_impl):
    mod = load_impl(EX)
    # Parallel to the y faces and lying in them (y = 0 and y = 1 exactly): the closed box [0, 1]^3 holds the whole
    # chord x in [0, 1], so t runs from 2 to 3; the same for a ray in the z = 0 face.
    o = np.array([[-2.0, 0.0, 0.5], [-2.0, 1.0, 0.5], [-2.0, 0.5, 0.0]])
    d = np.array([[1.0, 0.0, 0.0]] * 3)
    te, tx = (np.asarray(a, dtype=float) for a in mod.intersect_box(o, d, np.zeros(3), np.ones(3)))
    assert_close(te, [2.0, 2.0, 2.0], atol=1e-12, name="t_enter of rays lying in the faces y = 0, y = 1, z = 0")
    assert_close(tx, [3.0, 3.0, 3.0], atol=1e-12, name="t_exit of rays lying in the faces y = 0, y = 1, z = 0")
