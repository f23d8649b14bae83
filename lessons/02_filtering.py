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
# # Lesson 2: Loading, filtering and resampling
#
# **What you will learn**
#
# * how to store a scan with its spacing and orientation and load it back
# * window and level: which values the display shows
# * what Gaussian, median and edge-preserving bilateral denoising keep and lose
# * how to clean non-finite values, resample to isotropic voxels and crop
#
# **Slides:** 10
#
# Raw data is rarely ready to render (slide 10). It has to be **loaded** with the right spacing
# and orientation, **cleaned** (noise, non-finite values), mapped to a useful **value window**
# and **resampled** to the grid the renderer wants. Each step in `volkit.filters` takes a
# `Volume` and returns one, and reports what it changed where that matters.
#
# Exercise 9 is the edge-preserving bilateral filter.

# %%
import warnings

import matplotlib.pyplot as plt
import numpy as np

from volkit import Volume, filters
from volkit import io as vio
from volkit.acquire import ct
from volkit.lesson import setup

lesson = setup("02_filtering")
N = lesson.size(128, 64)


def show(ax, vol, title="", k=None, **kw):
    k = vol.shape[2] // 2 if k is None else k
    lo, hi = vol.bounds
    ax.imshow(vol.data[:, :, k].T, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), **kw)
    ax.set_title(title, fontsize=8)
    ax.set_xticks([]), ax.set_yticks([])


# %% [markdown]
# ## A CT scan, saved and loaded back
#
# We scan the head phantom at a low dose, reconstruct it, and store it in Hounsfield units as
# NIfTI, the file a scanner pipeline would hand us. `volkit.io.load` reads it back with its
# spacing and orientation (NIfTI's world space is RAS); with `return_info=True` it says how.
# The file goes to this lesson's output folder, never next to any input.

# %%
bounds = ((-10.0, -10.0, -1.5), (10.0, 10.0, 1.5))
truth_mu = ct.shepp_logan((N, N, 4), bounds=bounds, supersample=2)
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    sino = ct.add_photon_noise(ct.radon(truth_mu, lesson.size(180, 90)), 2e4, seed=0)
scan_hu = ct.fbp(sino).with_data(ct.mu_to_hu(ct.fbp(sino).data), name="ct")
path = vio.save(scan_hu, lesson.out / "ct_scan.nii.gz")
loaded, info = vio.load(path, return_info=True)
print(loaded)
print(f"format {info.format}, world space {info.space}, flipped axes {info.flipped}")
truth_hu = truth_mu.with_data(ct.mu_to_hu(truth_mu.data))

# %% [markdown]
# ## Window and level
#
# CT values span -1000 HU (air) to +1000 HU (bone); the eye separates a few dozen grey levels.
# A **window** of width W around a **level** L maps [L - W/2, L + W/2] to black..white and clips
# the rest: the brain window (W 80, L 40) shows soft tissue, the bone window (W 1800, L 400) the skull.

# %%
fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
show(axes[0], filters.normalize(loaded), "min-max normalised", cmap="gray")
for ax, preset in zip(axes[1:], ("brain", "bone")):
    win, rep = filters.window_level(loaded, preset=preset, return_report=True)
    show(ax, win, f"{preset} window W{rep.details['window']:g} L{rep.details['level']:g}\n"
         f"{100 * rep.fraction:.0f} % of voxels clipped", cmap="gray", vmin=0, vmax=1)
lesson.save(fig, "window_level")

# %% [markdown]
# **Look for** how each window shows a different tissue: the brain window spreads the few HU of soft tissue
# over the grey scale and clips the skull, the bone window shows the skull and flattens the brain; each title
# gives the share of voxels clipped.

# %% [markdown]
# ## Noise reduction
#
# Three filters on the noisy scan, compared with the phantom (which we know here):
#
# * **Gaussian**: a weighted mean of the neighbourhood; removes noise and blurs edges.
# * **Median**: the middle value of the 3x3x3 neighbourhood; removes outliers, keeps steps,
#   but erases any structure thinner than half its window (two voxels), as the skull is here.
# * **Bilateral** (exercise 9): a Gaussian whose weights also fall with the *value* difference,
#   so it averages within tissues but not across edges (Tomasi & Manduchi 1998).
#
# The table reports the error against the phantom in two places, because the filters trade one
# for the other: in the **soft tissue** inside the skull, what denoising is for, and in the
# **skull band** (the bone and the voxels next to it), a shell only one to three voxels thick
# here, whose +1000 HU step any blurring filter spreads out. Over the whole head the skull
# band's errors, several times those in the tissue, dominate the RMSE, so a single number
# would rank the Gaussian and the median below the noisy scan. It also gives the noise (standard deviation)
# inside the uniform brain tissue; the figure uses the subdural window (W 200, L 75).

# %%
from scipy.ndimage import binary_dilation, binary_erosion  # noqa: E402

head = truth_mu.data > 0
skull = binary_dilation(truth_hu.data > 300, np.ones((3, 3, 1))) & head  # bone and its in-plane neighbours
tissue = head & ~skull
brain = binary_erosion(np.abs(truth_hu.data - 40) < 1, np.ones((3, 3, 1)), iterations=2)
h = loaded.spacing[0]
candidates = {
    "noisy": loaded,
    "gaussian 1 voxel": filters.gaussian(loaded, h),
    "median 3": filters.median(loaded, 3),
    "bilateral": filters.bilateral(loaded, 1.5 * h, 80.0),
}
fig, axes = plt.subplots(1, 5, figsize=(14, 3.2))
show(axes[0], filters.window_level(truth_hu, preset="subdural"), "phantom", cmap="gray", vmin=0, vmax=1)
print(f"{'filter':18s} {'RMSE tissue (HU)':>17s} {'RMSE skull (HU)':>16s} {'brain noise (HU)':>17s}")
for ax, (name, vol) in zip(axes[1:], candidates.items()):
    err = vol.data - truth_hu.data
    rmse_tissue, rmse_skull = (np.sqrt(np.mean(err[m] ** 2)) for m in (tissue, skull))
    noise = vol.data[brain].std()
    print(f"{name:18s} {rmse_tissue:17.1f} {rmse_skull:16.1f} {noise:17.1f}")
    show(ax, filters.window_level(vol, preset="subdural"),
         f"{name}: noise {noise:.0f} HU\nRMSE tissue {rmse_tissue:.0f} HU, skull {rmse_skull:.0f} HU",
         cmap="gray", vmin=0, vmax=1)
lesson.save(fig, "denoising")

# %% [markdown]
# **Look for** the noise inside the brain tissue falling with every filter while the thin skull tells them
# apart: the Gaussian spreads it and the median erases part of it (their skull error grows past the noisy
# scan's), the bilateral keeps it. The titles give both errors.

# %% [markdown]
# ## Non-finite values
#
# Files sometimes carry NaN (missing detector data, division by zero in a pipeline) or
# infinities. A `Volume` refuses them, so the loader raises a clear error unless asked to
# replace them, and `clean_nonfinite` says exactly how many it replaced.

# %%
raw = loaded.data.copy()
rng = np.random.default_rng(1)
raw[tuple(rng.integers(0, n, 25) for n in raw.shape)] = np.nan
raw[0, 0, 0] = np.inf
try:
    Volume(raw)
except ValueError as exc:
    print("Volume(raw):", exc)
clean, report = filters.clean_nonfinite(raw, method="nearest")
print(report)

# %% [markdown]
# ## Resampling to isotropic voxels
#
# Clinical scans often have thick slices. We take a thick-slice scan of the phantom (here:
# every fourth slice of a finer one, spacing 4x larger in z) and resample it to isotropic
# voxels with each reconstruction filter (lesson 3), comparing with the phantom's analytic
# values at the new nodes (RMSE in HU; the sharp skull edges dominate it).

# %%
fine = ct.shepp_logan((N // 2, N // 2, 33), bounds=((-10, -10, -8), (10, 10, 8)), supersample=2, units="hu")
thick = Volume(fine.data[:, :, ::4], spacing=fine.spacing * [1, 1, 4], origin=fine.origin, name="thick")
print(f"thick slices: shape {thick.shape}, spacing {np.round(thick.spacing, 3).tolist()} cm")
fig, axes = plt.subplots(1, 4, figsize=(13, 3.2))
j = fine.shape[1] // 2


def side(ax, vol, title):
    lo, hi = vol.bounds
    ax.imshow(filters.window_level(vol, preset="bone").data[:, j, :].T, origin="lower", cmap="gray",
              extent=(lo[0], hi[0], lo[2], hi[2]), aspect="equal")
    ax.set_title(title, fontsize=8), ax.set_xticks([]), ax.set_yticks([])


side(axes[0], fine, "fine phantom (x-z)")
for ax, filt in zip(axes[1:], ("nearest", "trilinear", "catmull_rom")):
    iso, rep = filters.resample(thick, "isotropic", reconstruct=filt, return_report=True)
    err = np.sqrt(np.mean((iso.data - ct.shepp_logan.field(iso.grid_points(), units="hu")) ** 2))
    side(ax, iso, f"{filt}: {rep.details['old_shape']} -> {rep.details['new_shape']}\nRMSE {err:.0f} HU")
    print(f"{filt:12s} RMSE {err:.1f} HU")
lesson.save(fig, "resample_isotropic")

# %% [markdown]
# **Look for** the thick-slice steps along z in the side view, how each reconstruction filter fills them in
# when resampling to isotropic voxels, and its RMSE in HU in the title.

# %% [markdown]
# ## Cropping
#
# Keeping only the region of interest saves memory and rendering time. `crop` takes a world
# box (None for no limit) and keeps the nodes inside it, with the origin moved accordingly.

# %%
roi, rep = filters.crop(loaded, lower=(-7, -2, None), upper=(7, 9.5, None), return_report=True)
print(roi)
print(rep)

# %% [markdown]
# **Exercise 9.** Write `bilateral(volume, sigma_spatial, sigma_range)` in
# solutions/ex09_denoise.py and use it in place of `filters.bilateral` above. Try a
# `sigma_range` of 30 HU and 1000 HU (above: 80 HU, about 2.5x the noise): what happens to the noise, and to the edges?
