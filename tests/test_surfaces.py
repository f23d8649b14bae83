"""Opaque surfaces inside the medium and the spot and projective lights (issue 12; slides 36, 38-40).

Closed forms on the CPU reference: a Lambert plane behind a homogeneous slab, a sphere's terminator and its shadow
on a floor, a spot light's cone on a plane, a projected texture's texels on known points. The scenes look straight
down with an orthographic camera, so each pixel's ray and its hit point are known exactly.
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError
from volkit import light as Lt
from volkit import surface as S
from volkit.acquire import constant

RHO = 0.6  # the Lambert albedo of the test surfaces


def _slab(sigma=1.5, albedo=None, bounds=((-1.0, -1.0, 0.2), (1.0, 1.0, 0.6))):
    """A homogeneous slab: sigma_t constant, no emission; albedo makes it scatter."""
    kw = {} if albedo is None else dict(albedo=[[albedo] * 3] * 2)
    return constant(shape=(5, 5, 5), bounds=bounds), TransferFunction.from_points([0, 2], [sigma, sigma], [[0, 0, 0]] * 2, **kw)


def _empty():
    """A medium that is not there (sigma_t = 0): the surfaces alone."""
    return _slab(sigma=0.0)


def _top_camera(height=2.0, at=(0.0, 0.0)):
    return Camera(eye=(at[0], at[1], 5.0), target=(at[0], at[1], 0.0), up=(0, 1, 0), projection="orthographic",
                  ortho_height=height)


def _pixel_points(w, h, height=2.0):
    """World (x, y) of the pixel centres of _top_camera(height) (row 0 at the top, +y)."""
    x = (2 * (np.arange(w) + 0.5) / w - 1) * height / 2 * (w / h)
    y = (1 - 2 * (np.arange(h) + 0.5) / h) * height / 2
    return np.meshgrid(x, y)


def test_lambert_plane_behind_an_absorbing_slab_is_the_closed_form():
    # L = T_view * rho / pi * E * cos(theta) * T_light; vertical view rays cross the slab's thickness h, the shadow ray
    # h / cos(theta) (it leaves through the top face: x + 0.6 tan(theta) < 1 for the pixels here). Homogeneous: the
    # march and the shadow rays are Beer's law in closed form, so only float64 rounding remains (a few ulps).
    vol, tf = _slab(sigma=1.5)
    th = np.radians(30.0)
    scene = Scene(vol, tf, _top_camera(1.0), lights=(Lt.DirectionalLight((np.sin(th), 0, -np.cos(th)), 2.0),),
                  surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),))
    img = volkit.render(scene, 8, 8)
    h, E = 0.4, 2.0
    want = np.exp(-1.5 * h) * RHO / np.pi * E * np.cos(th) * np.exp(-1.5 * h / np.cos(th))
    np.testing.assert_allclose(img.radiance, want, rtol=1e-13)
    np.testing.assert_allclose(img.transmittance, np.exp(-1.5 * h), rtol=1e-13)


def test_lambert_plane_behind_a_lit_slab_adds_the_slabs_in_scattering_within_the_midpoint_error():
    # The slab now scatters (albedo a, isotropic phase 1 / (4 pi)): at depth s below its top the volume radiance is
    # Lv(s) = a E / (4 pi) exp(-k s), k = sigma / cos(theta) (the shadow ray's closed form), and the view ray adds
    # L_in = int_0^h sigma exp(-sigma s) Lv(s) ds = a E / (4 pi) (1 - exp(-(sigma + k) h)) sigma / (sigma + k).
    # The midpoint rule holds Lv at each interval's middle: per interval it is low by k (k + 2 sigma) dt^2 / 24 of its
    # share to leading order (expand both in dt), so L_in is off by that fraction; the surface term stays exact.
    sigma, a, E = 1.5, 0.8, 2.0
    vol, tf = _slab(sigma=sigma, albedo=a)
    th = np.radians(30.0)
    scene = Scene(vol, tf, _top_camera(1.0), lights=(Lt.DirectionalLight((np.sin(th), 0, -np.cos(th)), E),),
                  surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),))
    step, h, c = 0.05, 0.4, np.cos(th)
    img = volkit.render(scene, 4, 4, step=step, threshold=0.0)
    k = sigma / c
    L_in = a * E / (4 * np.pi) * (1 - np.exp(-(sigma + k) * h)) * sigma / (sigma + k)
    L_surf = np.exp(-sigma * h) * RHO / np.pi * E * c * np.exp(-k * h)
    predicted = k * (k + 2 * sigma) * step**2 / 24  # relative error of L_in, leading order
    measured = (L_in + L_surf - img.radiance) / L_in
    # the next order is O(dt^4), a fraction ~ ((sigma + k) dt)^2 = 0.026 of the leading term here: 5 % covers it
    np.testing.assert_allclose(measured, predicted, rtol=0.05)
    assert predicted > 1e-4  # the check sees the discretisation, not just rounding


def _sphere_hits(w, h, center, radius, height):
    """Analytic hits of the vertical pixel rays on a sphere: mask, hit points, normals."""
    X, Y = _pixel_points(w, h, height)
    dx, dy = X - center[0], Y - center[1]
    r2 = dx * dx + dy * dy
    mask = r2 < radius**2
    z = center[2] + np.sqrt(np.maximum(radius**2 - r2, 0))
    n = np.stack([dx, dy, z - center[2]], axis=-1) / radius
    return mask, np.stack([X, Y, z], axis=-1), n


def test_a_spheres_terminator_lies_where_n_dot_l_is_zero():
    # Lambert: L = rho / pi * E * max(n . l, 0) at the analytic hit of each pixel's ray, 0 past the terminator (no
    # ambient light). Rounding only: the hit points agree to ~1e-15 in position.
    vol, tf = _empty()
    l = np.array([1.0, 0.3, 0.4]) / np.linalg.norm([1.0, 0.3, 0.4])  # towards the light
    c, r = (0.0, 0.0, -0.5), 0.7
    scene = Scene(vol, tf, _top_camera(2.0), lights=(Lt.DirectionalLight(-l, 1.5),),
                  surfaces=(S.Sphere(c, r, S.Lambert(RHO)),))
    img = volkit.render(scene, 24, 24)
    mask, _, n = _sphere_hits(24, 24, c, r, 2.0)
    nl = n @ l
    want = np.where(mask, RHO / np.pi * 1.5 * np.maximum(nl, 0), 0.0)
    np.testing.assert_allclose(img.radiance[..., 0], want, rtol=1e-9, atol=1e-12)
    dark, lit = mask & (nl < 0), mask & (nl > 0)
    assert dark.sum() > 50 and lit.sum() > 50  # both sides of the terminator are in the picture
    assert np.all(img.radiance[dark] == 0.0) and np.all(img.radiance[lit] > 0)


def test_a_sphere_shadows_the_floor_exactly_where_its_silhouette_falls():
    # V(x, light) = 0 for floor points whose ray towards the light passes within r of the centre; those keep only
    # the ambient term rho * L_a. Pixels within 1e-3 of the shadow's edge are left out (the test, not the renderer,
    # would have to decide them).
    vol, tf = _empty()
    l = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    c, r, La, E = np.array([0.1, 0.2, 0.5]), 0.3, 0.05, 1.0
    scene = Scene(vol, tf, _top_camera(2.0), lights=(Lt.DirectionalLight(-l, E), Lt.AmbientLight(La)),
                  surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)), S.Sphere(c, r, S.Lambert(RHO))))
    img = volkit.render(scene, 32, 32)
    X, Y = _pixel_points(32, 32, 2.0)
    sphere, _, _ = _sphere_hits(32, 32, c, r, 2.0)
    p = np.stack([X, Y, np.zeros_like(X)], axis=-1)
    v = c - p
    miss = np.linalg.norm(v - (v @ l)[..., None] * l, axis=-1) - r  # > 0: the light's ray misses the sphere
    floor = ~sphere & (np.abs(miss) > 1e-3)
    want = RHO * La + np.where(miss > 0, RHO / np.pi * E * l[2], 0.0)
    np.testing.assert_allclose(img.radiance[..., 1][floor], want[floor], rtol=1e-12)
    assert (floor & (miss < 0)).sum() > 10  # a shadow is in the picture


def _smooth(e0, e1, x):
    t = np.clip((x - e0) / (e1 - e0), 0, 1)
    return t * t * (3 - 2 * t)


def test_a_spot_lights_cone_edge_falls_where_the_closed_form_says():
    # A spot light at height H over a Lambert floor, pointing down: at radius r the floor sees cos(alpha) = H / d,
    # d^2 = H^2 + r^2, irradiance I s(cos alpha) / d^2 on a surface facing the light and cos(alpha) of it on the floor:
    # L = rho / pi * I s(cos alpha) cos(alpha) / d^2, with s the smoothstep from cos(outer) to cos(inner). So the cone
    # is dark beyond H tan(outer), unattenuated inside H tan(inner) and at half strength where cos alpha is midway.
    vol, tf = _empty()
    H, I, inner, outer = 1.0, 3.0, 20.0, 35.0
    scene = Scene(vol, tf, _top_camera(2.0), lights=(Lt.SpotLight((0, 0, H), (0, 0, -1), I, inner, outer),),
                  surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),))
    img = volkit.render(scene, 32, 32)
    X, Y = _pixel_points(32, 32, 2.0)
    r = np.hypot(X, Y)
    d2 = H * H + r * r
    ca = H / np.sqrt(d2)
    co, ci = np.cos(np.radians(outer)), np.cos(np.radians(inner))
    full = RHO / np.pi * I * ca / d2
    np.testing.assert_allclose(img.radiance[..., 2], full * _smooth(co, ci, ca), rtol=1e-12, atol=1e-15)
    L = img.radiance[..., 2]
    assert np.all(L[r > H * np.tan(np.radians(outer))] == 0.0)
    inside = r < H * np.tan(np.radians(inner))
    np.testing.assert_allclose(L[inside], full[inside], rtol=1e-12)
    # the half-strength ring: along the middle row the fraction L / full crosses 1/2 between the pixels that bracket
    # r_half = H tan(acos((cos inner + cos outer) / 2))
    r_half = H * np.tan(np.arccos((ci + co) / 2))
    row = 16
    frac = L[row] / full[row]
    xs = X[row]
    right = xs > 0
    xr, fr = xs[right], frac[right]
    k = np.flatnonzero((fr[:-1] >= 0.5) & (fr[1:] < 0.5))[0]
    assert np.hypot(xr[k], Y[row, 0]) <= r_half <= np.hypot(xr[k + 1], Y[row, 0])


def test_a_projected_texture_puts_each_texel_on_the_point_the_projection_maps_it_to():
    # A projector 2 above the floor looking straight down, fov 90 (tan = 1) and a 4 x 4 texture: texel (i, j) has its
    # centre at x = 2 ((2 j + 1) / 4 - 1), y = 2 (1 - (2 i + 1) / 4) on the floor, i.e. -1.5, -0.5, 0.5, 1.5. The
    # camera's 18 pixels over 6 units put pixel centres there (pixel 4 + 3 j), where bilinear filtering returns the
    # texel itself: L = rho / pi * I * texel * cos(alpha) / d^2. Beyond |x| or |y| = 2 the floor is dark.
    vol, tf = _empty()
    tex = np.arange(16, dtype=float).reshape(4, 4) / 15 + 0.1
    I = 2.0
    proj = Lt.ProjectiveLight((0, 0, 2), (0, 0, 0), tex, up=(0, 1, 0), fov=90.0, intensity=I)
    scene = Scene(vol, tf, _top_camera(6.0), lights=(proj,), surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),))
    img = volkit.render(scene, 18, 18)
    X, Y = _pixel_points(18, 18, 6.0)
    d2 = X * X + Y * Y + 4.0
    rows = cols = 4 + 3 * np.arange(4)
    at = np.ix_(rows, cols)
    np.testing.assert_allclose(X[at][0], [-1.5, -0.5, 0.5, 1.5])  # the geometry the comment states
    want = RHO / np.pi * I * tex * (2.0 / np.sqrt(d2[at])) / d2[at]
    np.testing.assert_allclose(img.radiance[..., 0][at], want, rtol=1e-12)
    outside = (np.abs(X) > 2) | (np.abs(Y) > 2)
    assert np.all(img.radiance[outside] == 0.0) and np.all(img.radiance[~outside] > 0)


def test_the_lights_incident_irradiance_is_the_inverse_square_law_with_their_intensity_profile():
    p = np.array([[0.3, -0.2, 0.0], [0.0, 0.0, -1.0], [2.0, 0.0, 1.0]])
    spot = Lt.SpotLight((0, 0, 1), (0, 0, -1), (2.0, 1.0, 0.5), 10.0, 40.0)
    w, d, E = spot.incident(p)
    v = spot.position - p
    np.testing.assert_allclose(d, np.linalg.norm(v, axis=1), rtol=1e-15)
    ca = -(w @ spot.direction)
    co, ci = np.cos(np.radians(40.0)), np.cos(np.radians(10.0))
    np.testing.assert_allclose(E, spot.intensity * (_smooth(co, ci, ca) / d**2)[:, None], rtol=1e-14)
    assert E[2].max() == 0.0  # the third point is behind the cone
    hard = Lt.SpotLight((0, 0, 1), (0, 0, -1), 1.0, 25.0, 25.0)  # equal angles: a hard edge, no division by zero
    assert np.all(np.isfinite(hard.incident(p)[2]))


def test_a_lit_medium_is_shadowed_by_a_surface_between_it_and_the_light():
    # Slide 38's V at the volume samples: under an opaque sphere, with the light straight above, the in-scattered
    # light of a sample is zero; beside it, the unoccluded closed form a * E / (4 pi) * T.
    vol, tf = _slab(sigma=1.0, albedo=0.5, bounds=((-1, -1, -1), (1, 1, 1)))
    scene = Scene(vol, tf, _top_camera(), lights=(Lt.DirectionalLight((0, 0, -1), 2.0),),
                  surfaces=(S.Sphere((0, 0, 0.5), 0.2),))
    lit = volkit.light.lit_field(lambda q: (np.ones(len(q)), np.ones(len(q)), np.zeros((len(q), 3))), tf, scene.lights,
                                 *vol.bounds, homogeneous=True, occluders=scene.surfaces)
    q = np.array([[0.0, 0.0, 0.0], [0.6, 0.0, 0.0]])
    _, _, Lv = lit(q, np.tile([0.0, 0.0, -1.0], (2, 1)))
    assert np.all(Lv[0] == 0.0)
    np.testing.assert_allclose(Lv[1], 0.5 * 2.0 / (4 * np.pi) * np.exp(-1.0), rtol=1e-13)


def test_a_mesh_renders_like_the_analytic_shape_it_tiles():
    # Two triangles tiling the square [-0.8, 0.8]^2 of the plane z = 0.1: inside it the Moller-Trumbore hits give the
    # analytic plane's image (another intersection method, the same shading); outside, the background.
    vol, tf = _slab(sigma=0.7)
    light = (Lt.DirectionalLight((0.2, 0.1, -1.0), 1.5), Lt.AmbientLight(0.1))
    mat = S.BlinnPhong(0.5, 0.3, 12.0)
    quad = S.Mesh([[-0.8, -0.8, 0.1], [0.8, -0.8, 0.1], [0.8, 0.8, 0.1], [-0.8, 0.8, 0.1]], [[0, 1, 2], [0, 2, 3]], mat)
    cam = Camera(eye=(0.3, -2.0, 3.0), target=(0, 0, 0.3), up=(0, 0, 1))
    a = volkit.render(Scene(vol, tf, cam, background=(0.2, 0.0, 0.0), lights=light, surfaces=(quad,)), 20, 20)
    b = volkit.render(Scene(vol, tf, cam, background=(0.2, 0.0, 0.0), lights=light,
                            surfaces=(S.Plane((0, 0, 0.1), (0, 0, 1), mat),)), 20, 20)
    origins, dirs = cam.rays(20, 20)
    t = (0.1 - origins[..., 2]) / dirs[..., 2]
    hit = origins + t[..., None] * dirs
    inside = np.all(np.abs(hit[..., :2]) < 0.79, axis=-1)
    outside = np.any(np.abs(hit[..., :2]) > 0.81, axis=-1) | (t < 0)
    assert inside.sum() > 50 and outside.sum() > 20
    np.testing.assert_allclose(a.radiance[inside], b.radiance[inside], rtol=1e-11)
    no_mesh = volkit.render(Scene(vol, tf, cam, background=(0.2, 0.0, 0.0), lights=light), 20, 20)
    np.testing.assert_allclose(a.radiance[outside], no_mesh.radiance[outside], rtol=1e-12)


def test_an_isosurface_mesh_covers_the_pixels_of_the_sphere_it_approximates():
    # The level set |x| = 0.5 of a distance field, meshed by marching cubes (volkit.iso), against the analytic sphere:
    # the hit masks agree except within a voxel (0.1) of the silhouette.
    g = np.linspace(-1, 1, 21)
    dist = np.sqrt(sum(a**2 for a in np.meshgrid(g, g, g, indexing="ij")))
    vol = volkit.Volume(dist, spacing=0.1, origin=(-1, -1, -1))
    mesh = S.isosurface_mesh(vol, 0.5)
    _, tf = _empty()
    scene = Scene(vol, tf, _top_camera(2.0), lights=(Lt.DirectionalLight((0, 0, -1), 1.0),), surfaces=(mesh,))
    img = volkit.render(scene, 16, 16)
    X, Y = _pixel_points(16, 16, 2.0)
    r = np.hypot(X, Y)
    lit = img.radiance[..., 0] > 0
    assert np.all(lit[r < 0.4]) and not np.any(lit[r > 0.6])


def test_trace_of_a_pixel_equals_its_rendered_value_with_surfaces():
    vol, tf = _slab(sigma=1.2, albedo=0.7)
    scene = Scene(vol, tf, Camera(eye=(0.5, -3, 2), target=(0, 0, 0.3), up=(0, 0, 1)),
                  lights=(Lt.SpotLight((0.3, 0.2, 1.5), (0, 0, -1), 4.0, 15, 40),),
                  surfaces=(S.Plane((0, 0, 0), (0, 0, 1), S.Lambert(RHO)),))
    img = volkit.render(scene, 12, 12, seed=2)
    for x, y in ((6, 6), (2, 9), (10, 1)):
        rec = volkit.trace_pixel(scene, x, y, 12, 12, seed=2)
        np.testing.assert_allclose(rec.L, img.radiance[y, x], rtol=1e-12, atol=1e-15)


def test_bad_surfaces_and_lights_are_refused_with_a_clear_message():
    vol, tf = _empty()
    with pytest.raises(VolkitError, match="Scene.surfaces must hold volkit.surface shapes"):
        Scene(vol, tf, _top_camera(), surfaces=("floor",))
    with pytest.raises(VolkitError, match="SpotLight angles"):
        Lt.SpotLight((0, 0, 1), inner_angle=40, outer_angle=30)
    with pytest.raises(VolkitError, match="ProjectiveLight texture"):
        Lt.ProjectiveLight((0, 0, 1), texture=np.ones((2, 2, 2)))
    with pytest.raises(VolkitError, match="Sphere radius"):
        S.Sphere((0, 0, 0), -1.0)
    with pytest.raises(VolkitError, match="Lambert albedo"):
        S.Lambert(1.5)
    with pytest.raises(VolkitError, match="Mesh faces index"):
        S.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3]])
    with pytest.raises(VolkitError, match="splats the medium alone"):
        volkit.splat.render(Scene(vol, tf, _top_camera(), surfaces=(S.Plane(),)), 4, 4)
    with pytest.raises(VolkitError, match="march_bricks marches the medium alone"):
        volkit.accel.march_bricks(Scene(vol, tf, _top_camera(), surfaces=(S.Plane(),)), (0, 0, 5), (0, 0, -1), 0.1)
    with pytest.raises(VolkitError, match="projects values and sees no surfaces"):
        volkit.render(Scene(vol, tf, _top_camera(), surfaces=(S.Plane(),)), 2, 2, march="mip")


def test_scene_files_carry_surfaces_and_refuse_bad_ones(tmp_path):
    head = """
[volume]
generator = "constant"
shape = [4, 4, 4]
[transfer]
values = [0.0, 2.0]
sigma_t = [0.5, 0.5]
emission = [[0, 0, 0], [0, 0, 0]]
[camera]
eye = [0, -4, 1]
[[lights]]
type = "spot"
position = [0, 0, 2]
outer_angle = 30
"""
    good = head + """
[[surfaces]]
type = "plane"
point = [0, 0, -1]
normal = [0, 0, 1]
material = { type = "blinn_phong", albedo = 0.5, specular = 0.2, shininess = 8 }
[[surfaces]]
type = "sphere"
center = [0, 0, 0]
radius = 0.4
"""
    path = tmp_path / "s.toml"
    path.write_text(good)
    scene = volkit.load_scene(str(path))  # lights without an albedo are fine: they light the surfaces
    assert scene.surfaces == (S.Plane((0, 0, -1), (0, 0, 1), S.BlinnPhong(0.5, 0.2, 8.0)), S.Sphere((0, 0, 0), 0.4))
    assert isinstance(scene.lights[0], Lt.SpotLight) and scene.lights[0].outer_angle == 30.0
    for bad, message in [('type = "torus"', r"surfaces\[0\]: type must be one of \['mesh', 'plane', 'sphere'\]"),
                         ('type = "plane"\ncolour = 1', r"unknown key\(s\) \['colour'\] for a plane surface"),
                         ('type = "plane"\nmaterial = { type = "mirror" }', r"surfaces\[0\].material: type must be one of"),
                         ('type = "sphere"\nradius = -1', "Sphere radius must be")]:
        path.write_text(head + "[[surfaces]]\n" + bad + "\n")
        with pytest.raises(VolkitError, match=message):
            volkit.load_scene(str(path))
    path.write_text(head)
    with pytest.raises(VolkitError, match="no surfaces, so the lights would be ignored"):
        volkit.load_scene(str(path))
