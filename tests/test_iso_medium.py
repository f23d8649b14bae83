"""The isosurface inside the medium (volkit.iso_medium, march=isosurface_in_medium(level)) and its GLSL twin.

Against closed forms: an exact sphere (an analytic reconstruction of |p|) in a homogeneous emitting, absorbing box
under a directional light and under the headlight, shadowing itself, the lit medium and a floor; a plane (a linear
field,
which trilinear interpolation
reproduces exactly) on both engines. Against an independent method: where rays miss the surface the render is the
front-to-back render. The GLSL twin against its CPU twin in a lit scene with surfaces and several kinds of light.
GPU tests fail, never skip, without a context.
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume, VolkitError, gpu
from volkit import light as Lt
from volkit import surface as S
from volkit.acquire import gaussian_blobs
from volkit.iso_medium import HEADLIGHT_IRRADIANCE, isosurface_in_medium

from gpu_parity import assert_gpu_parity

SIGMA, RHO, E0 = 1.0, 0.8, 2.0
LE = np.array([0.2, 0.1, 0.05])
BG = np.array([0.1, 0.2, 0.3])


def _box(data=None):
    """The box [-1, 1]^3 (5^3 nodes) holding a homogeneous medium: sigma_t = SIGMA and emission LE at every value."""
    z = np.broadcast_to(np.linspace(-1, 1, 5), (5, 5, 5)) if data is None else data
    vol = Volume(np.array(z), spacing=(0.5, 0.5, 0.5), origin=(-1, -1, -1))
    return vol, TransferFunction.from_points([-1, 2], [SIGMA, SIGMA], [LE, LE])


def _exact_radius(volume, points):
    """An analytic reconstruction: the exact |p|, so the isosurface is the exact sphere."""
    return np.linalg.norm(points, axis=-1)


@pytest.mark.parametrize("lit", [True, False])
def test_a_sphere_in_a_homogeneous_box_matches_its_closed_form(lit):
    """Rays along +y from y = -5 enter the box at t = 4 and meet the sphere |p| = R at y_h = -sqrt(R^2 - r^2),
    after d = 1 + y_h of medium: L = LE (1 - e^{-sigma d}) + e^{-sigma d} L_s (the midpoint rule is exact for a
    constant medium). Under the directional light along -z: L_s = RHO / pi * E0 * cos * e^{-sigma (1 - z)}, cos = z / R
    (0 below the equator), the shadow ray running up to the box's top z = 1, V = 1 (a convex surface does not shadow
    its lit half). Under the headlight: L_s = RHO / pi * pi * (n . v) with n . v = -y_h / R.
    Error budget: the normal is the central difference of |p| over h = 1e-3, off by at most h^2 max|f'''| / 6 per
    component, |f'''| <= 3 / R^2: at most sqrt(3) h^2 / (2 R^2) = 3.5e-6 in the unit normal, so the cosine is off by at
    most 7e-6 and L_s (at most RHO E0 / pi = 0.51) by 3.6e-6; the hit's bisection leaves 2^-40 step, the rest is
    float64 rounding. Tolerance 1e-5. A pixel whose ray misses the sphere by a margin sees the medium and the
    background, to rounding."""
    vol, tf = _box()
    cam = Camera(eye=(0, -5, 0), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=1.4)
    lights = (Lt.DirectionalLight((0, 0, -1), E0),) if lit else ()
    scene = Scene(vol, tf, cam, lights=lights, background=tuple(BG))
    R, w = 0.5, 16
    march = isosurface_in_medium(R, material=S.Lambert(RHO), gradient_step=1e-3)
    img = volkit.render(scene, w, w, step=0.02, reconstruct=_exact_radius, march=march, threshold=0.0)
    o, _ = cam.rays(w, w)
    x, z = o[..., 0], o[..., 2]
    r2 = x * x + z * z
    y_h = -np.sqrt(np.maximum(R * R - r2, 0.0))
    d = 1.0 + y_h
    if lit:
        L_s = RHO / np.pi * E0 * np.maximum(z / R, 0.0) * np.exp(-SIGMA * (1.0 - z))
    else:
        L_s = RHO / np.pi * HEADLIGHT_IRRADIANCE * (-y_h / R)
    expected = LE * (1 - np.exp(-SIGMA * d))[..., None] + (np.exp(-SIGMA * d) * L_s)[..., None]
    hit, miss = r2 < (R - 0.05) ** 2, r2 > (R + 0.05) ** 2
    assert hit.sum() > 60 and miss.sum() > 60
    assert np.abs(img.radiance[hit] - expected[hit]).max() <= 1e-5
    assert np.all(img.transmittance[hit] == 0.0)  # opaque
    np.testing.assert_allclose(img.depth[hit], 4.0 + d[hit], rtol=0, atol=1e-12)
    np.testing.assert_allclose(img.radiance[miss], np.broadcast_to(LE * (1 - np.exp(-2 * SIGMA)) + np.exp(-2 * SIGMA) * BG,
                                                                  (miss.sum(), 3)), rtol=0, atol=1e-12)
    np.testing.assert_allclose(img.transmittance[miss], np.exp(-2 * SIGMA), rtol=1e-12)


def test_the_isosurface_shadows_itself():
    """Two spheres of radius R = 0.3, one above the other (the field min(|p - c1|, |p - c2|), reconstructed exactly),
    under the light along -z: every point of the lower sphere that faces the light lies in the upper sphere's shadow
    (its shadow ray crosses the level: V = 0), so it reflects the ambient light only, L_s = RHO A; the upper sphere is
    lit as in the test above. Pixels whose shadow ray cuts the upper sphere along a chord of at least 0.33 (well over
    the step 0.02 at which the visibility is sampled) are compared; tolerance as above."""
    vol, tf = _box()
    c1, c2, R, A = np.array([0, 0, -0.45]), np.array([0, 0, 0.45]), 0.3, 0.1

    def two_spheres(volume, points):
        return np.minimum(np.linalg.norm(points - c1, axis=-1), np.linalg.norm(points - c2, axis=-1))

    cam = Camera(eye=(0, -5, 0), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=1.6)
    scene = Scene(vol, tf, cam, lights=(Lt.DirectionalLight((0, 0, -1), E0), Lt.AmbientLight(A)), background=tuple(BG))
    w = 24
    img = volkit.render(scene, w, w, step=0.02, reconstruct=two_spheres, threshold=0.0,
                        march=isosurface_in_medium(R, material=S.Lambert(RHO), gradient_step=1e-3))
    o, _ = cam.rays(w, w)
    x, z = o[..., 0], o[..., 2]
    lower = x * x + (z - c1[2]) ** 2 < (R - 0.05) ** 2
    upper = x * x + (z - c2[2]) ** 2 < (R - 0.05) ** 2
    y_h = -np.sqrt(np.maximum(R * R - x * x - np.where(lower, z - c1[2], z - c2[2]) ** 2, 0.0))
    # facing away from the light (below the equator), or the vertical shadow ray's chord through the upper sphere
    shadowed = lower & ((z < c1[2]) | (x * x + y_h * y_h < (R - 0.05) ** 2))
    d = 1.0 + y_h
    L_s = RHO * A + np.where(upper, RHO / np.pi * E0 * np.maximum((z - c2[2]) / R, 0.0) * np.exp(-SIGMA * (1.0 - z)), 0.0)
    expected = LE * (1 - np.exp(-SIGMA * d))[..., None] + (np.exp(-SIGMA * d) * L_s)[..., None]
    assert shadowed.sum() >= 10 and upper.sum() >= 10
    for sel in (shadowed, upper):
        assert np.abs(img.radiance[sel] - expected[sel]).max() <= 1e-5


def test_the_isosurface_shadows_the_lit_medium():
    """The exact sphere |p| = R in a homogeneous medium that scatters (albedo A, isotropic, no emission) under the
    light along -z. A camera ray along +y at height z0 below the sphere misses it; its sample at (x, y, z0) scatters
    S = E0 / (4 pi) e^{-sigma (1 - z0)} unless its shadow ray crosses the sphere (x^2 + y^2 < R^2: S = 0), so
    L = A S0 [(1 - e^{-2 sigma}) - (e^{-sigma (y1 + 1)} - e^{-sigma (y2 + 1)})] with y1, y2 = -+sqrt(R^2 - x^2), the
    shadow's ends. Error budget: the midpoint rule is exact on the intervals where S is constant (a homogeneous
    medium); the two intervals holding a shadow's end take either value, at most sigma step A S0 each; the visibility
    is sampled at the step, which misses only chords through the sphere shorter than the step, within
    step^2 / (8 sqrt(R^2 - x^2)) (under 3e-4 here) of the shadow's ends, inside those same intervals."""
    vol, _ = _box()
    A, R, step = 0.8, 0.5, 0.02
    tf = TransferFunction.from_points([-1, 2], [SIGMA, SIGMA], [[0, 0, 0]] * 2, albedo=[[A] * 3] * 2)
    # two rows of eight pixels, at z0 = -0.875 and -0.625, x from -1 to 1
    cam = Camera(eye=(0, -5, -0.75), target=(0, 0, -0.75), up=(0, 0, 1), projection="orthographic", ortho_height=0.5)
    scene = Scene(vol, tf, cam, lights=(Lt.DirectionalLight((0, 0, -1), E0),))
    img = volkit.render(scene, 8, 2, step=step, reconstruct=_exact_radius, threshold=0.0,
                        march=isosurface_in_medium(R, material=S.Lambert(RHO)))
    o, _ = cam.rays(8, 2)
    x, z = o[..., 0], o[..., 2]
    S0 = A * E0 / (4 * np.pi) * np.exp(-SIGMA * (1.0 - z))
    half = np.sqrt(np.maximum(R * R - x * x, 0.0))
    shadow = np.where(np.abs(x) < R, np.exp(-SIGMA * (1 - half)) - np.exp(-SIGMA * (1 + half)), 0.0)
    expected = S0 * ((1 - np.exp(-2 * SIGMA)) - shadow)
    below = (z < -R - 0.05) & ((np.abs(x) < R - 0.05) | (np.abs(x) > R + 0.05))
    assert below.sum() >= 12 and (below & (np.abs(x) < R)).sum() >= 4
    tol = 2 * SIGMA * step * S0 + 1e-12
    err = np.abs(img.radiance - expected[..., None]).max(axis=-1)
    assert np.all(err[below] <= tol[below]), (err[below].max(), tol[below].min())
    shadowed = below & (np.abs(x) < R)
    assert np.all(S0[shadowed] * shadow[shadowed] > 3 * tol[shadowed])  # the shadow is well above the tolerance


def test_the_isosurface_shadows_the_scenes_surfaces():
    """A floor z = -0.9 (Lambert RHO) under the sphere |p| = 0.3 (the linear-interpolated |p| of a 21^3 grid on the
    GPU's side too) in an absorbing medium, the light travelling along l = (0.6, 0, -0.8), seen from above: a floor
    point p is in the sphere's shadow where the line p - s l (s > 0) passes within 0.3 of the centre, and then
    reflects nothing (no ambient light); elsewhere RHO / pi E0 0.8 e^{-sigma s_out} with s_out its shadow ray's
    chord to the box's top or side, all seen through e^{-1.9 sigma} of medium. Floor points within 0.05 of the
    shadow's edge (in the distance of their line from the centre) are left out: the sphere's sampled surface is off
    by at most 3 h^2 / (8 (R - h)) = 0.016 (tests/test_iso.py) and the visibility misses only chords shorter than
    the step there. Elsewhere the closed form holds to float64 rounding. (The GPU's twin, surfaces.glsl with
    VOLKIT_ISO_OCCLUDES, is held to the CPU by the parity test below, whose floor lies under the blobs.)"""
    n = 21
    g = np.linspace(-1, 1, n)
    X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
    vol = Volume(np.sqrt(X**2 + Y**2 + Z**2), spacing=2 / (n - 1), origin=(-1, -1, -1))
    tf = TransferFunction.from_points([0, 2], [SIGMA, SIGMA], [[0, 0, 0]] * 2)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.9)
    l = np.array([0.6, 0.0, -0.8])
    floor = S.Plane((0, 0, -0.9), (0, 0, 1), S.Lambert(RHO))
    scene = Scene(vol, tf, cam, lights=(Lt.DirectionalLight(tuple(l), E0),), surfaces=(floor,))
    w = 16
    img = volkit.render(scene, w, w, step=0.02, threshold=0.0, march=isosurface_in_medium(0.3))
    o, _ = cam.rays(w, w)
    p = o.copy()
    p[..., 2] = -0.9
    miss = (o[..., 0] ** 2 + o[..., 1] ** 2) > 0.35 ** 2  # the camera ray passes the sphere and meets the floor
    closest = np.linalg.norm(np.cross(-p, l), axis=-1)  # distance of the line p - s l from the centre
    in_shadow, lit = closest < 0.25, closest > 0.35
    s_out = np.minimum(1.9 / 0.8, (p[..., 0] + 1) / 0.6)
    expected = np.exp(-1.9 * SIGMA) * np.where(in_shadow, 0.0, RHO / np.pi * E0 * 0.8 * np.exp(-SIGMA * s_out))
    assert (miss & in_shadow).sum() >= 6 and (miss & lit).sum() >= 50
    for sel in (miss & in_shadow, miss & lit):
        np.testing.assert_allclose(img.radiance[sel], np.repeat(expected[sel][:, None], 3, axis=1), rtol=0, atol=1e-12)


@pytest.fixture(scope="module")
def plane_renders(request):
    """The plane z = Z0 of the linear field v = z, seen from above (orthographic, rays along -z from z = 5), under a
    slanted directional light, on the CPU and the GPU, and under the headlight (no lights) on both."""
    vol, tf = _box()
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.6)
    march = isosurface_in_medium(-0.25, material=S.Lambert(RHO))
    out = {}
    for lights in ("sun", "headlight"):
        light = (Lt.DirectionalLight((0.6, 0.0, -0.8), E0),) if lights == "sun" else ()
        scene = Scene(vol, tf, cam, lights=light, background=tuple(BG))
        for backend in ("cpu", "gpu"):
            kw = dict(skip_empty=False) if backend == "gpu" else {}
            out[lights, backend] = volkit.render(scene, 12, 12, step=0.05, march=march, threshold=0.0, backend=backend,
                                                 **kw)
    return cam, out


@pytest.mark.gpu
@pytest.mark.parametrize("backend", ["cpu", "gpu"])
@pytest.mark.parametrize("lights", ["sun", "headlight"])
def test_a_plane_in_a_homogeneous_box_matches_its_closed_form_on_both_engines(gpu_context, plane_renders, lights,
                                                                               backend):
    """Trilinear interpolation reproduces v = z exactly and its central differences give the normal (0, 0, 1)
    exactly, so the hit and the shading are exact: d = 1 - Z0 of medium, the sun's to_light (-0.6, 0, 0.8) at
    cos = 0.8, its shadow ray leaving the box through the top (after (1 - Z0) / 0.8) or the side x = -1 (after
    (x + 1) / 0.6), whichever comes first; the headlight: cos = 1, E = pi. The CPU agrees to float64 rounding
    (1e-12); the GPU in float32: about 25 composite steps and 30 shadow steps each rounded to ~1e-7 relative, and
    llvmpipe's exp to ~1e-6 relative, so 2e-5 on radiances below 0.6."""
    cam, renders = plane_renders
    img = renders[lights, backend]
    Z0 = -0.25
    o, _ = cam.rays(12, 12)
    x = o[..., 0]
    d = 1.0 - Z0
    if lights == "sun":
        t_shadow = np.minimum((1.0 - Z0) / 0.8, (x + 1.0) / 0.6)
        L_s = RHO / np.pi * E0 * 0.8 * np.exp(-SIGMA * t_shadow)
    else:
        L_s = np.full(x.shape, RHO)
    expected = LE * (1 - np.exp(-SIGMA * d)) + (np.exp(-SIGMA * d) * L_s)[..., None]
    tol = 1e-12 if backend == "cpu" else 2e-5
    np.testing.assert_allclose(img.radiance, expected, rtol=0, atol=tol)
    assert np.all(img.transmittance == 0.0)


def _lit_scene(lights=None, surfaces=()):
    vol = gaussian_blobs(shape=(20, 20, 20), centers=[[-0.3, 0, 0], [0.35, 0.2, 0.1]], sigmas=[0.25, 0.2])
    tf = TransferFunction.from_points([0, 0.05, 0.4, 1], [0, 0.5, 1.5, 1.5],
                                      [[0, 0, 0], [0.02, 0.01, 0], [0.1, 0.05, 0], [0.1, 0.05, 0]],
                                      albedo=[[0.9, 0.8, 0.7]] * 4)
    if lights is None:
        lights = (Lt.PointLight((1.5, -1.5, 2.0), (30, 25, 20)), Lt.AmbientLight(0.05))
    return Scene(vol, tf, Camera.orbit(distance=3, azimuth=25, elevation=15, fov=35), background=(0.05, 0.05, 0.1),
                 lights=lights, surfaces=surfaces)


def test_where_rays_miss_the_surface_the_render_is_the_front_to_back_render():
    """An independent path for the medium: in an emitting, absorbing medium (no albedo: nothing for the isosurface
    to shadow) a ray that meets no crossing of the level marches the same samples of the same field as
    march='front_to_back', to rounding; a ray that meets one is opaque. In the lit scene the trace of a hit pixel is
    the pixel."""
    lit = _lit_scene(lights=(Lt.PointLight((1.5, -1.5, 2.0), (30, 25, 20)),))
    x = np.linspace(0, 1, 32)
    unlit_tf = TransferFunction.from_points(x, lit.transfer.table(32)[:, 0], lit.transfer.table(32)[:, 1:] + 0.05)
    scene = Scene(lit.volume, unlit_tf, lit.camera, background=lit.background, lights=lit.lights)
    assert not scene.lit
    march = isosurface_in_medium(0.3)
    img = volkit.render(scene, 12, 12, march=march, seed=2)
    ref = volkit.render(scene, 12, 12, march="front_to_back", seed=2)
    hit = img.transmittance == 0
    assert 10 < hit.sum() < 100
    np.testing.assert_allclose(img.radiance[~hit], ref.radiance[~hit], rtol=1e-12, atol=1e-15)
    assert np.all(ref.transmittance[hit] > 0)  # the surface, not the medium, made them opaque
    y, x = np.argwhere(hit)[0]
    pixel = volkit.render(lit, 12, 12, march=march, seed=2).radiance[y, x]
    rec = volkit.trace_pixel(lit, int(x), int(y), 12, 12, seed=2, march=march)
    np.testing.assert_allclose(rec.L, pixel, rtol=1e-12)
    assert rec.radiance[-1] == pytest.approx(rec.L, rel=1e-12)


def test_bad_choices_are_refused():
    with pytest.raises(VolkitError, match="material"):
        isosurface_in_medium(0.5, material="shiny")
    with pytest.raises(VolkitError, match="level"):
        isosurface_in_medium(float("nan"))
    scene = _lit_scene(lights=())
    with pytest.raises(VolkitError, match="preintegrated"):
        volkit.render(scene, 4, 4, march=isosurface_in_medium(0.5), classify="preintegrated")


@pytest.mark.gpu
def test_the_gpu_twin_matches_the_cpu_in_a_lit_scene_with_surfaces(gpu_context):
    """A lit medium (point, spot and ambient light), a Blinn-Phong isosurface, a sphere between the point light and
    the blobs (it shadows the isosurface: V, changing hit pixels by 0.1) and a floor that the blobs shadow (45
    pixels by up to 0.1: surfaces.glsl's VOLKIT_ISO_OCCLUDES), jittered samples. Tolerances of
    tests/test_gpu_iso.py: a hit found by one engine and not the other needs a sample within float32 rounding of the
    level, allowed on 0.5% of the pixels; elsewhere the parity tolerances of tests/test_gpu_light.py, max 2e-3 and
    mean 1e-4 (float32 rounding summed over a ray, a shadow or visibility decision flipped at an edge)."""
    lights = (Lt.PointLight((1.5, -1.5, 2.0), (30, 25, 20)), Lt.SpotLight((0.3, -0.4, 2.5), (0, 0.1, -1), (20, 20, 20), 15, 30),
              Lt.AmbientLight(0.05))
    surfaces = (S.Sphere((0.75, -0.75, 1.0), 0.25, S.Lambert(0.7)), S.Plane((0, 0, -0.9), (0, 0, 1), S.Lambert(0.5)))
    scene = _lit_scene(lights, surfaces)
    march = isosurface_in_medium(0.3, material=S.BlinnPhong((0.6, 0.5, 0.4), 0.3, 20))
    kw = dict(march=march, seed=4, step=0.08, shadow_step=0.1)
    g = volkit.render(scene, 20, 20, backend="gpu", **kw)
    c = volkit.render(gpu.cpu_twin(scene), 20, 20, **kw)
    hg, hc = g.transmittance == 0, c.transmittance == 0
    assert hc.sum() > 40 and np.mean(hg != hc) <= 0.005
    assert_gpu_parity(g.radiance[hg == hc], c.radiance[hg == hc])
    assert c.radiance[hc].max() > 0.3  # the lights reach the surface
    with pytest.raises(VolkitError, match="nearest"):
        volkit.render(scene, 4, 4, backend="gpu", march=march, reconstruct="nearest")
