"""Exercise 10: the shadow ray (public tests).

Expected values come from closed forms: Beer's law in a homogeneous box, the
erf optical depth of a Gaussian blob (with the midpoint-rule error bound), and
the reference renderer for the whole lit image.
"""

import numpy as np
import pytest

import volkit
from volkit.acquire.procedural import gaussian_optical_depth
from volkit.course.feedback import assert_close

EX = "ex10_shadow_ray"
LO, HI = -np.ones(3), np.ones(3)


def const_field(sigma):
    def field(p):
        n = len(p)
        return np.ones(n), np.full(n, sigma), np.zeros((n, 3))

    return field


@pytest.mark.points(2)
def test_homogeneous_box_is_beer_lambert(load_impl):
    mod = load_impl(EX)
    # Points on the z axis, light straight up: the chord to the top face z = 1 is 1 - z.
    z = np.array([-0.9, -0.3, 0.0, 0.55, 0.99])
    pts = np.stack([np.zeros(5), np.zeros(5), z], axis=1)
    up = np.tile([0.0, 0.0, 1.0], (5, 1))
    T = mod.shadow_transmittance(const_field(1.3), pts, up, np.full(5, np.inf), LO, HI, 0.07)
    # The midpoint rule is exact for a constant: T = exp(-1.3 (1 - z)) to rounding.
    assert_close(T, np.exp(-1.3 * (1 - z)), rtol=1e-12, name="T towards a directional light", inputs=pts,
                 input_names=["point"])


@pytest.mark.points(2)
def test_a_light_inside_the_volume_stops_the_ray(load_impl):
    mod = load_impl(EX)
    # A point light 0.4 above each point: only 0.4 of medium lies in between.
    pts = np.array([[0.0, 0.0, -0.5], [0.2, -0.3, 0.1]])
    up = np.tile([0.0, 0.0, 1.0], (2, 1))
    T = mod.shadow_transmittance(const_field(2.0), pts, up, np.array([0.4, 0.4]), LO, HI, 0.05)
    assert_close(T, np.exp(-2.0 * 0.4) * np.ones(2), rtol=1e-12, name="T towards a light 0.4 away", inputs=pts,
                 input_names=["point"])


@pytest.mark.points(3)
def test_gaussian_blob_against_erf(load_impl):
    mod = load_impl(EX)
    k, a, s = 3.0, 1.0, 0.3

    def field(p):
        v = a * np.exp(-np.sum(p**2, axis=1) / (2 * s * s))
        return v, k * v, np.zeros((len(p), 3))

    rng = np.random.default_rng(5)
    pts = rng.uniform(-0.9, 0.9, (40, 3))
    w = rng.normal(size=(40, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    h = 0.01
    T = mod.shadow_transmittance(field, pts, w, np.full(40, np.inf), LO, HI, h)
    te, tx = volkit.march.intersect_box(pts, w, LO, HI)
    tau = gaussian_optical_depth(pts, w, te, tx, sigma=s, amplitude=a, density=k)  # erf closed form
    # Midpoint rule: |error in tau| <= l h^2 max|sigma''| / 24 with max|sigma''| = k a / s^2,
    # and |exp(-x) - exp(-y)| <= |x - y|.
    bound = float(np.max(tx - te)) * h * h * k * a / (24 * s * s)
    assert_close(T, np.exp(-tau), atol=bound, name="T through a Gaussian blob", inputs=(pts, w),
                 input_names=["point", "to_light"])


@pytest.mark.points(3)
def test_in_the_renderer(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("smoke_lit")
    ref = volkit.render(scene, 12, 12, step=0.06, threshold=0)
    mine = volkit.render(scene, 12, 12, step=0.06, threshold=0, shadow=mod.shadow_transmittance)
    # Same midpoint scheme; sample positions differ only by the rounding of
    # t += step versus t_enter + k step (~1e-15), so the images agree to ~1e-12.
    assert_close(mine.radiance, ref.radiance, atol=1e-9, name="lit image with your shadow rays")
