"""Exercise 27: gradient (Blinn-Phong) shading of volume samples (public tests).

Expected values from the closed form of slides 40-41 at chosen angles: a light at 45 degrees from the normal
(n . l = cos 45, n . h = cos 22.5), the headlight (h = v), an ambient light and a point light straight above
(E = I / d^2); and the reference renderer's ``shading=Phong(...)`` on the same samples.
"""

import numpy as np
import pytest

import volkit
from volkit import light as Lt
from volkit.course.feedback import assert_close
from volkit.shade import Phong, PhongField

EX = "ex27_gradient_shading"
K = dict(ambient=0.2, diffuse=0.6, specular=0.5, shininess=4.0)
LV = np.array([[0.5, 0.2, 0.1]])
UP = np.array([[0.0, 0.0, 1.0]])
ORIGIN = np.zeros((1, 3))


@pytest.mark.points(2)
def test_a_light_at_45_degrees(load_impl):
    mod = load_impl(EX)
    sun = Lt.DirectionalLight((-1.0, 0.0, -1.0), 2.0)  # travels down and along -x: l = (1, 0, 1) / sqrt 2
    out = mod.blinn_phong(LV, UP, UP, ORIGIN, (sun,), **K)
    cos2_half = (1 + np.sqrt(0.5)) / 2  # cos^2 22.5 degrees: the half vector lies halfway between l and v = n
    want = LV * (0.2 + 0.6 * 2 * np.sqrt(0.5)) + 0.5 * 2 * cos2_half**2
    # a few roundings of O(1) numbers
    assert_close(out, want, rtol=1e-13, name="Blinn-Phong under a light 45 degrees off the normal")


@pytest.mark.points(2)
def test_the_headlight(load_impl):
    """No light: l = v, E = 1, so h = v; normals at 0 and 60 degrees from v give Lv (k_a + k_d cos) + k_s cos^p."""
    mod = load_impl(EX)
    v = np.tile([0.0, 0.0, 1.0], (2, 1))
    n = np.array([[0.0, 0.0, 1.0], [np.sin(np.pi / 3), 0.0, 0.5]])
    Lv = np.array([[0.5, 0.2, 0.1], [0.3, 0.3, 0.9]])
    out = mod.blinn_phong(Lv, n, v, np.zeros((2, 3)), (), **K)
    cos = np.array([1.0, 0.5])
    want = Lv * (0.2 + 0.6 * cos)[:, None] + 0.5 * (cos**4)[:, None]
    assert_close(out, want, rtol=1e-13, name="the headlight (no lights)", inputs=n, input_names=["normal"])


@pytest.mark.points(2)
def test_ambient_and_a_point_light_overhead(load_impl):
    """A point light of intensity 8 at height 2: E = 8 / 2^2 = 2, n . l = n . h = 1; the ambient light's radiance
    adds to k_a (and leaves the headlight out: it is not a light with a direction)."""
    mod = load_impl(EX)
    A = Lt.AmbientLight((0.1, 0.2, 0.3))
    out = mod.blinn_phong(LV, UP, UP, ORIGIN, (A, Lt.PointLight((0, 0, 2), 8.0)), **K)
    assert_close(out, LV * (0.2 + np.array([0.1, 0.2, 0.3]) + 0.6 * 2) + 0.5 * 2, rtol=1e-13,
                 name="ambient plus a point light overhead")
    out = mod.blinn_phong(LV, UP, UP, ORIGIN, (A,), **K)
    assert_close(out, LV * (0.2 + np.array([0.1, 0.2, 0.3]) + 0.6) + 0.5, rtol=1e-13,
                 name="an ambient light only: ambient plus the headlight")


@pytest.mark.points(2)
def test_in_the_renderer(load_impl):
    """The blobs under a point light, shaded by yours through the library's gradient normals: the image of
    render(shading=Phong(...)) with the same coefficients."""
    mod = load_impl(EX)

    class Field(PhongField):  # the exercise's YourPhongField: PhongField shading with your blinn_phong
        def shade_samples(self, Lv, normals, to_eye, points):
            k = self.phong
            return mod.blinn_phong(Lv, normals, to_eye, points, self.lights, k.ambient, k.diffuse, k.specular,
                                   k.shininess)

    class Yours(Phong):
        def __call__(self, field, scene, reconstruct):
            f = super().__call__(field, scene, reconstruct)
            return Field(f.base, f.volume, f.reconstruct, f.lights, f.phong, f.floor)

    base = volkit.load_scene("blobs")
    scene = volkit.Scene(base.volume, base.transfer, base.camera, lights=(Lt.PointLight((1.5, -1.0, 2.0), 6.0),))
    ref = volkit.render(scene, 8, 8, step=0.1, shading=Phong(**K))
    mine = volkit.render(scene, 8, 8, step=0.1, shading=Yours(**K))
    # the same formula on the same samples: rounding of O(1) numbers, composited over ~20 samples
    assert_close(mine.radiance, ref.radiance, atol=1e-12, name="the blobs shaded by your blinn_phong")
