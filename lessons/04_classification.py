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
# # Lesson 4: Classification -- from data values to optical properties
#
# Measured values ("weird values", slide 12) mean nothing optically. The
# **classification** (mapping) stage turns them into optical properties
# (slide 22): here the extinction coefficient sigma_t (per world unit) and the
# volume radiance Lv (RGB).
#
# * A **transfer function** is an empirical, task-specific mapping (slide 24),
#   stored as control points and interpolated in between -- or an analytic function.
# * A **physical mapping** (slide 23) derives the properties from the physics
#   (soot concentration to density, temperature to blackbody emission).
# * **Pre-classification** classifies the voxels, then interpolates the optical
#   properties; **post-classification** interpolates the value, then classifies (slide 25).

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import TransferFunction, Volume
from volkit import classify as C
from volkit import reconstruct as R
from volkit.lesson import setup

lesson = setup("04_classification")

# %% [markdown]
# ## The presets
#
# Each preset lives on [0, 1] and is rescaled to a scene's value range. The top
# of each panel shows sigma_t, the strip below it the radiance colour.

# %%
names = sorted(volkit.TRANSFER_PRESETS)
fig, axes = plt.subplots(len(names), 1, figsize=(7, 1.35 * len(names)), sharex=True)
x = np.linspace(0, 1, 512)
for ax, name in zip(axes, names):
    tf = TransferFunction.preset(name)
    s, e = tf(x)
    top = max(s.max(), 1e-9)
    ax.set_facecolor("0.88")  # a white radiance strip (the uniform preset) shows against grey
    ax.imshow(np.clip(e, 0, 1)[None], extent=(0, 1, 0, 0.25 * top), aspect="auto")
    ax.plot(x, s, "k", lw=1.5)
    ax.set_ylabel(name, rotation=0, ha="right", va="center")
    ax.set_ylim(0, 1.15 * top)  # a constant sigma_t (uniform) stays off the frame
axes[-1].set_xlabel("data value (normalised)")
fig.suptitle("transfer-function presets: sigma_t (line) and radiance Lv (colour)")
lesson.save(fig, "presets")

# %% [markdown]
# ## Pre- versus post-classification
#
# For an affine transfer function and a linear filter the two are identical.
# For a transfer function with a narrow feature they are not: the feature can
# lie *between* two voxel values, where only post-classification finds it.
# Consider one cell whose two voxels hold 0 and 1 and the `band` preset with
# its peak at 0.5:

# %%
vol = Volume(np.stack([np.zeros((2, 2)), np.ones((2, 2))]))
band = TransferFunction.preset("band")
xs = np.linspace(0, 1, 201)
pts = np.stack([xs, np.full_like(xs, 0.5), np.full_like(xs, 0.5)], axis=-1)
fig, ax = plt.subplots(figsize=(6, 3.5))
ax.plot(xs, C.post(vol, band, pts, R.trilinear)[1], label="post: classify(interpolate(value))")
ax.plot(xs, C.pre(vol, band, pts, R.trilinear)[1], label="pre: interpolate(classify(voxels))")
ax.set_xlabel("x inside the cell")
ax.set_ylabel("sigma_t")
ax.legend()
ax.set_title("a thin feature between two voxels")
lesson.save(fig, "pre_post_cell")

# %% [markdown]
# The same in a rendered image: the Marschner-Lobb signal with a band transfer
# function. Pre-classification loses most of the band and shows the voxel grid.

# %%
scene = volkit.load_scene("marschner_lobb")
size = lesson.image(256, 64)
post_img = volkit.render(scene, size, size, classify="post")
pre_img = volkit.render(scene, size, size, classify="pre")
fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
axes[0].imshow(post_img.display)
axes[0].set_title("post-classification")
axes[1].imshow(pre_img.display)
axes[1].set_title("pre-classification")
diff = np.abs(post_img.radiance - pre_img.radiance).max(axis=-1)
im = axes[2].imshow(diff, cmap="magma")
axes[2].set_title(f"|difference|, max {diff.max():.2f}")
fig.colorbar(im, ax=axes[2], shrink=0.8)
for ax in axes:
    ax.set_axis_off()
lesson.save(fig, "pre_post_render")

# %% [markdown]
# ## Lookup tables
#
# The GPU stores a transfer function as a 1-D texture of n entries. Sampling it
# with linear filtering is the piecewise-linear function through n evenly spaced
# samples (`TransferFunction.tabulate(n)`): it misses control points that fall
# between table entries by at most slope * h / 2.

# %%
fire = TransferFunction.preset("fire", density=4.0)
xs = np.linspace(0, 1, 4001)
fig, ax = plt.subplots(figsize=(6, 3.5))
for n in (8, 32, 256):
    err = np.abs(fire.tabulate(n)(xs)[0] - fire(xs)[0])
    ax.semilogy(xs, err + 1e-16, label=f"n = {n}, max {err.max():.2e}")
ax.set_xlabel("value")
ax.set_ylabel("|sigma_t error|")
ax.legend()
ax.set_title("tabulated transfer function error")
lesson.save(fig, "table_error")

# %% [markdown]
# ## Several volumes at once (slide 11)
#
# Two data sets on their own grids -- say a CT and a functional scan -- can be
# rendered together: where they overlap, extinctions add and the radiance is
# the extinction-weighted mean (`volkit.multi`).

# %%
from volkit import multi
from volkit.acquire import exponential_fog, gaussian_blobs

blob = gaussian_blobs(shape=(48, 48, 48), bounds=((-0.6, -0.6, -0.6), (0.6, 0.6, 0.6)), sigmas=(0.25,))
fog = exponential_fog(shape=(24, 24, 24), bounds=((-1, -1, -1), (1, 1, 1)), density=1.0, height_scale=0.4)
layers = [(blob, TransferFunction.preset("fire", density=6.0)),
          (fog, TransferFunction.from_points([0, 1], [0, 1.5], [[0.2, 0.35, 0.6], [0.5, 0.7, 1.0]]))]
cam = volkit.Camera.orbit(distance=4.0, azimuth=30, elevation=15, fov=40)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.4))
for ax, (title, ls) in zip(axes, [("blob alone", layers[:1]), ("fog alone", layers[1:]), ("both, overlapping", layers)]):
    img = volkit.render(multi.scene(ls, cam), size, size, classify=multi.classifier(ls))
    ax.imshow(img.display)
    ax.set_title(title)
    ax.set_axis_off()
lesson.save(fig, "multi_volume")

# %% [markdown]
# ## Exercise
#
# **Exercise 2** (`exercises/ex02_classify.py`): implement the transfer-function
# lookup and both classification orders, `pre` and `post`, with the signature
# `classify(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)`.
