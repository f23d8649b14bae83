"""GPU surfaces (glsl/surfaces.glsl) and the spot and projective lights (glsl/lights.glsl) against the CPU twin.

Runs on llvmpipe in CI and fails (never skips) without an OpenGL context. Tolerances as in test_gpu_light.py: float32
rounding of each sample's contribution summed over a ray (~1e-6 relative), plus at most threshold * max radiance where
the two renderers terminate a ray one sample apart, and a surface point's shadow ray or visibility decided the other
way where the float32 hit lands within rounding of an edge (a cone's, a frustum's, a silhouette's): a few such pixels
of radiance up to ~2 stay below 2e-3 in the mean only if they are rare, so the mean bound is 1e-4.
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, gpu
from volkit import light as Lt
from volkit import surface as S
from volkit.acquire import constant, gaussian_blobs
from volkit.gpu._meshes import BLOCK, MAX_TRIANGLES

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]
MAX_TOL, MEAN_TOL = 2e-3, 1e-4
RHO = 0.6


def _compare(scene, w=32, h=32, gpu_kw=None, **kw):
    img = volkit.render(scene, w, h, backend="gpu", **(gpu_kw or {}), **kw)
    ref = volkit.render(gpu.cpu_twin(scene), w, h, **kw)
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, (d.max(), d.mean())
    return img, ref


def _smoke_over_a_floor(albedo=True):
    vol = gaussian_blobs(shape=(20, 20, 20), centers=[[-0.3, 0, 0], [0.35, 0.2, 0.1]], sigmas=[0.25, 0.2])
    kw = dict(albedo=[[0.9, 0.8, 0.7]] * 3) if albedo else {}
    tf = TransferFunction.from_points([0, 0.05, 1], [0, 0, 8], [[0, 0, 0], [0.02, 0.01, 0], [0.1, 0.05, 0.0]], **kw)
    texture = np.random.default_rng(1).random((6, 8, 3))
    lights = (Lt.SpotLight((0.5, -0.5, 2.5), (-0.2, 0.2, -1), (40, 35, 30), 15, 30),
              Lt.ProjectiveLight((-1.5, 1.0, 2.0), (0, 0, -0.5), texture, up=(0, 0, 1), fov=50, intensity=10),
              Lt.DirectionalLight((0.3, 0.2, -1), 0.5), Lt.AmbientLight(0.05))
    surfaces = (S.Plane((0, 0, -1.05), (0, 0, 1), S.Lambert((0.7, 0.6, 0.5))),
                S.Sphere((0.6, -0.5, -0.5), 0.35, S.BlinnPhong((0.5, 0.3, 0.3), 0.3, 20)))
    return Scene(vol, tf, Camera.orbit(distance=4, azimuth=25, elevation=25), background=(0.05, 0.05, 0.1),
                 lights=lights, surfaces=surfaces)


@pytest.mark.parametrize("kw", [dict(), dict(threshold=0.0, seed=3, shadow_step=0.08)])
def test_lit_smoke_over_a_floor_and_a_sphere_with_spot_projective_and_directional_lights(kw):
    img, ref = _compare(_smoke_over_a_floor(), **kw)
    assert ref.radiance.max() > 0.5  # the lights reach the surfaces


def test_surfaces_behind_a_medium_that_only_absorbs():
    # VOLKIT_SURFACES without VOLKIT_LIGHTS: the medium has no albedo, the surfaces are lit through it
    scene = _smoke_over_a_floor(albedo=False)
    assert not scene.lit
    _compare(scene, march="front_to_back", gpu_kw=dict(skip_empty=False))


def test_an_isosurface_seen_above_a_floor():
    # the ray-cast isosurface's miss branch composites what lies behind it: the floor
    scene = _smoke_over_a_floor(albedo=False)
    _compare(scene, march=volkit.iso.raycast_isosurface(0.5))


def test_the_gpu_spot_cone_and_projected_texels_match_their_closed_forms():
    # the closed forms of test_surfaces.py, on the GPU: float32 rounding only (relative ~1e-6)
    vol, tf = constant(shape=(5, 5, 5)), TransferFunction.from_points([0, 2], [0, 0], [[0, 0, 0]] * 2)
    floor = (S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=6.0)
    x = (2 * (np.arange(18) + 0.5) / 18 - 1) * 3
    X, Y = np.meshgrid(x, -x)
    tex = np.arange(16, dtype=float).reshape(4, 4) / 15 + 0.1
    proj = Lt.ProjectiveLight((0, 0, 2), (0, 0, 0), tex, up=(0, 1, 0), fov=90.0, intensity=2.0)
    same = dict(backend="gpu", march="front_to_back", skip_empty=False)  # one program for both renders
    img = volkit.render(Scene(vol, tf, cam, lights=(proj,), surfaces=floor), 18, 18, **same)
    at = np.ix_(4 + 3 * np.arange(4), 4 + 3 * np.arange(4))
    d2 = X[at] ** 2 + Y[at] ** 2 + 4.0
    np.testing.assert_allclose(img.radiance[..., 0][at], RHO / np.pi * 2.0 * tex * 2.0 / np.sqrt(d2) / d2, rtol=1e-5)
    spot = Lt.SpotLight((0, 0, 1), (0, 0, -1), 3.0, 20.0, 35.0)
    img = volkit.render(Scene(vol, tf, cam, lights=(spot,), surfaces=floor), 18, 18, **same)
    d2 = X * X + Y * Y + 1.0
    ca = 1.0 / np.sqrt(d2)
    t = np.clip((ca - np.cos(np.radians(35))) / (np.cos(np.radians(20)) - np.cos(np.radians(35))), 0, 1)
    np.testing.assert_allclose(img.radiance[..., 0], RHO / np.pi * 3.0 * t * t * (3 - 2 * t) * ca / d2, rtol=1e-5,
                               atol=1e-7)


def _icosphere(center, radius, material, subdivisions=1):
    """The icosahedron's 20 faces split in 4 per subdivision and pushed onto the sphere (80 triangles for one)."""
    p = (1 + 5**0.5) / 2
    v = [[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0], [0, -1, p], [0, 1, p], [0, -1, -p], [0, 1, -p],
         [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]]
    f = [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6],
         [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
         [8, 6, 7], [9, 8, 1]]
    v = [np.asarray(x, float) / np.linalg.norm(x) for x in v]
    mid = {}

    def middle(a, b):
        if (min(a, b), max(a, b)) not in mid:
            m = v[a] + v[b]
            v.append(m / np.linalg.norm(m))
            mid[min(a, b), max(a, b)] = len(v) - 1
        return mid[min(a, b), max(a, b)]

    for _ in range(subdivisions):  # a face's four children stay together: consecutive triangles are neighbours
        faces = []
        for a, b, c in f:
            ab, bc, ca = middle(a, b), middle(b, c), middle(c, a)
            faces += [[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]
        f = faces
    return S.Mesh(np.asarray(center) + radius * np.asarray(v), f, material)


def test_a_triangle_mesh_behind_fog_under_a_light_matches_the_cpu_mesh():
    # An 80-triangle icosphere (off the volume's centre, so no pixel ray runs along a mesh edge by symmetry) in lit
    # smoke, over a floor, under a directional light: the GPU's Moller-Trumbore in float32 against the
    # CPU's in float64. The hit parameters differ by float32 rounding (~1e-7 relative), which moves the shading and
    # the chord's end by as little; a silhouette or edge pixel decided the other way would need a ray within that
    # distance of an edge, none of the 1024 here (the bounds of _compare hold with one such pixel excluded only
    # if it is dim, so they are not loosened for it).
    base = _smoke_over_a_floor()
    ball = _icosphere((0.13, -0.21, -0.37), 0.42, S.BlinnPhong((0.3, 0.5, 0.6), 0.3, 16))
    assert len(ball.faces) == 80
    scene = Scene(base.volume, base.transfer, base.camera, background=base.background,
                  lights=base.lights[2:], surfaces=(base.surfaces[0], ball))
    img, ref = _compare(scene)
    origins, dirs = scene.camera.rays(32, 32)
    t, index, _ = S.first_hit(scene.surfaces, origins.reshape(-1, 3), dirs.reshape(-1, 3))
    assert (index == 1).sum() > 40  # the ball covers many pixels
    assert img.radiance.reshape(-1, 3)[index == 1].max() > 0.1  # and is lit
    # the ball shadows the smoke and the floor on the GPU as on the CPU: without it the image differs
    bare = volkit.render(Scene(scene.volume, scene.transfer, scene.camera, background=scene.background,
                               lights=scene.lights, surfaces=scene.surfaces[:1]), 32, 32, backend="gpu")
    assert np.abs(bare.radiance - img.radiance).reshape(-1, 3)[index != 1].max() > 1e-2


def test_a_mesh_in_many_blocks_matches_the_cpu_which_tests_every_triangle():
    # 320 triangles in blocks of 32 (gpu._meshes.BLOCK): a block is skipped when the ray misses its box or enters it
    # beyond the nearest hit so far; the CPU tests every triangle, so a wrongly skipped block shows as a pixel of
    # the floor (or the background) where the CPU sees the mesh: the parity bounds of _compare hold only without.
    base = _smoke_over_a_floor(albedo=False)
    mesh = _icosphere((0.07, -0.11, -0.3), 0.6, S.BlinnPhong((0.3, 0.5, 0.8), 0.3, 32), subdivisions=2)
    assert len(mesh.faces) == 10 * BLOCK
    scene = Scene(base.volume, base.transfer, base.camera, background=base.background, lights=base.lights[2:],
                  surfaces=(mesh, base.surfaces[0]))
    img, ref = _compare(scene, 24, 24)
    origins, dirs = scene.camera.rays(24, 24)
    _, index, _ = S.first_hit(scene.surfaces, origins.reshape(-1, 3), dirs.reshape(-1, 3))
    assert (index == 0).sum() > 40 and (index == 1).sum() > 40  # the mesh and the floor both in view


def test_what_the_gpu_cannot_do_with_surfaces_is_refused():
    scene = _smoke_over_a_floor(albedo=False)
    # brute force: a mesh beyond the triangle cap is refused, naming the cap and the fixes
    n = MAX_TRIANGLES + 1
    big = S.Mesh(np.random.default_rng(0).random((n + 2, 3)), np.stack([np.arange(n), np.arange(n) + 1,
                                                                          np.arange(n) + 2], axis=1))
    with pytest.raises(VolkitError, match=f"at most {n - 1} triangles in a scene; this one has {n}: decimate"):
        volkit.render(Scene(scene.volume, scene.transfer, scene.camera, surfaces=(big,)), 4, 4, backend="gpu")
    with pytest.raises(VolkitError, match="does not see surfaces on the GPU"):
        volkit.render(scene, 4, 4, backend="gpu", march="mip")
    two = scene.lights + (Lt.ProjectiveLight((1, 1, 2), texture=np.ones((2, 2))),)
    with pytest.raises(VolkitError, match="one projective light"):
        volkit.render(Scene(scene.volume, scene.transfer, scene.camera, lights=two, surfaces=scene.surfaces), 4, 4,
                      backend="gpu")


def test_surface_shadow_rays_beyond_llvmpipes_loop_cap_are_refused_not_wrong():
    # Every surface point marches a shadow ray per light: with 2 lights and a 2e-5 shadow step through the
    # volume's diagonal (3.5) that is ~86000 unrolled iterations, past llvmpipe's silent 65535 per pixel. Refused
    # there; other drivers have no such cap and must render it.
    scene = _smoke_over_a_floor(albedo=False)
    scene = Scene(scene.volume, scene.transfer, scene.camera, lights=scene.lights[:1] + scene.lights[2:3],
                  surfaces=scene.surfaces)
    if "llvmpipe" in gpu.default_renderer().ctx.info.get("GL_RENDERER", ""):
        with pytest.raises(VolkitError, match="surfaces' shadow rays need up to"):
            volkit.render(scene, 4, 4, backend="gpu", shadow_step=2e-5)
    else:
        _compare(scene, 4, 4, shadow_step=2e-5)
