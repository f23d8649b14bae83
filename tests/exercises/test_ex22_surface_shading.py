"""Exercise 22: a surface behind fog (public tests).

Expected values come from closed forms: a Lambert plane under a distant light, the same behind Beer's-law fog (one
transmittance per point, or one per RGB channel in a tinting fog), the ambient term, a light behind the surface; and
the reference renderer for a whole image (behind a grey and a tinting medium).
"""

import numpy as np
import pytest

import volkit
from volkit import light as Lt
from volkit import surface as S
from volkit.course.feedback import assert_close

EX = "ex22_surface_shading"
RHO = 0.6
FLOOR = (S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),)
PTS = np.array([[0.0, 0.0, 0.0], [0.4, -0.3, 0.0], [-0.7, 0.2, 0.0]])
UP = np.tile([0.0, 0.0, 1.0], (3, 1))
EYE = np.tile([0.0, 0.6, 0.8], (3, 1))  # unit directions towards the eye, above the floor
SUN = Lt.DirectionalLight((0.3, 0.0, -1.0), 2.0)  # travelling down and along +x


def _cos():
    w = -SUN.direction
    return float(w[2])


@pytest.mark.points(2)
def test_lambert_floor_under_a_distant_light(load_impl):
    mod = load_impl(EX)
    L = mod.shade(FLOOR, np.zeros(3, dtype=int), PTS, UP, EYE, (SUN,))
    # no medium: L = rho / pi * E * cos(theta), the same at every point of the plane
    assert_close(L, np.full((3, 3), RHO / np.pi * 2.0 * _cos()), rtol=1e-12, name="radiance of the floor",
                 inputs=PTS, input_names=["point"])


@pytest.mark.points(3)
def test_the_shadow_ray_through_fog_dims_the_floor(load_impl):
    mod = load_impl(EX)
    sigma, top = 1.3, 0.5  # fog from the floor up to z = top: Beer's law over the shadow ray's chord top / cos

    def fog(points, to_light, distance):
        return np.exp(-sigma * (top - points[:, 2]) / to_light[:, 2])

    L = mod.shade(FLOOR, np.zeros(3, dtype=int), PTS, UP, EYE, (SUN,), fog)
    want = RHO / np.pi * 2.0 * _cos() * np.exp(-sigma * top / _cos())
    assert_close(L, np.full((3, 3), want), rtol=1e-12, name="radiance of the floor behind fog", inputs=PTS,
                 input_names=["point"])


@pytest.mark.points(2)
def test_a_tinting_fog_dims_each_channel_by_its_own_transmittance(load_impl):
    mod = load_impl(EX)
    # fog with one extinction per RGB channel: transmittance returns (M, 3), Beer's law per channel
    sigma, top = np.array([0.4, 1.3, 2.2]), 0.5

    def tinting_fog(points, to_light, distance):
        return np.exp(-sigma * ((top - points[:, 2]) / to_light[:, 2])[:, None])

    L = mod.shade(FLOOR, np.zeros(3, dtype=int), PTS, UP, EYE, (SUN, Lt.AmbientLight(0.1)), tinting_fog)
    want = RHO / np.pi * 2.0 * _cos() * np.exp(-sigma * top / _cos()) + RHO * 0.1  # ambient light: no shadow ray
    assert_close(L, np.tile(want, (3, 1)), rtol=1e-12, name="radiance of the floor behind a tinting fog", inputs=PTS,
                 input_names=["point"])


@pytest.mark.points(2)
def test_ambient_light_and_a_light_behind_the_surface(load_impl):
    mod = load_impl(EX)
    below = Lt.DirectionalLight((0.0, 0.0, 1.0), 5.0)  # travels up: lights the floor's underside only
    L = mod.shade(FLOOR, np.zeros(3, dtype=int), PTS, UP, EYE, (below, Lt.AmbientLight(0.25)))
    assert_close(L, np.full((3, 3), RHO * 0.25), rtol=1e-12, name="floor lit from below, plus ambient light",
                 inputs=PTS, input_names=["point"])


@pytest.mark.points(2)
def test_a_surface_has_two_sides(load_impl):
    mod = load_impl(EX)
    # the normal handed in points away from the eye: the eye still sees the lit side
    L = mod.shade(FLOOR, np.zeros(3, dtype=int), PTS, -UP, EYE, (SUN,))
    assert_close(L, np.full((3, 3), RHO / np.pi * 2.0 * _cos()), rtol=1e-12, name="floor with a flipped normal",
                 inputs=PTS, input_names=["point"])


def _fog_box(sigma):
    """A lit box of fog over the floor with a sphere in it; ``sigma`` a number or one per RGB channel."""
    vol = volkit.acquire.constant(shape=(5, 5, 5), bounds=((-1, -1, 0.2), (1, 1, 0.6)))
    tf = volkit.TransferFunction.from_points([0, 2], [sigma, sigma], [[0, 0, 0]] * 2, albedo=[[0.8] * 3] * 2)
    return volkit.Scene(vol, tf, volkit.Camera(eye=(0.4, -3, 2), target=(0, 0, 0.2), up=(0, 0, 1)),
                        lights=(Lt.PointLight((0.5, 0.5, 2.0), 6.0), Lt.AmbientLight(0.05)),
                        surfaces=FLOOR + (S.Sphere((0.3, -0.2, 0.4), 0.25),))


@pytest.mark.points(3)
def test_in_the_renderer(load_impl):
    mod = load_impl(EX)
    scene = _fog_box(1.5)
    ref = volkit.render(scene, 10, 10, step=0.05)
    mine = volkit.render(scene, 10, 10, step=0.05, surface_shade=mod.shade)
    # the same formula on the same shadow rays: equal up to the order of a sum (float64 rounding)
    assert_close(mine.radiance, ref.radiance, atol=1e-12, rtol=1e-12, name="image with your surface shading")


@pytest.mark.points(2)
def test_in_the_renderer_behind_a_tinting_medium(load_impl):
    mod = load_impl(EX)
    scene = _fog_box([0.5, 1.5, 3.0])  # one extinction per RGB channel: the shadow rays' transmittance is (M, 3)
    assert scene.transfer.rgb_extinction
    ref = volkit.render(scene, 8, 8, step=0.05)
    mine = volkit.render(scene, 8, 8, step=0.05, surface_shade=mod.shade)
    # the same formula on the same shadow rays, per channel: equal up to the order of a sum (float64 rounding)
    assert_close(mine.radiance, ref.radiance, atol=1e-12, rtol=1e-12, name="image behind a tinting medium")
