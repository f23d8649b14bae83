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
# # Lesson 9: Indirect volume rendering -- isosurfaces
#
# **What you will learn**
#
# * indirect volume rendering: the isosurface of a scalar field
# * marching cubes and rasterization (forward mapping) against ray-cast isosurfaces (backward mapping)
# * where ray casting misses a surface: the sampling limit
# * an isosurface inside lit fog: the medium in front composited over the shaded hit
# * splatting: direct volume rendering in object order
#
# **Slides:** 2, 11, 32, 36, 38, 40
#
# Direct volume rendering shows the whole volume as a translucent medium.
# **Indirect** volume rendering first maps the data to geometric primitives
# (slide 11): the surface where the field crosses an *isovalue*. Two routes:
#
# * **object order, forward mapping**: extract a triangle mesh with *marching
#   cubes* and rasterize it (here with pyrender, through EGL);
# * **image order, backward mapping**: cast a ray per pixel, find the first
#   sample pair that brackets the isovalue, refine the crossing by bisection
#   and shade it with the gradient -- a marcher with the same signature as
#   front-to-back compositing, so `volkit.render` takes it.

# %%
import dataclasses
import time

import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import filters, iso
from volkit.acquire import marschner_lobb
from volkit.acquire.ct import shepp_logan
from volkit.lesson import setup

lesson = setup("09_isosurfaces")
size = lesson.image(256, 80)

# %% [markdown]
# ## A CT phantom: direct rendering versus its bone isosurface
#
# The Shepp-Logan phantom in Hounsfield units. Its skull is a shell only
# 0.2 to 0.46 cm thick, one or two voxels here: averaged over a voxel (partial
# volume), the shell stays below +500 HU wherever it is thinner than a voxel,
# and how it meets the grid changes slowly over the head. So the bone
# isosurface at +500 HU is full of holes and moire rings in *both* renderers
# (the last panel): the data has no closed surface at that level, and where
# the shell is thinner than the ray's step the ray caster steps over what is
# left (the sampling limit, below). The head's
# outer surface, air (-1000 HU) against bone, is a closed surface at any
# resolution; we take it at -500 HU.
#
# A second source of rings: the phantom's edges are ideal steps, and averaging
# each voxel over its own box alone (partial volume) leaves the step's position
# quantised to the voxel layers, so the surface and its gradient terrace along
# them and the shading shows rings (moire). A scanner's point spread blurs over
# about a voxel; we blur the phantom the same way (a Gaussian of one voxel).
# Blurred, the thin skull stays below +500 HU almost everywhere, so the last
# panel shows the +500 HU surface of the unblurred phantom.

# %%
n = lesson.size(96, 40)
ideal = shepp_logan(shape=(n, n, n), units="hu", supersample=lesson.size(3, 2))  # partial volume: a box per voxel
head = filters.gaussian(ideal, ideal.spacing[0])  # a scanner's point spread, one voxel: no terraces (see above)
cam = Camera.orbit(target=head.center, distance=48.0, azimuth=-60, elevation=25, fov=30)
dvr_scene = Scene(head, TransferFunction.preset("ct_bone", domain=(-1000, 1000), density=0.6), cam)
level = -500.0  # air to bone: closed at any resolution (the +500 HU bone level is not, below)
t0 = time.perf_counter()
dvr = volkit.render(dvr_scene, size, size)
t_dvr = time.perf_counter() - t0
t0 = time.perf_counter()
cast = volkit.render(dvr_scene, size, size, march=iso.raycast_isosurface(level))
t_cast = time.perf_counter() - t0
t0 = time.perf_counter()
mesh = iso.extract_isosurface(head, level)
t_mc = time.perf_counter() - t0
t0 = time.perf_counter()
rgb, t_mesh = iso.render_mesh(mesh, cam, size, size)
t_raster = time.perf_counter() - t0
bone = volkit.render(dataclasses.replace(dvr_scene, volume=ideal), size, size, march=iso.raycast_isosurface(500.0))  # no blur
silhouette = cast.transmittance == 0
print(f"rays that hit the {level:g} HU surface: {silhouette.sum()}; of those, rays that find a +500 HU crossing (unblurred): "
      f"{(bone.transmittance == 0)[silhouette].mean():.0%}")
fig, axes = plt.subplots(1, 4, figsize=(18, 4.8))
axes[0].imshow(dvr.display)
axes[0].set_title(f"direct (ct_bone): {t_dvr:.2f} s")
axes[1].imshow(cast.display)
axes[1].set_title(f"ray-cast isosurface {level:g} HU: {t_cast:.2f} s")
axes[2].imshow(rgb)
axes[2].set_title(f"marching cubes {level:g} HU, {len(mesh.faces)} triangles\n{t_mc:.2f} s + rasterization {t_raster:.2f} s")
axes[3].imshow(bone.display)
axes[3].set_title(f"ray-cast +500 HU, unblurred\nhit on {(bone.transmittance == 0)[silhouette].mean():.0%} of the head's rays")
for ax in axes:
    ax.set_axis_off()
lesson.save(fig, "ct_direct_vs_indirect")

# %% [markdown]
# **Look for** the same bone seen translucent (direct rendering), as a ray-cast surface and as a marching-
# cubes mesh, with the times in the titles; the last panel is the unblurred +500 HU surface and the share of
# the head's rays that hit it.

# %% [markdown]
# ## Do forward and backward mapping see the same surface?
#
# The depth along each pixel's ray from the rasterized mesh against the ray
# caster's hit distance. They differ by the two approximations (linear
# interpolation along cell edges versus the trilinear field along the ray),
# most at silhouettes, where a sub-pixel shift changes the depth a lot.

# %%
both = np.isfinite(t_mesh) & (cast.transmittance == 0)
from volkit import gpu

if gpu.available()[0]:  # the fragment shader has the same isosurface ray caster
    g_cast = volkit.render(dvr_scene, size, size, backend="gpu", march=iso.raycast_isosurface(level))
    hit = (g_cast.transmittance == 0) & (cast.transmittance == 0)
    print(f"GPU isosurface {g_cast.info['seconds']:.3f} s (CPU {t_cast:.2f} s); "
          f"max |depth GPU - CPU| = {np.abs(g_cast.depth - cast.depth)[hit].max():.1e} cm")
diff = np.ma.masked_where(~both, np.where(both, t_mesh - cast.depth, 0.0))  # masked where either misses
fig, ax = plt.subplots(figsize=(5.5, 4.5))
im = ax.imshow(diff, cmap="coolwarm", vmin=-0.5, vmax=0.5)
fig.colorbar(im, ax=ax, label="mesh depth - ray-cast depth [cm]")
ax.set_title(f"median |diff| {np.ma.median(np.abs(diff)):.3f} cm (voxel {head.spacing[0]:.2f} cm)")
ax.set_axis_off()
lesson.save(fig, "depth_agreement")

# %% [markdown]
# **Look for** how little the mesh's depth and the ray-cast depth differ against the size of a voxel (the
# title), except at silhouettes: forward and backward mapping see the same surface.

# %% [markdown]
# ## Where ray casting breaks: the sampling limit
#
# The ray caster only sees a crossing if two consecutive samples straddle the
# isovalue. A surface that the ray enters and leaves within one step is missed:
# the thin ripples of the Marschner-Lobb signal vanish as the step grows.

# %%
ml = marschner_lobb(shape=(41, 41, 41))
ml_cam = Camera.orbit(distance=4.5, azimuth=30, elevation=35, fov=35)
ml_scene = Scene(ml, TransferFunction.preset("ramp"), ml_cam)
fig, axes = plt.subplots(1, 3, figsize=(14, 4.6))
for ax, step in zip(axes, (0.01, 0.1, 0.4)):
    img = volkit.render(ml_scene, lesson.size(200, 64), lesson.size(200, 64), step=step, march=iso.raycast_isosurface(0.5))
    ax.imshow(img.display)
    ax.set_title(f"isovalue 0.5, step {step} ({step / ml.spacing[0]:.1f} voxels)")
    ax.set_axis_off()
lesson.save(fig, "sampling_limit")

# %% [markdown]
# **Look for** the thin ripples of the surface vanishing as the step grows (the titles give it in voxels): a
# ripple that a ray enters and leaves within one step is never seen.

# %% [markdown]
# ## Forward mapping for direct volume rendering: splatting
#
# Object order works for the translucent medium too: project every voxel,
# spread its opacity and colour with a Gaussian footprint into a *sheet* per
# slice, and composite the sheets front to back (Westover 1990,
# `volkit.splat`). Empty voxels are never visited. On the GPU
# (`backend="gpu"`) each splat is an instanced quad: additive blending sums
# the footprints into a float sheet buffer, and the "under" blend composites
# the sheets. It is the same computation as the numpy loop, to float32 rounding.

# %%
from volkit import splat

blobs = volkit.load_scene("blobs")
s = lesson.image(160, 64)
t0 = time.perf_counter()
rm = volkit.render(blobs, s, s)
t_rm = time.perf_counter() - t0
sp = splat.render(blobs, s, s)
from volkit import gpu

if gpu.available()[0]:
    spg = splat.render(blobs, s, s, backend="gpu")
    print(f"GPU splatting: {spg.info['seconds']:.3f} s against {sp.info['seconds']:.3f} s in numpy; "
          f"max |difference| {np.abs(spg.radiance - sp.radiance).max():.1e}")
diff = np.abs(sp.radiance - rm.radiance).max(axis=-1)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
axes[0].imshow(rm.display)
axes[0].set_title(f"ray marching (image order): {t_rm:.2f} s")
axes[1].imshow(sp.display)
axes[1].set_title(f"splatting (object order): {sp.info['seconds']:.2f} s, {sp.info['splats']} splats")
im = axes[2].imshow(diff, cmap="magma")
axes[2].set_title(f"|difference|, mean {diff.mean():.3f}")
fig.colorbar(im, ax=axes[2], shrink=0.8)
for ax in axes:
    ax.set_axis_off()
lesson.save(fig, "splatting")

# %% [markdown]
# **Look for** how close object-order splatting comes to image-order ray marching, and where they differ (the
# difference panel).

# %% [markdown]
# ## An isosurface inside the fog (slides 32, 36, 38, 40)
#
# The ray caster above sees its surface alone, lit by a headlight. In a scene
# the surface sits *inside* the medium: the fog in front of it glows and
# absorbs, and the surface is lit by the scene's lights through the fog.
# `volkit.iso_medium.isosurface_in_medium(level)` is that marcher: it finds the
# first crossing of the level, marches the (lit) medium front to back up to it,
# and composites what lies behind, the surface, as slide 36's `trace()`:
#
#     L = L_medium(t_enter, t_hit) + T(t_enter, t_hit) * L_surface
#     L_surface = albedo * L_ambient + sum_lights f(w_i, w_o) E cos(theta_i) T_shadow V
#
# `T_shadow` is the shadow ray's transmittance through the fog (slide 40),
# `V` is 0 where the isosurface itself (or another surface) lies between the
# point and the light (slide 38): the blobs shadow each other, and they shadow
# the fog behind them (the fog's shadow rays see the isosurface too). Below:
# the opaque isosurface with a headlight, the lit fog alone, and the two together.

# %%
from volkit import light as Lt
from volkit import surface as S
from volkit.acquire import gaussian_blobs
from volkit.iso_medium import isosurface_in_medium

fog_volume = gaussian_blobs(shape=(32, 32, 32), centers=[[-0.3, 0, -0.1], [0.3, 0.15, 0.25]], sigmas=[0.3, 0.22])
fog_tf = TransferFunction.from_points([0, 0.1, 0.5, 1], [0, 0.3, 0.9, 0.9],
                                      [[0, 0, 0], [0.01, 0.01, 0.02], [0.02, 0.02, 0.04], [0.02, 0.02, 0.04]],
                                      albedo=[[0.8, 0.85, 0.9]] * 4)
fog = Scene(fog_volume, fog_tf, Camera.orbit(distance=3.2, azimuth=30, elevation=20, fov=35), background=(0.02, 0.02, 0.03),
            lights=(Lt.PointLight((1.2, -1.6, 2.2), (30, 26, 22)), Lt.AmbientLight(0.04)))
fog_backend = "gpu" if gpu.available()[0] else "cpu"
s = lesson.image(200, 40)
level = 0.5
panels = [("opaque, headlight (iso.raycast_isosurface)", dict(march=iso.raycast_isosurface(level))),
          ("the lit fog alone (front_to_back)", dict(march="front_to_back")),
          ("isosurface inside the lit fog", dict(march=isosurface_in_medium(level, material=S.Lambert((0.9, 0.6, 0.4)))))]
fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
for ax, (title, kw) in zip(axes, panels):
    img = volkit.render(fog, s, s, backend=fog_backend, **kw)
    ax.imshow(img.display)
    ax.set_title(title, fontsize=10)
    ax.set_axis_off()
lesson.save(fig, "iso_in_fog")

# %% [markdown]
# **Look for** the right panel against the other two: the surface of the left panel, now in the light and
# behind the veil of the fog of the middle one.

# %% [markdown]
# The surface keeps its shape but takes the fog's light: dimmer where the
# fog between it and the light is thick, dark where the other blob shadows
# it, and veiled by the glowing fog in front. A pixel that meets the surface
# is opaque (`T = 0`); elsewhere the render is the front-to-back render of
# the fog, darker in the surface's shadow (which falls on the scene's planes,
# spheres and meshes too). `tests/test_iso_medium.py` checks a sphere, two
# spheres and a plane in a homogeneous box against their closed forms, and the
# sphere's shadow in the fog and on a floor.

# %% [markdown]
# ## Exercise
#
# **Exercise 12** (`exercises/ex12_isosurface.py`): write `isosurface_hit`, the
# first-crossing search with bisection refinement, and render with
# `volkit.render(scene, w, h, march=iso.raycast_isosurface(level, hit=isosurface_hit))`.
#
# **Exercise 28** (`exercises/ex28_iso_in_medium.py`): write `composite_hit`, the
# last step of the isosurface inside the fog, `L = L_medium + T * L_surface` (an
# opaque surface: `T = 0`; the background where the ray meets none; nothing
# behind a ray that early termination stopped), and render with
# `volkit.render(scene, w, h, march=YourIsoInMedium(level))`.
