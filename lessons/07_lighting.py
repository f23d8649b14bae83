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
# # Lesson 7: Lights, shadows and phase functions
#
# **What you will learn**
#
# * ambient fog against point lights and the inverse-square law
# * shadow rays: the transmittance to the light at every sample (slide 40)
# * phase functions: isotropic against Henyey-Greenstein scattering
# * what shadow rays cost in heterogeneous smoke, and the same on the GPU
#
# **Slides:** 32-33, 37-41
#
# So far the volume radiance Lv came straight from the transfer function: the
# medium glowed. A medium that *scatters* light gets its radiance from the
# lights (slides 32-41):
#
#     Lv(x, w) = Le(x) + albedo(x) * ( L_ambient + sum_lights phase(cos) * E(x) * T(x, light) )
#
# * **Ambient homogeneous fog** (slide 32): constant ambient light everywhere,
#   no shadowing: Lv = L_a rho_v. Simple and efficient -- but no true light and
#   no volumetric shadows (slide 33).
# * **Point lights** (slides 38-39): E = I / |x - y|^2 (inverse square law), and
#   the light is attenuated by the medium between the sample and the light:
#   T(x, light), a **shadow ray** marched at every sample (slide 40).
# * The **phase function** replaces the BRDF (slide 37): isotropic 1/(4 pi), or
#   Henyey-Greenstein with mean cosine g.
#
# volkit does this work only when a scene asks for it: no lights or no albedo
# means no shadow rays at all.

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import Camera, Scene, TransferFunction, Volume
from volkit import light as Lt
from volkit.acquire.procedural import grid
from volkit.figures import ray_figure
from volkit.lesson import setup

lesson = setup("07_lighting")
size = lesson.image(200, 64)
from volkit import gpu

# The pictures come from the fragment shader when there is an OpenGL context (it lights
# exactly like the CPU, see the end of the lesson), else from the numpy reference.
BACKEND = "gpu" if gpu.available()[0] else "cpu"

# %% [markdown]
# ## A fog bank with an occluder
#
# Thin homogeneous fog fills the box; a dense ball floats in it. The value is
# the density; grey fog of albedo 0.9, no emission.

# %%
pts, spacing, origin = grid((48, 48, 48))
value = 0.12 + 4.0 * np.exp(-np.sum((pts - [0.0, 0.0, 0.35]) ** 2, axis=-1) / (2 * 0.18**2))
vol = Volume(value, spacing=spacing, origin=origin, name="fog + ball")
tf = TransferFunction.from_points([0.0, 4.2], [0.0, 4.2 * 3.0], [[0, 0, 0]] * 2, albedo=[[0.9] * 3] * 2)
cam = Camera.orbit(distance=4.0, azimuth=-70, elevation=8, fov=40)
lights = {
    "ambient only (slide 32)": [Lt.AmbientLight(radiance=(0.6, 0.6, 0.6))],
    "point light above": [Lt.PointLight(position=(0.0, 0.0, 1.6), intensity=(25, 22, 18))],
    "point light + ambient": [Lt.PointLight(position=(0.0, 0.0, 1.6), intensity=(25, 22, 18)),
                              Lt.AmbientLight(radiance=(0.08, 0.09, 0.12))],
}
fig, axes = plt.subplots(1, 3, figsize=(14, 4.8))
for ax, (title, ls) in zip(axes, lights.items()):
    scene = Scene(vol, tf, cam, lights=tuple(ls))
    t0 = time.perf_counter()
    img = volkit.render(scene, size, size, step=0.03, backend=BACKEND)
    ax.imshow(img.display)
    ax.set_title(f"{title}\n{time.perf_counter() - t0:.2f} s ({BACKEND})")
    ax.set_axis_off()
fig.suptitle("the ball casts a volumetric shadow into the fog only when the light is a real light")
lesson.save(fig, "fog_shadow")

# %% [markdown]
# **Look for** the volumetric shadow behind the ball: absent under ambient light alone, present once a real
# light sends shadow rays.

# %% [markdown]
# ## One ray through the shadow
#
# The per-ray plot of a lit medium: sigma_t along the ray, and the *lit* volume
# radiance that the shadow rays produced at each sample (the "contribution"
# panel dips where the sample lies in the ball's shadow).

# %%
scene = Scene(vol, tf, cam, lights=tuple(lights["point light above"]))
img = volkit.render(scene, size, size, step=0.03, backend=BACKEND)
px = (size // 2, int(size * 0.62))
rec = volkit.trace_pixel(scene, *px, size, size, step=0.03)
lesson.save(ray_figure(img, rec, px, title="a lit ray: Lv from shadow rays"), "lit_ray")

# %% [markdown]
# **Look for** Lv rising where the shadow ray sees the light and falling inside the shadow; the sample's
# colour now comes from the light, not from the transfer function.

# %% [markdown]
# ## Phase functions: looking into the light
#
# Henyey-Greenstein with g > 0 scatters forward. With the light behind the
# fog, forward scattering sends much more light to the eye.

# %%
back_cam = Camera(eye=(0.0, -4.0, 0.2), target=(0, 0, 0.2), up=(0, 0, 1), fov=40)
behind = (Lt.PointLight(position=(0.3, 2.2, 0.6), intensity=(12, 11, 10)),)
fig, axes = plt.subplots(1, 3, figsize=(14, 4.6))
for ax, g in zip(axes, (-0.5, 0.0, 0.7)):
    scene = Scene(vol, tf, back_cam, lights=behind, phase=Lt.henyey_greenstein(g))
    img = volkit.render(scene, size, size, step=0.04, backend=BACKEND)
    ax.imshow(img.display)
    ax.set_title(f"g = {g:+.1f}, mean radiance {img.radiance.mean():.3f}")
    ax.set_axis_off()
lesson.save(fig, "phase")
c = np.linspace(-1, 1, 401)
fig, ax = plt.subplots(figsize=(6, 3.5))
for g in (-0.5, 0.0, 0.3, 0.7):
    ax.semilogy(c, Lt.henyey_greenstein(g)(c), label=f"g = {g}")
ax.set_xlabel("cos theta (1 = forward)")
ax.set_ylabel("phase function [1/sr]")
ax.legend()
lesson.save(fig, "phase_functions")

# %% [markdown]
# **Look for** the fog brightening towards the light as g grows (forward scattering) and darkening as g falls
# below 0, with the mean radiance in each title.

# %% [markdown]
# ## Heterogeneous smoke and the cost of shadow rays
#
# Every sample of a lit heterogeneous medium marches a shadow ray (slide 40):
# the cost is samples x shadow samples. A coarser shadow step is a cheap
# approximation; in a homogeneous medium the closed form replaces the march.

# %%
smoke = volkit.load_scene("smoke_lit")
s = lesson.size(160, 48)
unlit = Scene(smoke.volume, TransferFunction.preset("fire", density=6.0), smoke.camera, smoke.background)
rows = []
fig, axes = plt.subplots(1, 4, figsize=(16, 4.3))
ref = None
for ax, (title, scene, kw) in zip(axes, [("emission only (no lights)", unlit, {}),
                                          ("lit, shadow step 0.03", smoke, dict(shadow_step=0.03)),
                                          ("lit, shadow step 0.12", smoke, dict(shadow_step=0.12)),
                                          ("lit, shadow step 0.4", smoke, dict(shadow_step=0.4))]):
    t0 = time.perf_counter()
    img = volkit.render(scene, s, s, step=0.03, **kw)
    dt = time.perf_counter() - t0
    if scene is smoke and ref is None:
        ref = img.radiance
    err = "" if ref is None or scene is not smoke else f", RMSE {np.sqrt(np.mean((img.radiance - ref) ** 2)):.4f}"
    ax.imshow(img.display)
    ax.set_title(f"{title}\n{dt:.2f} s{err}")
    ax.set_axis_off()
    rows.append((title, dt))
lesson.save(fig, "smoke_cost")
for title, dt in rows:
    print(f"{title:28s} {dt:6.2f} s")

# %% [markdown]
# **Look for** what lighting adds to the smoke (depth and self-shadowing) and what it costs: the time in each
# title falls as the shadow step grows, and the error against the fine shadow step rises.

# %% [markdown]
# ## The same on the GPU
#
# The fragment shader has the same lighting stage: a shadow ray per light at
# every lit sample. The CPU twin (the transfer function as the GPU's lookup
# table) gives the same image to float32 rounding.

# %%
ok, why = gpu.available()
if ok:
    s = lesson.image(160, 48)
    g_img = volkit.render(smoke, s, s, backend="gpu")
    c_img = volkit.render(gpu.cpu_twin(smoke), s, s)
    diff = np.abs(g_img.radiance - c_img.radiance)
    print(f"GPU {g_img.info['seconds']:.2f} s, CPU {c_img.info['seconds']:.2f} s; "
          f"max |GPU - CPU| = {diff.max():.2e}, mean {diff.mean():.2e}")
else:
    print(f"no GPU renderer here: {why}")

# %% [markdown]
# ## Exercise
#
# **Exercise 10** (`exercises/ex10_shadow_ray.py`): write
# `shadow_transmittance(field, points, to_light, distance, lower, upper, step)`,
# the midpoint-rule march from each sample towards its light, and render the
# lit smoke with it: `volkit.render(scene, w, h, shadow=shadow_transmittance)`.
