"""Exercise 27, hidden tests (never shipped to students): several lights of every kind on random samples,
against the formula written out sample by sample."""

import numpy as np
import pytest

from volkit import light as Lt
from volkit.course.feedback import assert_close

EX = "ex27_gradient_shading"


def _unit(a):
    return a / np.linalg.norm(a, axis=-1, keepdims=True)


def _reference(Lv, n, v, points, lights, ka, kd, ks, p):
    """The formula of the module notes, one sample and one light at a time."""
    out = np.zeros_like(Lv)
    A = sum((l.radiance for l in lights if isinstance(l, Lt.AmbientLight)), np.zeros(3))
    sources = [l for l in lights if not isinstance(l, Lt.AmbientLight)]
    for i in range(len(Lv)):
        d, s = np.zeros(3), np.zeros(3)
        for light in sources:
            to_light, _, E = light.incident(points[i:i + 1])
            l, E = to_light[0], E[0]
            h = (l + v[i]) / np.linalg.norm(l + v[i])
            d += max(0.0, float(n[i] @ l)) * E
            s += max(0.0, float(n[i] @ h)) ** p * E
        if not sources:
            d, s = np.full(3, max(0.0, float(n[i] @ v[i]))), np.full(3, max(0.0, float(n[i] @ v[i]))) ** p
        out[i] = Lv[i] * (ka + A + kd * d) + ks * s
    return out


def _samples(seed, m=25):
    rng = np.random.default_rng(seed)
    v = _unit(rng.normal(size=(m, 3)))
    n = _unit(rng.normal(size=(m, 3)))
    n = np.where((np.sum(n * v, axis=1) < 0)[:, None], -n, n)  # facing the viewer
    return rng.uniform(0, 1, (m, 3)), n, v, rng.uniform(-1, 1, (m, 3))


@pytest.mark.points(2)
def test_every_kind_of_light_on_random_samples(load_impl):
    mod = load_impl(EX)
    Lv, n, v, pts = _samples(27)
    lights = (Lt.PointLight((0.5, 1.5, 2.0), (3.0, 2.0, 1.0)), Lt.DirectionalLight((0.3, -0.2, -1.0), (0.5, 0.7, 0.9)),
              Lt.SpotLight((0, 0, 3), (0, 0.1, -1), 9.0, 20, 40), Lt.AmbientLight((0.05, 0.0, 0.1)))
    for k in ((0.3, 0.7, 0.3, 24.0), (0.0, 1.0, 0.8, 1.0), (0.1, 0.2, 1.5, 50.0)):
        want = _reference(Lv, n, v, pts, lights, *k)
        out = mod.blinn_phong(Lv, n, v, pts, lights, *k)
        # sums of a few O(1) terms in another order: rounding
        assert_close(out, want, rtol=1e-11, atol=1e-13, name=f"four lights, k = {k}", inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_the_headlight_on_random_samples(load_impl):
    mod = load_impl(EX)
    Lv, n, v, pts = _samples(28)
    want = _reference(Lv, n, v, pts, (), 0.25, 0.5, 0.75, 7.0)
    assert_close(mod.blinn_phong(Lv, n, v, pts, (), 0.25, 0.5, 0.75, 7.0), want, rtol=1e-11, atol=1e-13,
                 name="headlight, random samples")


@pytest.mark.points(1)
def test_a_light_beside_the_sample_adds_no_diffuse_light(load_impl):
    """l perpendicular and behind the normal (n . l = 0, -0.6): no diffuse term; the specular one of the formula
    (n . h > 0 for the light beside the sample) stays."""
    mod = load_impl(EX)
    up = np.array([[0.0, 0.0, 1.0]])
    side = Lt.DirectionalLight((-1.0, 0.0, 0.0), 1.0)  # l = +x
    below = Lt.DirectionalLight((-0.8, 0.0, 0.6), 1.0)  # l = (0.8, 0, -0.6)
    Lv = np.array([[0.4, 0.5, 0.6]])
    out = mod.blinn_phong(Lv, up, up, np.zeros((1, 3)), (side,), 0.0, 1.0, 1.0, 2.0)
    assert_close(out, np.full((1, 3), 0.5), rtol=1e-13, name="a light beside: n . h = cos 45, squared")
    out = mod.blinn_phong(Lv, up, up, np.zeros((1, 3)), (below,), 0.0, 1.0, 0.0, 2.0)
    assert_close(out, np.zeros((1, 3)), atol=1e-15, name="a light below: nothing diffuse")
