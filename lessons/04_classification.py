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
# **What you will learn**
#
# * how a transfer function maps a data value to extinction sigma_t and radiance Lv
# * pre- against post-classification (slide 25), and where they differ
# * why a sharp transfer function needs a finer step or pre-integration
# * colour bleeding in pre-classification, label volumes, several volumes in one scene
# * 2D transfer functions over the value and the gradient magnitude (Kniss et al.)
# * a coloured extinction (sigma_t per RGB channel, Beer's law per channel) that tints what lies behind it
#
# **Slides:** 11, 18, 21-25, 31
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
# **Look for** where each preset puts its extinction (the black line) and which colour it gives those values
# (the strip below): that is what a scene rendered with it shows.

# %% [markdown]
# ## Pre- versus post-classification
#
# For an affine sigma_t and a linear filter the two give the same extinction
# (pre-classification weights each voxel's colour by its extinction, see
# "colour bleeding" below, so the colours agree where sigma_t is constant).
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
# **Look for** post-classification finding the thin feature between the two voxels, and pre-classification
# missing it: interpolated optical properties never reach the peak.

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
# **Look for** the band that pre-classification loses and the voxel grid it shows instead; the difference
# panel says where the two orders disagree.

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
# **Look for** the error of the tabulated transfer function falling as the table grows, largest where the
# function bends.

# %% [markdown]
# ## Sharp transfer functions: finer steps, or pre-integration
#
# Post-classification samples `sigma_t(v(t))`, the transfer function squeezed
# along the ray by the data's gradient. A spike of width 0.02 in value is a
# fraction of a voxel wide in space: at the grid's step (half a voxel) the
# samples straddle it or miss it, and the image aliases. Two fixes:
#
# * a finer step: volkit's default now follows the transfer function
#   (`volkit._render.default_step`: two samples across its narrowest feature,
#   mapped through the data's steepest gradient, capped at 8 times the grid's
#   samples), and an explicit `step=` can go finer;
# * **pre-integration** (Engel, Kraus and Ertl 2001, `classify="preintegrated"`):
#   take the value as linear between two samples and look the whole segment up in
#   a table over (front value, back value), integrated once. Every feature the
#   value passes through is in the table, whatever the step.
#
# Below: a smooth blob seen through such a spike, against post-classification
# at a 32 times finer step (converged), all at the grid's step unless said.

# %%
n = lesson.size(40, 24)
g = np.linspace(-1, 1, n)
X, Y, Z = np.meshgrid(g, g, g, indexing="ij")
blob = Volume(np.exp(-(X**2 + Y**2 + Z**2) / 0.5) + 0.1 * np.sin(3 * X), spacing=2 / (n - 1), origin=(-1, -1, -1))
lo, hi = blob.range
c, w = 0.5 * (lo + hi), 0.01 * (hi - lo)  # a spike of full width 0.02 of the value range
blue, yellow = [0.2, 0.5, 1.0], [1.0, 0.8, 0.3]
spike = TransferFunction.from_points([lo, c - w, c, c + w, hi], [0, 0, 20, 0, 0], [blue, blue, yellow, blue, blue])
spike_scene = volkit.Scene(blob, spike, volkit.Camera(eye=(0.3, 0.4, 3.5), target=(0, 0, 0)), background=(0, 0, 0))
grid_step = 0.5 * float(blob.spacing.min())
side = lesson.image(128, 24)
ref = volkit.render(spike_scene, side, side, step=grid_step / 32, threshold=0, progress=False)
table = volkit.preintegrate.Preintegrated(n=256)  # 256 x 256 nodes, as on the GPU (a coarser table misses the spike)
runs = {"post, grid step": dict(step=grid_step), "post, step / 8": dict(step=grid_step / 8),
        "post, default step": dict(), "pre-integrated, grid step": dict(step=grid_step, classify=table)}
volkit.render(spike_scene, 4, 4, classify=table, step=grid_step, progress=False)  # build the table once (cached)
results = {}
for label, kw in runs.items():
    seconds, img = lesson.timed(lambda kw=kw: volkit.render(spike_scene, side, side, threshold=0, progress=False, **kw))
    results[label] = (seconds, float(np.sqrt(np.mean((img.radiance - ref.radiance) ** 2))), img)
fig, axes = plt.subplots(1, 5, figsize=(17, 4.2))
axes[0].imshow(ref.display)
axes[0].set_title("reference (step / 32)")
for ax, (label, (seconds, rmse, img)) in zip(axes[1:], results.items()):
    ax.imshow(img.display)
    ax.set_title(f"{label}\nRMSE {rmse:.4f}, {seconds:.2f} s", fontsize=9)
for ax in axes:
    ax.set_axis_off()
lesson.save(fig, "sharp_transfer")
for label, (seconds, rmse, img) in results.items():
    print(f"{label:28s} step {img.info['step']:.4f}  RMSE {rmse:.4f}  {seconds:.3f} s (median)")

# %% [markdown]
# **Look for** the aliasing (bands and gaps) that a spike in the transfer function leaves at the grid's step,
# what a finer step and pre-integration each remove, and the RMSE and time in each title.

# %% [markdown]
# The table costs about a second to build (once per transfer function and step;
# the GPU uploads it as a 256 x 512 texture and reads it per sample). What error
# remains comes from the value not being linear between samples: it shrinks as
# the step shrinks.
#
# **With lights** (lesson 07) a segment also scatters: `Lv = Le + albedo * S`,
# with `S` the light arriving through the shadow rays. Pre-integration keeps its
# table for `Le` and builds a second one for the albedo
# (`volkit.preintegrate.albedo_table`: the segment's extinction-weighted,
# self-attenuated mean albedo), and takes `S` at the segment's two ends (one
# shadow ray per interval edge), averaged. That is exact where `S` is constant
# along the segment and second order in the step where it changes smoothly; the
# shadow rays themselves are marched samples, so they want a fine `shadow_step`
# through a spike. The same spike, lit from above, all at a fine shadow step:

# %%
lit_spike = TransferFunction.from_points([lo, c - w, c, c + w, hi], [0, 0, 20, 0, 0], [[0, 0, 0]] * 5,
                                         albedo=[[0.9, 0.8, 0.7]] * 5)
lit_scene = volkit.Scene(blob, lit_spike, spike_scene.camera, background=(0, 0, 0),
                         lights=(volkit.light.DirectionalLight((0.3, -0.5, -1), 4.0), volkit.light.AmbientLight(0.05)))
lit_side = lesson.size(48, 12)
lit_kw = dict(threshold=0, progress=False, shadow_step=grid_step / 8)
lit_ref = volkit.render(lit_scene, lit_side, lit_side, step=grid_step / 16, **lit_kw).radiance
for label, kw in {"post, grid step": dict(step=grid_step), "post, step / 2": dict(step=grid_step / 2),
                  "pre-integrated, grid step": dict(step=grid_step, classify=table)}.items():
    img = volkit.render(lit_scene, lit_side, lit_side, **lit_kw, **kw)
    print(f"lit, {label:26s} RMSE {float(np.sqrt(np.mean((img.radiance - lit_ref) ** 2))):.4f}")

# %% [markdown]
# ## Colour bleeding in pre-classification
#
# Pre-classification interpolates classified voxels. Interpolating `sigma_t`
# and `Lv` separately gives a transparent voxel's colour the weight of its
# opaque neighbour: a blue cube in invisible red surroundings turns red at its
# edges. Interpolating `sigma_t` and `sigma_t Lv` and dividing (opacity-weighted
# colour, Wittenbrink, Malzbender and Goss 1998; `volkit.classify.pre`) weights
# each voxel's colour by its extinction, and the red voxels weigh nothing.

# %%
m = 16
a = np.abs(np.linspace(-1, 1, m))
cube = Volume(((a[:, None, None] <= 0.45) & (a[None, :, None] <= 0.45) & (a[None, None, :] <= 0.45)).astype(float),
              spacing=2 / (m - 1), origin=(-1, -1, -1))
red_blue = TransferFunction.from_points([0.0, 0.5, 1.0], [0.0, 0.0, 8.0], [[1, 0, 0], [0, 0, 1], [0, 0, 1]])
cube_scene = volkit.Scene(cube, red_blue, volkit.Camera.orbit(distance=4.0, azimuth=30, elevation=25), background=(0, 0, 0))


def bleeding_pre(volume, transfer, points, reconstruct):
    """Pre-classification without the weights: sigma_t and Lv interpolated separately (the old way)."""
    optical = np.maximum(reconstruct(C.classified_volume(volume, transfer), points), 0.0)
    return reconstruct(volume, points), optical[..., 0], optical[..., 1:4]


side = lesson.image(160, 32)
fig, axes = plt.subplots(1, 2, figsize=(9, 4.6))
for ax, (title, cl) in zip(axes, [("Lv interpolated alone", bleeding_pre), ("opacity-weighted (volkit)", "pre")]):
    img = volkit.render(cube_scene, side, side, classify=cl, progress=False)
    red = img.radiance[..., 0].sum() / max(img.radiance.sum(), 1e-12)
    ax.imshow(img.display)
    ax.set_title(f"{title}\n{100 * red:.0f}% of the light is red", fontsize=10)
    ax.set_axis_off()
lesson.save(fig, "bleeding")

# %% [markdown]
# **Look for** the red fringe where the colour is interpolated alone, and how opacity weighting removes it:
# the share of red light in each title.

# %% [markdown]
# ## Label volumes
#
# A segmentation holds an integer label per voxel, not a measurement: label 1
# is "skull", label 2 "brain", and 1.5 means nothing. `TransferFunction.labels`
# gives each label one colour and extinction (a plateau around each integer),
# and nearest reconstruction keeps every sample on a label; trilinear
# interpolation would pass from label 1 to label 3 through label 2's colour.
# Nearest's boundaries are the faces of the voxel boxes, a staircase.
# `classify="labels"` (`volkit.labels`) interpolates each label's *indicator*
# (1 on its voxels, 0 elsewhere) instead and takes the label with the largest
# weight: every voxel keeps its label, and the boundaries are smooth level sets.

# %%
m = lesson.size(48, 20)
r = np.linalg.norm(np.stack(np.meshgrid(*[np.linspace(-1, 1, m)] * 3, indexing="ij")), axis=0)
seg = Volume(np.select([r < 0.45, r < 0.8], [2.0, 1.0], 0.0), spacing=2 / (m - 1), origin=(-1, -1, -1))
seg = seg.with_data(np.where(np.arange(m)[:, None, None] > m // 2, 0.0, seg.data))  # cut away the front half
organs = TransferFunction.labels([[0, 0, 0], [0.95, 0.9, 0.8], [0.9, 0.3, 0.3]], [0.0, 1.5, 6.0])
seg_scene = volkit.Scene(seg, organs, volkit.Camera.orbit(distance=4.0, azimuth=60, elevation=20), background=(0, 0, 0))
side = lesson.image(160, 32)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.6))
for ax, (filt, how) in zip(axes, [("nearest", "post"), ("trilinear", "post"), ("trilinear", "labels")]):
    # the grid's step for all (trilinear through label ramps would ask the transfer function's finer one)
    ax.imshow(volkit.render(seg_scene, side, side, step=0.5 * float(seg.spacing.min()), reconstruct=filt,
                            classify=how, progress=False).display)
    ax.set_title(f"labels, {filt} reconstruction" if how == "post" else 'classify="labels": interpolated indicators',
                 fontsize=10)
    ax.set_axis_off()
lesson.save(fig, "labels")

# %% [markdown]
# **Look for** the clean label colours with nearest reconstruction, the blend that trilinear interpolation of
# the label numbers makes at the white-red border (a value like 1.5 is no organ at all); on the right the same
# clean colours with rounded instead of stair-stepped edges.

# %% [markdown]
# ## 2D transfer functions: value x gradient magnitude (Kniss et al. 2001)
#
# A 1D transfer function sees the value alone. Below, a sphere of material B
# (values 0.45 .. 0.55, a gentle drift as any scanned material has) sits beside
# a sphere of material C (value 1) in A (value 0). The A-C boundary is a smooth
# ramp from 0 to 1: it passes through B's values, and any 1D function that
# shows B paints a shell of B's colour around C. Inside a material the
# gradient is small, across a boundary large, so Kniss, Kindlmann and Hansen
# classify by the pair (value, |grad f|): `volkit.TransferFunction2D`, rendered
# with `classify="post2d"` (the gradient: central differences at the nodes,
# reconstructed with the render's filter). The joint histogram shows why it
# works: materials are blobs at |grad| = 0, a boundary between two materials
# an arch joining them (here a straight line at the ramp's slope, 1 / width,
# with rounded corners) -- the A-C arch crosses B's value high above B's blob.
# A box over B's blob picks B; Kniss's triangle widget (apex at zero gradient)
# picks the A-C boundary above the A-B one.

# %%
from volkit import BoxWidget, TransferFunction2D, TriangleWidget

n = lesson.size(40, 16)
g = np.linspace(-1, 1, n)
X, Y, Z = np.meshgrid(g, g, g, indexing="ij")


def shell(r, radius, width):
    """1 inside, 0 outside, a linear ramp of ``width`` across the surface (|grad| = 1 / width)."""
    return np.clip((radius + 0.5 * width - r) / width, 0.0, 1.0)


r_b = np.sqrt((X + 0.5) ** 2 + Y**2 + Z**2)
r_c = np.sqrt((X - 0.5) ** 2 + Y**2 + Z**2)
three = Volume((0.5 + 0.05 * Y / 0.3) * shell(r_b, 0.3, 0.3) + shell(r_c, 0.3, 0.2),
               spacing=2 / (n - 1), origin=(-1, -1, -1), name="A, B and C")
grad = np.linalg.norm(R.gradient_volume(three).data, axis=-1)
b_box = BoxWidget((0.4, 0.6), (0.0, 1.0), 6.0, yellow)
ac_tri = TriangleWidget(0.5, 0.35, (2.5, 6.0), 30.0, blue)  # A-C: |grad| = 1 / 0.2; A-B: at most 0.55 / 0.3
box_2d = TransferFunction2D.from_widgets([b_box], (0, 1), (0, 6.0), name="B box")
two_d = TransferFunction2D.from_widgets([b_box, ac_tri], (0, 1), (0, 6.0), name="B box + A-C triangle")
one_d = TransferFunction.from_points([0, 0.38, 0.4, 0.6, 0.62, 1], [0, 0, 6, 6, 0, 0], [yellow] * 6)
cam3 = volkit.Camera(eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.2)
side = lesson.image(160, 24)
step3 = lesson.size(0.25, 0.5) * float(three.spacing.min())  # the box's sharp edges would ask a finer default
renders = {"1D: a box over B's values": volkit.render(volkit.Scene(three, one_d, cam3), 2 * side, side, step=step3,
                                                      progress=False)}
for title, tf in [("2D: the box, |grad| <= 1", box_2d), ("2D: box + triangle", two_d)]:
    renders[title] = volkit.render(volkit.Scene(three, tf, cam3), 2 * side, side, classify="post2d", step=step3,
                                   progress=False)
fig, axes = plt.subplots(1, 4, figsize=(13, 2.9), gridspec_kw={"width_ratios": [1.1, 1.5, 1.5, 1.5]})
h, ve, ge = np.histogram2d(three.data.ravel(), grad.ravel(), bins=lesson.size((64, 48), (32, 24)),
                           range=((0, 1.05), (0, 6.0)))
axes[0].imshow(np.log1p(h.T), origin="lower", extent=(ve[0], ve[-1], ge[0], ge[-1]), aspect="auto", cmap="magma")
(v0, v1), (g0, g1) = b_box.value, b_box.gradient
axes[0].plot([v0, v1, v1, v0, v0], [g0, g0, g1, g1, g0], color=yellow, lw=2, label="box: material B")
c, hw, (t0, t1) = ac_tri.center, ac_tri.half_width, ac_tri.gradient
axes[0].plot([c - hw * t0 / t1, c - hw, c + hw, c + hw * t0 / t1, c - hw * t0 / t1], [t0, t1, t1, t0, t0], color=blue,
             lw=2, label="triangle: A-C boundary")
axes[0].plot([c, c - hw * t0 / t1], [0, t0], color=blue, lw=1, ls=":")
axes[0].plot([c, c + hw * t0 / t1], [0, t0], color=blue, lw=1, ls=":")
axes[0].set_xlabel("data value")
axes[0].set_ylabel("|grad f| (value per world unit)")
axes[0].set_title("joint histogram, log(1 + count)", fontsize=10)
axes[0].legend(loc="upper right", fontsize=8)
c_side = (np.arange(2 * side) + 0.5) / side - 1.0 > 0.1  # the image columns of C's sphere (right half)
for ax, (title, img) in zip(axes[1:], renders.items()):
    ax.imshow(img.display)
    ax.set_title(f"{title}\nmean opacity over C's half: {1 - float(img.transmittance[:, c_side].mean()):.3f}", fontsize=10)
    ax.set_axis_off()
lesson.save(fig, "transfer_2d")
for title, img in renders.items():
    print(f"{title:28s} opacity over C's half {1 - float(img.transmittance[:, c_side].mean()):.4f}")

# %% [markdown]
# What to look for: on the left of each image B, on the right C. The 1D box
# lights a yellow shell around C, the A-C boundary where it passes 0.4 .. 0.6,
# and no 1D function removes it without removing B (they hold the same values;
# `tests/test_transfer2d.py` proves the boundary keeps at least 1/20 of B's
# optical depth in a volume like this, whatever the function). The 2D box keeps
# B and drops the shell: over C's half the opacity falls to 0. Adding the
# triangle draws the A-C boundary in blue instead, a shell whose thickness in
# space does not depend on the boundary's contrast (the widget opens with the
# gradient). B's own rim (the A-B boundary, |grad| 1.5 .. 1.8) is in neither widget,
# so B looks smaller. In the histogram the blobs at |grad| = 0 are the
# materials; every boundary is a line or arch above them.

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
# **Look for** the blob and the fog composited in one march where they overlap: the blob seen through the fog,
# not pasted on top of it.

# %% [markdown]
# ## Coloured extinction: a medium that tints what lies behind it
#
# One sigma_t dims every channel alike: behind a grey medium a white
# background turns grey. Give sigma_t one value per RGB channel (control
# points of shape (n, 3)) and each channel has its own transmittance,
# T_c = exp(-integral of sigma_c dt): a medium that absorbs blue most tints
# white light orange, as tea or stained glass do. The marchers keep T per
# channel (`front_to_back`, `left_riemann`, `trapezoid` and `closed_form`, on
# the CPU and the GPU), `Image.transmittance` holds the three, and early
# termination waits until every channel is below the threshold. Surfaces in
# the medium are seen through T_c and lit through shadow rays with one
# transmittance per channel too (lesson 13). The stages that carry one
# transmittance (gradient shading, the projections, pre-classification, the
# isosurface in the medium, the path tracer) refuse it by name rather than
# average the channels.

# %%
tea = gaussian_blobs(shape=(24, 24, 24), sigmas=(0.35,))
dark = [[0, 0, 0], [0, 0, 0]]  # no emission: only what the medium lets through
media = [("grey: sigma_t = 2.4", TransferFunction.from_points([0, 1], [0, 2.4], dark)),
         ("tinted: sigma_t = (0.8, 2.4, 5.0)", TransferFunction.from_points([0, 1], [[0, 0, 0], [0.8, 2.4, 5.0]], dark))]
cam = volkit.Camera.orbit(distance=3.5, azimuth=30, elevation=15, fov=40)
fig, axes = plt.subplots(1, 3, figsize=(13, 4.2))
for ax, (title, tf) in zip(axes, media):
    img = volkit.render(volkit.Scene(tea, tf, cam, background=(1, 1, 1)), size, size, progress=False)
    ax.imshow(img.display)
    ax.set_title(title, fontsize=10)
    ax.set_axis_off()
row = img.transmittance[size // 2]  # the tinted render's middle row: T per channel
for c, colour in enumerate("rgb"):
    axes[2].plot(row[:, c], colour, label=f"T_{colour}")
axes[2].set_xlabel("pixel column")
axes[2].set_title("tinted: T per channel, middle row", fontsize=10)
axes[2].legend()
lesson.save(fig, "tinted_medium")

# %% [markdown]
# **Look for** the white background turned orange behind the tinted medium and grey behind the grey one,
# and the three transmittances apart wherever the medium is: red passes most, blue least.

# %% [markdown]
# Under a light the tint acts twice more. Each shadow ray has three
# transmittances to the light, T_light,c, so the light scattered towards the
# eye, albedo * phase * E_c * T_light,c, is coloured on its way in, and the
# camera ray's T_c colours it again on its way out (`volkit.light`; the GPU
# does the same in `lights.glsl`). And where the medium is thin, the channel
# it stops most is the one it scatters most (a sample scatters
# sigma_c * albedo of the light it receives).

# %%
lit_size = lesson.size(96, 24)
sun = (volkit.light.DirectionalLight(tuple(cam.right), (10.0, 10.0, 10.0)),)  # white light, left to right on screen
fig, axes = plt.subplots(1, 2, figsize=(8.6, 4.2))
for ax, (title, sigma) in zip(axes, [("grey: sigma_t = 2.4", [0, 2.4]),
                                     ("tinted: sigma_t = (0.8, 2.4, 5.0)", [[0, 0, 0], [0.8, 2.4, 5.0]])]):
    lit_tf = TransferFunction.from_points([0, 1], sigma, dark, albedo=[[0.9] * 3] * 2)  # a white albedo
    img = volkit.render(volkit.Scene(tea, lit_tf, cam, lights=sun), lit_size, lit_size, step=0.08, shadow_step=0.08,
                        progress=False)
    ax.imshow(img.display)
    ax.set_title(title + ", lit from the left", fontsize=10)
    ax.set_axis_off()
lesson.save(fig, "tinted_medium_lit")

# %% [markdown]
# **Look for** the grey medium bright on its lit left side and dim on its right; the tinted one blue at its thin lit
# rim (blue scatters most) and orange deeper in, where only red light is left after the way in and out: the blue
# sky and the red low sun of the same air.

# %% [markdown]
# ## Exercise
#
# **Exercise 2** (`exercises/ex02_classify.py`): implement the transfer-function
# lookup and both classification orders, `pre` and `post`, with the signature
# `classify(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)`.
#
# **Exercise 21** (`exercises/ex21_preintegration.py`): one entry of the
# pre-integration table by brute force, `segment(transfer, front, back, length,
# pieces)`: cut the segment into pieces, classify their middles and composite
# them front to back; `volkit.preintegrate.preintegration_table` computes all
# entries at once.
#
# **Exercise 23** (`exercises/ex23_transfer2d.py`): the bilinear lookup of a 2D
# transfer function's table, `lookup(table, domain, gradient_range, value,
# gradient)`, clamped at the edges; wrap it in a `TransferFunction2D` and render
# the scene above with `classify="post2d"`.
#
# **Exercise 29** (`exercises/ex29_lit_preintegration.py`): the light a lit
# segment scatters, `lit_emission(emission, albedo, S_front, S_back)`, the
# formula `Lv = Le + albedo * (S_front + S_back) / 2` of the section on lights
# above; render the lit spike with `classify=YourPreintegrated()`.
