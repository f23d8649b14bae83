"""Exercise 23: the lookup of a 2D transfer function (public tests).

Expected values from closed forms: a table's own nodes, bilinear interpolation reproducing a bilinear function
a + b v + c g + d v g exactly, the edge nodes outside the ranges, and Beer's law through a linear ramp whose
gradient magnitude is known.
"""

import numpy as np
import pytest

import volkit
from volkit import TransferFunction2D
from volkit.course.feedback import assert_close

EX = "ex23_transfer2d"
DOMAIN, GRANGE = (-1.0, 3.0), (0.0, 2.0)


def bilinear_table(n, m, coeffs, domain=DOMAIN, gradient_range=GRANGE):
    """Nodes of f(v, g) = a + b v + c g + d v g per channel (coeffs: (4, 4) rows a, b, c, d), and f itself."""
    a, b, c, d = np.asarray(coeffs, dtype=float)

    def f(v, g):
        v, g = np.asarray(v, float)[..., None], np.asarray(g, float)[..., None]
        return a + b * v + c * g + d * v * g

    v = np.linspace(*domain, n)
    g = np.linspace(*gradient_range, m)
    return f(v[:, None], g[None, :]), f


COEFFS = [[2.0, 0.1, 0.2, 0.3], [0.5, 0.2, 0.1, 0.05], [0.3, 0.05, 0.2, 0.1], [0.25, 0.1, 0.05, 0.2]]


@pytest.mark.points(2)
def test_the_nodes_read_their_own_entries(load_impl):
    mod = load_impl(EX)
    table = np.random.default_rng(23).uniform(0, 3, (7, 5, 4))
    i, j = np.meshgrid(np.arange(7), np.arange(5), indexing="ij")
    v = DOMAIN[0] + i * (DOMAIN[1] - DOMAIN[0]) / 6
    g = GRANGE[0] + j * (GRANGE[1] - GRANGE[0]) / 4
    sigma, emission = mod.lookup(table, DOMAIN, GRANGE, v.ravel(), g.ravel())
    # the nodes' coordinates are exact to a few ulp: the entries come back to 1e-12
    assert_close(np.asarray(sigma), table[..., 0].ravel(), atol=1e-12, name="sigma_t at the nodes (the last ones included)")
    assert_close(np.asarray(emission), table[..., 1:].reshape(-1, 3), atol=1e-12, name="emission at the nodes")


@pytest.mark.points(3)
def test_a_bilinear_function_is_reproduced_between_the_nodes(load_impl):
    """Bilinear interpolation is exact for a + b v + c g + d v g in every cell: 1e-12 at random points inside."""
    mod = load_impl(EX)
    table, f = bilinear_table(9, 6, COEFFS)
    rng = np.random.default_rng(7)
    v, g = rng.uniform(*DOMAIN, 300), rng.uniform(*GRANGE, 300)
    sigma, emission = mod.lookup(table, DOMAIN, GRANGE, v, g)
    ref = f(v, g)
    assert_close(np.asarray(sigma), ref[:, 0], atol=1e-12, name="sigma_t between the nodes", inputs=(v, g),
                 input_names=("value", "gradient"))
    assert_close(np.asarray(emission), ref[:, 1:], atol=1e-12, name="emission between the nodes")


@pytest.mark.points(2)
def test_outside_the_ranges_the_edges_hold(load_impl):
    """Values and gradients outside the table read the edge nodes: f at the clipped coordinates."""
    mod = load_impl(EX)
    table, f = bilinear_table(5, 4, COEFFS)
    v = np.array([-5.0, -1.5, 0.7, 3.5, 9.0, 1.0])
    g = np.array([0.5, -0.3, 4.0, 1.0, 7.0, 2.0])
    sigma, emission = mod.lookup(table, DOMAIN, GRANGE, v, g)
    ref = f(np.clip(v, *DOMAIN), np.clip(g, *GRANGE))
    assert_close(np.asarray(sigma), ref[:, 0], atol=1e-12, name="sigma_t outside the ranges", inputs=(v, g),
                 input_names=("value", "gradient"))
    assert_close(np.asarray(emission), ref[:, 1:], atol=1e-12, name="emission outside the ranges")


@pytest.mark.points(1)
def test_the_shapes_follow_the_points(load_impl):
    mod = load_impl(EX)
    table, f = bilinear_table(4, 3, COEFFS)
    v, g = np.full((2, 3), 0.5), np.full((2, 3), 1.5)
    sigma, emission = mod.lookup(table, DOMAIN, GRANGE, v, g)
    assert np.shape(sigma) == (2, 3) and np.shape(emission) == (2, 3, 3), (np.shape(sigma), np.shape(emission))
    assert_close(np.asarray(sigma), np.full((2, 3), f(0.5, 1.5)[0]), atol=1e-12, name="sigma_t of a (2, 3) grid of points")


@pytest.mark.points(2)
def test_it_renders_beers_law_through_a_ramp(load_impl):
    """v = 0.5 + 0.1 z over z in [-0.5, 0.5], |grad| = 0.1 everywhere; sigma_t = 1 + 4 v + 10 g (affine in the
    table, so read exactly): along z, tau = 1 + 4 * 0.5 + 10 * 0.1 = 4 (the midpoint rule is exact for a linear
    integrand), T = exp(-4) to rounding."""
    mod = load_impl(EX)
    table, _ = bilinear_table(6, 4, [[1.0, 0.4, 0.4, 0.4], [4.0, 0, 0, 0], [10.0, 0, 0, 0], [0.0, 0, 0, 0]],
                              (0.0, 1.0), (0.0, 0.5))
    vol = volkit.acquire.linear_ramp(shape=(5, 5, 9), bounds=((-0.5,) * 3, (0.5,) * 3), gradient=(0, 0, 0.1), offset=0.5)
    tf = TransferFunction2D(lambda v, g: mod.lookup(table, (0.0, 1.0), (0.0, 0.5), v, g), (0.0, 1.0), (0.0, 0.5))
    cam = volkit.Camera(eye=(0, 0, -3), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=0.5)
    img = volkit.render(volkit.Scene(vol, tf, cam), 2, 2, classify="post2d", step=0.05, threshold=0.0)
    assert_close(img.transmittance, np.full((2, 2), np.exp(-4.0)), rtol=1e-10, name="T through the ramp")
    assert_close(img.radiance[..., 0], np.full((2, 2), 0.4 * (1 - np.exp(-4.0))), rtol=1e-10,
                 name="red radiance (a constant Lv of 0.4, times 1 - T)")
