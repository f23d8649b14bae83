"""Exercise 25: a spot light's cone and the inverse-square law (public tests).

Expected values from the closed forms: ``E = I / d^2`` on the axis; points placed at a chosen angle ``alpha``
from a tilted axis get ``I * smoothstep(cos outer, cos inner, cos alpha) / d^2`` (full inside the inner angle,
half at the mean of the two cosines, 5/32 and 27/32 at a quarter and three quarters of the edge, nothing
outside the outer angle or behind the light); and the reference renderer with volkit's SpotLight.
"""

import numpy as np
import pytest

import volkit
from volkit import light as Lt
from volkit import surface as S
from volkit.course.feedback import assert_close

EX = "ex25_spot_light"
POSITION = np.array([0.3, -0.2, 1.5])
AXIS = np.array([0.2, 0.1, -1.0]) / np.linalg.norm([0.2, 0.1, -1.0])
INTENSITY = np.array([8.0, 4.0, 2.0])
SPOT = Lt.SpotLight(POSITION, AXIS, INTENSITY, inner_angle=20.0, outer_angle=30.0)
CO, CI = np.cos(np.radians(30.0)), np.cos(np.radians(20.0))


def at_angles(alpha_deg, radius):
    """Points at angles alpha (degrees) from the spot's axis, at distances radius from the light."""
    u = np.cross(AXIS, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    a = np.radians(np.asarray(alpha_deg, dtype=np.float64))
    r = np.asarray(radius, dtype=np.float64)
    return POSITION + r[:, None] * (np.cos(a)[:, None] * AXIS + np.sin(a)[:, None] * u)


def smoothstep_at(t):
    return t * t * (3 - 2 * t)


@pytest.mark.points(2)
def test_the_inverse_square_law_on_the_axis(load_impl):
    mod = load_impl(EX)
    d = np.array([0.5, 1.0, 2.0, 4.0])
    pts = POSITION + d[:, None] * AXIS
    to_light, distance, E = mod.incident(SPOT, pts)
    assert_close(distance, d, rtol=1e-14, name="distances to the light", inputs=pts, input_names=["point"])
    assert_close(to_light, np.tile(-AXIS, (4, 1)), atol=1e-14, name="unit directions towards the light")
    # on the axis the cone is at full intensity: E = I / d^2 (a few roundings of O(1) numbers: 1e-14 relative)
    assert_close(E, INTENSITY / d[:, None] ** 2, rtol=1e-13, name="irradiance on the axis, I / d^2", inputs=pts,
                 input_names=["point"])


@pytest.mark.points(3)
def test_the_cone_edge_where_the_closed_form_places_it(load_impl):
    mod = load_impl(EX)
    mid = np.degrees(np.arccos((CI + CO) / 2))  # half intensity
    quarter = np.degrees(np.arccos(CO + 0.25 * (CI - CO)))  # t = 1/4: 5/32
    three = np.degrees(np.arccos(CO + 0.75 * (CI - CO)))  # t = 3/4: 27/32
    alpha = np.array([0.0, 10.0, 19.0, three, mid, quarter, 31.0, 45.0, 150.0])
    want = np.array([1, 1, 1, 27 / 32, 0.5, 5 / 32, 0, 0, 0])
    r = np.array([1.0, 2.0, 0.5, 1.5, 1.0, 3.0, 1.0, 2.0, 1.0])
    pts = at_angles(alpha, r)
    _, distance, E = mod.incident(SPOT, pts)
    # cos alpha of the built points is exact to ~1e-16; the edge's slope is at most 1.5 / (CI - CO) ~ 25 per
    # unit of cos: 1e-13 relative to I / d^2 covers it
    assert_close(E / (INTENSITY / r[:, None] ** 2), np.repeat(want[:, None], 3, axis=1), atol=1e-13,
                 name="E / (I / d^2): the cone's profile", inputs=alpha, input_names=["alpha [deg]"])


@pytest.mark.points(1)
def test_the_falloff_is_half_at_the_mean_cosine(load_impl):
    mod = load_impl(EX)
    c = np.array([1.0, CI, (CI + CO) / 2, CO, 0.0, -1.0])
    s = mod.falloff(SPOT, c)
    assert_close(s, [1.0, 1.0, 0.5, 0.0, 0.0, 0.0], atol=1e-14, name="falloff(cos alpha), inner 20, outer 30 degrees",
                 inputs=c, input_names=["cos alpha"])


@pytest.mark.points(2)
def test_in_the_renderer(load_impl):
    """A floor under the spot, clear air: the same image as volkit's SpotLight (one incident() call per render)."""
    mod = load_impl(EX)

    args = dict(position=(0.1, 0.0, 1.2), direction=(0.2, 0.1, -1), intensity=5.0, inner_angle=15, outer_angle=25)
    spot = Lt.SpotLight(**args)

    class Yours(Lt.SpotLight):  # the exercise's YourSpotLight (a plain SpotLight goes to your incident())
        def incident(self, points):
            return mod.incident(spot, points)

    vol = volkit.acquire.constant(shape=(3, 3, 3), value=0.0)
    tf = volkit.TransferFunction.from_points([0, 1], [0, 0], [[0, 0, 0]] * 2)
    camera = volkit.Camera(eye=(0.0, -2.5, 2.5), target=(0, 0, -1), up=(0, 0, 1))
    floor = (S.Plane((0, 0, -1), (0, 0, 1), S.Lambert(0.7)),)
    ref = volkit.render(volkit.Scene(vol, tf, camera, lights=(spot,), surfaces=floor), 12, 12)
    mine = volkit.render(volkit.Scene(vol, tf, camera, lights=(Yours(**args),), surfaces=floor), 12, 12)
    lit = ref.radiance.max(axis=-1) > 0
    assert 0 < lit.sum() < lit.size, "the disc of light covers part of the floor"
    # the same formula on the same points: rounding of O(1) numbers
    assert_close(mine.radiance, ref.radiance, atol=1e-12, name="the floor under your spot light")
