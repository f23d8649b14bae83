"""Representations: tetrahedral meshes, curvilinear grids, point clouds; resampling and pyvista conversions.

Resampling is checked against closed forms (linear fields are reproduced
exactly by barycentric interpolation) and against VTK (pyvista's ``sample``
and ``interpolate`` filters) on the same data.
"""

from __future__ import annotations

import numpy as np
import pytest

from volkit import Volume, VolkitError, grids
from volkit.acquire import procedural

BOX = ((-1.0, -1.0, -1.0), (1.0, 1.0, 1.0))


def linear(p):
    return 0.3 * p[..., 0] - 1.2 * p[..., 1] + 0.7 * p[..., 2] + 0.2


def smooth(p):
    return np.sin(2 * p[..., 0]) * np.cos(p[..., 1]) + p[..., 2] ** 2


def _empty_image(shape, bounds=BOX):
    import pyvista as pv
    _, spacing, origin = procedural.grid(shape, bounds)
    return pv.ImageData(dimensions=shape, spacing=tuple(spacing), origin=tuple(origin))


def _image_values(ds, shape, name="values"):
    return np.asarray(ds.point_data[name]).reshape(shape, order="F")


def test_barycentric_properties():
    rng = np.random.default_rng(0)
    tets = rng.normal(size=(200, 4, 3))
    w = rng.dirichlet(np.ones(4), size=200)
    p = np.einsum("ti,tij->tj", w, tets)
    lam = grids.barycentric(tets, p)
    np.testing.assert_allclose(lam, w, atol=1e-9)  # a point built from weights gives them back
    np.testing.assert_allclose(lam.sum(axis=1), 1.0, atol=1e-12)
    # vertices have unit weights
    np.testing.assert_allclose(grids.barycentric(tets[:, None], tets).reshape(200, 4, 4), np.broadcast_to(np.eye(4), (200, 4, 4)), atol=1e-9)
    flat = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float)
    assert not np.all(np.isfinite(grids.barycentric(flat, [0.2, 0.2, 0.0])))


def test_tetmesh_resampling_exact_for_linear_field():
    rng = np.random.default_rng(1)
    corners = np.array(np.meshgrid(*[[-1, 1]] * 3, indexing="ij")).reshape(3, -1).T
    pts = np.vstack([corners, rng.uniform(-1, 1, size=(150, 3))])
    mesh = grids.tetrahedralize(pts, linear(pts))
    vol, rep = mesh.resample((17, 15, 13), return_report=True)
    assert rep.covered == rep.total == 17 * 15 * 13  # the hull of the corners is the whole box
    np.testing.assert_allclose(vol.data, linear(vol.grid_points()), atol=1e-12)
    # the (cell, node) pairs are processed in batches; tiny batches must give the same volume
    small = grids.resample_tetrahedra(mesh, (17, 15, 13), batch=50)
    np.testing.assert_array_equal(small.data, vol.data)
    outside = mesh.resample((9, 9, 9), bounds=((-2, -2, -2), (2, 2, 2)), outside=-7.0)
    assert outside.data[0, 0, 0] == -7.0


def test_tetmesh_agrees_with_pyvista_sample():
    cg = grids.warped_grid(smooth, (8, 8, 8), amplitude=0.15)
    mesh = cg.to_tetrahedra()
    shape = (24, 24, 24)
    mine = mesh.resample(shape, bounds=BOX).data
    ref = _image_values(_empty_image(shape).sample(grids.to_pyvista(mesh)), shape)
    diff = np.abs(ref - mine)
    # Both evaluate the linear interpolant of a tetrahedron. VTK accepts a point as inside a
    # tetrahedron when its parametric coordinates are >= -0.001 (vtkTetra::EvaluatePosition), so
    # near a shared face it may use the neighbour's extrapolation, differing by at most about
    # 0.001 x (4 x the largest value difference within a tetrahedron) = 0.004 x 0.6 here.
    # Everywhere else the values coincide to rounding.
    spread = np.ptp(mesh.values[mesh.cells], axis=1).max()
    assert np.mean(diff < 1e-9) > 0.98
    assert diff.max() < 0.004 * spread


def test_curvilinear_linear_exact_and_close_to_vtk_trilinear_cells():
    shape = (20, 20, 20)
    cg = grids.warped_grid(linear, (10, 10, 10), amplitude=0.15)
    v = cg.resample(shape, bounds=BOX)
    np.testing.assert_allclose(v.data, linear(v.grid_points()), atol=1e-12)
    ref = _image_values(_empty_image(shape).sample(grids.to_pyvista(cg)), shape)
    # VTK inverts each hexahedron's trilinear map by Newton iteration (tolerance ~1e-9 relative):
    # on a linear field both are exact.
    np.testing.assert_allclose(ref, v.data, atol=1e-7)
    # On a curved field the two piecewise interpolants (tetrahedral split vs trilinear hexahedra)
    # differ by O(h^2): halving the cell size must cut the largest difference by ~4 (accept > 3).
    diffs = []
    for n in (8, 16):
        c = grids.warped_grid(smooth, (n, n, n), amplitude=0.15)
        mine = c.resample(shape, bounds=BOX).data
        diffs.append(np.abs(_image_values(_empty_image(shape).sample(grids.to_pyvista(c)), shape) - mine).max())
    assert diffs[0] / diffs[1] > 3.0, diffs


def test_point_cloud_gaussian_equals_vtk_gaussian_kernel():
    rng = np.random.default_rng(2)
    p = rng.uniform(-1, 1, size=(3000, 3))
    cloud = grids.PointCloud(p, smooth(p))
    shape = (20, 20, 20)
    mine, rep = cloud.resample(shape, bounds=BOX, radius=0.3, sharpness=2.0, return_report=True)
    ref = _empty_image(shape).interpolate(grids.to_pyvista(cloud), radius=0.3, sharpness=2.0, strategy="null_value",
                                          null_value=0.0)
    # the same formula (weights exp(-(s r / R)^2) over the points within R, normalised): rounding only
    np.testing.assert_allclose(_image_values(ref, shape), mine.data, atol=1e-12)
    assert rep.covered == rep.total


def test_point_cloud_methods_converge():
    rng = np.random.default_rng(3)
    shape = (16, 16, 16)
    errs = {}
    for n in (1000, 8000):
        p = rng.uniform(-1, 1, size=(n, 3))
        cloud = grids.PointCloud(p, smooth(p))
        for m in ("gaussian", "idw", "nearest"):
            v = cloud.resample(shape, bounds=BOX, method=m)
            g = v.grid_points()
            inner = np.all(np.abs(g) < 0.8, axis=-1)  # away from the one-sided borders
            errs[m, n] = np.sqrt(np.mean((v.data - smooth(g))[inner] ** 2))
    # 8x the points halves the mean spacing: every neighbourhood scheme must improve (by > 1.3x)
    for m in ("gaussian", "idw", "nearest"):
        assert errs[m, 1000] > 1.3 * errs[m, 8000], errs
    # a sample exactly on a node is reproduced by idw and nearest
    pts = procedural.grid((3, 3, 3))[0].reshape(-1, 3)
    c = grids.PointCloud(pts, linear(pts))
    for m in ("idw", "nearest"):
        np.testing.assert_allclose(c.resample((3, 3, 3), bounds=BOX, method=m).data.ravel(), linear(pts))
    far = c.resample((5, 5, 5), bounds=((5, 5, 5), (6, 6, 6)), method="gaussian", radius=0.5, outside=-1.0)
    assert np.all(far.data == -1.0)
    with pytest.raises(VolkitError, match="method"):
        c.resample(method="kriging")


def test_pyvista_round_trips():
    import pyvista as pv
    rng = np.random.default_rng(4)
    vol = Volume(rng.random((4, 5, 6)), spacing=(0.5, 1.0, 2.0), origin=(1, 2, 3))
    img = grids.to_pyvista(vol)
    assert isinstance(img, pv.ImageData) and tuple(img.dimensions) == (4, 5, 6)
    # VTK's point order is x fastest: point id i + 4 (j + 5 k) holds data[i, j, k]
    assert img.point_data["values"][1 + 4 * (2 + 5 * 3)] == vol.data[1, 2, 3]
    np.testing.assert_allclose(img.points[1 + 4 * (2 + 5 * 3)], vol.index_to_world([1, 2, 3]))
    back = grids.from_pyvista(img)
    np.testing.assert_array_equal(back.data, vol.data)
    np.testing.assert_allclose(back.spacing, vol.spacing)
    np.testing.assert_allclose(back.origin, vol.origin)
    vec = Volume(rng.random((3, 4, 5, 2)))
    np.testing.assert_array_equal(grids.from_pyvista(grids.to_pyvista(vec)).data, vec.data)

    cg = grids.warped_grid(smooth, (4, 5, 6))
    sg = grids.to_pyvista(cg)
    assert isinstance(sg, pv.StructuredGrid)
    np.testing.assert_allclose(sg.points[1 + 4 * (2 + 5 * 3)], cg.points[1, 2, 3])
    cg2 = grids.from_pyvista(sg)
    np.testing.assert_array_equal(cg2.points, cg.points)
    np.testing.assert_array_equal(cg2.values, cg.values)

    mesh = cg.to_tetrahedra()
    ug = grids.to_pyvista(mesh)
    assert ug.n_cells == 6 * 3 * 4 * 5
    np.testing.assert_allclose(ug.volume, np.abs(grids._triple(*(mesh.points[mesh.cells][:, k] - mesh.points[mesh.cells][:, 0] for k in (1, 2, 3)))).sum() / 6)
    m2 = grids.from_pyvista(ug)
    np.testing.assert_array_equal(m2.cells, mesh.cells)
    np.testing.assert_array_equal(m2.values, mesh.values)

    cloud = grids.PointCloud(rng.random((10, 3)), rng.random(10))
    c2 = grids.from_pyvista(grids.to_pyvista(cloud))
    np.testing.assert_array_equal(c2.points, cloud.points)
    np.testing.assert_array_equal(c2.values, cloud.values)

    with pytest.raises(VolkitError, match="triangulate"):
        grids.from_pyvista(_hex_grid(pv))


def _hex_grid(pv):
    ug = pv.ImageData(dimensions=(3, 3, 3)).cast_to_unstructured_grid()
    ug.point_data["values"] = np.zeros(ug.n_points)
    return ug


def test_curvilinear_tetrahedra_fill_the_cells():
    cg = grids.warped_grid(smooth, (5, 4, 3), amplitude=0.2)
    mesh = cg.to_tetrahedra()
    v = mesh.points[mesh.cells]
    vol = np.abs(grids._triple(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], v[:, 3] - v[:, 0])) / 6
    # the warp keeps the box (no normal displacement on the faces) and folds nothing: volumes add up to 8
    np.testing.assert_allclose(vol.sum(), 8.0, rtol=1e-12)
    with pytest.raises(VolkitError, match="shape"):
        grids.CurvilinearGrid(np.zeros((2, 2, 3)), np.zeros((2, 2)))
