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
# # Lesson 8: Monte Carlo volume rendering and multiple scattering
#
# **What you will learn**
#
# * the radiative transfer equation: absorption, out-scattering, in-scattering and emission (slide 29)
# * delta tracking: free-flight distances through a heterogeneous medium
# * two transmittance estimators, charted speed against error
# * single against multiple scattering, and cinematic rendering of CT data (slide 26)
# * why Monte Carlo noise falls like 1 / sqrt(samples)
#
# **Slides:** 8, 26, 29, 36, 43-44
#
# The ray marcher of lesson 5 is deterministic but biased: a step size, a
# termination threshold, single scattering only. **Full volumetric light
# simulation** (slides 43-44) follows light through many scattering events;
# the practical way is Monte Carlo: random paths whose *average* is the
# exact answer, with an error that falls like 1/sqrt(N).
#
# The key tool is **delta tracking**: pad the medium with fictitious particles
# up to a constant majorant sigma_max, step with exponentially distributed
# distances of rate sigma_max, and accept each tentative collision as real with
# probability sigma_t(x) / sigma_max.

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import montecarlo as MC
from volkit.acquire.procedural import gaussian_optical_depth
from volkit.figures import readable_log_ticks
from volkit.lesson import setup

lesson = setup("08_monte_carlo")

# %% [markdown]
# ## The physics the slides assume: the radiative transfer equation (slide 29)
#
# Four things happen to light travelling along a ray through a participating
# medium ("scattering in a volume", slide 29):
#
# * **absorption**: photons turn into heat, at the rate sigma_a (per unit length);
# * **out-scattering**: photons are deflected out of the ray's direction, at the rate sigma_s;
# * **emission**: the medium glows (a flame, or the colour a transfer function gives it);
# * **in-scattering**: light arriving from other directions is deflected into the
#   ray, weighted by the phase function p (lesson 7).
#
# Absorption and out-scattering both remove light from the ray, so they add up
# to the **extinction coefficient** `sigma_t = sigma_a + sigma_s` (lesson 5's
# sigma_t). The **single-scattering albedo** `a = sigma_s / sigma_t` is the
# probability that a collision scatters the photon rather than absorbs it.
# Together they make the radiative transfer equation (Chandrasekhar,
# *Radiative Transfer*, 1950; for volume rendering Kajiya and Von Herzen,
# "Ray tracing volume densities", SIGGRAPH 1984, and Max, "Optical models for
# direct volume rendering", IEEE TVCG 1995):
#
#     (w . grad) L(x, w) = - sigma_t L(x, w)                     absorption + out-scattering
#                          + sigma_a L_e(x, w)                   emission
#                          + sigma_s  int p(w, w') L(x, w') dw'  in-scattering
#
# Integrated along the ray from the eye (t = 0) to where it leaves the medium (t = d):
#
#     L(0) = int_0^d T(t) sigma_t(t) Lv(t) dt + T(d) L_background,   T(t) = exp(-int_0^t sigma_t)
#     sigma_t Lv = sigma_a L_e + sigma_s int p L dw'
#
# with Lv the volume radiance of slides 31-36. Slides 34-44 discretise this
# integral: lesson 5 takes Lv from the transfer function (emission and
# absorption, no scattering) and sums piecewise-constant intervals, slide 35's
# `L(x0) = (1 - T) Lv + T L(x1)`; lesson 7 adds single scattering, the light of
# each lamp reaching the sample through a shadow ray, `a p T_light E`; the path
# tracer of this lesson estimates the in-scattering integral itself by
# following paths through many collisions. (In volkit the transfer function's
# emission e is the emitted part of Lv: `sigma_t e` stands for `sigma_a L_e`.)
#
# **A closed form for multiple scattering.** In a homogeneous medium filling
# all space, lit from every direction by the uniform light E (slide 32's
# ambient light) and emitting e, the radiance is the same everywhere and in
# every direction, so the left side vanishes and the in-scattered light is L
# itself: `0 = -sigma_t L + sigma_t e + sigma_s (E + L)`, that is
#
#     L = (e + a E) / (1 - a) = (e + a E) (1 + a + a^2 + a^3 + ...)
#
# The k-th term is the light that collided k + 1 times before reaching the
# eye. A path tracer that stops after K collisions sums the first K terms.
# Below, the camera sits inside a box so optically thick (optical half-width
# 400) that no path reaches its walls; `tests/test_multiple_scattering.py`
# checks the same with a z-test.

# %%
from volkit import Camera, Scene, TransferFunction, Volume
from volkit import light as Lt

a_inf, e_inf, E_inf = 0.8, 0.05, 0.5
infinite = Scene(Volume(np.full((4, 4, 4), 0.5), spacing=2 / 3, origin=(-1, -1, -1)),
                 TransferFunction.from_points([0, 1], [400.0, 400.0], [[e_inf] * 3] * 2, albedo=[[a_inf] * 3] * 2),
                 Camera(eye=(0, 0, 0), target=(0, 0, -1)), lights=(Lt.AmbientLight(radiance=(E_inf,) * 3),))
orders = np.array([1, 2, 3, 4, 6, 8, 12, 16, 24, 32])
est, err = [], []
for K in orders:
    img = MC.path_trace(infinite, lesson.size(16, 8), lesson.size(16, 8), spp=8, max_bounces=int(K), seed=int(K))
    means = img.radiance[..., 0].ravel()  # every pixel has the same expectation: pixel means are batch means
    est.append(means.mean())
    err.append(means.std(ddof=1) / np.sqrt(means.size))
partial = (e_inf + a_inf * E_inf) * (1 - a_inf ** orders) / (1 - a_inf)
fig, ax = plt.subplots(figsize=(6.5, 4.2), constrained_layout=True)
ax.plot(orders, partial, "k-", lw=1, label=r"$(e + aE)\,\sum_{k<K} a^k$")
ax.errorbar(orders, est, yerr=2 * np.array(err), fmt="o", color="tab:red", ms=4, capsize=3,
            label="path tracer (2 standard errors)")
ax.axhline((e_inf + a_inf * E_inf) / (1 - a_inf), color="tab:blue", ls=":", label=r"$(e + aE) / (1 - a)$")
ax.set_xscale("log")
readable_log_ticks(ax.xaxis)
ax.set_xlabel("K, collisions per path")
ax.set_ylabel("radiance L")
ax.legend(fontsize=8, loc="lower right")
ax.set_title(f"an infinite medium, albedo a = {a_inf}: the geometric series")
lesson.save(fig, "infinite_medium")
# With K = 1 every path scores exactly e + a E (no variance); beyond, z = (estimate - partial sum) / standard error.
z = [f"{(m - p_) / se:6.2f}" if se > 1e-9 * p_ else " exact" for m, p_, se in zip(est, partial, err)]
print("K:", " ".join(f"{k:6d}" for k in orders))
print("z:", " ".join(z))

# %% [markdown]
# **Look for** the path tracer's estimates (with two standard errors) on the partial sums of the geometric
# series, one more term per collision allowed, approaching the closed form.

# %% [markdown]
# ## Free-flight distances through a Gaussian blob
#
# The first real collision has density sigma_t(t) T(t): delta tracking samples
# it exactly, although it only ever evaluates sigma_t at points.

# %%
k, s = 3.0, 0.3


def blob(p):
    v = np.exp(-np.sum(p**2, axis=1) / (2 * s * s))
    return v, k * v, np.zeros((len(p), 3))


def tau(o, d, ta, tb):  # the erf closed form of the optical depth
    return gaussian_optical_depth(o, d, ta, tb, sigma=s, density=k)


n = lesson.size(200000, 20000)
o, d = np.array([-2.0, 0.1, -0.05]), np.array([1.0, 0.0, 0.0])
te, tx = (float(v) for v in volkit.march.intersect_box(o, d, -np.ones(3), np.ones(3)))
O, D = np.tile(o, (n, 1)), np.tile(d, (n, 1))
hit, t, *_ = MC.free_flight(blob, O, D, np.full(n, te), np.full(n, tx), k, np.random.default_rng(0))
ts = np.linspace(te, tx, 400)
sigma_t = k * np.exp(-np.sum((o + ts[:, None] * d) ** 2, axis=1) / (2 * s * s))
density = sigma_t * np.exp(-np.array([tau(o, d, te, x) for x in ts]))
fig, ax = plt.subplots(figsize=(7, 4))
ax.hist(t[hit], bins=60, density=False, weights=np.full(hit.sum(), 60 / (tx - te) / n), alpha=0.6, label="delta tracking")
ax.plot(ts, density, "k", label=r"$\sigma_t(t)\,T(t)$ (exact)")
ax.set_xlabel("collision distance t")
ax.set_title(f"free flight: {100 * (~hit).mean():.2f}% escape, exact T = {100 * np.exp(-tau(o, d, te, tx)):.2f}%")
ax.legend()
lesson.save(fig, "free_flight")

# %% [markdown]
# **Look for** the histogram of delta tracking's collision distances on the exact density sigma_t T, and the
# escaping share matching the exact transmittance.

# %% [markdown]
# ## Two transmittance estimators: speed against error
#
# Delta tracking estimates T with 0 or 1 (escaped or not); ratio tracking
# multiplies the null-collision probabilities 1 - sigma_t / sigma_max instead.
# Both are unbiased; ratio tracking has a much lower variance at the same cost.
# A looser majorant costs more steps for ratio tracking but stays unbiased.

# %%
T_exact = np.exp(-tau(o, d, te, tx))
rows = []
for name, fn in (("delta tracking", MC.delta_tracking_transmittance), ("ratio tracking", MC.ratio_tracking_transmittance)):
    for smax in (k, 2 * k):
        errs, times = [], []
        for m in (100, 1000, lesson.size(30000, 5000)):
            # The median time of repeated runs (each with the same seed), so the time axis does not zig-zag.
            seconds, est = lesson.timed(lambda: fn(blob, O[:m], D[:m], np.full(m, te), np.full(m, tx), smax,
                                                   np.random.default_rng(m)))
            times.append(seconds)
            errs.append(np.std(est) / np.sqrt(m))  # standard error of the mean
        rows.append((f"{name}, sigma_max = {smax:g}", times, errs))
fig, ax = plt.subplots(figsize=(6.5, 4.5))
for label, times, errs in rows:
    ax.loglog(times, errs, "o-", label=label)
ax.set_xlabel(f"time [s] (median of {lesson.size(5, 3)} runs)")
ax.set_ylabel("standard error of T")
readable_log_ticks(ax.xaxis)  # the range of a time axis changes with the machine; labels like 3x10^-3 collide
ax.grid(alpha=0.3, which="both")
ax.legend(fontsize=8)
ax.set_title(f"estimating T = {T_exact:.4f}")
lesson.save(fig, "estimators")

# %% [markdown]
# **Look for** which estimator reaches a given error in less time (lower and further left is better), and what
# the looser majorant sigma_max = 6 costs each of them.

# %% [markdown]
# ### Residual ratio tracking: a control in closed form
#
# In a thick medium ratio tracking's variance grows like `exp(int sigma_t^2 / sigma_max) - 1` (lesson 14's
# stability atlas). Residual ratio tracking (Novak, Selle, Jarosz 2014) splits `sigma_t` into a control
# `sigma_c`, whose transmittance `exp(-tau_c)` is known in closed form, and a residual tracked against a
# residual majorant `sigma_r >= |sigma_t - sigma_c|`:
# `T = exp(-tau_c) E[prod (1 - (sigma_t - sigma_c) / sigma_r)]`. Below, a slab of optical depth about 6
# whose extinction varies by +-10 % (`path_trace(transmittance="residual")` does this per brick, with each
# brick's minimum as the control).

# %%
def slab(p):
    return p[:, 0], 6.0 * (1.0 + 0.1 * np.sin(7.0 * p[:, 0])), None


m = lesson.size(20000, 4000)
Os, Ds, t0s, t1s = np.zeros((m, 3)), np.tile([1.0, 0.0, 0.0], (m, 1)), np.zeros(m), np.ones(m)
for label, est in (
        ("ratio tracking, sigma_max = 6.6", MC.ratio_tracking_transmittance(slab, Os, Ds, t0s, t1s, 6.6,
                                                                           np.random.default_rng(1))),
        ("residual, sigma_c = 5.4, sigma_r = 1.2", MC.residual_ratio_tracking_transmittance(
            slab, Os, Ds, t0s, t1s, 5.4, 1.2, np.random.default_rng(2)))):
    print(f"{label:40s} mean {est.mean():.5f} +- {est.std() / np.sqrt(m):.5f} (standard error), "
          f"relative standard deviation {est.std() / est.mean():.2f}")
print(f"{'exact':40s} T = {np.exp(-6.0 * (1 + 0.1 * (1 - np.cos(7.0)) / 7.0)):.5f}")

# %% [markdown]
# **Look for** both means agreeing with the exact T within their noise, and the residual estimator's far
# smaller spread: it evaluates the field about 1.2 times per ray instead of 6.6.

# %% [markdown]
# ### Local majorants
#
# One constant sigma_max must bound the densest voxel, so a ray through thin smoke makes many null
# collisions. `MC.majorant_grid(scene)` bounds sigma_t per brick of voxels instead (the filter's overshoot
# included); the trackers walk the bricks a ray crosses (a 3-D DDA, as in lesson 10) and sample tentative
# collisions at each brick's own rate, starting afresh at every brick face (the exponential is memoryless).
# The estimate is the same, the null collisions are fewer. `path_trace` does this by default
# (`majorants="local"`; `"global"` for one constant); `make bench-path` measures the time both take to the
# same error.

# %% [markdown]
# ## Path tracing the lit smoke: single versus multiple scattering
#
# With one bounce, the path tracer estimates exactly what the lit ray marcher of
# lesson 7 integrates (the tests check this with a chi-square test). More
# bounces add the light scattered several times: the smoke gets brighter and
# softer, and the shadows fill in.

# %%
scene = volkit.load_scene("smoke_lit")
size, spp = lesson.image(96, 24), lesson.size(64, 8)
marched = volkit.render(scene, size, size, step=0.03)
single = MC.path_trace(scene, size, size, spp=spp, max_bounces=1, seed=1)
multi = MC.path_trace(scene, size, size, spp=spp, max_bounces=16, seed=1)
fig, axes = plt.subplots(1, 3, figsize=(14, 4.7))
for ax, (title, img) in zip(axes, [("ray marcher, single scattering", marched),
                                   (f"path tracer, 1 bounce, {spp} spp", single),
                                   (f"path tracer, 16 bounces, {spp} spp", multi)]):
    ax.imshow(volkit.post.srgb(img.radiance))
    extra = f", {img.info['seconds']:.1f} s"
    ax.set_title(title + extra)
    ax.set_axis_off()
lesson.save(fig, "smoke_paths")
print(f"mean radiance: marcher {marched.radiance.mean():.4f}, 1 bounce {single.radiance.mean():.4f}, "
      f"16 bounces {multi.radiance.mean():.4f}")

# %% [markdown]
# **Look for** the light that multiple scattering adds: brighter, softer smoke with lit shadows, against the
# darker single-scattering march.

# %% [markdown]
# The fragment shader runs the same path tracer (its own random numbers, so
# the two agree statistically; the tests check it with a chi-square test).
# Many more samples per pixel fit in the same time: the noise is gone.

# %%
from volkit import gpu

if gpu.available()[0]:
    big_spp = lesson.size(1024, 64)
    g = MC.path_trace(scene, size, size, spp=big_spp, max_bounces=16, seed=1, backend="gpu")
    fig, ax = plt.subplots(figsize=(5, 5))
    ax.imshow(volkit.post.srgb(g.radiance))
    ax.set_title(f"GPU path tracer, 16 bounces, {big_spp} spp: {g.info['seconds']:.1f} s")
    ax.set_axis_off()
    lesson.save(fig, "smoke_gpu")
    print(f"GPU, {big_spp} spp: mean radiance {g.radiance.mean():.4f} +- {np.sqrt(np.mean(g.info['stderr'] ** 2) / g.radiance.size):.4f}")

# %% [markdown]
# **Look for** the noise gone: many more samples per pixel fit in about the same time on the GPU.

# %% [markdown]
# ## Cinematic rendering (slide 26)
#
# Path tracing a CT scan with a physically motivated transfer function --
# scattering tissue and bone under a key light and sky light -- is what
# "cinematic rendering" of medical data does. A clipping plane cuts the phantom
# open (`clip=[(normal, offset)]`, `volkit.clip`: each ray's interval is cut to
# the kept half-space `normal . x >= offset` in closed form, not the voxels, so
# the cut face is sharp and the removed half neither scatters nor casts shadows).
# Left: single scattering (the lit ray marcher); right: multiple scattering,
# which brightens and softens the tissue like skin.

# %%
from volkit import Scene, TransferFunction
from volkit import light as Lt
from volkit.acquire.ct import shepp_logan

n_ct = lesson.size(96, 40)
head = shepp_logan(shape=(n_ct, n_ct, n_ct), supersample=lesson.size(3, 1))
cut = [((-1.0, 0.0, 0.0), 0.0)]  # keep x <= 0: the half facing the camera is cut away
tissue = TransferFunction.from_points([0.0, 0.1, 0.19, 0.21, 0.3, 0.36, 0.4], [0, 0, 0.25, 0.3, 0.3, 4.0, 8.0],
                                      [[0, 0, 0]] * 7, albedo=[[0.9, 0.55, 0.45]] * 4 + [[0.95, 0.93, 0.88]] * 3)
cinema = Scene(head, tissue, volkit.Camera.orbit(distance=42.0, azimuth=40, elevation=25, fov=35),
               background=(0.02, 0.02, 0.03), phase=Lt.henyey_greenstein(0.3),
               lights=(Lt.DirectionalLight(direction=(-0.4, -0.6, -1.0), irradiance=(7.0, 6.8, 6.4)),
                       Lt.AmbientLight(radiance=(0.12, 0.13, 0.16))))
backend = "gpu" if gpu.available()[0] else "cpu"
s3 = lesson.image(192, 48)
single_ct = volkit.render(cinema, s3, s3, backend=backend, clip=cut)
multi_ct = MC.path_trace(cinema, s3, s3, spp=lesson.size(96, 8), max_bounces=6, seed=1, backend=backend, clip=cut)
tone = lambda r: volkit.post.srgb(volkit.post.reinhard(1.5 * r))
fig, axes = plt.subplots(1, 2, figsize=(10, 5))
axes[0].imshow(tone(single_ct.radiance))
axes[0].set_title(f"single scattering ({backend}), {single_ct.info['seconds']:.1f} s")
axes[1].imshow(tone(multi_ct.radiance))
axes[1].set_title(f"path traced, 6 bounces, {multi_ct.info['spp']} spp ({backend}), {multi_ct.info['seconds']:.1f} s")
for ax in axes:
    ax.set_axis_off()
lesson.save(fig, "cinematic")

# %% [markdown]
# **Look for** the soft, deep look that multiple scattering gives the CT head (cinematic rendering) against
# the flatter single-scattering image.

# %% [markdown]
# ## Noise falls like 1 / sqrt(samples)

# %%
s2 = lesson.size(32, 12)
ref = volkit.render(scene, s2, s2, step=0.01, threshold=0.0, shadow_step=0.01).radiance
spps = [4, 16, 64] if lesson.quick else [4, 16, 64, 256]
rmse = [np.sqrt(np.mean((MC.path_trace(scene, s2, s2, spp=n_, max_bounces=1, seed=n_).radiance - ref) ** 2)) for n_ in spps]
fig, ax = plt.subplots(figsize=(6, 4))
ax.loglog(spps, rmse, "o-", label="path tracer vs converged marcher")
ax.loglog(spps, rmse[0] * np.sqrt(spps[0] / np.array(spps)), "k--", label=r"$\propto 1/\sqrt{N}$")
ax.set_xlabel("samples per pixel")
ax.set_ylabel("RMSE")
readable_log_ticks(ax.xaxis)
ax.legend()
lesson.save(fig, "convergence")

# %% [markdown]
# **Look for** the error falling along the 1/sqrt(N) line: four times the samples halve the noise.

# %% [markdown]
# ## Exercise
#
# **Exercise 11** (`exercises/ex11_delta_tracking.py`): write `free_flight`, the
# delta-tracking sampler. It is graded with a chi-square test of your collision
# distances against the exact distribution and a t-test of your escape fraction
# against the transmittance: a correct sampler fails such a test one time in a
# thousand, and passing is evidence, not proof.
