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
# # Lesson 5: Ray marching the emission-absorption model
#
# **What you will learn**
#
# * Beer's law and its closed form for a homogeneous medium (slides 30-31)
# * the front-to-back loop of slide 36, sample by sample along one ray
# * the marched ray on the axial, coronal and sagittal slices of a CT scan, through a window
# * how the error falls with the step size: midpoint against left Riemann sums
# * what too large a step does to an image
# * early ray termination (slide 42): the work it saves and the error it may cost
# * the last stage of the pipeline (slide 8): tone mapping and gamma, from linear radiance to the screen
#
# **Slides:** 8-10, 30-31, 34-36, 42
#
# **Beer's law** (slides 30-31): through a segment of constant extinction
# sigma the transmittance is T = exp(-sigma (x1 - x0)), and a medium of constant
# volume radiance Lv adds (1 - T) Lv:
#
#     L(x0) = (1 - T) Lv + T L(x1)
#
# For a heterogeneous medium we cut the ray into intervals, assume each is
# homogeneous and substitute recursively (slide 35). Front to back, that is the
# loop of slide 36:
#
#     L = 0; T = 1; t = t_enter
#     while t < t_exit:
#         dt = min(t_step, t_exit - t)
#         P  = origin + (t + dt/2) * direction
#         b  = exp(-sigma(P) * dt)
#         L += T * (1 - b) * Lv(P)
#         T *= b
#         t += t_step
#     L += T * background

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import march as M
from volkit.figures import ray_figure
from volkit.lesson import setup

lesson = setup("05_ray_marching")
scene = volkit.load_scene(lesson.scene or "blobs")
size = lesson.image(256, 96)

# %% [markdown]
# ## One ray, sample by sample
#
# `volkit.trace` records every sample of one pixel's ray with exactly the
# positions the image renderer uses, so the traced L equals the pixel.

# %%
image = volkit.render(scene, size, size)
px = (size // 2, size // 2)
record = volkit.trace_pixel(scene, *px, size, size)
fig = ray_figure(image, record, px, title="front-to-back marching, one ray")
lesson.save(fig, "ray")
print("pixel:", image.radiance[px[1], px[0]], " traced L:", record.L)

# %% [markdown]
# **Look for** T falling where sigma_t is large, the contribution T (1 - b) Lv of each sample, and the
# accumulated L reaching the pixel's colour (the dotted lines) once the background term is added.

# %% [markdown]
# ## The ray on the slices: axial, coronal, sagittal
#
# A clinician reads a CT scan slice by slice before anything is rendered: **axial** (z constant),
# **coronal** (y constant) and **sagittal** (x constant), in the radiological convention (the
# patient's right on the screen's left; `volkit.slices` documents the axes). Grey values go through
# a **window** of width W around a **level** L: [L - W/2, L + W/2] maps linearly to black..white and
# the rest is clipped (`slices.window_level`). The brain window W80/L40 in Hounsfield units becomes,
# for this phantom in 1/cm, `preset_window("brain", units="mu")`. On each plane: one pixel's marched
# ray from its entry (dot) to its exit (arrow), where it crosses the plane (circled cross), and its
# samples (filled within half a voxel of the plane); dashed lines mark the other two planes.

# %%
from volkit import slices
from volkit.acquire import ct

n_ct = lesson.size(64, 24)
head = volkit.Scene(ct.shepp_logan((n_ct, n_ct, n_ct)),
                    volkit.TransferFunction.preset("ct_bone", domain=(0.0, 0.4), density=0.3),
                    volkit.Camera.orbit(distance=45.0, azimuth=30, elevation=20, fov=35), name="ct_head")
ray = volkit.trace_pixel(head, 13, 11, 24, 24)  # a pixel of a 24 x 24 view, just off the centre
brain = slices.preset_window("brain", units="mu")
fig = slices.plot_slices(head, ray=ray, window=brain[0], level=brain[1], units="1/cm")
fig.suptitle(f"the marched ray of pixel (13, 11) on the CT slices, brain window W{brain[0]:.4f} L{brain[1]:.4f} 1/cm")
lesson.save(fig, "slices")

# %% [markdown]
# **Look for** on each plane the ray of one pixel from its entry into the head (dot) to its exit (arrow),
# where it crosses the plane, and its samples near the plane: what the march sees, in the slices a clinician
# reads. The window itself is **Exercise 24** (`exercises/ex24_window_level.py`).

# %% [markdown]
# ## A homogeneous medium: the closed form is exact
#
# The `constant` scene is a uniform box. The closed-form integrator takes one
# sample per ray; the marcher takes many and agrees to rounding, because the
# product of exp(-sigma dt) is exp(-sigma l).

# %%
box = volkit.load_scene("constant")
s = lesson.size(128, 48)
cf = volkit.render(box, s, s, march="closed_form")
fb = volkit.render(box, s, s, march="front_to_back", threshold=0)
print(f"closed form vs marcher: max |diff| = {np.abs(cf.radiance - fb.radiance).max():.2e}, "
      f"samples {cf.info['samples']} vs {fb.info['samples']}")

# %% [markdown]
# ## Step size and convergence: midpoint versus left Riemann
#
# The slides sample each interval at its **midpoint**; sampling at its start
# (left Riemann sum) is first-order accurate only. On the exponential fog,
# whose optical depth along a line has a closed form, halving the step divides
# the midpoint error by 4 and the left-Riemann error by 2.

# %%
k, H, base = 1.5, 0.5, -1.0


def fog(p):
    v = k * np.exp(-(p[:, 2] - base) / H)
    return v, v, np.ones((len(p), 3))


o = np.array([[-2.0, -0.3, -1.5]])
d = np.array([[1.0, 0.2, 0.9]]) / np.linalg.norm([1.0, 0.2, 0.9])
te, tx = M.intersect_box(o, d, (-1, -1, -1), (1, 1, 1))
za, zb = o[0, 2] + te[0] * d[0, 2], o[0, 2] + tx[0] * d[0, 2]
T_exact = np.exp(-k * H / d[0, 2] * (np.exp(-(za - base) / H) - np.exp(-(zb - base) / H)))
ns = 2 ** np.arange(2, 10)
steps = (tx[0] - te[0]) / ns
fig, ax = plt.subplots(figsize=(6, 4.5))
for name in ("front_to_back", "left_riemann", "trapezoid"):
    err = [abs(M.MARCHERS[name](fog, o, d, te, tx, h, np.zeros(3), threshold=0).transmittance[0] - T_exact) for h in steps]
    slope = np.polyfit(np.log(steps[2:]), np.log(err[2:]), 1)[0]
    ax.loglog(steps, err, "o-", label=f"{name}: order {slope:.2f}")
ax.set_xlabel("step [world units]")
ax.set_ylabel("|T - T_exact|")
ax.grid(alpha=0.3, which="both")
ax.legend()
ax.set_title("convergence on exponential fog")
lesson.save(fig, "convergence")

# %% [markdown]
# **Look for** the slopes: the midpoint rule converges with order 2, left Riemann sums with order 1, so
# halving the step quarters the midpoint error.

# %% [markdown]
# ## Images: too large a step
#
# Coarse steps show *wood-grain* banding (slices of constant t); jittering the
# start of each ray's sample grid by a hashed offset per pixel trades the
# banding for noise, which averages out over frames.

# %%
s = lesson.size(192, 96)
ml = volkit.load_scene("marschner_lobb")
coarse = 0.12
ref = volkit.render(ml, s, s, step=0.005)
fig, axes = plt.subplots(1, 4, figsize=(15, 4))
for ax, (title, kw) in zip(axes, [("step 0.005 (reference)", dict(step=0.005)), (f"step {coarse}", dict(step=coarse)),
                                   (f"step {coarse}, jittered", dict(step=coarse, seed=1)),
                                   (f"step {coarse}, mean of 8 seeds", None)]):
    if kw is None:
        rad = np.mean([volkit.render(ml, s, s, step=coarse, seed=i).radiance for i in range(8)], axis=0)
    else:
        rad = volkit.render(ml, s, s, **kw).radiance
    ax.imshow(volkit.post.srgb(rad))
    ax.set_title(f"{title}\nRMSE {np.sqrt(np.mean((rad - ref.radiance) ** 2)):.4f}")
    ax.set_axis_off()
lesson.save(fig, "jitter")

# %% [markdown]
# **Look for** the wood-grain bands that the coarse step leaves, the noise that jittering the first sample
# trades them for, and the RMSE against the fine step in each title.

# %% [markdown]
# ## Early ray termination (slide 42)
#
# Once T < epsilon the rest of the ray can add at most epsilon times the
# brightest radiance behind it: stop there. That is a *bias* bounded by
# epsilon * max(Lv, L_bg). It saves only the samples behind the point where T
# drops below epsilon, so the saving depends on the scene: large where most
# rays turn opaque early, small where many rays cross thin edges or miss the
# dense part. The printout measures it here (the fraction of samples kept and
# the saving); the right panel shows the error against its bound.

# %%
dense = volkit.Scene(scene.volume, volkit.TransferFunction.preset("fire", density=20.0), scene.camera, scene.background)
s = lesson.size(160, 64)
full = volkit.render(dense, s, s, threshold=0.0)
rows = []
for eps in (1e-4, 1e-3, 1e-2, 5e-2):
    cut = volkit.render(dense, s, s, threshold=eps)
    rows.append((eps, cut.info["samples"] / full.info["samples"], np.abs(cut.radiance - full.radiance).max()))
    print(f"epsilon {eps:7.0e}: {100 * rows[-1][1]:5.1f}% of the samples (saves {100 * (1 - rows[-1][1]):4.1f}%), "
          f"max error {rows[-1][2]:.2e} (bound {eps:.0e})")
fig, axes = plt.subplots(1, 3, figsize=(14, 4), constrained_layout=True)
im = axes[0].imshow(volkit.render(dense, s, s, threshold=1e-3).samples, cmap="viridis")
axes[0].set_title("samples per pixel, epsilon = 1e-3")
fig.colorbar(im, ax=axes[0])
axes[0].set_axis_off()
e = np.array(rows)
# The error divided by its bound: at most 1 (the shaded region), so it cannot hide under the bound line.
axes[1].axhspan(0, 1, color="0.9", label=r"allowed: error $\leq$ epsilon")
axes[1].semilogx(e[:, 0], e[:, 2] / e[:, 0], "o-", color="tab:red", label="max error / epsilon")
axes[1].set_ylim(0, 1.2)
axes[1].set_xlabel("epsilon")
axes[1].legend(loc="lower right", fontsize=8)
axes[1].set_title("termination bias against its bound")
axes[2].semilogx(e[:, 0], 100 * (1 - e[:, 1]), "o-", color="tab:blue")
axes[2].set_ylim(0, 100)
axes[2].set_xlabel("epsilon")
axes[2].set_ylabel("samples saved [%]")
axes[2].set_title("the saving, on this scene")
lesson.save(fig, "early_termination")

# %% [markdown]
# **Look for** the pixels that stop early (few samples) behind opaque material, the measured error staying
# under its bound epsilon, and the share of samples saved at each epsilon.

# %% [markdown]
# ## From radiance to the screen: tone mapping and gamma (slide 8)
#
# The marcher returns *linear radiance* (`Image.radiance`): any value >= 0, twice the light is twice the
# number. The last stage of the pipeline (slide 8, post-processing) turns it into display values in [0, 1].
# A **tone map** squeezes the range: Reinhard's `L / (1 + L)` keeps the darks nearly linear and never clips
# a highlight. Then the display's **gamma** curve (sRGB: a linear toe up to 0.0031308, then about
# `x^(1/2.2)`) spends the 8 bits where the eye tells shades apart. `render(post=...)` picks the stage
# (`volkit.post`; `Image.display`), and the radiance stays linear.

# %%
from volkit import post

bright = 4.0 * full.radiance  # the dense fire above, four times brighter: highlights well above 1
fig, axes = plt.subplots(1, 4, figsize=(15, 3.8), constrained_layout=True)
for ax, (title, stage) in zip(axes, [("clamp (linear)", post.clamp), ("sRGB", post.srgb),
                                     ("Reinhard, then sRGB", post.reinhard_srgb)]):
    ax.imshow(stage(bright))
    ax.set_title(title)
    ax.set_axis_off()
x = np.linspace(0.0, 4.0, 401)
for stage, label in ((post.clamp, "clamp"), (post.srgb, "sRGB"), (post.reinhard, "Reinhard"),
                     (post.reinhard_srgb, "Reinhard, then sRGB")):
    axes[3].plot(x, stage(x), label=label)
axes[3].set_xlabel("linear radiance")
axes[3].set_ylabel("display value")
axes[3].legend(fontsize=8)
lesson.save(fig, "post")

# %% [markdown]
# **Look for** the hot cores: clamped or sRGB-encoded their channels saturate at 1 into flat discs, while
# Reinhard keeps a gradient in them; and the dark background, lifted by the sRGB curve (on the right, its
# steep start far above the linear line).

# %% [markdown]
# ## Exercises
#
# * **Exercise 3** (`exercises/ex03_raybox.py`): the ray-box intersection, robust to
#   zero direction components and to a camera inside the volume.
# * **Exercise 4** (`exercises/ex04_march.py`): the loop above, for one ray.
# * **Exercise 5** (`exercises/ex05_early_termination.py`): add early termination.
# * **Exercise 24** (`exercises/ex24_window_level.py`): the window/level of a CT slice,
#   `window_level(values, window, level)`: [L - W/2, L + W/2] linearly onto black..white, the ends
#   included, the rest clipped; show the slices above through yours.
# * **Exercise 26** (`exercises/ex26_tone_mapping.py`): the post-processing stage, `reinhard`
#   (with a white point) and `srgb`; `render(scene, w, h, post=post)` displays through yours.
