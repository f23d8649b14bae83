"""Exercise 22, hidden tests (never shipped to students): visibility, other lights and BRDFs, several surfaces, a
tinting fog (one transmittance per RGB channel)."""

import numpy as np
import pytest

import volkit
from volkit import light as Lt
from volkit import surface as S
from volkit.course.feedback import assert_close

EX = "ex22_surface_shading"
UP = np.array([0.0, 0.0, 1.0])


@pytest.mark.points(1)
def test_a_sphere_between_the_floor_and_the_light_shadows_it(load_impl):
    mod = load_impl(EX)
    surfaces = (S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(0.5)), S.Sphere((0, 0, 1), 0.3))
    pts = np.array([[0.0, 0.0, 0.0], [0.1, -0.1, 0.0], [1.0, 0.0, 0.0]])  # under the sphere, under it, beside it
    light = Lt.DirectionalLight((0, 0, -1), 1.0)
    L = mod.shade(surfaces, np.zeros(3, dtype=int), pts, np.tile(UP, (3, 1)), np.tile(UP, (3, 1)), (light,))
    assert_close(L, np.array([[0.0] * 3, [0.0] * 3, [0.5 / np.pi] * 3]), atol=1e-15, name="floor under a sphere",
                 inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_a_surface_does_not_shadow_itself(load_impl):
    mod = load_impl(EX)
    ball = (S.Sphere((0, 0, 0), 1.0, S.Lambert(0.7)),)
    rng = np.random.default_rng(3)
    n = rng.normal(size=(40, 3))
    n /= np.linalg.norm(n, axis=1, keepdims=True)
    light = Lt.DirectionalLight((0.2, -0.3, -1.0), 1.5)
    L = mod.shade(ball, np.zeros(40, dtype=int), n, n, n, (light,))  # seen from straight outside
    want = 0.7 / np.pi * 1.5 * np.maximum(n @ -light.direction, 0)
    assert_close(L, np.repeat(want[:, None], 3, axis=1), rtol=1e-12, atol=1e-15, name="sphere lit from one side",
                 inputs=n, input_names=["point"])


@pytest.mark.points(1)
def test_point_spot_and_blinn_phong_against_the_reference(load_impl):
    mod = load_impl(EX)
    surfaces = (S.Plane((0, 0, 0), (0, 0.2, 1), S.BlinnPhong(0.4, 0.4, 20)), S.Sphere((0.5, 0, 0.5), 0.3))
    lights = (Lt.PointLight((0.3, 0.4, 1.5), 3.0), Lt.SpotLight((-0.5, 0, 2), (0.2, 0, -1), 8.0, 10, 30),
              Lt.AmbientLight((0.02, 0.03, 0.04)))
    rng = np.random.default_rng(4)
    xy = rng.uniform(-1, 1, (30, 2))
    nrm = np.asarray(surfaces[0].normal)
    pts = np.column_stack([xy, -0.2 * xy[:, 1]])  # on the tilted plane n . x = 0
    eye = np.array([0.2, -2.0, 2.0]) - pts
    eye /= np.linalg.norm(eye, axis=1, keepdims=True)
    idx = np.zeros(30, dtype=int)
    normals = np.tile(nrm, (30, 1))

    def fog(points, to_light, distance):
        return np.exp(-0.4 * np.minimum(distance, 3.0))

    want = S.shade(surfaces, idx, pts, normals, eye, lights, fog)
    L = mod.shade(surfaces, idx, pts, normals, eye, lights, fog)
    assert_close(L, want, rtol=1e-12, atol=1e-15, name="glossy plane under three lights", inputs=pts,
                 input_names=["point"])


@pytest.mark.points(1)
def test_points_on_several_surfaces_with_their_own_materials(load_impl):
    mod = load_impl(EX)
    surfaces = (S.Plane((0, 0, 0), (0, 0, 1), S.Lambert((0.9, 0.1, 0.1))), S.Sphere((0, 0, 2), 0.5, S.Lambert((0.1, 0.9, 0.1))))
    pts = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 2.5], [-1.0, 0.0, 0.0]])
    normals = np.array([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0], [0.0, 0.0, 1.0]])
    idx = np.array([0, 1, 0])
    light = Lt.DirectionalLight((0, 0, -1), 1.0)
    L = mod.shade(surfaces, idx, pts, normals, normals, (light, Lt.AmbientLight(0.1)))
    want = np.array([[0.9, 0.1, 0.1], [0.1, 0.9, 0.1], [0.9, 0.1, 0.1]]) * (1 / np.pi + 0.1)
    assert_close(L, want, rtol=1e-12, name="each point shaded with its own surface's material", inputs=pts,
                 input_names=["point"])


@pytest.mark.points(1)
def test_a_tinting_fog_under_several_lights_against_the_reference(load_impl):
    mod = load_impl(EX)
    surfaces = (S.Plane((0, 0, 0), (0, 0.2, 1), S.BlinnPhong((0.5, 0.4, 0.3), 0.3, 12)), S.Sphere((0.5, 0, 0.5), 0.3))
    lights = (Lt.PointLight((0.3, 0.4, 1.5), (3.0, 2.0, 1.0)), Lt.DirectionalLight((0.2, -0.3, -1.0), 1.5),
              Lt.AmbientLight((0.02, 0.03, 0.04)))
    rng = np.random.default_rng(5)
    xy = rng.uniform(-1, 1, (30, 2))
    pts = np.column_stack([xy, -0.2 * xy[:, 1]])  # on the tilted plane n . x = 0
    eye = np.array([-0.3, -2.0, 1.5]) - pts
    eye /= np.linalg.norm(eye, axis=1, keepdims=True)
    idx = np.zeros(30, dtype=int)
    normals = np.tile(np.asarray(surfaces[0].normal), (30, 1))
    sigma = np.array([0.2, 0.9, 2.1])

    def tinting_fog(points, to_light, distance):  # (M, 3): one transmittance per RGB channel
        return np.exp(-sigma * np.minimum(distance, 2.0 + points[:, 0])[:, None])

    want = S.shade(surfaces, idx, pts, normals, eye, lights, tinting_fog)
    L = mod.shade(surfaces, idx, pts, normals, eye, lights, tinting_fog)
    assert_close(L, want, rtol=1e-12, atol=1e-15, name="glossy plane behind a tinting fog", inputs=pts,
                 input_names=["point"])

    # a fog whose three channels are equal shades as the grey fog of one transmittance
    def grey(points, to_light, distance):
        return np.exp(-0.7 * np.minimum(distance, 2.0 + points[:, 0]))

    def equal_channels(points, to_light, distance):
        return np.repeat(grey(points, to_light, distance)[:, None], 3, axis=1)

    assert_close(mod.shade(surfaces, idx, pts, normals, eye, lights, equal_channels),
                 mod.shade(surfaces, idx, pts, normals, eye, lights, grey), rtol=1e-12, atol=1e-15,
                 name="equal channels against one transmittance", inputs=pts, input_names=["point"])
