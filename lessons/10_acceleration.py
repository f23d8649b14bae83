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
# # Lesson 10: Making ray casting fast (slide 42)
#
# **What you will learn**
#
# * grid traversal with the 3D DDA
# * empty-space skipping, stored maximum step sizes and bulk integration over homogeneous bricks
# * each speed-up charted against the error it costs
# * the same accelerations on the GPU
#
# **Slides:** 42
#
# * **Early ray termination**: stop when T < epsilon (lesson 5) -- skips work
#   *behind* opaque material.
# * **Grid traversal (3D DDA)**: walk exactly the cells a ray crosses.
# * **Adaptive marching**: skip *empty* space with precomputed per-brick bounds
#   (bulk integration over homogeneous regions), and let the step grow as the
#   accumulated transmittance falls.
#
# Every speed-up here is charted against the error it costs: skipping empty
# bricks costs none; a growing step costs some.

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import accel as A
from volkit.acquire import gaussian_blobs
from volkit.figures import readable_log_ticks
from volkit.lesson import setup

lesson = setup("10_acceleration")

# %% [markdown]
# ## 3D DDA: the cells one ray visits
#
# Amanatides and Woo: per axis keep the ray parameter of the next cell
# boundary (t_max) and the distance between boundaries (t_delta); always step
# along the axis whose boundary comes first.

# %%
lower, cell, dims = np.array([0.0, 0.0, 0.0]), np.array([1.0, 1.0, 1.0]), (10, 7, 1)
o, d = np.array([0.3, 0.8, 0.5]), np.array([0.9, 0.45, 0.0])
d /= np.linalg.norm(d)
te, tx = volkit.march.intersect_box(o[None], d[None], lower, lower + cell * dims)
cells, t0, t1 = A.dda(o, d, lower, cell, dims, te[0], tx[0])
fig, ax = plt.subplots(figsize=(7, 5))
for c in cells:
    ax.add_patch(plt.Rectangle(c[:2], 1, 1, color="tab:orange", alpha=0.4))
for x in range(dims[0] + 1):
    ax.axvline(x, color="grey", lw=0.5)
for y in range(dims[1] + 1):
    ax.axhline(y, color="grey", lw=0.5)
ax.plot(*(o + np.outer([te[0], tx[0]], d))[:, :2].T, "k-")
ax.plot(*(o + np.outer(t0, d))[:, :2].T, "k.", ms=6)
ax.set_aspect("equal")
ax.set_xlim(0, dims[0])
ax.set_ylim(0, dims[1])
ax.set_title(f"3D DDA: {len(cells)} cells, a dot at each boundary crossing")
lesson.save(fig, "dda")

# %% [markdown]
# **Look for** the ray visiting exactly the cells it crosses, one dot at each boundary crossing, and no cell
# twice.

# %% [markdown]
# ## Empty-space skipping
#
# A sparse scene: two blobs, and a transfer function that makes values below
# 0.05 exactly transparent. A macro-cell grid stores an upper bound of
# sigma_t per brick of voxels; samples in bricks with bound 0 are never
# reconstructed or classified. The image is identical.

# %%
n = lesson.size(96, 48)
vol = gaussian_blobs(shape=(n, n, n), centers=[[-0.4, -0.3, 0.0], [0.45, 0.3, 0.2]], sigmas=[0.18, 0.15])
tf = TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 12.0], [[0, 0, 0], [0.2, 0.1, 0.0], [1.0, 0.7, 0.3]])
scene = Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=30, elevation=20), background=(0.05, 0.05, 0.1))
size = lesson.image(192, 64)
ref = volkit.render(scene, size, size, step=0.0025, threshold=0.0)
rows = []


def run(label, **kw):
    # The median of repeats (one in quick mode, where only the errors are looked at).
    dt, img = lesson.timed(lambda: volkit.render(scene, size, size, **kw), repeats=lesson.size(3, 1))
    err = float(np.sqrt(np.mean((img.radiance - ref.radiance) ** 2)))
    rows.append((label, dt, err, int(img.samples.sum())))
    return img


for brick in (4, 8, 16):
    grid = A.MacroGrid(scene, brick=brick)
    print(f"brick {brick:2d}: {100 * grid.empty_fraction:4.1f}% of bricks empty")
steps = (0.02, 0.01, 0.005)
for h in steps:
    run(f"front-to-back, step {h}", step=h, threshold=0.0)
    run(f"skip empty (brick 8), step {h}", step=h, threshold=0.0, march=A.skip_empty(A.MacroGrid(scene, brick=8)))
    run(f"adaptive T^-1 (max 4x), step {h}", step=h, threshold=0.0, march=A.adaptive(power=1.0, max_factor=4.0))
    run(f"early termination 1e-2, step {h}", step=h, threshold=1e-2)

# %% [markdown]
# ## Stored maximum step sizes
#
# Slide 42's adaptive marching also suggests to "pre-compute and store maximum
# step size separately". `StepGrid` does that per brick from the same bounds:
# the step `tau_max / sigma_max` keeps every interval's optical depth below
# `tau_max`, so one sample never hides more than `1 - exp(-tau_max)` of what
# lies behind it. Thin bricks get long steps (capped at `max_factor` render
# steps, because a thin brick can still glow), dense bricks get short ones and
# empty bricks none. Each interval stays inside one brick.

# %%
grid = A.StepGrid(scene, tau_max=0.05, brick=8)
mid = grid.steps.shape[2] // 2
empty = np.isinf(grid.steps[:, :, mid])  # masked (drawn white), not NaN
shown = np.ma.masked_where(empty, np.minimum(np.where(empty, 0.0, grid.steps[:, :, mid]), 4 * 0.01))
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2))
a.imshow(vol.data[:, :, vol.shape[2] // 2].T, origin="lower", cmap="gray")
a.set_title("the volume, middle slice")
im = b.imshow(shown.T, origin="lower", cmap="viridis")
b.set_title("stored step per brick (white: empty)")
fig.colorbar(im, ax=b, label="step [world units], capped at 4 x 0.01")
for ax in (a, b):
    ax.set_axis_off()
lesson.save(fig, "stored_steps")
for tau in (0.2, 0.05, 0.0125):
    run(f"stored steps, tau_max {tau}", step=0.01, threshold=0.0,
        march=A.stored_steps(A.StepGrid(scene, tau_max=tau, brick=8), max_factor=4.0))
print(f"{'method':38s} {'time [s]':>9s} {'RMSE':>10s} {'samples':>10s}")
for label, dt, err, s in rows:
    print(f"{label:38s} {dt:9.3f} {err:10.2e} {s:10d}")

# %% [markdown]
# **Look for** the stored step of each brick beside the volume: long in thin bricks, short in dense ones, none
# in the empty (white) bricks.

# %% [markdown]
# ## Bulk integration over homogeneous bricks
#
# In segmented or piecewise-constant data, whole bricks have one extinction
# and one colour. Without lights (or with ambient light only) the volume
# radiance is then constant in the brick and the midpoint rule is Beer's law,
# exact for an interval of any length, so `StepGrid(..., bulk=True)` crosses
# such a brick in a single interval (the vectorized, GPU-ready form of
# `march_bricks`). The image is the same to rounding; the samples are fewer.
#
# Under a point or directional light it is not exact: the shadow ray from a
# point deep in the brick crosses more of it than one near the lit face, so
# the in-scattered light varies inside a brick of constant sigma_t, and one
# midpoint sample cannot stand for it (on a lit cube of sigma_t 10: 12% of the
# peak radiance off). volkit refuses bulk bricks with such a lit field, on the
# CPU and the GPU; `march_bricks` marches a lit scene's homogeneous bricks.

# %%
m = lesson.size(65, 33)
g1 = np.abs(np.linspace(-1, 1, m))
solid = ((g1[:, None, None] <= 0.5) & (g1[None, :, None] <= 0.5) & (g1[None, None, :] <= 0.5)).astype(float)
cube = Scene(volkit.Volume(solid, (2 / (m - 1),) * 3, (-1, -1, -1), name="cube"),
             TransferFunction.from_points([0.0, 0.2, 1.0], [0.0, 0.5, 2.0], [[0, 0, 0], [0.2, 0.3, 0.9], [1.0, 0.8, 0.3]]),
             Camera.orbit(distance=4.0, azimuth=25, elevation=30), background=(0.05, 0.05, 0.1))
bulk_grid = A.StepGrid(cube, tau_max=0.05, brick=4, bulk=True)
csize = lesson.image(160, 48)
with_bulk = volkit.render(cube, csize, csize, step=0.02, threshold=0.0, march=A.stored_steps(bulk_grid))
without = volkit.render(cube, csize, csize, step=0.02, threshold=0.0, march=A.stored_steps(A.StepGrid(cube, tau_max=0.05, brick=4)))
kind = np.where(np.isinf(bulk_grid.steps), 0, np.where(bulk_grid.bulk, 2, 1))[:, :, bulk_grid.steps.shape[2] // 2]
fig, (a, b) = plt.subplots(1, 2, figsize=(10, 4.2))
im = a.imshow(kind.T, origin="lower", cmap=plt.get_cmap("viridis", 3), vmin=-0.5, vmax=2.5)
fig.colorbar(im, ax=a, ticks=[0, 1, 2], shrink=0.8).ax.set_yticklabels(["empty", "marched", "bulk"])
a.set_title("bricks, middle slice")
b.imshow(with_bulk.display)
b.set_title(f"bulk: {with_bulk.samples.sum()} samples, without: {without.samples.sum()}")
for ax in (a, b):
    ax.set_axis_off()
lesson.save(fig, "bulk_integration")
print(f"bricks: {int(np.isinf(bulk_grid.steps).sum())} empty, {int(bulk_grid.bulk.sum())} bulk, "
      f"{int((~np.isinf(bulk_grid.steps) & ~bulk_grid.bulk).sum())} marched")
print(f"samples {with_bulk.samples.sum()} with bulk, {without.samples.sum()} without; "
      f"max |difference| {np.abs(with_bulk.radiance - without.radiance).max():.1e}")

# %% [markdown]
# **Look for** the bricks crossed in one interval (bulk), those marched and the empty ones, and the samples
# saved in the title.

# %% [markdown]
# ## Speed against error
#
# Each line is one method over the three step sizes. Skipping moves points
# left (faster) at no cost in error; early termination costs a bounded error.
# The adaptive step saves little here: in this sparse scene most rays keep
# T near 1, so their step hardly grows. Behind dense material it saves more
# (on the `blobs` preset at step 0.016: 17% fewer samples, 22% less time, RMSE
# 8.4e-5 against 7.8e-5). Measure, do not assume.
#
# The stored steps make the same point. At `tau_max = 0.05` they take about
# 4.5x fewer samples than front-to-back at step 0.02, for an RMSE of 2.0e-5
# against 1.3e-5 (full-quality run). But they take about as long. In numpy
# every iteration also looks up bricks and exits for all the rays, and the
# samples were cheap to begin with. The GPU section below tests whether a
# shader, where each sample is the cost, gains from fewer samples.

# %%
fig, ax = plt.subplots(figsize=(7, 5))
for method in ("front-to-back", "skip empty", "adaptive", "early termination", "stored steps"):
    pts = [(dt, err) for label, dt, err, _ in rows if label.startswith(method)]
    ax.loglog(*zip(*pts), "o-", label=method)
ax.set_xlabel("render time [s]")
readable_log_ticks(ax.xaxis)  # the range of a time axis changes with the machine
ax.set_ylabel("RMSE vs step 0.0025")
ax.grid(alpha=0.3, which="both")
ax.legend()
ax.set_title("acceleration: time against error")
lesson.save(fig, "speed_vs_error")

# %% [markdown]
# **Look for** each method as a curve of time against error: the lower left is better; skipping empty space
# moves a curve left without moving it up.

# %% [markdown]
# ## The same on the GPU
#
# `volkit.gpu` has twins of these marchers (`march=A.stored_steps(...)` with
# `backend="gpu"`). The shader walks the bricks with a 3D DDA. Plain marching
# there already skips empty bricks by itself (`skip_empty`, on by default when
# a fifth of the bricks are empty). Timings are per frame, the median of repeated draws.
# On the development machine (llvmpipe, 128^3, 384x384) stored steps at
# `tau_max` 0.2 and 0.05 took half to two thirds of the time of front-to-back
# at step 0.02 (18-27 ms against 35-42 ms over two runs), for 1.5-3x its
# error. Each of their samples costs more (the DDA, a loop per brick). At
# higher accuracy, front-to-back with a smaller step was the better trade. So
# stored steps win where speed matters more than the last digits.

# %%
from volkit import gpu

ok, device = gpu.available()
print("GPU renderer:", device)
if ok:
    gsize = lesson.image(384, 96)
    gref = gpu.render(scene, gsize, gsize, step=lesson.size(0.001, 0.004), threshold=0.0)
    grows = []
    for label, kw in [*[(f"front-to-back, step {h}", dict(step=h)) for h in steps],
                      *[(f"stored steps, tau_max {tau}", dict(step=0.01, march=A.stored_steps(A.StepGrid(scene, tau_max=tau, brick=8),
                                                                                                max_factor=4.0)))
                        for tau in (0.2, 0.05, 0.0125)]]:
        # The median draw time of repeats, after a call that compiles and uploads.
        draw, img = lesson.timed(lambda: gpu.render(scene, gsize, gsize, threshold=0.0, **kw),
                                 seconds=lambda im: im.info["draw_seconds"])
        err = float(np.sqrt(np.mean((img.radiance - gref.radiance) ** 2)))
        grows.append((label, draw, err, int(img.samples.sum())))
        print(f"{label:38s} {1e3 * draw:8.1f} ms {err:10.2e} {img.samples.sum():10d} samples")
    fig, ax = plt.subplots(figsize=(7, 5))
    for method in ("front-to-back", "stored steps"):
        pts = [(1e3 * dt, err) for label, dt, err, _ in grows if label.startswith(method)]
        ax.loglog(*zip(*pts), "o-", label=method)
    ax.set_xlabel(f"ms per frame ({gsize}x{gsize}, {device.split(' (')[0]}; median of {lesson.size(5, 3)} draws)")
    readable_log_ticks(ax.xaxis)
    ax.set_ylabel("RMSE vs a fine GPU render")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    ax.set_title("GPU: time against error")
    lesson.save(fig, "gpu_speed_vs_error")

# %% [markdown]
# **Look for** where each method lands on the GPU, in milliseconds per frame: stored steps are faster than
# front-to-back at a coarse step but with a larger error, and front-to-back with a smaller step wins at high
# accuracy.

# %% [markdown]
# ## Further reading
#
# Slide 42 ends with research methods that go beyond marching: unifying
# volumetric light transport estimators by "vertex connection and merging" and
# "joint path sampling" (SIGGRAPH 2014; e.g. Krivanek et al., "Unifying points,
# beams, and paths in volumetric light transport simulation", ACM TOG 33(4),
# 2014). Lesson 8's path tracer is the unbiased baseline they improve on.

# %% [markdown]
# ## Exercise
#
# **Exercise 13** (`exercises/ex13_dda.py`): write the 3D DDA, `dda(origin,
# direction, lower, cell, dims, t_enter, t_exit)`, returning the visited cells
# with their entry and exit distances.
#
# **Exercise 15** (`exercises/ex15_stored_steps.py`): march one ray with the
# stored steps of a `StepGrid`: find the brick, its exit and its step, skip
# empty bricks, and sample and composite the others. It is graded sample by
# sample against `volkit.accel.stored_steps`.
