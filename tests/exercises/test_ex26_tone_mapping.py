"""Exercise 26: tone mapping and gamma (public tests).

Expected values from the closed forms: Reinhard's L / (1 + L) at L = 0, 1, 3, 9 (0, 1/2, 3/4, 9/10), the white
point mapping to 1, the sRGB curve's two pieces and its clipping; and the reference post-processing
(``post="reinhard"``, volkit.post.reinhard then volkit.post.srgb) on a rendered image.
"""

import numpy as np
import pytest

import volkit
from volkit.course.feedback import assert_close

EX = "ex26_tone_mapping"


@pytest.mark.points(2)
def test_reinhard_squeezes_radiance_into_0_1(load_impl):
    mod = load_impl(EX)
    L = np.array([[[0.0, 1.0, 3.0], [9.0, -2.0, 0.25]]])  # (1, 2, 3): negative radiance counts as 0
    out = mod.reinhard(L)
    # one division of small integers and quarters: exact or one rounding (1e-16)
    assert_close(out, [[[0.0, 0.5, 0.75], [0.9, 0.0, 0.2]]], atol=1e-15, name="Reinhard L / (1 + L)", inputs=L.reshape(-1),
                 input_names=["L"])
    assert np.shape(out) == L.shape, f"the shape of the radiance {L.shape}, got {np.shape(out)}"


@pytest.mark.points(1)
def test_the_white_point_maps_to_one(load_impl):
    mod = load_impl(EX)
    L = np.array([4.0, 1.0, 0.0])
    # L (1 + L / w^2) / (1 + L) with w = 4: 4 * (1 + 1/4) / 5 = 1, 1 * (1 + 1/16) / 2 = 17/32, 0
    assert_close(mod.reinhard(L, white=4.0), [1.0, 17 / 32, 0.0], atol=1e-15, name="extended Reinhard, white 4",
                 inputs=L, input_names=["L"])


@pytest.mark.points(2)
def test_the_srgb_curve(load_impl):
    mod = load_impl(EX)
    x = np.array([0.0, 0.002, 0.0031308, 0.5, 1.0, 2.0, -0.5])
    want = [0.0, 12.92 * 0.002, 12.92 * 0.0031308, 1.055 * 0.5 ** (1 / 2.4) - 0.055, 1.0, 1.0, 0.0]
    # the same piecewise closed form: one pow and a few roundings of O(1) values
    assert_close(mod.srgb(x), want, atol=1e-14, name="sRGB (linear toe up to 0.0031308, clipped to [0, 1])",
                 inputs=x, input_names=["linear"])


@pytest.mark.points(2)
def test_in_the_renderer(load_impl):
    """Through render(post=...): Image.display is the reference Reinhard + sRGB of the same linear radiance."""
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    ref = volkit.render(scene, 8, 8, step=0.1, post="reinhard")
    mine = volkit.render(scene, 8, 8, step=0.1, post=mod.post)
    assert_close(mine.radiance, ref.radiance, atol=0.0, name="Image.radiance (post-processing leaves it linear)")
    assert_close(mine.display, ref.display, atol=1e-14, name="Image.display of render(..., post=post)")
