"""Exercise 13: the 3D DDA (public tests).

Expected cells come from rays whose crossings are known by construction and
from an independent dense search along the ray.
"""

import numpy as np
import pytest

import volkit
from volkit.course.feedback import assert_close

EX = "ex13_dda"


def call(mod, *args):
    out = mod.dda(*args)
    assert isinstance(out, tuple) and len(out) == 3, "dda must return (cells, t0, t1)"
    return np.asarray(out[0]).reshape(-1, 3), np.asarray(out[1], float), np.asarray(out[2], float)


@pytest.mark.points(2)
def test_axis_parallel_ray(load_impl):
    mod = load_impl(EX)
    cells, t0, t1 = call(mod, [-2.0, 0.1, 0.1], [1.0, 0.0, 0.0], [-1, -1, -1], [0.5, 0.5, 0.5], (4, 4, 4), 1.0, 3.0)
    # x from -1 to 1 in cells of 0.5: cells 0..3 along x, y and z fixed in cell 2
    assert cells.tolist() == [[0, 2, 2], [1, 2, 2], [2, 2, 2], [3, 2, 2]], f"cells {cells.tolist()}"
    assert_close(t0, [1.0, 1.5, 2.0, 2.5], atol=1e-12, name="t0 (entry into each cell)")
    assert_close(t1, [1.5, 2.0, 2.5, 3.0], atol=1e-12, name="t1 (exit from each cell)")


@pytest.mark.points(2)
def test_diagonal_ray_in_2d(load_impl):
    mod = load_impl(EX)
    # From (0.5, 0.25) along (1, 1)/sqrt2 in unit cells: x = 1 is reached first (at y = 0.75,
    # t = 0.5 sqrt2) -> cell (1, 0); then y = 1 (x = 1.25) -> (1, 1); x = 2 (y = 1.75) -> (2, 1);
    # y = 2 (x = 2.25) -> (2, 2).
    d = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    o = np.array([0.5, 0.25, 0.5])
    cells, t0, t1 = call(mod, o, d, [0, 0, 0], [1, 1, 1], (3, 3, 1), 0.0, np.sqrt(2) * 2.5)
    expect = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [2, 1, 0], [2, 2, 0]]
    assert cells.tolist() == expect, f"visited {cells.tolist()}, expected {expect}"
    s = np.sqrt(2)
    assert_close(t0, [0.0, 0.5 * s, 0.75 * s, 1.5 * s, 1.75 * s], atol=1e-12, name="t0")


@pytest.mark.points(3)
def test_random_rays_against_a_dense_search(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(3)
    lower, cell, dims = np.array([-1.0, -1.0, -1.0]), np.array([0.25, 0.5, 0.4]), (8, 4, 5)
    upper = lower + cell * dims
    for _ in range(25):
        o = rng.uniform(-3, 3, 3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        te, tx = volkit.march.intersect_box(o[None], d[None], lower, upper)
        cells, t0, t1 = call(mod, o, d, lower, cell, dims, te[0], tx[0])
        if tx[0] <= te[0]:
            assert len(cells) == 0, "a ray that misses the grid visits no cells"
            continue
        assert_close(t0[1:], t1[:-1], atol=1e-12, name="contiguity t0[i+1] = t1[i]")
        mid = o + (0.5 * (t0 + t1))[:, None] * d
        inside = np.floor((mid - lower) / cell).astype(int)
        assert np.array_equal(inside, cells), f"ray {o} + t {d}: interval midpoints lie in cells {inside.tolist()}, you report {cells.tolist()}"
        assert t0[0] == pytest.approx(te[0]) and t1[-1] == pytest.approx(tx[0])
