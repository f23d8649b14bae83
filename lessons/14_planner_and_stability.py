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
# # Lesson 14: Ask for an accuracy, get the cheapest render -- and where each method breaks
#
# **What you will learn**
#
# * how to ask for an accuracy and read the plan that reaches it at the least cost
# * how the planner estimates errors: step halving, Richardson extrapolation, the termination bound, a
#   pilot's variance
# * how the planner does on scenes it has not seen
# * the stability atlas: where each method breaks, the theory that says so, and the fix
#
# **Slides:** 34-36, 42-43
#
# Every earlier lesson charted a method's time against its error. This one
# takes the step after the chart: name the error you can accept, and let
# `volkit.plan` choose the marcher, the step, the acceleration, the
# termination threshold and the shadow step that reach it at the least
# predicted time -- and say why. Then the other side of the same coin: the
# **stability atlas**, every method pushed to the point where it breaks,
# with the theory that says where, and the fix.
#
# * The planner's error is *estimated*, not assumed: step halving and
#   Richardson extrapolation on a small preview, the termination bound, a
#   reconstruction term, a pilot's variance for Monte Carlo.
# * The atlas entries are tests (`tests/test_stability.py`): each asserts that
#   the break happens where the theory says and that the fix removes it.

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import stability as S
from volkit._plan import converged, image_error
from volkit.lesson import setup
from volkit.plan_scenes import generated_scenes

lesson = setup("14_planner_and_stability")
size = lesson.image(64, 16)

# %% [markdown]
# ## A plan, read line by line
#
# `volkit.plan(scene, w, h, tolerance)` renders a preview (the same camera at
# about 32 pixels across) with each candidate at the steps `2 h0`, `h0` and
# `h0/2` (`h0` the scene's default step). Two differences give the observed
# order `p = log2(|D1| / |D2|)`; Richardson's estimate of the finest step's
# error is `|D2| / (2^p - 1)`, and the error at any step `h` follows as
# `(h / h_fine)^p` times that. Where the observed order is far below the
# method's (a sharp transfer function: the steps are not yet in the
# asymptotic range) it halves the step again before trusting the estimate.
# The table lists every candidate with its predicted time and error and the
# reason it was kept or dropped.

# %%
scene = volkit.load_scene("fog")
p = volkit.plan(scene, size, size, tolerance=1e-3)
print(p.table())

# %% [markdown]
# The plan is a frozen value: `p.render(scene)` renders it (so does
# `volkit.render(scene, w, h, tolerance=1e-3)`, and on the command line
# `volkit render fog --tolerance 1e-3` prints the same table). Is its error
# really under the tolerance? Against the converged image (Richardson from
# `h0/8` down until its own error is under a twentieth of the tolerance):

# %%
ref, ref_bound = converged(scene, size, size, 1e-3)
planned = p.render(scene)
default = volkit.render(scene, size, size)
print(f"planned: RMSE {image_error(planned.radiance, ref):.2g} (predicted {p.predicted_error:.2g}), "
      f"default: {image_error(default.radiance, ref):.2g}; reference good to {ref_bound:.1g}")

# %% [markdown]
# ## The planner on scenes it has not seen
#
# Seeded generated scenes of five kinds -- random blobs, fog, sharp transfer
# functions, thin shells, lit smoke -- each planned for RMSE 1e-3 and
# measured. `benchmarks/bench_plan.py` (`make bench-plan`) runs many more and
# every preset, and prints the hit rate and the speed-ups over the default
# render. Where the default step is too coarse (a sharp transfer function)
# the plan is slower but right; where the default is more accurate than asked
# the plan takes a larger step.

# %%
cases = generated_scenes(lesson.size(10, 5), seed=4, n=lesson.size(24, 16))
rows = []
for s in cases:
    w = 8 if s.lit else size // 2
    q = volkit.plan(s, w, w, 1e-3, scattering="single")  # the lit marcher's model: its converged image is the reference
    r, _ = converged(s, w, w, 1e-3)
    img, dflt = q.render(s), volkit.render(s, w, w)
    rows.append((s.name, q.method, image_error(img.radiance, r), image_error(dflt.radiance, r)))
    print(f"{s.name:16} {q.method:14} planned {rows[-1][2]:.2g}  default {rows[-1][3]:.2g}")

fig, ax = plt.subplots(figsize=(7, 4.2))
x = np.arange(len(rows))
ax.bar(x - 0.2, [max(r[2], 1e-7) for r in rows], 0.4, label="planned", color="tab:blue")
ax.bar(x + 0.2, [max(r[3], 1e-7) for r in rows], 0.4, label="default", color="tab:grey")
ax.axhline(1e-3, color="tab:red", ls="--", label="tolerance")
ax.set_yscale("log")
ax.set_xticks(x)
ax.set_xticklabels([r[0] for r in rows], rotation=30, ha="right", fontsize=8)
ax.set_ylabel("RMSE against the converged image")
ax.set_title("planned renders stay under the tolerance")
ax.legend(fontsize=8)
lesson.save(fig, "plan_hits")

# %% [markdown]
# **Look for** every planned render (blue) under the tolerance line, and the default settings (grey) above it
# where the default step is too coarse (a sharp transfer function), or far below it where the default is more
# accurate than asked and the plan takes a larger step.
#
# Two more rows of every table. The **default render** (`volkit.render`
# with no settings) is always a candidate, its error measured on the preview
# against the reference: where it meets the tolerance, another candidate
# replaces it only when clearly faster. Renders of a few milliseconds (small
# images, the GPU), where a time fit to the previews is noise, are timed:
# both full renders, the best of a few alternating runs ("measured: 9.6 ms vs
# 11 ms (the default), best of 5"); longer ones must be predicted at least
# 20% faster. So the plan is never slower than asking for nothing. And
# candidates whose cheapest preview (the
# largest step they may take) already takes longer than the fastest kept
# plan are not measured further ("cannot be the fastest": branch and bound).
#
# ## When single scattering is not enough
#
# Every marcher computes *single* scattering: light from the lights, shadowed,
# scattered once towards the eye. In a dense, bright medium light scatters
# many times -- about `1 / (1 - albedo)` times before it is absorbed, once the
# medium is optically thick. For a lit scene the planner traces two small
# pilots, paths of one bounce and paths of up to 64, and measures what the
# further bounces add (their difference, with the pilots' noise removed).
# Where that exceeds half the tolerance no marcher can meet it and the plan
# path traces with multiple scattering, its sample count from the pilot's
# variance; otherwise the table says "single scattering suffices: multiple
# scattering adds < X".

# %%
import volkit.montecarlo as mc


def lit_cube(sigma, albedo):
    vol = volkit.Volume(np.ones((8, 8, 8)), spacing=2 / 7, origin=(-1, -1, -1))
    tf = volkit.TransferFunction.from_points([0, 1], [sigma, sigma], [[0, 0, 0]] * 2, albedo=[[albedo] * 3] * 2)
    return volkit.Scene(vol, tf, volkit.Camera.orbit(distance=4.0, azimuth=30, elevation=25),
                        lights=(volkit.light.DirectionalLight(direction=(0.3, -1.0, 0.2), irradiance=(1, 1, 1)),))


for sigma, albedo, tol in ((4.0, 0.95, 0.02), (0.02, 0.9, 2e-3)):
    cube = lit_cube(sigma, albedo)
    q = volkit.plan(cube, 8, 8, tol)
    print(f"optical depth {2 * sigma:g}, albedo {albedo}: {q.method}"
          f"{f' ({q.spp} spp, {q.bounces} bounces)' if q.bounces else ''} -- {q.notes[-1]}")
    if q.bounces:
        full = mc.path_trace(cube, 8, 8, spp=lesson.size(1000, 200), max_bounces=q.bounces, seed=9).radiance
        once, _ = converged(cube, 8, 8, tol)
        print(f"  planned render vs converged multiple scattering: {image_error(q.render(cube).radiance, full):.2g}; "
              f"single scattering's converged image: {image_error(once, full):.2g} (tolerance {tol:g})")

# %% [markdown]
# ## The stability atlas
#
# `volkit stability --out DIR` writes one figure per entry. Each pairs a
# measured error curve with the curve (or the point) the theory predicts.
#
# **A step larger than the feature.** The midpoint rule sums samples of a
# Gaussian sheet of width `w` every `h`. Poisson summation turns that sum
# into the integral times `1 + 2 sum_k exp(-2 pi^2 k^2 w^2 / h^2) cos(...)`,
# so the worst offset is off by `2 sum_k exp(-2 pi^2 k^2 (w/h)^2)`: nothing
# at `h = w`, 1.4% at `2w`, 10% at `2.57 w`, everything beyond. The measured
# worst case lies on that curve.

# %%
for name in ("step_vs_feature", "sharp_tf", "adaptive_sheet", "stored_steps_cap"):
    b = S.ENTRIES[name](quick=lesson.quick)
    print(f"{name}: predicted break {b.predicted:.3g}, observed {b.observed:.3g}")
    lesson.save(S.figure(b), f"atlas_{name}")

# %% [markdown]
# **Look for** in each atlas figure the measured error against the curve or point the theory predicts, where
# the method breaks, and the fix (or volkit's refusal) beside it.

# %% [markdown]
# A **sharp transfer function** under post-classification is the same law
# for a hat: the classified signal `sigma_t(v(t))` is a hat of half width
# `w / G` (`G` the data's gradient), and the uniform rule's worst error is
# `2 sum_k sinc^2(k / x)` at `x = step G / w`: exact up to `x = 1` -- the rule
# volkit's default step follows -- and 100% at `x = 2`. Pre-integration
# (`classify="preintegrated"`) integrates each segment exactly for a linear
# field, at any step.
#
# The same law breaks two accelerations. **Adaptive steps** grow to `h / T`
# behind a veil: a thin glowing sheet behind it is sampled at the grown step,
# and the error follows Poisson's curve with `h / T` for `h`; capping the
# growth at the sheet's width removes it. **Stored steps** `tau_max /
# sigma_max` cross a thin but bright brick in one sample: the cap (`max_factor`
# render steps) is what keeps the interval below the emission's width.
#
# **Floating point.** float32's `exp(-tau)` is subnormal past `tau = 87.3`
# (zero on GPUs that flush subnormals) and rounds to zero past `150 ln 2 =
# 104`: `-log T` has lost the optical depth. The atlas measures it on the GPU
# renderer itself (slabs of growing optical depth): llvmpipe flushes, so the
# depth is gone just past 87.3; the GPU's DRR projection, which integrates the
# data instead of multiplying transmittances, keeps it. And a transmittance
# multiplied `10^5` times drifts by up to `n (|delta_b| + u)`. The fix for
# both is to carry the optical depth (summed pairwise) and exponentiate once.

# %%
for name in ("float32_exp", "float32_products", "termination", "catmull_rom_overshoot", "pre_bleeding"):
    b = S.ENTRIES[name](quick=lesson.quick)
    lesson.save(S.figure(b), f"atlas_{name}")

# %% [markdown]
# **Look for** in each atlas figure the measured error against the curve or point the theory predicts, where
# the method breaks, and the fix (or volkit's refusal) beside it.

# %% [markdown]
# **Early termination** stops a ray once `T < threshold` and drops what lies
# behind: at most `threshold * L_max`, at least `b` times that (`b` the last
# sample's `exp(-sigma dt)`). The planner sets `threshold = tolerance / 10 /
# L_max` from exactly this bound. **Catmull-Rom** overshoots a unit step by
# `2/27` a third of a cell past the edge (its kernel's negative lobe,
# `-t (1 - t)^2 / 2` at `t = 1/3`): a transfer function that is zero up to
# the data's maximum lights a ghost shell that trilinear reconstruction never
# shows. **Pre-classification bleeding**: classify the voxels, then
# interpolate extinction and colour separately, and a sample between an opaque
# blue voxel and a transparent red one is `t` red (its interpolation weight)
# with the blue voxel's opacity -- a third of the blue cube's light is red;
# weighting the colours by extinction (`classify="pre"`) leaves none.
#
# **Monte Carlo.** Delta tracking with a majorant below the true maximum
# accepts every tentative collision and estimates `exp(-f tau)`: volkit
# refuses it (x0.5, x0.9); above it (x10) the estimate is unbiased and only
# the number of tentative collisions grows, `f` times. Ratio tracking's
# relative variance is `exp(tau / c) - 1` for a majorant `c sigma`: one past
# `tau = c ln 2`.

# %%
for name in ("majorant", "ratio_tracking", "bulk_lit", "llvmpipe_loop_cap", "mlem", "fbp_angles"):
    b = S.ENTRIES[name](quick=lesson.quick)
    if b.refused:
        print(f"{name}: refused -- {b.refused[:110]}...")
    lesson.save(S.figure(b), f"atlas_{name}")

# %% [markdown]
# **Look for** in each atlas figure the measured error against the curve or point the theory predicts, where
# the method breaks, and the fix (or volkit's refusal) beside it.

# %% [markdown]
# **Bulk integration** crosses a homogeneous brick in one interval; under a
# shadowing light the in-scattered light varies inside it, so volkit refuses
# it there and per-step stored steps converge instead. **The llvmpipe loop
# cap**: Mesa's software GPU ends a fragment's loops after 65535 iterations
# without an error, so a ray of more samples would simply stop; volkit's GPU
# renderer refuses such a step ("more than llvmpipe's loop limit"), and the
# path tracer runs its samples in passes below the cap. **MLEM** on noisy
# counts improves, then fits the noise: stop at the minimum (or count more).
# **FBP** streaks until the angular Nyquist rate, about `(pi / 2)` times the
# detector bins across the object.
#
# ## What to take away
#
# * A tolerance is a better question than a step: the planner measures each
#   method's own convergence on a preview and picks the cheapest that meets
#   it, and it says why in a table.
# * Every method has a breaking point that a formula predicts. The atlas
#   shows the formula and the measurement on one chart -- and the fix.
