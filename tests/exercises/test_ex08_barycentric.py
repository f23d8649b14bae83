"""Exercise 08: barycentric coordinates (public tests).

Expected values come from construction (points built from known weights),
the vertices themselves, and the exact reproduction of linear fields when
the function drives the mesh resampling of :mod:`volkit.grids`.
"""

import numpy as np
import pytest

from volkit import grids
from volkit.course.feedback import assert_close

EX = "ex08_barycentric"


def random_tets(n, seed):
    rng = np.random.default_rng(seed)
    return rng.normal(size=(n, 4, 3))


@pytest.mark.points(2)
def test_weights_of_points_built_from_weights(load_impl):
    mod = load_impl(EX)
    tets = random_tets(100, 1)
    w = np.random.default_rng(2).dirichlet(np.ones(4), size=100)
    p = np.einsum("ti,tij->tj", w, tets)
    # A 3x3 solve of well-conditioned random tetrahedra (condition number < 1e4 here): error << 1e-9.
    assert_close(mod.barycentric(tets, p), w, atol=1e-9, name="barycentric(tet, sum_i w_i v_i)", inputs=p,
                 input_names=["point"])


@pytest.mark.points(1)
def test_vertices_and_outside_points(load_impl):
    mod = load_impl(EX)
    tet = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 0], [0, 0, 1]], float)
    assert_close(mod.barycentric(np.broadcast_to(tet, (4, 4, 3)), tet), np.eye(4), atol=1e-12,
                 name="barycentric(tet, vertex i)", inputs=tet, input_names=["vertex"])
    # p = v0 + 1.5 (v1 - v0): l1 = 1.5, l0 = -0.5 (outside, on the line through v0 and v1)
    assert_close(mod.barycentric(tet, [3.0, 0, 0]), [-0.5, 1.5, 0, 0], atol=1e-12, name="barycentric(tet, (3, 0, 0))")
    # centroid of the face opposite v0
    assert_close(mod.barycentric(tet, tet[1:].mean(axis=0)), [0, 1 / 3, 1 / 3, 1 / 3], atol=1e-12,
                 name="barycentric(tet, face centroid)")


@pytest.mark.points(1)
def test_broadcasts_over_leading_axes(load_impl):
    mod = load_impl(EX)
    tets = random_tets(12, 3).reshape(3, 4, 4, 3)
    p = np.random.default_rng(4).normal(size=(3, 4, 3))
    lam = np.asarray(mod.barycentric(tets, p))
    assert lam.shape == (3, 4, 4)
    assert_close(lam, grids.barycentric(tets, p), atol=1e-9, name="barycentric on a (3, 4) stack")


@pytest.mark.points(2)
def test_drives_mesh_resampling(load_impl):
    mod = load_impl(EX)
    f = lambda p: 1.0 + 0.5 * p[..., 0] - 2.0 * p[..., 1] + 0.25 * p[..., 2]  # noqa: E731
    cg = grids.warped_grid(f, (6, 6, 6), amplitude=0.15)
    mesh = cg.to_tetrahedra()
    vol = grids.resample_tetrahedra(mesh, (13, 11, 9), barycentric=mod.barycentric)
    # Barycentric interpolation is exact for linear fields: rounding only (|f| < 5).
    assert_close(vol.data, f(vol.grid_points()), atol=1e-10, name="resample_tetrahedra(linear field)")
