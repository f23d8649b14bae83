"""Gradient (Blinn-Phong) shading of the volume (volkit.shade, render option shading="phong").

Against closed forms: a sphere-shaped field, whose normals are known, and a linear field, whose
constant normal turns the shaded render into an affine map of the unshaded one; the guard where
the gradient vanishes; the registry; the GPU twin (glsl/shade_phong.glsl) against the CPU.
GPU tests fail, never skip, without a context.
"""

import numpy as np
import pytest

import volkit
from volkit import gpu
from volkit import light as Lt
from volkit import shade as S
from volkit.acquire import constant, linear_ramp
from volkit.acquire.procedural import grid

from gpu_parity import assert_gpu_parity

C = np.array([0.1, -0.05, 0.0])


def _tf():
    return volkit.TransferFunction.from_points([0.0, 2.0], [0.0, 3.0], [[0.2, 0.1, 0.0], [1.0, 0.8, 0.4]])


def _sphere_field(n=17):
    """f = |x - c|^2: central differences of a quadratic are exact at the interior nodes (2 (x - c)), and the
    trilinear interpolant of a linear gradient is exact, in every cell away from the boundary nodes."""
    pts, spacing, origin = grid((n, n, n))
    return volkit.Volume(np.sum((pts - C) ** 2, axis=-1), spacing, origin)


def _blinn_phong(Lv, n, v, lights, k):
    """The module's formula with the given normals (faced to the viewer here, independently)."""
    n = np.where((np.sum(n * v, axis=-1) < 0)[:, None], -n, n)
    diffuse, specular = np.zeros_like(Lv), np.zeros_like(Lv)
    for l, E in lights:
        h = (l + v) / np.linalg.norm(l + v, axis=-1, keepdims=True)
        diffuse += np.clip(np.sum(n * l, axis=-1), 0, None)[:, None] * E
        specular += (np.clip(np.sum(n * h, axis=-1), 0, None) ** k.shininess)[:, None] * E
    return Lv * (k.ambient + k.diffuse * diffuse) + k.specular * specular


def test_a_sphere_shaped_field_is_shaded_with_its_radial_normals():
    """At points inside the inner cells the gradient is 2 (x - c) exactly, so the normal is the radial
    direction; the shaded radiance equals Blinn-Phong with those normals (a point light at p_L:
    l = (p_L - x) / |p_L - x|, E = I / |p_L - x|^2; a directional one: l = -direction) to rounding."""
    vol = _sphere_field()
    tf = _tf()
    rng = np.random.default_rng(3)
    x = rng.uniform(-0.8, 0.8, (200, 3))  # the boundary cells (|x| > 1 - h = 0.875) are left out
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    point = Lt.PointLight(position=(1.5, 2.0, -1.0), intensity=(4.0, 3.0, 2.0))
    sun = Lt.DirectionalLight(direction=(0.3, -1.0, -0.5), irradiance=(0.8, 0.9, 1.0))
    scene = volkit.Scene(vol, tf, volkit.Camera(), lights=(point, sun))
    k = S.Phong(ambient=0.2, diffuse=0.6, specular=0.4, shininess=12)
    base = lambda p: volkit.classify.post(vol, tf, p, volkit.reconstruct.trilinear)
    shaded = k(base, scene, volkit.reconstruct.trilinear)
    value, sigma_t, Lv = shaded(x, d)
    v0, s0, Lv0 = base(x)
    assert np.array_equal(value, v0) and np.array_equal(sigma_t, s0)
    q = point.position - x
    lights = [(q / np.linalg.norm(q, axis=1, keepdims=True), point.intensity / np.sum(q * q, axis=1)[:, None]),
              (np.broadcast_to(-sun.direction, x.shape), np.broadcast_to(sun.irradiance, x.shape))]
    radial = (x - C) / np.linalg.norm(x - C, axis=1, keepdims=True)
    ref = _blinn_phong(Lv0, radial, -d, lights, k)
    assert np.abs(Lv - ref).max() < 1e-12 * max(1.0, np.abs(ref).max())
    # the headlight (no point or directional light): l = v, so diffuse is |n . v| and n . h = |n . v|
    head = k(base, volkit.Scene(vol, tf, volkit.Camera()), volkit.reconstruct.trilinear)
    cos = np.abs(np.sum(radial * d, axis=1))[:, None]
    ref = Lv0 * (k.ambient + k.diffuse * cos) + k.specular * cos**k.shininess
    assert np.abs(head(x, d)[2] - ref).max() < 1e-12


def test_where_the_gradient_vanishes_the_sample_is_left_unshaded():
    """A constant volume has no normal anywhere: Lv passes through unchanged (and nothing is NaN)."""
    vol = constant(shape=(6, 6, 6), value=1.3)
    scene = volkit.Scene(vol, _tf(), volkit.Camera.orbit(distance=4))
    plain = volkit.render(scene, 12, 12, march="front_to_back")
    shaded = volkit.render(scene, 12, 12, march="front_to_back", shading="phong")
    assert np.array_equal(plain.radiance, shaded.radiance) and shaded.info["shading"] == "phong"


def test_the_shading_formula_is_a_hook_a_subclass_replaces():
    """PhongField's call shades through ``shade_samples`` (the method exercise 27's field overrides): a subclass
    returning a marker gets it exactly where the normal is defined (the sphere's inner points) and the unshaded
    ``Lv`` where it is not (a constant volume), with the normals, ``v = -d`` and the points handed over."""
    vol, tf = _sphere_field(), _tf()
    seen = {}

    class Marked(S.PhongField):
        def shade_samples(self, Lv, normals, to_eye, points):
            seen.update(n=normals, v=to_eye, x=points)
            return np.full_like(Lv, 7.0)

    base = lambda p: volkit.classify.post(vol, tf, p, volkit.reconstruct.trilinear)
    f = S.Phong()(base, volkit.Scene(vol, tf, volkit.Camera()), volkit.reconstruct.trilinear)
    x = np.array([[0.3, 0.2, -0.1], [-0.4, 0.1, 0.5]])
    d = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
    marked = Marked(f.base, f.volume, f.reconstruct, f.lights, f.phong, f.floor)
    assert np.array_equal(marked(x, d)[2], np.full((2, 3), 7.0))
    assert np.array_equal(seen["v"], -d) and np.array_equal(seen["x"], x)
    assert np.array_equal(seen["n"], f.normals(x, d)[0])
    flat = constant(shape=(6, 6, 6), value=1.3)
    g = S.Phong()(lambda p: volkit.classify.post(flat, tf, p, volkit.reconstruct.trilinear),
                  volkit.Scene(flat, tf, volkit.Camera()), volkit.reconstruct.trilinear)
    flat_marked = Marked(g.base, g.volume, g.reconstruct, g.lights, g.phong, g.floor)
    assert np.array_equal(flat_marked(x, d)[2], g.base(x)[2])


@pytest.mark.parametrize("march", ["front_to_back", "trapezoid", "left_riemann"])
def test_a_linear_field_shades_every_sample_alike(march):
    """f = g . x has the one normal n = -g / |g| (faced to the viewer); with a directional light and an
    orthographic camera every sample gets Lv' = a Lv + s with constant a and s, so the shaded image is
    a (L - T L_bg) + s (1 - T) + T L_bg of the unshaded one (the weights sum to 1 - T), to rounding."""
    g = np.array([0.3, 0.5, -0.4])
    vol = linear_ramp(shape=(9, 9, 9), gradient=g, offset=1.0)
    sun = Lt.DirectionalLight(direction=(-0.2, -0.6, -1.0), irradiance=(1.2, 1.0, 0.9))
    cam = volkit.Camera(eye=(1.0, 3.0, 2.5), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=2.5)
    bg = np.array([0.05, 0.1, 0.2])
    scene = volkit.Scene(vol, _tf(), cam, background=tuple(bg), lights=(sun,))
    k = S.Phong(ambient=0.25, diffuse=0.5, specular=0.35, shininess=8)
    plain = volkit.render(volkit.Scene(vol, _tf(), cam, background=tuple(bg)), 14, 12, march=march, threshold=0.0)
    shaded = volkit.render(scene, 14, 12, march=march, threshold=0.0, shading=k)
    v = -cam.forward
    n = -g / np.linalg.norm(g)
    n = n if n @ v >= 0 else -n
    l = -sun.direction
    h = (l + v) / np.linalg.norm(l + v)
    a = k.ambient + k.diffuse * max(n @ l, 0) * sun.irradiance
    s = k.specular * max(n @ h, 0) ** k.shininess * sun.irradiance
    T = plain.transmittance[..., None]
    ref = a * (plain.radiance - T * bg) + s * (1 - T) + T * bg
    assert (1 - T).max() > 0.5 and np.abs(ref - plain.radiance).max() > 0.05  # the medium shows, the shading matters
    assert np.abs(shaded.radiance - ref).max() < 1e-13


def test_shading_names_come_from_the_registry_and_bad_values_are_refused():
    from volkit import registry

    assert registry.names("shading") == ("phong",)
    scene = volkit.Scene(_sphere_field(9), _tf(), volkit.Camera())
    with pytest.raises(volkit.VolkitError, match="did you mean 'phong'"):
        volkit.render(scene, 4, 4, shading="phnog")
    with pytest.raises(volkit.VolkitError, match="shininess"):
        S.Phong(shininess=0.5)
    with pytest.raises(volkit.VolkitError, match="diffuse"):
        S.Phong(diffuse=-1)
    with pytest.raises(volkit.VolkitError, match="does not shade"):
        volkit.render(scene, 4, 4, shading="phong", march="mip")
    rec = volkit.trace_pixel(scene, 2, 2, 4, 4, shading="phong")  # trace takes it too: the pixel's numbers
    assert np.allclose(rec.L, volkit.render(scene, 4, 4, shading="phong").radiance[2, 2], rtol=0, atol=1e-15)


@pytest.mark.gpu
@pytest.mark.parametrize("lit", [False, True])
def test_gpu_gradient_shading_matches_the_cpu(gpu_context, lit):
    """The GLSL twin against the CPU twin (the same gradient volume, float32): the tolerances of
    tests/test_gpu.py (max 2e-3, mean 1e-4 on radiance)."""
    lights = (Lt.DirectionalLight(direction=(1, -1, -1), irradiance=(1.5, 1.5, 1.5)),
              Lt.PointLight(position=(0, 2, 2), intensity=(3, 2, 2)), Lt.AmbientLight(radiance=(0.1, 0.1, 0.1)))
    base = volkit.load_scene("blobs")
    scene = volkit.Scene(base.volume, base.transfer, base.camera, lights=lights if lit else ())
    img = gpu.render(scene, 20, 16, shading="phong", seed=1)
    ref = volkit.render(gpu.cpu_twin(scene), 20, 16, shading="phong", seed=1)
    plain = volkit.render(gpu.cpu_twin(scene), 20, 16, seed=1)
    assert np.abs(ref.radiance - plain.radiance).max() > 0.1 and img.info["shading"] == "phong"
    assert_gpu_parity(img.radiance, ref.radiance)
    with pytest.raises(volkit.VolkitError, match="does not shade"):
        gpu.render(scene, 4, 4, shading="phong", march="mip")


@pytest.mark.gpu
def test_gpu_gradient_shading_with_spot_and_projective_lights_matches_the_cpu(gpu_context):
    """Spot and projective lights under gradient shading (refused on the GPU before: it took point and directional
    lights only); the shading reads lights.glsl's light_incident, the sources the lit medium and the surfaces see.
    The tolerances of the test above. The spot's cone and the projector's frustum cross the blobs, so both edges are
    in the image (each light alone changes the shaded render by more than 0.05)."""
    texture = np.random.default_rng(2).random((4, 6, 3))
    spot = Lt.SpotLight((0.4, -0.6, 2.0), (-0.2, 0.3, -1.0), (6, 5, 4), 10.0, 25.0)
    projector = Lt.ProjectiveLight((-1.5, 1.0, 1.5), (0, 0, 0), texture, up=(0, 0, 1), fov=40.0, intensity=4.0)
    base = volkit.load_scene("blobs")
    scene = volkit.Scene(base.volume, base.transfer, base.camera, lights=(spot, projector, Lt.AmbientLight(0.05)))
    img = gpu.render(scene, 20, 16, shading="phong", seed=1)
    ref = volkit.render(gpu.cpu_twin(scene), 20, 16, shading="phong", seed=1)
    for alone in ((projector, Lt.AmbientLight(0.05)), (spot, Lt.AmbientLight(0.05))):
        other = volkit.render(gpu.cpu_twin(volkit.Scene(base.volume, base.transfer, base.camera, lights=alone)), 20, 16,
                              shading="phong", seed=1)
        assert np.abs(ref.radiance - other.radiance).max() > 0.05
    assert_gpu_parity(img.radiance, ref.radiance)
