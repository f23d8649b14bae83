"""Exercise 01: trilinear interpolation (public tests).

Expected values come from fields that trilinear interpolation reproduces
exactly (affine and multilinear functions, the samples at the nodes) and from
volkit's reference :func:`volkit.reconstruct.trilinear`.
"""

import numpy as np
import pytest

import volkit
from volkit import Volume
from volkit.course.feedback import assert_close, assert_images_close

EX = "ex01_trilinear"


def grid_volume(fn, shape=(5, 6, 7), spacing=(0.5, 0.25, 1.0), origin=(-1.0, 0.5, 2.0)):
    v = Volume(np.zeros(shape), spacing, origin)
    return Volume(fn(v.grid_points()), spacing, origin)


def inside_points(volume, n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = volume.bounds
    return lo + rng.uniform(size=(n, 3)) * (hi - lo)


@pytest.mark.points(2)
def test_affine_field_is_reproduced_exactly(load_impl):
    mod = load_impl(EX)
    f = lambda p: 1.5 + p @ np.array([2.0, -3.0, 0.5])
    vol = grid_volume(f)
    pts = inside_points(vol, 200, seed=1)
    # Trilinear interpolation is exact for affine fields; only rounding remains:
    # |f| < 20 and about 10 floating-point operations per point -> error < 1e-12.
    assert_close(mod.trilinear(vol, pts), f(pts), atol=1e-11, name="trilinear(volume, points) of f = 1.5 + 2x - 3y + 0.5z",
                 inputs=pts, input_names=["point"])


@pytest.mark.points(2)
def test_product_field_needs_all_eight_corners(load_impl):
    mod = load_impl(EX)
    # x*y*z is multilinear, so it lies in the span of the eight corner weights of
    # slide 19 and is reproduced exactly; a wrong cross term (e.g. a missing
    # (1 - wy) factor) is not. |f| < 30 -> rounding below 1e-11.
    f = lambda p: p[..., 0] * p[..., 1] * p[..., 2]
    vol = grid_volume(f)
    pts = inside_points(vol, 200, seed=2)
    assert_close(mod.trilinear(vol, pts), f(pts), atol=1e-11, name="trilinear(volume, points) of f = x y z",
                 inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_nodes_return_their_samples(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(3)
    vol = Volume(rng.uniform(size=(4, 3, 5)), spacing=(0.3, 0.7, 0.2), origin=(1.0, -2.0, 0.0))
    nodes = vol.grid_points().reshape(-1, 3)  # includes the upper faces (the last node belongs to the last cell)
    # At a node every weight is 0 or 1 up to one rounding of (p - origin) / spacing -> error < 1e-14.
    assert_close(mod.trilinear(vol, nodes), vol.data.reshape(-1), atol=1e-12, name="trilinear at the grid nodes",
                 inputs=nodes, input_names=["node"])


@pytest.mark.points(1)
def test_outside_the_bounds_is_zero(load_impl):
    mod = load_impl(EX)
    vol = Volume(np.ones((3, 3, 3)) * 2.0)  # bounds [0, 2]^3
    outside = np.array([[-0.01, 1, 1], [2.01, 1, 1], [1, -0.5, 1], [1, 1, 2.5], [5, 5, 5]])
    assert_close(mod.trilinear(vol, outside), np.zeros(5), atol=0, name="trilinear outside the volume (must be 0)",
                 inputs=outside, input_names=["point"])
    faces = np.array([[0, 1, 1], [2, 1, 1], [1, 2, 2], [0, 0, 0], [2, 2, 2]], dtype=float)
    assert_close(mod.trilinear(vol, faces), np.full(5, 2.0), atol=1e-12, name="trilinear on the faces (inside)",
                 inputs=faces, input_names=["point"])


@pytest.mark.points(1)
def test_channels_are_interpolated_independently(load_impl):
    mod = load_impl(EX)
    coeffs = np.array([[1.0, 0, 0], [0, 1.0, 0], [0, 0, 1.0], [1.0, -1.0, 2.0]])  # four affine channels
    f = lambda p: p @ coeffs.T
    vol = grid_volume(f, shape=(4, 4, 4), spacing=(0.5, 0.5, 0.5), origin=(0, 0, 0))
    pts = inside_points(vol, 50, seed=4)
    out = mod.trilinear(vol, pts)
    # Affine per channel -> exact up to rounding (values < 10).
    assert_close(out, f(pts), atol=1e-11, name="trilinear of a 4-channel volume (shape (..., 4))",
                 inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_matches_the_reference_on_random_data(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(5)
    vol = Volume(rng.normal(size=(6, 5, 4)), spacing=(0.4, 0.5, 0.6), origin=(-1, -1, -1))
    lo, hi = vol.bounds
    pts = lo - 0.2 + rng.uniform(size=(300, 3)) * (hi - lo + 0.4)  # some outside
    # Same formula, different order of operations: values < 5 -> rounding below 1e-13.
    assert_close(mod.trilinear(vol, pts), volkit.reconstruct.trilinear(vol, pts), atol=1e-12,
                 name="trilinear vs volkit.reconstruct.trilinear", inputs=pts, input_names=["point"])


@pytest.mark.points(2)
def test_in_the_renderer(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    expected = volkit.render(scene, 24, 24, march="front_to_back", progress=False).radiance
    actual = volkit.render(scene, 24, 24, reconstruct=mod.trilinear, march="front_to_back", progress=False).radiance
    # Per-sample values agree to ~1e-15; through exp() and ~150 samples per ray the
    # radiance (< 2) moves by far less than 1e-9.
    assert_images_close(actual, expected, atol=1e-9, name="render(blobs, reconstruct=your trilinear)")
