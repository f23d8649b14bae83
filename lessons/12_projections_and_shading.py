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
# # Lesson 12: Projections, X-rays, gradient shading and cut-aways
#
# **What you will learn**
#
# * maximum, minimum and average intensity projections and the X-ray radiograph
# * clipping planes that cut the volume open
# * why the radiograph is one projection of the CT scanner (Beer-Lambert)
# * gradient shading against shadow rays: the look and the cost
#
# **Slides:** 8, 11, 30, 36, 40-41
#
# The first pictures a radiologist asks for are not light transport at all.
# A **projection** marches the same rays and the same samples as slide 36 but
# reduces the *data value* `f` along each ray instead of compositing light:
#
# | `march=` | per pixel | use |
# | --- | --- | --- |
# | `"mip"` | `max_k f(x_k)` | vessels in contrast, bone |
# | `"minip"` | `min_k f(x_k)` | airways, ventricles |
# | `"average"` | `sum_k f(x_k) dt_k / (t_exit - t_enter)` | a thick slice |
# | `"drr"` | `p = sum_k f(x_k) dt_k`, image `exp(-p)` | the X-ray radiograph |
#
# The projected value is `Image.value`; the colour is its grey through a window
# (`volkit.project.MaximumIntensity(window=(lo, hi))`, default the volume's
# range), for the radiograph the transmitted intensity `exp(-mu p)` of a unit
# X-ray source behind the head (Beer-Lambert, slide 30, with the CT volume's
# attenuation coefficients). Then two tools every volume renderer has:
# **gradient shading** (`shading="phong"`), the cheap stand-in for shadow rays,
# and **clipping planes** (`clip=[(normal, offset)]`) that cut the volume open.

# %%
import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import Camera, Scene, TransferFunction, gpu
from volkit import light as Lt
from volkit import project as P
from volkit.acquire.ct import radon, shepp_logan
from volkit.lesson import setup

lesson = setup("12_projections_and_shading")
size = lesson.image(192, 40)
n_ct = lesson.size(96, 32)
head = shepp_logan(shape=(n_ct, n_ct, n_ct))  # attenuation mu in 1/cm, world units cm
BACKEND = "cpu" if lesson.quick or not gpu.available()[0] else "gpu"
# CSF (ventricles, 0.192 1/cm) blue, brain (0.198) faint, the tumours (0.201-0.203) orange, the skull (0.38)
# pale and half transparent: emission-absorption (unlit) DVR
values = [0.0, 0.17, 0.19, 0.194, 0.197, 0.199, 0.201, 0.205, 0.3, 0.36, 0.4]
colours = np.array([[0, 0, 0], [0, 0, 0], [0.3, 0.5, 1.0], [0.3, 0.5, 1.0], [0.6, 0.35, 0.3], [0.6, 0.35, 0.3],
                    [1.0, 0.6, 0.1], [1.0, 0.6, 0.1], [0, 0, 0], [0.9, 0.9, 0.85], [0.9, 0.9, 0.85]])
extinction = [0, 0, 1.0, 1.0, 0.04, 0.04, 1.5, 1.5, 0.0, 0.5, 0.8]
tissue = TransferFunction.from_points(values, extinction, colours)
STEP = 0.25 * float(head.spacing.min())  # half the grid's Nyquist step: the sharp features above alias less
SEED = 1  # jittered samples: the remaining wood-grain rings become noise
oblique = Camera.orbit(distance=42.0, azimuth=35, elevation=20, fov=35)
ct = Scene(head, tissue, oblique, name="CT head")

# %% [markdown]
# ## Four projections beside direct volume rendering
#
# Left the DVR of the same rays (slide 36), then MIP (the skull is the
# largest value on almost every ray), the average (a thick radiograph-like
# slab), and the DRR. The values are in the volume's units, 1/cm (the DRR's
# line integral is dimensionless).
#
# **Exercise 20** (`exercises/ex20_mip.py`): write `mip_ray`, the maximum of
# the data value at the interval midpoints of one ray (the intervals of
# exercise 04); the given `mip` runs it for every pixel, so
# `volkit.render(scene, 24, 24, march=mip).value` is your projection.

# %%
views = {"DVR (front to back)": volkit.render(ct, size, size, step=STEP, seed=SEED, backend=BACKEND)}
for name in ("mip", "average", "drr"):
    views[name] = volkit.render(ct, size, size, march=name, step=STEP, backend=BACKEND)
fig, axes = plt.subplots(1, 4, figsize=(15, 3.8), gridspec_kw={"wspace": 0.35})
axes[0].imshow(views["DVR (front to back)"].display)
axes[0].set_title("DVR (front to back)")
for ax, name in zip(axes[1:], ("mip", "average", "drr")):
    img = views[name]
    shown = img.transmittance if name == "drr" else img.value
    im = ax.imshow(shown, cmap="gray")
    fig.colorbar(im, ax=ax, fraction=0.046)
    ax.set_title(f"march={name!r}: " + ("exp(-p)" if name == "drr" else "1/cm"))
for ax in axes:
    ax.set_axis_off()
lesson.save(fig, "projections")
print("MIP max", f"{views['mip'].value.max():.3f} 1/cm (bone: 2 mu_water = 0.38);",
      "DRR line integral max", f"{views['drr'].value.max():.2f}")

# %% [markdown]
# **Look for** what each view brings out of the same CT head: the skull on almost every ray of the MIP, a
# thick radiograph-like slab in the average, and the X-ray picture of the DRR beside the direct rendering.

# %% [markdown]
# ## MinIP of a slab, with two clipping planes
#
# The minimum along a ray through the whole box is the air around the head,
# everywhere. Clipping the rays to a 3 cm axial slab (`n . x >= offset` with
# `n = (0, 0, 1)` and `n = (0, 0, -1)`) and looking down the patient's axis
# keeps the rays inside the head: now the minimum finds the ventricles (CSF,
# 1% below brain) and the average shows the slab as a thick CT slice.

# %%
axial = Camera(eye=(0, 0, 40), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=20.0)
slab = [((0, 0, 1), -1.5), ((0, 0, -1), -1.5)]  # keep -1.5 <= z <= 1.5 cm
top = Scene(head, tissue, axial, name="axial slab")
window = (0.185, 0.205)  # soft tissue: CSF 0.192, brain 0.198, tumours 0.20 (1/cm)
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), gridspec_kw={"wspace": 0.4})
for ax, name in zip(axes, ("mip", "minip", "average")):
    img = volkit.render(top, size, size, march=name, clip=slab, step=STEP, backend=BACKEND)
    lo, hi = (0.0, 0.4) if name == "mip" else window
    im = ax.imshow(img.value, cmap="gray", vmin=lo, vmax=hi)
    fig.colorbar(im, ax=ax, fraction=0.046, ticks=np.linspace(lo, hi, 3), format="%.3f")
    ax.set_title(f"{name} of a 3 cm slab, 1/cm")
    ax.set_axis_off()
lesson.save(fig, "slab")

# %% [markdown]
# **Look for** what the two clipping planes make of the slab's projections: the MinIP now finds the ventricles
# (1% below brain), the average shows a thick CT slice.

# %% [markdown]
# ## The radiograph is one projection of the CT scanner
#
# `volkit.acquire.ct.radon` measured the line integrals `p(theta, s)` of every
# slice (lesson 1). An orthographic camera looking along the scanner's ray
# direction `e_t` at angle `theta = 0`, one pixel per detector bin and per
# slice, takes the same lines: its DRR's `value` *is* that projection, up to
# the two quadratures (radon sums samples every half bin, the DRR takes the
# midpoint of each step; `tests/test_project.py` bounds the difference).

# %%
sino = radon(head, angles=[0.0])
n_det, nz = sino.data.shape[1], n_ct
ds = sino.detector_spacing
# looking along +y (e_t at theta = 0), image right = +x (e_s), up = +z; one pixel per detector bin (ds = dz
# here: a cubic grid) and per slice, so the pixel centres are radon's bin centres and the slices' nodes
side = Camera(eye=(0, -40, 0), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic",
              ortho_height=nz * head.spacing[2])
xray = Scene(head, tissue, side, background=(1.0, 1.0, 1.0), name="radiograph")
drr = volkit.render(xray, n_det, nz, march="drr", step=0.5 * ds)  # radon's step: half a bin
radon_image = sino.data[0].T[::-1]  # rows from the top: the highest slice first
diff = drr.value - radon_image
fig, axes = plt.subplots(1, 3, figsize=(13, 3.8), gridspec_kw={"wspace": 0.35})
for ax, shown, title in ((axes[0], drr.transmittance, "DRR, exp(-p)"), (axes[1], radon_image, "radon, p"),
                         (axes[2], diff, "DRR p - radon p")):
    im = ax.imshow(shown, cmap="gray" if ax is not axes[2] else "RdBu")
    fig.colorbar(im, ax=ax, fraction=0.046)
    ax.set_title(title)
    ax.set_axis_off()
lesson.save(fig, "drr_vs_radon")
print(f"DRR vs radon: max |difference| {np.abs(diff).max():.2e} of line integrals up to {radon_image.max():.2f}")

# %% [markdown]
# **Look for** the radiograph's line integrals matching one projection of the CT scanner (the difference panel
# is near zero).

# %% [markdown]
# ## Gradient shading against shadow rays
#
# Single scattering (lesson 7) sends a shadow ray from every sample to every
# light: a march inside the march. **Gradient shading** (Levoy 1988) treats
# each sample as a bit of surface whose normal is the normalised gradient of
# the reconstructed field, `n = -grad f / |grad f|`, and lights it with
# Blinn-Phong:
#
#     Lv' = Lv (k_a + k_d max(0, n . l) E) + k_s max(0, n . h)^p E
#
# One gradient per sample instead of a shadow march: far cheaper, but no
# shadows (a light behind the skull still lights the brain) and noise where
# the gradient is small (flat tissue has no well-defined normal; where it
# vanishes the sample is left unshaded). The lights are the scene's own, on
# both engines: point, directional, spot (`E` follows the cone) and projective
# (`E` is the projected texture), as for the shadow rays. Below, the same head
# and light: plain emission-absorption, gradient shading, and single scattering
# with shadow rays (the same colours as albedo), each timed as the median of repeats.

# %%
sun = Lt.DirectionalLight(direction=(-0.5, 0.6, -0.6), irradiance=(2.5, 2.4, 2.2))
scatter_tf = TransferFunction.from_points(values, extinction, np.zeros_like(colours),
                                          albedo=np.minimum(colours, 0.95))  # the same colours, scattered
lit = Scene(head, tissue, oblique, lights=(sun, Lt.AmbientLight(radiance=(0.08, 0.08, 0.1))))
scattering = Scene(head, scatter_tf, oblique, lights=lit.lights)
s2 = lesson.image(128, 32)
repeats = lesson.size(3, 2)
runs = {
    "emission-absorption": lambda: volkit.render(ct, s2, s2, step=STEP, seed=SEED, backend=BACKEND),
    "gradient shading": lambda: volkit.render(lit, s2, s2, step=STEP, seed=SEED, shading="phong", backend=BACKEND),
    "shadow rays": lambda: volkit.render(scattering, s2, s2, step=STEP, seed=SEED, backend=BACKEND),
}
timed = {name: lesson.timed(fn, repeats=repeats) for name, fn in runs.items()}
fig, axes = plt.subplots(1, 3, figsize=(12, 4.2))
for ax, (name, (seconds, img)) in zip(axes, timed.items()):
    ax.imshow(volkit.post.srgb(volkit.post.reinhard(img.radiance)))
    ax.set_title(f"{name}: {seconds * 1e3:.0f} ms")
    ax.set_axis_off()
lesson.save(fig, "shading")
base = timed["emission-absorption"][0]
print(f"{BACKEND}, {s2}x{s2}, median of {repeats}:")
for name, (seconds, _) in timed.items():
    print(f"  {name:20s} {seconds * 1e3:8.1f} ms  ({seconds / base:5.1f} x emission-absorption)")

# %% [markdown]
# **Look for** what gradient shading adds to plain emission-absorption at a fraction of the shadow rays' time
# (in each title), and what only the shadow rays show: shadows.
#
# **Exercise 27** (`exercises/ex27_gradient_shading.py`): write `blinn_phong(Lv, normals, to_eye, points,
# lights, ...)`, the formula above summed over the scene's lights (ambient ones add to `k_a`, none at all
# gives a headlight); the given `YourPhong` shades with it: `volkit.render(scene, w, h, shading=YourPhong())`.

# %% [markdown]
# ## A cut-away
#
# `clip=[(normal, offset)]` keeps `normal . x >= offset`. Each ray's
# interval `[t_enter, t_exit]` is cut in closed form before the marcher runs
# (`volkit.clip`: `a = n . d`, `b = offset - n . o`; `a > 0` raises `t_enter`
# to `b / a`, `a < 0` lowers `t_exit`), so it works with every marcher, on
# both engines, and the samples start exactly on the cut. Lit renders end
# their shadow rays where they leave the kept region: the removed half casts
# no shadow. Here the half of the head facing the camera is cut away and the
# rest gradient-shaded; the cut opens the skull onto the ventricles (blue)
# and the large tumour (orange).

# %%
cut = [((-np.cos(np.radians(35)), -np.sin(np.radians(35)), 0.0), 0.0)]  # the normal points away from the camera
fig, axes = plt.subplots(1, 2, figsize=(9, 4.4))
for ax, shading, title in ((axes[0], None, "cut, emission-absorption"), (axes[1], "phong", "cut, gradient shading")):
    img = volkit.render(lit if shading else ct, size, size, step=STEP, seed=SEED, clip=cut, shading=shading,
                        backend=BACKEND)
    ax.imshow(volkit.post.srgb(volkit.post.reinhard(img.radiance)))
    ax.set_title(title)
    ax.set_axis_off()
lesson.save(fig, "cutaway")

# %% [markdown]
# **Look for** the ventricles (blue) and the tumour (orange) where the cut opens the skull, plain and
# gradient-shaded.

# %% [markdown]
# ## What to take away
#
# * A projection is a marcher: same rays, same samples, another reduction.
#   MIP needs no transfer function, which is why it is the first view of a
#   CT angiogram; MinIP and the average need a slab (clipping planes) to mean
#   anything inside the body.
# * The DRR is the physics of the scanner: its value is `radon`'s line
#   integral, its image Beer's law.
# * Gradient shading costs about one extra reconstruction per sample; shadow
#   rays cost a march per sample and light. It gives shape, not shadows.
# * A cut-away clips each ray's interval in closed form: no voxel changes, the
#   cut is sharp, and every marcher sees it.
