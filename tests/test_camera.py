"""Camera rays: unit directions through pixel centres, perspective and orthographic."""

import numpy as np
import pytest

from volkit import Camera, VolkitError


def test_perspective_rays_through_pixel_centres():
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), fov=90)
    o, d = cam.rays(4, 2)
    assert o.shape == d.shape == (2, 4, 3)
    np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1.0, atol=1e-15)
    # fov 90: the image plane at distance 1 spans y in [-1, 1] and x in [-2, 2]
    # (aspect 2). Pixel (0, 0) centre: u = -0.75, v = 0.5 -> (-1.5, 0.5, -1) normalised.
    expect = np.array([-1.5, 0.5, -1.0]) / np.linalg.norm([-1.5, 0.5, -1.0])
    np.testing.assert_allclose(d[0, 0], expect, atol=1e-15)
    np.testing.assert_array_equal(o, np.broadcast_to([0, 0, 5.0], o.shape))
    # symmetric image: centre-symmetric pixels have mirrored directions
    np.testing.assert_allclose(d[0, 0, :2], -d[1, 3, :2], atol=1e-15)


def test_orthographic_rays_parallel():
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=2)
    o, d = cam.rays(2, 2)
    np.testing.assert_allclose(d, np.broadcast_to([0, 0, -1.0], d.shape))
    np.testing.assert_allclose(o[0, 0], [-0.5, 0.5, 5])  # top-left pixel centre


def test_single_ray_equals_image_ray():
    cam = Camera.orbit(distance=3, azimuth=40, elevation=25)
    o, d = cam.rays(7, 5)
    o1, d1 = cam.ray(5, 3, 7, 5)
    np.testing.assert_allclose(o1, o[3, 5], atol=0)
    np.testing.assert_allclose(d1, d[3, 5], atol=1e-16)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(eye=(0, 0, 0), target=(0, 0, 0)), "coincide"),
        (dict(eye=(0, 0, 1), target=(0, 0, 0), up=(0, 0, 1)), "parallel"),
        (dict(fov=180), "fov"),
        (dict(projection="fisheye"), "projection"),
    ],
)
def test_bad_camera(kwargs, match):
    with pytest.raises(VolkitError, match=match):
        Camera(**kwargs)


def test_bad_image_sizes():
    cam = Camera()
    for w, h in [(0, 4), (4, -1), (2.5, 4)]:
        with pytest.raises(VolkitError, match="image size"):
            cam.rays(w, h)
