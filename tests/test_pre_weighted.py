"""Opacity-weighted pre-classification (Wittenbrink, Malzbender and Goss 1998): no colour bleeding from invisible voxels."""

import numpy as np
import pytest

import volkit
from volkit import TransferFunction, Volume
from volkit import classify as C
from volkit import reconstruct as R
from volkit.stability import bleeding_scene

from gpu_parity import assert_gpu_parity


def _blue_cube():
    """A blue cube (value 1) in red surroundings (value 0) that the transfer function makes invisible (sigma_t 0).

    Every value with sigma_t > 0 (above 0.5) is pure blue, so no red light may reach the eye: red can come only
    from the red, transparent voxels (the scene of the stability atlas's entry ``pre_bleeding``).
    """
    return bleeding_scene()


@pytest.fixture(scope="module")
def blue_cube():
    return _blue_cube()


def red_fraction(img):
    """The largest share of red in a pixel's light, over the pixels with at least 1% of the brightest one's."""
    total = img.radiance.sum(axis=-1)
    seen = total >= 0.01 * total.max()
    return float(np.max(img.radiance[..., 0][seen] / total[seen]))


def test_pre_classification_does_not_bleed_invisible_colour(blue_cube):
    """Interpolating (sigma_t, Lv) separately gave an edge sample between a red node (sigma_t 0) and a blue one the
    colour purple with the blue node's opacity: measured before the fix (32 x 32), 34% of all the light was red and
    pixels at 1% (10%) of the brightest were up to 99% (91%) red. Interpolating
    (sigma_t, sigma_t Lv) and dividing weights each node's colour by its extinction: the red nodes weigh 0, so the
    red channel is 0 up to rounding (1e-12 of the total; it is exactly 0 here)."""
    img = volkit.render(blue_cube, 32, 32, classify="pre", progress=False)
    assert img.radiance.sum(axis=-1).max() > 0.5  # the cube is there
    assert red_fraction(img) <= 1e-12


def test_pre_classification_weights_colours_by_extinction():
    """Between a node (sigma_t 1, Lv a) and a node (sigma_t 3, Lv b), halfway: sigma_t 2, Lv = (1 a + 3 b) / 4."""
    vol = Volume(np.stack([np.zeros((2, 2)), np.ones((2, 2))]), spacing=1.0)
    a, b = np.array([0.8, 0.4, 0.0]), np.array([0.0, 0.4, 0.8])
    tf = TransferFunction.from_points([0.0, 1.0], [1.0, 3.0], [a, b])
    _, sigma, emission = C.pre(vol, tf, np.array([[0.5, 0.5, 0.5]]), R.trilinear)
    assert sigma[0] == pytest.approx(2.0, abs=1e-15)
    np.testing.assert_allclose(emission[0], (1 * a + 3 * b) / 4, atol=1e-15)
    # where every node in reach is transparent, no colour at all (its weight is 0, and so is its light)
    tf0 = TransferFunction.from_points([0.0, 1.0], [0.0, 0.0], [a, b])
    assert np.array_equal(C.pre(vol, tf0, np.array([[0.5, 0.5, 0.5]]), R.trilinear)[2], np.zeros((1, 3)))


def test_gpu_pre_classification_does_not_bleed(gpu_context, blue_cube):
    """The GPU twin (classify_pre.glsl on the weighted texture): the same bound, and parity with the CPU twin."""
    from volkit import gpu

    img = gpu.render(blue_cube, 32, 32, classify="pre")
    assert red_fraction(img) <= 1e-6  # float32 division: at most rounding of the blue channel into red, none here
    ref = volkit.render(gpu.cpu_twin(blue_cube), 32, 32, classify="pre", progress=False)
    assert_gpu_parity(img.radiance, ref.radiance)
