"""Exercise 23: the lookup of a 2D transfer function (hidden tests).

The reference is volkit._transfer2d.lookup, the same bilinear interpolation: a correct solution matches it to
rounding (four products and a few sums per channel, 1e-12 on entries of order 1).
"""

import numpy as np
import pytest

from volkit._transfer2d import lookup as reference
from volkit.course.feedback import assert_close

EX = "ex23_transfer2d"


@pytest.mark.points(2)
def test_matches_the_reference_on_random_tables_and_ranges(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(230)
    for _ in range(5):
        n, m = (int(k) for k in rng.integers(2, 12, 2))
        table = rng.uniform(0, 4, (n, m, 4))
        lo = float(rng.uniform(-2, 1))
        domain = (lo, lo + float(rng.uniform(0.2, 3)))
        glo = float(rng.uniform(0, 1))
        g_range = (glo, glo + float(rng.uniform(0.3, 5)))
        v = rng.uniform(domain[0] - 0.5, domain[1] + 0.5, 200)  # some outside: clamped
        g = rng.uniform(max(g_range[0] - 0.5, 0.0), g_range[1] + 0.5, 200)
        sigma, emission = mod.lookup(table, domain, g_range, v, g)
        ref_sigma, ref_emission = reference(table, domain, g_range, v, g)
        assert_close(np.asarray(sigma), ref_sigma, atol=1e-12, name=f"sigma_t, a {n} x {m} table over {domain} x {g_range}")
        assert_close(np.asarray(emission), ref_emission, atol=1e-12, name=f"emission, a {n} x {m} table")


@pytest.mark.points(1)
def test_a_two_by_two_table_is_one_cell(load_impl):
    """n = m = 2: every point lies in the one cell; its centre reads the mean of the four corners."""
    mod = load_impl(EX)
    table = np.arange(16, dtype=float).reshape(2, 2, 4)
    sigma, emission = mod.lookup(table, (0.0, 2.0), (1.0, 3.0), np.array([1.0, 2.0, 0.0]), np.array([2.0, 3.0, 1.0]))
    assert_close(np.asarray(sigma), [table[..., 0].mean(), table[1, 1, 0], table[0, 0, 0]], atol=1e-12,
                 name="sigma_t of a 2 x 2 table (centre, top corner, bottom corner)")
    assert_close(np.asarray(emission)[0], table[..., 1:].reshape(4, 3).mean(axis=0), atol=1e-12, name="emission at the centre")


@pytest.mark.points(1)
def test_the_gradient_axis_starts_at_its_lower_end(load_impl):
    """gradient_range = (1, 2): a gradient of 1 reads node 0 and 1.5 the middle of the axis, not 1 / 2 and 3 / 4."""
    mod = load_impl(EX)
    table = np.zeros((3, 3, 4))
    table[:, :, 0] = np.array([0.0, 1.0, 4.0])[None, :]  # sigma_t by gradient node only
    sigma, _ = mod.lookup(table, (0.0, 1.0), (1.0, 2.0), np.full(3, 0.3), np.array([1.0, 1.5, 1.75]))
    assert_close(np.asarray(sigma), [0.0, 1.0, 2.5], atol=1e-12, name="sigma_t along a gradient axis from 1 to 2")


@pytest.mark.points(1)
def test_values_on_the_cell_walls_read_either_side_alike(load_impl):
    """A value exactly on a node between two cells: both cells give the node (continuity); no off-by-one."""
    mod = load_impl(EX)
    table = np.random.default_rng(231).uniform(0, 1, (5, 4, 4))
    v = np.array([0.25, 0.5, 0.75]) * 4.0  # nodes 1, 2, 3 of a domain (0, 4)
    sigma, _ = mod.lookup(table, (0.0, 4.0), (0.0, 3.0), v, np.full(3, 1.0))
    assert_close(np.asarray(sigma), table[1:4, 1, 0], atol=1e-12, name="sigma_t on the interior value nodes")
