"""Exercise 01, hidden tests (never shipped to students): shapes and small grids."""

import numpy as np
import pytest

import volkit
from volkit import Volume
from volkit.course.feedback import assert_close

EX = "ex01_trilinear"


@pytest.mark.points(1)
def test_leading_axes_are_kept(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(21)
    vol = Volume(rng.uniform(size=(3, 4, 5)), spacing=(0.5, 0.5, 0.5))
    pts = rng.uniform(0, 1, size=(4, 5, 3))
    out = np.asarray(mod.trilinear(vol, pts))
    assert out.shape == (4, 5), f"points of shape (4, 5, 3) must give values of shape (4, 5), got {out.shape}"
    # Reference with the same formula: rounding only.
    assert_close(out, volkit.reconstruct.trilinear(vol, pts), atol=1e-12, name="trilinear with leading axes (4, 5)")


@pytest.mark.points(1)
def test_single_cell_volume(load_impl):
    mod = load_impl(EX)
    data = np.arange(8.0).reshape(2, 2, 2)  # f = 4x + 2y + z on the unit cube: affine, reproduced exactly
    vol = Volume(data)
    pts = np.array([[0.5, 0.5, 0.5], [1.0, 1.0, 1.0], [0.25, 0.0, 0.75], [0.0, 1.0, 0.0]])
    assert_close(mod.trilinear(vol, pts), pts @ [4.0, 2.0, 1.0], atol=1e-12, name="trilinear on a single 2x2x2 cell",
                 inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_points_on_the_faces_are_inside(load_impl):
    mod = load_impl(EX)
    # Points on the six faces in world coordinates (one coordinate from volume.bounds, or from the box's centre
    # plus or minus its half size, as a ray-box intersection computes it): rounding of (p - origin) / spacing puts
    # some a hair outside [0, n - 1]; the docstring grants 1e-9 voxel for them.
    spacing, origin, shape = np.array([0.13, 0.17, 0.19]), np.array([0.1, 0.2, -0.3]), (6, 5, 4)
    coef = np.array([2.0, -1.0, 0.5])
    f = lambda p: 1.0 + p @ coef
    v = Volume(np.zeros(shape), spacing, origin)
    vol = Volume(f(v.grid_points()), spacing, origin)
    lo, hi = vol.bounds
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    rng = np.random.default_rng(22)
    pts = []
    for axis in range(3):
        for face in (lo, hi, centre - half, centre + half):
            p = lo + rng.uniform(size=(20, 3)) * (hi - lo)
            p[:, axis] = face[axis]
            pts.append(p)
    pts = np.concatenate(pts)
    g = (pts - origin) / spacing
    assert np.any((g < 0) | (g > np.array(shape) - 1)), "fixture: some face points must round outside the grid"
    # Affine field: reproduced exactly up to rounding (|f| < 5, error < 1e-13).
    assert_close(mod.trilinear(vol, pts), f(pts), atol=1e-11, name="trilinear on the faces (world coordinates)",
                 inputs=pts, input_names=["point"])
