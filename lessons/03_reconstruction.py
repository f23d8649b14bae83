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
# # Lesson 3: Reconstruction filters
#
# **What you will learn**
#
# * trilinear interpolation as successive linear interpolations (slides 19-20)
# * what nearest, trilinear and Catmull-Rom reconstruction look like on one slice
# * how fast each filter's error falls as the grid is refined (its order)
# * how the filter shows in a rendered image
#
# **Slides:** 16, 18-20
#
# A volume is a 3-D lattice of samples (slide 16). To render it we need its
# value *between* the samples: the **reconstruction filter** (slide 18).
#
# * **Nearest neighbour** treats the samples as *cell-centred*: each sample fills
#   the box of half a spacing around its node. Cheap, blocky, first-order.
# * **Trilinear** treats them as *node-centred* and interpolates linearly along
#   x, then y, then z (slides 19-20). Continuous, second-order.
# * **Catmull-Rom** (tricubic) uses 4 x 4 x 4 samples; smooth (C1) and third-order,
#   at 8 times the memory traffic of trilinear.
#
# In volkit each filter is a function `filter(volume, points) -> values`; the
# renderer takes it as an argument, so your own trilinear (exercise 1) drops in.

# %%
import inspect

import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import Volume
from volkit import reconstruct as R
from volkit.acquire import marschner_lobb
from volkit.lesson import setup

lesson = setup("03_reconstruction")

# %% [markdown]
# ## Trilinear interpolation as successive linear interpolations
#
# Slide 20 writes the eight-term formula of slide 19 as seven `lerp`s. This is
# volkit's reference, verbatim:

# %%
src = inspect.getsource(R.trilinear)
print(src[src.index("    c00 ="):])

# %% [markdown]
# ## One slice, three filters
#
# The Marschner-Lobb signal (Marschner and Lobb, 1994) sampled at 41^3 sits close
# to the Nyquist limit, so the filters differ visibly. We reconstruct the slice
# z = 0 on a fine grid and compare with the analytic function.

# %%
n_fine = lesson.size(300, 120)
vol = marschner_lobb(shape=(41, 41, 41))
ax1 = np.linspace(-1, 1, n_fine)
X, Y = np.meshgrid(ax1, ax1, indexing="xy")
pts = np.stack([X, Y, np.zeros_like(X)], axis=-1)
truth = marschner_lobb.field(pts)
fig, axes = plt.subplots(2, 4, figsize=(14, 7), sharex=True, sharey=True, constrained_layout=True)
axes[0, 0].imshow(truth, origin="lower", extent=(-1, 1, -1, 1), cmap="viridis", vmin=0, vmax=1)
axes[0, 0].set_title("analytic")
axes[1, 0].set_axis_off()
for col, (name, filt) in enumerate(R.FILTERS.items(), start=1):
    rec = filt(vol, pts)
    err = np.abs(rec - truth)
    axes[0, col].imshow(rec, origin="lower", extent=(-1, 1, -1, 1), cmap="viridis", vmin=0, vmax=1)
    axes[0, col].set_title(name)
    im = axes[1, col].imshow(err, origin="lower", extent=(-1, 1, -1, 1), cmap="magma", vmin=0, vmax=0.3)
    axes[1, col].set_title(f"|error| max {err.max():.3f}\nmean {err.mean():.4f}")
fig.colorbar(im, ax=axes[1, 1:], shrink=0.8, label="absolute error")
fig.suptitle("Marschner-Lobb at 41^3, slice z = 0")
lesson.save(fig, "filters_slice")

# %% [markdown]
# **Look for** the blocks of nearest neighbour and the damped outer rings of trilinear, and in the bottom row
# (one colour scale for all three) the error falling from nearest to trilinear to Catmull-Rom, largest where
# the rings are finest.

# %% [markdown]
# ## Convergence: how fast does the error fall?
#
# Halving the spacing h should divide the error by 2 (nearest), 4 (trilinear) or
# 8 (Catmull-Rom) on a smooth field. We measure it on a smooth test function at
# points away from the border.

# %%
f = lambda p: np.sin(2.1 * p[..., 0]) * np.cos(1.7 * p[..., 1]) + 0.5 * np.sin(1.3 * p[..., 2])
probe = np.random.default_rng(0).uniform(-0.5, 0.5, (lesson.size(20000, 3000), 3))
ns = [9, 17, 33, 65] if lesson.quick else [9, 17, 33, 65, 129]
errors = {name: [] for name in R.FILTERS}
for n in ns:
    g = np.linspace(-1, 1, n)
    P = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1)
    v = Volume(f(P), spacing=2 / (n - 1), origin=(-1, -1, -1))
    for name, filt in R.FILTERS.items():
        errors[name].append(np.abs(filt(v, probe) - f(probe)).max())
hs = 2 / (np.array(ns) - 1)
fig, ax = plt.subplots(figsize=(6, 4.5))
for name, e in errors.items():
    order = np.polyfit(np.log(hs), np.log(e), 1)[0]
    ax.loglog(hs, e, "o-", label=f"{name}: slope {order:.2f}")
ax.set_xlabel("grid spacing h")
ax.set_ylabel("max |error|")
ax.grid(alpha=0.3, which="both")
ax.legend()
ax.set_title("Reconstruction error vs spacing")
lesson.save(fig, "filters_convergence")
for name, e in errors.items():
    print(f"{name:12s} errors: " + ", ".join(f"{x:.2e}" for x in e))

# %% [markdown]
# **Look for** the slope of each line on the log-log chart: the order of the filter, about 1 for nearest, 2
# for trilinear and higher for Catmull-Rom.

# %% [markdown]
# ## In the renderer
#
# The same scene rendered with each filter: nearest shows the voxel cubes,
# trilinear shows the grid in the iso-band, Catmull-Rom is smoother but costs more.

# %%
scene = volkit.load_scene("marschner_lobb")
size = lesson.image(256, 72)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
for ax, name in zip(axes, R.FILTERS):
    img = volkit.render(scene, size, size, reconstruct=name)
    ax.imshow(img.display)
    ax.set_title(f"{name}: {img.info['seconds']:.2f} s")
    ax.set_axis_off()
lesson.save(fig, "filters_render")

# %% [markdown]
# **Look for** the voxel cubes of nearest reconstruction, the grid that trilinear leaves in the iso-band, the
# smoother Catmull-Rom, and the render time of each in its title.

# %% [markdown]
# ## Exercise
#
# **Exercise 1** (`exercises/ex01_trilinear.py`): implement `trilinear(volume, points)`
# with successive linear interpolations. The autograder compares it with the
# reference on random points, on linear fields (which must come out exact) and
# inside the renderer.
