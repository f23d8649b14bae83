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
# # Lesson 6: The GPU ray marcher
#
# **What you will learn**
#
# * how slide 36's loop becomes a fragment shader, one invocation per pixel
# * how the shader is checked against the numpy reference, sample for sample
# * why hardware texture filtering is not exact
# * how fast the GPU marcher is against the CPU one
#
# **Slides:** 28, 34-36
#
# Lesson 5 marched rays in numpy, all pixels of a chunk at once. On a GPU the
# same loop runs in a **fragment shader**: one invocation per pixel, each
# marching its own ray through the volume stored as a 3-D texture
# (Krueger and Westermann 2003; Engel et al., *Real-Time Volume Graphics*, ch. 7).
# `volkit.gpu` is that shader, written as the GPU twin of the numpy reference:
# the same camera rays, the same interval edges and midpoints, the same
# jitter, so the two can be compared sample for sample.
#
# It runs anywhere: on a machine without a graphics card the OpenGL context
# comes from Mesa's *llvmpipe*, which compiles the shader to SIMD code for the CPU.

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import gpu
from volkit.figures import ray_figure
from volkit.lesson import setup

lesson = setup("06_gpu_raymarcher")
scene = volkit.load_scene(lesson.scene or "blobs")
size = lesson.image(256, 96)
ok, device = gpu.available()
print("GPU renderer:", device)
if not ok:
    raise SystemExit("this lesson needs an OpenGL context; the message above says what is missing")

# %% [markdown]
# ## The shader's loop next to the slides
#
# The fragment shader is a template, `volkit/gpu/glsl/raymarch.glsl`. Its
# main loop is slide 36 with the sample positions of `volkit.march`
# (edges `e_k = min(t_enter + (k - u) step, t_exit)`, a sample at each
# interval's midpoint). The stages are **slots**: small `.glsl` files with
# one function each, pasted into the template by name. The marcher is one
# too: `march_midpoint.glsl` says where an interval is sampled
# (`rule_sample`), `march_trapezoid.glsl` averages its two ends, and so on;
# `volkit.gpu._marchers.MARCHERS` says which file each marcher uses.

# %%
def preprocess(text, defines):
    """Keep the lines a tiny C preprocessor would keep for these defines (#if/#ifdef/#elif/#else/#endif)."""
    keep, stack = [], []  # stack of (this branch taken, some branch taken)
    for line in text.splitlines():
        word = line.strip().split(" ", 1)
        cond = word[1] if len(word) > 1 else ""
        expr = lambda c: eval(c.replace("||", " or ").replace("&&", " and "), {}, dict(defines))
        if word[0] in ("#if", "#ifdef"):
            taken = (cond in defines) if word[0] == "#ifdef" else bool(expr(cond))
            stack.append((taken, taken))
        elif word[0] == "#elif":
            done = stack[-1][1]
            taken = not done and bool(expr(cond))
            stack[-1] = (taken, done or taken)
        elif word[0] == "#else":
            stack[-1] = (not stack[-1][1], True)
        elif word[0] == "#endif":
            stack.pop()
        elif all(t for t, _ in stack):
            keep.append(line)
    return "\n".join(keep)


template = gpu.glsl("raymarch.glsl")
start = template.index("    for (int k = k_first; k < n; ++k) {")
end = template.index("    finish(L, T, taken, evaluated, stopped, depth, radiance, diag);")
loop = preprocess(template[start:end], {}).splitlines()  # without empty-space skipping
rule = gpu.glsl("march_midpoint.glsl")  # the midpoint rule's sample, which the loop calls
loop += ["", "// march_midpoint.glsl"] + rule[rule.index("void rule_sample("):].splitlines()
slides = """L = 0; T = 1; t = t_enter
while t < t_exit:
    dt = min(t_step, t_exit - t)
    P  = origin + (t + dt/2) * direction


    sigma, Lv = classify(reconstruct(P))
    b  = exp(-sigma * dt)
    L += T * (1 - b) * Lv
    T *= b
    if T < threshold: stop
    t += t_step
L += T * background"""
fig, (a, b) = plt.subplots(1, 2, figsize=(15, 5.5), gridspec_kw=dict(width_ratios=[0.6, 1.4]))
for ax, text, title in ((a, slides, "slide 36 (pseudo-code)"), (b, "\n".join(loop), "raymarch.glsl, march_ray() (front-to-back, no skipping)")):
    ax.text(0.0, 1.0, text, family="monospace", fontsize=8.5, va="top", transform=ax.transAxes)
    ax.set_title(title)
    ax.set_axis_off()
lesson.save(fig, "loop_vs_slides")
print("\n".join(loop))

# %% [markdown]
# **Look for** the lines of slide 36 and their twins in the shader, in the same order: interval, midpoint, b,
# L, T.

# %% [markdown]
# That loop is the whole algorithm, and it runs every interval of a ray when
# the fast path below is off. For the midpoint rule, though, all intervals but
# the last have a simpler form: interval 0 is `[0, (1 - u) step]` and every
# interval `k = 1 .. n-2` is `[(k - u) step, (k + 1 - u) step]`. None of them is
# clamped to the chord, and all their midpoints lie inside the box. So
# `march_interior` marches them without the `min`/`max` bookkeeping and without
# the reconstruct slot's inside test, four samples per iteration. It tests
# termination after each group of four. A group that crosses the threshold is
# rolled back and redone one sample at a time, so the ray still stops at the
# very sample the CPU stops at. That is where most of the shader's speed comes
# from (about 20% of a frame on llvmpipe: see the benchmark below). The image
# is the per-sample loop's to float32 rounding, with the same sample counts.

# %%
interior = gpu.glsl("march_interior.glsl")
interior = interior[interior.index("int march_interior("):interior.index("    g_interior = false;\n    taken += k;")]
print(preprocess(interior, {}))

# %% [markdown]
# Each slot has a contract, written in its file's header and in the
# `volkit.gpu` docstring. The composite step, for instance, is exactly the
# three lines of the slide; early termination and the background are the
# template's job.

# %%
for name, signature in gpu.SLOTS.items():
    print(f"{name:12s} {signature}")
print()
print(gpu.glsl("composite_front_to_back.glsl").split("\n\n")[-1])

# %% [markdown]
# ## Parity: the shader against the numpy reference
#
# The GPU looks the transfer function up in a 256-texel table; the CPU
# reference computes the same function if we give it `transfer.tabulate(256)`
# (`gpu.cpu_twin(scene)`). Then the two renderers differ only by float32
# rounding, and by early termination where T lands within rounding of the
# threshold (at most threshold x radiance = 1e-3).

# %%
twin = gpu.cpu_twin(scene)
rows = []
fig, axes = plt.subplots(2, 4, figsize=(15, 7.5))
for col, (rec, cls) in enumerate([(r, c) for r in ("nearest", "trilinear") for c in ("post", "pre")]):
    g_img = gpu.render(scene, size, size, reconstruct=rec, classify=cls, seed=1)
    c_img = volkit.render(twin, size, size, reconstruct=rec, classify=cls, seed=1)
    d = np.abs(g_img.radiance - c_img.radiance)
    rows.append((rec, cls, d.max(), d.mean()))
    axes[0, col].imshow(g_img.display)
    axes[0, col].set_title(f"GPU, {rec}, {cls}")
    im = axes[1, col].imshow(np.log10(d.max(axis=-1) + 1e-12), vmin=-9, vmax=-3, cmap="magma")
    axes[1, col].set_title(f"|GPU - CPU| (log10), max {d.max():.1e}", fontsize=10)
for ax in axes.ravel():
    ax.set_axis_off()
fig.colorbar(im, ax=axes[1].tolist(), shrink=0.8)
lesson.save(fig, "parity")
print(f"{'filter':10s} {'class.':6s} {'max |diff|':>11s} {'mean |diff|':>11s}   (targets 2e-3 and 1e-4)")
for rec, cls, mx, mn in rows:
    print(f"{rec:10s} {cls:6s} {mx:11.2e} {mn:11.2e}")

# %% [markdown]
# **Look for** the difference panels: the GPU image against the numpy reference on a log scale, at float32
# rounding and far below what the eye sees.

# %% [markdown]
# ### Why nearest needs care
#
# Nearest-neighbour reconstruction is discontinuous: at a cell boundary a
# sample position rounded in float32 may fall on the other side and pick the
# neighbouring voxel. The shipped nearest slot asks the template to re-derive
# any sample within 1e-3 voxel of a boundary in double precision, with the
# very operations numpy performs. Here is what happens without that:

# %%
naive = gpu.glsl("reconstruct_nearest.glsl").replace("#define VOLKIT_SNAP_NEAREST 1", "")
big = lesson.size(256, 128)
exact = gpu.render(scene, big, big, reconstruct="nearest", seed=2)
plain = gpu.render(scene, big, big, reconstruct="nearest", seed=2, slots={"reconstruct": naive})
ref = volkit.render(twin, big, big, reconstruct="nearest", seed=2)
fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
for ax, img, title in ((axes[0], plain, "float32 positions only"), (axes[1], exact, "with the double-precision snap")):
    d = np.abs(img.radiance - ref.radiance).max(axis=-1)
    ax.imshow(np.log10(d + 1e-12), vmin=-9, vmax=-2, cmap="magma")
    ax.set_title(f"{title}\nmax |GPU - CPU| = {d.max():.1e}, {np.count_nonzero(d > 1e-4)} pixels > 1e-4")
    ax.set_axis_off()
lesson.save(fig, "nearest_snap")

# %% [markdown]
# **Look for** the scattered pixels where float32 positions pick the neighbouring voxel, and how the double-
# precision snap removes them.

# %% [markdown]
# ## One ray through the GPU image
#
# The signature figure: the GPU render, and the per-sample record of one of
# its pixels from `volkit.trace_pixel` (CPU, same samples, same jitter).
# The traced L and the GPU pixel agree to float32 rounding.

# %%
img = gpu.render(scene, size, size, seed=3)
px = (size // 2, size // 2)
record = volkit.trace_pixel(twin, *px, size, size, seed=3)
fig = ray_figure(img, record, px, title="GPU render and one of its rays", label="GPU fragment shader")
lesson.save(fig, "gpu_ray")
print(f"traced L  = {record.L}\nGPU pixel = {img.radiance[px[1], px[0]]}\n|diff|    = {np.abs(record.L - img.radiance[px[1], px[0]]).max():.2e}")

# %% [markdown]
# **Look for** the same per-sample curves as lesson 5, now read back from the GPU's ray: the shader marches
# the loop of slide 36 too.

# %% [markdown]
# ## Hardware filtering is not exact
#
# `hardware_filter=True` lets the texture unit interpolate: one `texture()`
# call instead of our own seven lerps. (The exact path reads the eight nodes
# with two `texelFetch` from a texture whose texels hold 2 x 2 blocks of
# nodes, so it is about as fast here.) On a GPU the texture unit is faster
# still, but its weights are the hardware's. NVIDIA GPUs compute them in fixed point with 8
# fractional bits (the CUDA programming guide, appendix "Texture Fetching",
# states 9-bit fixed point with 8 fractional bits); llvmpipe interpolates float
# textures in float32 and 8-bit textures in 8-bit fixed point.
#
# We measure both on this device, and emulate the NVIDIA rounding with a
# reconstruct slot that rounds each weight to a multiple of 1/256.

# %%
nvidia_like = gpu.glsl("reconstruct_trilinear.glsl").replace(
    "    vec3 w = gc - vec3(i0);", "    vec3 w = floor((gc - vec3(i0)) * 256.0 + 0.5) / 256.0;  // 8 fractional bits")
assert nvidia_like != gpu.glsl("reconstruct_trilinear.glsl")
err = {}
for fmt in ("float32", "uint16", "uint8"):
    manual = gpu.render(scene, size, size, volume_format=fmt)
    hw = gpu.render(scene, size, size, volume_format=fmt, hardware_filter=True)
    err[f"{fmt}: this device's texture unit"] = np.abs(hw.radiance - manual.radiance)
manual = gpu.render(scene, size, size)
emu = gpu.render(scene, size, size, slots={"reconstruct": nvidia_like})
err["float32: 8-bit weights (NVIDIA-like)"] = np.abs(emu.radiance - manual.radiance)
fig, axes = plt.subplots(1, len(err), figsize=(4 * len(err), 4.2))
for ax, (name, d) in zip(axes, err.items()):
    im = ax.imshow(np.log10(d.max(axis=-1) + 1e-12), vmin=-9, vmax=-2, cmap="magma")
    ax.set_title(f"{name}\nmax {d.max():.1e}, mean {d.mean():.1e}", fontsize=9)
    ax.set_axis_off()
fig.colorbar(im, ax=list(axes), shrink=0.8, label="log10 |hardware - manual|")
lesson.save(fig, "hardware_filter_error")
for name, d in err.items():
    print(f"{name:40s} max {d.max():.2e}  mean {d.mean():.2e}")

# %% [markdown]
# **Look for** how far the texture unit's interpolation strays from the exact (manual) trilinear one: little
# for float32 textures on this device, more for 8-bit textures and for 8-bit weights as NVIDIA GPUs compute
# them (the last panel).

# %% [markdown]
# ## Speed
#
# The same image from the numpy reference and from the shader. The full
# comparison (512 x 512, 128^3 and 256^3, a bare minimal shader and VTK's
# GPU and fixed-point ray casters, timed side by side) is
# `python benchmarks/bench_gpu.py --out out/bench`; its chart is shown
# below when it has been run.

# %%
timings = {}
for name, fn in {
    "CPU reference (numpy)": lambda: volkit.render(twin, size, size),
    "GPU exact (manual filtering)": lambda: gpu.render(scene, size, size),
    "GPU hardware filtering": lambda: gpu.render(scene, size, size, hardware_filter=True),
}.items():
    seconds, out = lesson.timed(fn)  # the median of repeats, after a warm-up call
    timings[name] = (seconds, out.info["samples"])
fig, ax = plt.subplots(figsize=(8, 3))
names = list(timings)
ax.barh(names, [timings[n][1] / timings[n][0] / 1e6 for n in names], color=["tab:gray", "tab:blue", "tab:orange"])
ax.set_xlabel(f"million samples per second ({size}x{size}, {scene.volume.shape[0]}^3, {device.split(' (')[0]}; median of {lesson.size(5, 3)} runs)")
ax.grid(axis="x", alpha=0.3)
lesson.save(fig, "speed")
for n in names:
    print(f"{n:30s} {1e3 * timings[n][0]:8.1f} ms  {timings[n][1] / timings[n][0] / 1e6:7.1f} M samples/s")

# %% [markdown]
# **Look for** how many million samples per second the numpy reference and the shader (exact or hardware
# filtering) reach on this device, each the median of repeated runs.

# %%
from pathlib import Path

chart = Path("out/bench/bench_gpu.png")
if chart.exists():
    fig, ax = plt.subplots(figsize=(12, 4.5))
    ax.imshow(plt.imread(chart))
    ax.set_axis_off()
    lesson.save(fig, "benchmark")
else:
    print("run `python benchmarks/bench_gpu.py --out out/bench` for the side-by-side benchmark chart")

# %% [markdown]
# **Look for** where volkit's shader stands in the full benchmark (it appears once `benchmarks/bench_gpu.py`
# has run): its time beside the numpy reference, a bare minimal shader and VTK's ray casters.

# %% [markdown]
# ## Try it
#
# * `volkit explore blobs`: click a pixel, step through its samples with the
#   arrow keys, change the step, the filter, the classification, the marcher and the
#   light; drag on the image to orbit, drag the transfer function's points over the
#   histogram, press `plan` for the planner's choice and the image's estimated error.
#   In this notebook: `%matplotlib widget`, then
#   `from volkit.gpu.explore import explore; ex = explore("blobs", 256, 256)`.
# * Write your own composite slot (the exercise): `gpu.render(scene, 256, 256,
#   slots={"composite": open("my_composite.glsl").read()})`, and compare with the
#   shipped one. A compiler error names the slot and the line.
