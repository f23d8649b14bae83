# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Lesson 13: Surfaces inside the medium, spot lights and projectors
#
# **What you will learn**
#
# * slide 36's trace() behind the volume: surfaces lit through fog
# * the shadows of surfaces and of smoke, on each other
# * spot lights, projective lights and the inverse-square law (slides 38-39)
# * Lambert against Blinn-Phong, an isosurface inside the fog, and light bouncing between surfaces (slide 44)
#
# **Slides:** 32, 36, 38-40, 44
#
# Until now a ray that left the volume saw a constant background. The fog of
# slides 32-40 hangs in front of *things*: a wall, a floor, a ball. Slide 36's
# marcher ends with
#
#     L += T * trace(ray.origin + t_exit * ray.direction, ray.direction);
#
# and `trace()` is the surface renderer: the ray stops at the first surface it
# hits (the march's `t_exit` is clipped there) and the surface sends
#
#     L_surface = albedo * L_ambient
#               + sum_lights  f(w_i, w_o) * E(x) * cos(theta_i) * T(x, light) * V(x, light)
#
# * `f` is the BRDF: Lambert `albedo / pi`, or Blinn-Phong with a glossy lobe;
# * `E` is the light's **irradiance**, `I(omega) / d^2` for a point-like light
#   (slides 38-39: the inverse-square law with an intensity that may depend on
#   the direction `omega`);
# * `T` is the **shadow ray's transmittance** through the medium (slide 40):
#   the fog between the wall and the light dims the wall;
# * `V` is the **visibility** (slide 38): 0 when another surface is in the way.
#
# The medium's own shadow rays see the surfaces too, so a ball in smoke
# shadows the smoke behind it. `volkit.surface` has the shapes (`Plane`,
# `Sphere`, `Mesh`) and materials (`Lambert`, `BlinnPhong`); `Scene(...,
# surfaces=...)` puts them in a scene.

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import Camera, Scene, TransferFunction, gpu
from volkit import light as Lt
from volkit import surface as S
from volkit.acquire import constant, gaussian_blobs
from volkit.lesson import setup

lesson = setup("13_surfaces_and_lights")
size = lesson.image(200, 48)
# The pictures come from the fragment shader when there is an OpenGL context (it shades surfaces exactly like the
# CPU, see the end of the lesson), else from the numpy reference; quick mode (CI) uses the numpy reference, whose
# small images cost less than compiling a shader per scene.
BACKEND = "cpu" if lesson.quick or not gpu.available()[0] else "gpu"


def fog(sigma, albedo=None, bounds=((-1.5, -1.0, -1.5), (1.5, 1.0, 1.5))):
    """A homogeneous fog bank: constant extinction sigma, no emission, optionally scattering."""
    kw = {} if albedo is None else dict(albedo=[[albedo] * 3] * 2)
    return constant(shape=(6, 6, 6), bounds=bounds), TransferFunction.from_points([0, 2], [sigma, sigma], [[0, 0, 0]] * 2, **kw)


def show(ax, img, title):
    ax.imshow(img.display)
    ax.set_title(title)
    ax.set_axis_off()


# %% [markdown]
# ## Fog in front of a lit wall
#
# A white Lambert wall stands behind a bank of homogeneous fog, with a ball
# in front of it; a distant light shines through the fog onto both. Three
# versions: no fog (the ball's shadow on the wall is `V`); fog that only
# absorbs (the wall is dimmed twice, on the way from the light, `T_light`, and
# on the way to the eye, `T_view`); fog that also scatters (the veil of
# in-scattered light, slides 37-38).

# %%
wall = S.Plane(point=(0, 1.2, 0), normal=(0, -1, 0), material=S.Lambert(0.8))
sun = Lt.DirectionalLight(direction=(0.2, 0.8, -0.3), irradiance=3.0)
cam = Camera(eye=(0, -4.5, 0), target=(0, 0, 0), up=(0, 0, 1), fov=40)
sigma = 0.5
ball0 = S.Sphere(center=(0.7, 0.3, -0.6), radius=0.3, material=S.BlinnPhong((0.7, 0.3, 0.2), 0.2, 24))
no_fog = Scene(*fog(0.0), cam, lights=(sun,), surfaces=(wall, ball0))
absorbing = Scene(*fog(sigma), cam, lights=(sun,), surfaces=(wall, ball0))
scattering = Scene(*fog(sigma, albedo=0.9), cam, lights=(sun,), surfaces=(wall, ball0))
fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
images = {}
for ax, (title, scene) in zip(axes, [("the wall, no fog", no_fog), ("absorbing fog", absorbing),
                                     ("scattering fog", scattering)]):
    images[title] = volkit.render(scene, size, size, step=0.02, threshold=0.0, backend=BACKEND)
    show(ax, images[title], title)
fig.suptitle("slide 36's trace(): the wall's radiance, seen through the medium")
lesson.save(fig, "fog_wall")

# %% [markdown]
# **Look for** the wall dimmed by the absorbing fog (twice: from the light to the wall and from the wall to
# the eye), and the veil of in-scattered light that the scattering fog adds.

# %% [markdown]
# The ray along the camera's axis (it misses the ball, and its wall point is
# outside the ball's shadow) has a closed form. It crosses the fog's depth
# `h = 2` at right angles; the light reaches the wall point through the fog
# along `w = -direction`, a path `h / |w_y|` long, and meets the wall at
# `cos(theta) = |w_y|`:
#
#     L_wall = T_view * albedo / pi * E * cos(theta) * T_light,
#     T_view = exp(-sigma h),  T_light = exp(-sigma h / |w_y|)
#
# With scattering, a fog point at depth `s` sees the light through
# `s / |w_y|` of fog, so the veil is
#
#     L_in = a E / (4 pi) * sigma / (sigma + k) * (1 - exp(-(sigma + k) h)),  k = sigma / |w_y|
#
# which the marcher's midpoint rule reproduces up to `k (k + 2 sigma) dt^2 / 24` of it.

# %%
w = -sun.direction
h, E, rho, a, dt = 2.0, 3.0, 0.8, 0.9, 0.02
k = sigma / abs(w[1])
L_wall = np.exp(-sigma * h) * rho / np.pi * E * abs(w[1]) * np.exp(-k * h)
L_in = a * E / (4 * np.pi) * sigma / (sigma + k) * (1 - np.exp(-(sigma + k) * h))
for title, want, bound in [("absorbing fog", L_wall, 1e-6), ("scattering fog", L_wall + L_in,
                                                              k * (k + 2 * sigma) * dt**2 / 24 * L_in + 1e-6)]:
    rec = volkit.trace(scattering if title == "scattering fog" else absorbing, cam.eye, cam.forward, step=dt,
                       threshold=0.0)
    got = rec.L[0]
    print(f"{title:15s} closed form {want:.6f}, traced {got:.6f}, |difference| {abs(got - want):.1e} "
          f"(midpoint bound {bound:.1e})")

# %% [markdown]
# ## A ball's shadow and the smoke's soft shadow on a floor
#
# Smoke (two Gaussian puffs) floats over a floor; a ball hangs beside it, and a
# point light shines from above. The ball casts a *hard* shadow: `V` is 0 or 1.
# The smoke casts a *soft* one: `T` falls smoothly with the optical depth the
# shadow ray crosses. With an albedo the smoke is lit as well, and the ball
# darkens the smoke beneath it (the medium's shadow rays see the ball).

# %%
puffs = gaussian_blobs(shape=(32, 32, 32), centers=[[-0.35, 0.1, 0.1], [0.25, -0.2, 0.3]], sigmas=[0.28, 0.2])
smoke_dark = TransferFunction.from_points([0, 0.05, 1], [0, 0, 10], [[0, 0, 0]] * 3)
smoke_lit = TransferFunction.from_points([0, 0.05, 1], [0, 0, 10], [[0, 0, 0]] * 3, albedo=[[0.9, 0.88, 0.85]] * 3)
floor = S.Plane(point=(0, 0, -1.0), normal=(0, 0, 1), material=S.Lambert((0.75, 0.72, 0.65)))
ball = S.Sphere(center=(0.55, 0.45, -0.25), radius=0.28, material=S.Lambert((0.8, 0.3, 0.2)))
lamp = (Lt.PointLight(position=(0.2, 0.3, 2.6), intensity=40.0), Lt.AmbientLight(0.04))
cam2 = Camera.orbit(distance=4.6, azimuth=-60, elevation=32, fov=42)
empty = TransferFunction.from_points([0, 1], [0, 0], [[0, 0, 0]] * 2)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
for ax, (title, tf) in zip(axes, [("no smoke: V alone", empty), ("absorbing smoke: T and V", smoke_dark),
                                  ("lit smoke", smoke_lit)]):
    scene = Scene(puffs, tf, cam2, background=(0.02, 0.02, 0.03), lights=lamp, surfaces=(floor, ball))
    show(ax, volkit.render(scene, size, size, step=0.03, backend=BACKEND), title)
lesson.save(fig, "smoke_floor")

# %% [markdown]
# **Look for** the ball's hard shadow on the floor (V) and the smoke's soft one (T), alone and together.

# %% [markdown]
# Seen from the light's side, the floor's shading factor `T * V` (what the
# light's irradiance is multiplied by): the disc of the ball's shadow has a
# sharp edge, the smoke's shadow fades out.

# %%
n = lesson.size(120, 40)
x = np.linspace(-1.6, 1.6, n)
X, Y = np.meshgrid(x, -x)
pts = np.stack([X.ravel(), Y.ravel(), np.full(X.size, -1.0)], axis=-1)
to_light, dist, _ = lamp[0].incident(pts)


def base(p):
    """The smoke's classified field, what the shadow rays cross (the renderer builds the same)."""
    return volkit.classify.post(puffs, smoke_dark, p, volkit.reconstruct.trilinear)


T = Lt.shadow_transmittance(base, pts, to_light, dist, *puffs.bounds, 0.03)
V = S.visibility((floor, ball), pts + S.SURFACE_EPS * np.array([0, 0, 1.0]), to_light, dist)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
for ax, (title, m) in zip(axes, [("V (the ball)", V), ("T (the smoke)", T), ("T x V", T * V)]):
    im = ax.imshow(m.reshape(n, n), extent=(-1.6, 1.6, -1.6, 1.6), vmin=0, vmax=1, cmap="gray")
    ax.set_title(title)
    ax.set_xlabel("x on the floor")
axes[0].set_ylabel("y on the floor")
fig.colorbar(im, ax=list(axes), shrink=0.8, label="fraction of the light")
lesson.save(fig, "floor_shadow_factors")

# %% [markdown]
# **Look for** the two factors on the floor: V is 0 or 1 (a hard edge), T falls smoothly through the smoke,
# and the shadow is their product.

# %% [markdown]
# ## A spot light's cone in fog
#
# A spot light (slide 38's anisotropic point light) has the intensity
# `I(omega) = I * smoothstep(cos(outer), cos(inner), cos(alpha))`: full inside
# the inner angle, nothing outside the outer one, a smooth edge between. In
# thin scattering fog the cone itself becomes visible, and on the floor it
# draws a disc whose edge the closed form places.

# %%
spot = Lt.SpotLight(position=(0, 0, 1.4), direction=(0.15, 0.1, -1), intensity=20.0, inner_angle=12, outer_angle=22)
haze = Scene(*fog(0.25, albedo=0.9, bounds=((-1.5, -1.5, -1.0), (1.5, 1.5, 1.5))),
             Camera.orbit(distance=5.0, azimuth=-35, elevation=12, fov=42), background=(0.01, 0.01, 0.02),
             lights=(spot,), surfaces=(S.Plane(point=(0, 0, -1.0), normal=(0, 0, 1), material=S.Lambert(0.7)),))
img = volkit.render(haze, size, size, step=0.03, backend=BACKEND)
fig, axes = plt.subplots(1, 2, figsize=(11, 4.4))
show(axes[0], img, "a spot light in fog")
alpha = np.linspace(0, 30, 301)
axes[1].plot(alpha, spot.falloff(np.cos(np.radians(alpha))), label="I(omega) / I")
for angle, name in ((spot.inner_angle, "inner"), (spot.outer_angle, "outer")):
    axes[1].axvline(angle, color="0.6", linestyle="--")
    axes[1].text(angle + 0.4, 0.55 if name == "inner" else 0.35, name)
axes[1].set_xlabel("angle from the axis [degrees]")
axes[1].set_ylabel("relative intensity")
axes[1].legend(loc="lower left")
lesson.save(fig, "spot_cone")

# %% [markdown]
# **Look for** the cone of light in the fog and its falloff between the inner and the outer angle, the curve
# on the right.
# The cone and the inverse-square law are **Exercise 25** (`exercises/ex25_spot_light.py`).

# %% [markdown]
# ## A projective light (slide 39)
#
# A projector is a point light whose intensity is a picture: a point maps
# through the light's frustum to texture coordinates, and `I(omega)` is the
# texel there. Here it throws a pattern onto the wall through the fog; the
# shafts of light carry the pattern through the medium.

# %%
tex = np.zeros((8, 8, 3))
tex[::2, ::2] = tex[1::2, 1::2] = 1.0  # a checker board ...
tex[..., 0] *= np.linspace(0.3, 1.0, 8)[None, :]  # ... fading from cyan to white
tex[2:6, 2:6] = (1.0, 0.6, 0.1)  # with an orange square
tex = np.kron(tex, np.ones((8, 8, 1)))  # 64 x 64 texels: bilinear filtering blurs only the squares' edges
projector = Lt.ProjectiveLight(position=(-1.2, -2.4, 0.8), target=(0, 1.2, 0), texture=tex, up=(0, 0, 1), fov=28,
                               intensity=60.0)
show_scene = Scene(*fog(0.12, albedo=0.9), cam, lights=(projector, Lt.AmbientLight(0.03)), surfaces=(wall,))
img = volkit.render(show_scene, size, size, step=0.03, backend=BACKEND)
fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
axes[0].imshow(tex)
axes[0].set_title("the projector's texture")
axes[0].set_axis_off()
show(axes[1], img, "projected onto the wall, through fog")
lesson.save(fig, "projector")

# %% [markdown]
# **Look for** the projector's pattern on the wall and the shafts of light that carry it through the fog.

# %% [markdown]
# ## Lambert and Blinn-Phong
#
# The Blinn-Phong BRDF adds a lobe around the mirror direction,
# `specular (s + 8) / (8 pi) (n . h)^s` (normalised so its reflectance stays
# near `specular` for any shininess `s`).

# %%
mats = [("Lambert", S.Lambert(0.7)), ("Blinn-Phong, s = 16", S.BlinnPhong(0.5, 0.3, 16)),
        ("Blinn-Phong, s = 128", S.BlinnPhong(0.5, 0.3, 128))]
fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
for ax, (title, mat) in zip(axes, mats):
    scene = Scene(*fog(0.0), Camera(eye=(0, -4, 0.5), target=(0, 0, 0), up=(0, 0, 1), fov=30),
                  background=(0.1, 0.1, 0.12), lights=(Lt.PointLight((1.5, -2.5, 2.0), 30.0), Lt.AmbientLight(0.05)),
                  surfaces=(S.Sphere((0, 0, 0), 0.8, mat), S.Plane((0, 0, -0.8), (0, 0, 1), S.Lambert(0.5))))
    show(ax, volkit.render(scene, size, size, backend=BACKEND), title)
lesson.save(fig, "brdfs")

# %% [markdown]
# **Look for** the matte Lambert surface against Blinn-Phong's highlight, which narrows and sharpens as the
# shininess s grows from 16 to 128.

# %% [markdown]
# ## An isosurface inside the fog
#
# An isosurface of the data (lesson 09) can be a surface of the scene too:
# `S.isosurface_mesh(volume, level)` meshes it with marching cubes, and the
# mesh is shaded like any surface, by the scene's lights, through the fog,
# with the fog in front of it and the surface's shadow on the floor. (The GPU
# intersects a mesh triangle by triangle, up to 4096 triangles in a scene. The
# fog here only absorbs: a scattering fog would test every sample's shadow ray
# against every triangle, about 40 times slower here on the CPU.)

# %%
blob = gaussian_blobs(shape=(24, 24, 24), centers=[[0.0, 0.0, 0.0], [0.3, 0.25, 0.25]], sigmas=[0.3, 0.2])
iso_mesh = S.isosurface_mesh(blob, 0.5, S.BlinnPhong((0.3, 0.5, 0.8), 0.3, 32))
iso_scene = Scene(*fog(0.25, bounds=((-1.5, -1.5, -1.0), (1.5, 1.5, 1.5))),
                  Camera.orbit(distance=4.2, azimuth=-40, elevation=25, fov=40), background=(0.02, 0.02, 0.03),
                  lights=(Lt.PointLight((1.0, -1.0, 1.4), 30.0), Lt.AmbientLight(0.05)),
                  surfaces=(iso_mesh, S.Plane((0, 0, -0.9), (0, 0, 1), S.Lambert(0.7))))
n_iso = lesson.size(128, 32)
img = volkit.render(iso_scene, n_iso, n_iso, step=0.04, backend=BACKEND)  # meshes render on the GPU too
fig, ax = plt.subplots(figsize=(5, 5))
show(ax, img, f"isosurface (level 0.5, {len(iso_mesh.faces)} triangles) in fog")
lesson.save(fig, "isosurface_in_fog")

# %% [markdown]
# **Look for** the isosurface mesh lit like any surface of the scene, seen through the absorbing fog, with its
# shadow on the floor.

# %% [markdown]
# ## Light that bounces: path tracing with surfaces (slide 44)
#
# The marcher stops at single scattering: light reaches the eye after one
# event, in the medium or on a surface. The path tracer
# (`volkit.montecarlo.path_trace`) follows paths further: at a surface it
# scores the direct light (the same `f E cos T V`, with a ratio-tracked
# shadow ray) and bounces in a cosine-distributed direction with weight
# `albedo`. With one bounce it estimates exactly what the marcher computes;
# with more, light bounces off the walls (the green wall tints the room) and
# the shadows fill with light from the fog and the walls.

# %%
room = (S.Plane((0, 0, -1.0), (0, 0, 1), S.Lambert(0.8)), S.Plane((0, 1.0, 0), (0, -1, 0), S.Lambert(0.8)),
        S.Plane((1.2, 0, 0), (-1, 0, 0), S.Lambert((0.2, 0.7, 0.3))),
        S.Sphere((-0.1, 0.2, -0.55), 0.45, S.Lambert((0.85, 0.15, 0.1))))
room_scene = Scene(*fog(0.06, albedo=0.9), Camera(eye=(-0.6, -4.0, 0.6), target=(0.1, 0.3, -0.4), up=(0, 0, 1), fov=45),
                   lights=(Lt.PointLight((-0.6, -0.9, 1.3), 10.0),), surfaces=room)
n_pt, spp = lesson.size(96, 20), lesson.size(48, 8)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
marched = volkit.render(room_scene, n_pt, n_pt, step=0.04)
show(axes[0], marched, "marcher: single scattering")
for ax, bounces in zip(axes[1:], (1, 6)):
    traced = volkit.montecarlo.path_trace(room_scene, n_pt, n_pt, spp=spp, max_bounces=bounces, seed=1)
    show(ax, traced, f"path traced, {bounces} bounce{'s' if bounces > 1 else ''}")
    if bounces == 1:
        # the image's mean (red) radiance: the pixels' paths are independent, so its standard error is
        # sqrt(sum se^2) / N over the N pixels
        red, se = traced.radiance[..., 0], traced.info["stderr"][..., 0]
        se_mean = np.sqrt(np.sum(se**2)) / red.size
        diff = red.mean() - marched.radiance[..., 0].mean()
        print(f"1 bounce: mean red radiance {red.mean():.5f} +- {se_mean:.5f}, the marcher's "
              f"{marched.radiance[..., 0].mean():.5f}: {diff / se_mean:+.2f} standard errors apart")
lesson.save(fig, "path_traced_room")

# %% [markdown]
# **Look for** the one-bounce path tracer matching the marcher up to its noise, then, with more bounces, the
# green wall tinting the room and the shadows filling with light.

# %% [markdown]
# ## The same on the GPU
#
# `glsl/surfaces.glsl` is the twin of `volkit.surface`: the same hits, the
# same BRDFs, the same shadow rays (`glsl/lights.glsl`, which also holds the
# spot and projective lights). The CPU twin of the scene gives the same image
# to float32 rounding.

# %%
ok, why = gpu.available()
if ok:
    scene = Scene(puffs, smoke_lit, cam2, background=(0.02, 0.02, 0.03), lights=lamp + (spot,), surfaces=(floor, ball))
    volkit.render(scene, size, size, backend="gpu")  # the first render compiles the shader: time the second
    pair = {"GPU": volkit.render(scene, size, size, backend="gpu"), "CPU twin": volkit.render(gpu.cpu_twin(scene), size, size)}
    diff = np.abs(pair["GPU"].radiance - pair["CPU twin"].radiance).max(axis=-1)
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
    for ax, (title, img) in zip(axes, pair.items()):
        show(ax, img, f"{title}, {img.info['seconds']:.2f} s")
    im = axes[2].imshow(diff, cmap="magma")
    axes[2].set_title(f"|GPU - CPU|, max {diff.max():.1e}")
    axes[2].set_axis_off()
    fig.colorbar(im, ax=axes[2], shrink=0.8)
    lesson.save(fig, "gpu_parity")
else:
    print(f"no GPU renderer here: {why}")

# %% [markdown]
# **Look for** the GPU and CPU images agreeing to rounding (the difference panel), and the times in the
# titles.

# %% [markdown]
# ## Exercises
#
# **Exercise 22** (`exercises/ex22_surface_shading.py`): write
# `shade(surfaces, index, points, normals, to_eye, lights, transmittance)`, the
# radiance of surface points behind fog: the BRDF times the light's
# irradiance, the cosine on the side the eye sees, the shadow ray's
# transmittance (one per RGB channel, shape `(M, 3)`, in a tinting fog) and the
# visibility. Render with it: `volkit.render(scene, w, h, surface_shade=shade)`.
#
# **Exercise 25** (`exercises/ex25_spot_light.py`): a spot light's `falloff(light, cos_alpha)`
# (the smoothstep from the outer to the inner cone, a hard edge for equal angles) and
# `incident(light, points)`, the irradiance `I(omega) / d^2` with the signature of
# `SpotLight.incident`; `YourSpotLight` lights a scene with yours.
