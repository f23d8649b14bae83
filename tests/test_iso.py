"""Isosurfaces: marching-cubes meshes, ray-cast isosurfaces and their agreement (indirect volume rendering)."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume, VolkitError
from volkit import iso
from volkit.acquire.procedural import grid

R0 = 0.6  # sphere radius


@pytest.fixture(scope="module")
def sphere():
    pts, spacing, origin = grid((33, 33, 33))
    return Volume(np.linalg.norm(pts, axis=-1), spacing=spacing, origin=origin)


def _scene(vol):
    cam = Camera(eye=(0.3, -3.0, 0.8), target=(0, 0, 0), up=(0, 0, 1), fov=30)
    return Scene(vol, TransferFunction.preset("ramp", domain=(0, 2)), cam)


def test_marching_cubes_vertices_lie_on_the_sphere(sphere):
    # Vertices are linear interpolants of f = |p| along cell edges; the error of
    # linear interpolation of |p| over an edge of length h is at most h^2 / (8 R0)
    # (|f''| <= 1 / |p| across the edge direction), so |  |v| - R0 | <= h^2 / (8 (R0 - h)).
    mesh = iso.extract_isosurface(sphere, R0)
    h = sphere.spacing[0]
    r = np.linalg.norm(mesh.vertices, axis=1)
    assert len(mesh.faces) > 500
    assert np.abs(r - R0).max() <= h * h / (8 * (R0 - h)) + 1e-12


def test_raycast_hits_match_ray_sphere_intersection(sphere):
    # Exact hit: |o + t d| = R0. The ray caster solves trilinear(f) = R0; trilinear
    # reproduces f to within 3 h^2 / (8 (R0 - h)) (sum of the three axis terms),
    # and an error e in value moves the hit by e / |grad f . d| = e / cos.
    scene = _scene(sphere)
    w = h_ = 24
    img = volkit.render(scene, w, h_, march=iso.raycast_isosurface(R0), step=0.02)
    o, d = scene.camera.rays(w, h_)
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    b = np.sum(o * d, axis=1)
    disc = b * b - (np.sum(o * o, axis=1) - R0 * R0)
    exact_hit = disc > 0
    t_exact = -b - np.sqrt(np.maximum(disc, 0))
    cos = np.abs(np.sum((o + t_exact[:, None] * d) / R0 * d, axis=1))
    central = exact_hit & (cos > 0.5)
    depth = img.depth.reshape(-1)
    hs = sphere.spacing[0]
    bound = 3 * hs * hs / (8 * (R0 - hs)) / cos[central]
    assert np.all(img.transmittance.reshape(-1)[central] == 0)
    assert np.all(np.abs(depth[central] - t_exact[central]) <= bound + 1e-9)
    # pixels whose ray passes clearly outside the sphere see the background
    far = disc < -0.05
    np.testing.assert_array_equal(img.transmittance.reshape(-1)[far], 1.0)


def test_rasterized_mesh_and_ray_cast_see_the_same_surface(sphere):
    # Forward mapping (pyrender) against backward mapping (ray casting): both
    # approximate the same sphere. Their depths may differ by
    #  * the ray caster's bound (3 h^2 / (8 (R0 - h)) / cos, see above),
    #  * the mesh's: vertex error h^2 / (8 (R0 - h)) plus the sag of a flat
    #    triangle of edge ~h under the sphere, h^2 / (8 R0), also over cos,
    #  * pyrender's 4x multisampling: the resolved depth is that of one sample,
    #    which the standard pattern places up to 3/8 pixel from the centre; we
    #    allow half a pixel times the depth's change per pixel (from the ray-cast image),
    #  * float32 z-buffer rounding, ~1e-6 relative at these depths.
    scene = _scene(sphere)
    w = h_ = 32
    mesh = iso.extract_isosurface(sphere, R0)
    rgb, t_mesh = iso.render_mesh(mesh, scene.camera, w, h_)
    img = volkit.render(scene, w, h_, march=iso.raycast_isosurface(R0), step=0.02)
    hit = img.transmittance == 0
    # interior pixels: the pixel and its 8 neighbours hit in both renders
    both = np.isfinite(t_mesh) & hit
    interior = both.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            interior[1:-1, 1:-1] &= both[1 + dy:h_ - 1 + dy, 1 + dx:w - 1 + dx]
    interior[[0, -1], :] = interior[:, [0, -1]] = False
    assert interior.sum() > 0.15 * w * h_
    depth = np.where(hit, img.depth, np.nan)
    gy, gx = np.gradient(depth)
    o, d = scene.camera.rays(w, h_)
    p = o + img.depth[..., None] * d
    cos = np.abs(np.sum(p / np.linalg.norm(p, axis=-1, keepdims=True) * d, axis=-1))
    hs = sphere.spacing[0]
    bound = (3 * hs * hs / (8 * (R0 - hs)) + hs * hs / (8 * (R0 - hs)) + hs * hs / (8 * R0)) / cos \
        + 0.5 * (np.abs(gx) + np.abs(gy)) + 1e-5
    diff = np.abs(t_mesh - img.depth)
    assert np.all(diff[interior] <= bound[interior]), (diff - bound)[interior].max()
    # coverage agrees except along the silhouette
    assert np.mean(np.isfinite(t_mesh) == hit) > 0.9
    assert rgb.shape == (h_, w, 3)


def test_isovalue_outside_the_range_is_an_error(sphere):
    with pytest.raises(VolkitError, match="outside the data range"):
        iso.extract_isosurface(sphere, 5.0)


def test_thin_skull_has_no_closed_bone_isosurface_at_lesson_resolution():
    """Lesson 09's CT figure (quick mode: a 40^3 Shepp-Logan head, 0.51 cm voxels). The skull is a shell
    0.2-0.46 cm thick from -1000 to +1000 HU; a voxel that holds a share s of it averages to -1000 + 2000 s, which
    passes +500 HU only where s > 3/4. So the +500 HU surface of the sampled head has holes that no step finds
    (here a step of 1/20 voxel), while the air-to-bone surface at -500 HU is hit on every ray that passes well
    inside the skull's outer ellipsoid (closed form) and on none that passes well outside."""
    from volkit.acquire.ct import shepp_logan

    head = shepp_logan(shape=(40, 40, 40), units="hu", supersample=2)
    cam = Camera.orbit(target=head.center, distance=48.0, azimuth=-60, elevation=25, fov=30)
    scene = Scene(head, TransferFunction.preset("ct_bone", domain=(-1000, 1000)), cam)
    w = 20
    o, d = cam.rays(w, w)
    axes = 10.0 * np.array([0.69, 0.92, 0.81])  # the skull's outer semi-axes in cm, centred at the origin
    p, q = o.reshape(-1, 3) / axes, d.reshape(-1, 3) / axes
    t_min = -np.sum(p * q, axis=1) / np.sum(q * q, axis=1)
    closest = np.sum((p + t_min[:, None] * q) ** 2, axis=1)  # (normalised radius)^2 at the ray's closest approach
    inside, outside = closest < 0.8, closest > 1.2  # margins of 10 % of the radius: 0.7-0.9 cm, over a voxel
    skin = volkit.render(scene, w, w, march=iso.raycast_isosurface(-500.0)).transmittance.reshape(-1) == 0
    assert inside.sum() > 50 and skin[inside].all() and not skin[outside].any()
    bone = volkit.render(scene, w, w, step=head.spacing[0] / 20, march=iso.raycast_isosurface(500.0))
    found = (bone.transmittance.reshape(-1) == 0)[inside]
    assert found.mean() < 0.9, found.mean()


def test_gpu_renders_still_work_after_a_mesh_is_rasterized(sphere):
    # pyrender's EGL platform calls eglTerminate on deleting its renderer; the
    # EGL display is one per process, so that tore down the GPU renderer's own
    # context: a render after render_mesh came back with NaN pixels or failed
    # to create textures (seen under xdist when one worker ran both). The same
    # render before and after rasterizing a mesh must give the same image, bit
    # for bit (the same program, inputs and driver).
    scene = _scene(sphere)
    before = volkit.render(scene, 16, 16, step=0.05, backend="gpu")
    iso.render_mesh(iso.extract_isosurface(sphere, R0), scene.camera, 16, 16)
    after = volkit.render(scene, 16, 16, step=0.05, backend="gpu")
    assert np.isfinite(after.radiance).all()
    np.testing.assert_array_equal(after.radiance, before.radiance)
    np.testing.assert_array_equal(after.transmittance, before.transmittance)
