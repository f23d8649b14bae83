"""Exercise 02: transfer-function lookup with pre- and post-classification (public tests).

Expected values come from closed forms on tiny volumes (the transfer function
evaluated by hand), from identities (pre = post for an affine transfer
function and for nearest-neighbour reconstruction) and from volkit's
reference classifiers.
"""

import numpy as np
import pytest

import volkit
from volkit import TransferFunction, Volume
from volkit.course.feedback import assert_close, assert_images_close
from volkit.reconstruct import nearest, trilinear

EX = "ex02_classify"

# Control points: sigma_t and RGB emission piecewise linear in the value.
BAND = TransferFunction.from_points([0.0, 0.45, 0.5, 0.55, 1.0], [0, 0, 6, 0, 0],
                                    [[0, 0, 0], [0, 0, 0], [1, 0.5, 0.25], [0, 0, 0], [0, 0, 0]])
RAMP = TransferFunction.from_points([0.0, 1.0], [0.5, 2.5], [[0, 0, 1], [1, 0.5, 0]])


def two_cells():
    # A 3 x 2 x 2 volume whose value is 0.4 at x = 0, 0.6 at x = 1 and 0.4 at x = 2.
    data = np.zeros((3, 2, 2))
    data[0], data[1], data[2] = 0.4, 0.6, 0.4
    return Volume(data)


def check_shapes(result, n, what):
    assert isinstance(result, tuple) and len(result) == 3, f"{what} must return (value, sigma_t, emission), got {type(result).__name__}"
    value, sigma_t, emission = (np.asarray(r) for r in result)
    assert value.shape == (n,), f"{what}: value has shape {value.shape}, expected ({n},)"
    assert sigma_t.shape == (n,), f"{what}: sigma_t has shape {sigma_t.shape}, expected ({n},)"
    assert emission.shape == (n, 3), f"{what}: emission has shape {emission.shape}, expected ({n}, 3)"


@pytest.mark.points(2)
def test_post_classifies_the_interpolated_value(load_impl):
    mod = load_impl(EX)
    vol = two_cells()
    pts = np.array([[0.5, 0.5, 0.5], [0.25, 0.0, 1.0], [1.5, 1.0, 0.0]])
    result = mod.post(vol, BAND, pts, trilinear)
    check_shapes(result, 3, "post")
    value, sigma_t, emission = result
    # By hand: the values are 0.5, 0.45, 0.5 (linear along x); the band peaks at 0.5
    # with sigma_t = 6 and emission (1, 0.5, 0.25) and is 0 at 0.45. Exact up to rounding.
    assert_close(value, [0.5, 0.45, 0.5], atol=1e-12, name="post: value", inputs=pts, input_names=["point"])
    assert_close(sigma_t, [6.0, 0.0, 6.0], atol=1e-9, name="post: sigma_t", inputs=pts, input_names=["point"])
    assert_close(emission, [[1, 0.5, 0.25], [0, 0, 0], [1, 0.5, 0.25]], atol=1e-9, name="post: emission",
                 inputs=pts, input_names=["point"])


@pytest.mark.points(2)
def test_pre_interpolates_the_classified_voxels(load_impl):
    mod = load_impl(EX)
    vol = two_cells()
    pts = np.array([[0.5, 0.5, 0.5], [1.0, 0.0, 0.0], [0.25, 1.0, 1.0]])
    result = mod.pre(vol, BAND, pts, trilinear)
    check_shapes(result, 3, "pre")
    value, sigma_t, emission = result
    # Every voxel value (0.4, 0.6) lies outside the band, so every classified voxel
    # has sigma_t = 0 and emission 0, and so does any interpolation of them:
    # pre-classification misses the feature that post-classification finds (slide 25).
    assert_close(value, [0.5, 0.6, 0.45], atol=1e-12, name="pre: value (still the interpolated data value)",
                 inputs=pts, input_names=["point"])
    assert_close(sigma_t, np.zeros(3), atol=1e-12, name="pre: sigma_t", inputs=pts, input_names=["point"])
    assert_close(emission, np.zeros((3, 3)), atol=1e-12, name="pre: emission", inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_pre_equals_post_for_an_affine_transfer_function(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(7)
    vol = Volume(rng.uniform(size=(5, 4, 6)), spacing=(0.5, 0.4, 0.3))
    lo, hi = vol.bounds
    pts = lo + rng.uniform(size=(100, 3)) * (hi - lo)
    # RAMP's sigma_t is affine on [0, 1] and trilinear weights sum to one, so classifying
    # before or after interpolating gives the same sigma_t; rounding only (< 1e-12).
    a, b = mod.pre(vol, RAMP, pts, trilinear), mod.post(vol, RAMP, pts, trilinear)
    assert_close(a[1], b[1], atol=1e-12, name="pre vs post sigma_t (affine transfer function)", inputs=pts, input_names=["point"])
    # The colour is opacity-weighted: the same as post where every voxel has the same sigma_t (equal weights).
    flat = TransferFunction.from_points([0.0, 1.0], [2.0, 2.0], [[0.1, 0.2, 0.3], [1.0, 0.5, 0.0]])
    a, b = mod.pre(vol, flat, pts, trilinear), mod.post(vol, flat, pts, trilinear)
    assert_close(a[2], b[2], atol=1e-12, name="pre vs post emission (constant sigma_t)", inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_the_given_reconstruction_filter_is_used(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(8)
    vol = Volume(rng.uniform(size=(4, 4, 4)))
    pts = rng.uniform(0, 3, size=(60, 3))
    # With nearest-neighbour reconstruction both orders pick one voxel, so pre and
    # post both equal BAND(nearest value), computed here independently.
    expected_sigma, expected_emission = BAND(nearest(vol, pts))
    for name in ("post", "pre"):
        value, sigma_t, emission = getattr(mod, name)(vol, BAND, pts, nearest)
        assert_close(sigma_t, expected_sigma, atol=1e-12, name=f"{name}(..., reconstruct=nearest): sigma_t",
                     inputs=pts, input_names=["point"])
        assert_close(emission, expected_emission, atol=1e-12, name=f"{name}(..., reconstruct=nearest): emission",
                     inputs=pts, input_names=["point"])


@pytest.mark.points(2)
@pytest.mark.parametrize("name", ["post", "pre"])
def test_in_the_renderer(load_impl, name):
    mod = load_impl(EX)
    scene = volkit.load_scene("marschner_lobb")
    expected = volkit.render(scene, 24, 24, classify=name, march="front_to_back", progress=False).radiance
    actual = volkit.render(scene, 24, 24, classify=getattr(mod, name), march="front_to_back", progress=False).radiance
    # Same stage formulas: per-sample agreement to rounding, far below 1e-9 in the image.
    assert_images_close(actual, expected, atol=1e-9, name=f"render(marschner_lobb, classify=your {name})")
