"""Exercise 10, hidden tests (never shipped to students): oblique rays, a light outside the box, termination."""

import numpy as np
import pytest

import volkit
from volkit import light as Lt
from volkit.course.feedback import assert_close

EX = "ex10_shadow_ray"
LO, HI = -np.ones(3), np.ones(3)


def const_field(sigma):
    def field(p):
        return np.ones(len(p)), np.full(len(p), sigma), np.zeros((len(p), 3))

    return field


@pytest.mark.points(1)
def test_oblique_rays_to_a_point_light_outside(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(21)
    pts = rng.uniform(-0.8, 0.8, (30, 3))
    light = np.array([3.0, -2.0, 4.0])
    v = light - pts
    dist = np.linalg.norm(v, axis=1)
    w = v / dist[:, None]
    T = mod.shadow_transmittance(const_field(0.9), pts, w, dist, LO, HI, 0.037)
    _, tx = volkit.march.intersect_box(pts, w, LO, HI)  # the light is outside: the chord ends at the box
    assert_close(T, np.exp(-0.9 * tx), rtol=1e-12, name="T towards an outside point light", inputs=pts,
                 input_names=["point"])


@pytest.mark.points(1)
def test_matches_the_reference_on_a_heterogeneous_field(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")

    def field(p):
        return volkit.classify.post(scene.volume, scene.transfer, p, volkit.reconstruct.trilinear)

    rng = np.random.default_rng(22)
    pts = rng.uniform(-0.7, 0.7, (25, 3))
    w = rng.normal(size=(25, 3))
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    ref = Lt.shadow_transmittance(field, pts, w, np.full(25, np.inf), LO, HI, 0.02)
    mine = mod.shadow_transmittance(field, pts, w, np.full(25, np.inf), LO, HI, 0.02)
    # same midpoint scheme; t += step against t_enter + k step differs by rounding only
    assert_close(mine, ref, atol=1e-10, name="T through the blobs", inputs=(pts, w), input_names=["point", "to_light"])
