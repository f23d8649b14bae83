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
# # Lesson 1: Acquisition and representations
#
# **What you will learn**
#
# * how CT measures line integrals (the Radon transform) and filtered back-projection inverts them, and what
#   fewer angles and a lower dose cost
# * how MRI samples k-space, on lines or on radial spokes, and why skipped samples give ghosts or streaks
# * how PET, confocal and electron microscopy and ultrasound measure, and the artifact each is known for
# * procedural volumes (fractal noise) and a simulated fire plume
# * the grid, curvilinear, tetrahedral and point-cloud representations, and how each is resampled to a grid
#
# **Slides:** 8-9, 13-17
#
# Before anything is rendered, volume data has to come from somewhere (slides 8-17):
#
# * **Simulation and procedural models**: analytic fields, fractal noise, a fire plume.
# * **Measurement**: CT measures line integrals of X-ray attenuation, MRI samples the
#   Fourier transform of the magnetisation (k-space), a confocal microscope blurs and counts photons.
# * **Representations**: the rectilinear grid (`volkit.Volume`), curvilinear grids, unstructured
#   tetrahedral meshes and point clouds without topology; each can be resampled to a grid.
#
# Every generator here takes a seed and documents its units; every step is a plain function
# you can swap for your own (exercise 7: the ramp filter, exercise 8: barycentric coordinates).

# %%
import time

import matplotlib.pyplot as plt
import numpy as np

import volkit
from volkit import grids
from volkit.acquire import ct, microscopy, mri, perlin_fog, pet, simulation, ultrasound
from volkit.lesson import setup

lesson = setup("01_acquisition")
N = lesson.size(128, 64)  # in-plane resolution of the CT and MRI slices
SLAB = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))  # a 20 cm field of view, two slices 1 cm apart at mid-head


def show(ax, vol, k=None, title="", **kw):
    """Show the z slice ``k`` (default the middle) with x to the right and y up."""
    k = vol.shape[2] // 2 if k is None else k
    lo, hi = vol.bounds
    im = ax.imshow(vol.data[:, :, k].T, origin="lower", extent=(lo[0], hi[0], lo[1], hi[1]), **kw)
    ax.set_title(title, fontsize=9)
    ax.set_xticks([]), ax.set_yticks([])
    return im


# %% [markdown]
# ## Procedural volumes: fractal noise for non-homogeneous fog
#
# Perlin gradient noise (Perlin 1985, 2002) is zero on an integer lattice and blends random
# gradients smoothly in between; a fractal sum of octaves (fBm) adds detail at every scale.

# %%
fig, axes = plt.subplots(1, 3, figsize=(10, 3.2))
for ax, octaves in zip(axes, (1, 3, 6)):
    fog = perlin_fog((lesson.size(96, 48),) * 2 + (3,), octaves=octaves, seed=1)
    show(ax, fog, title=f"perlin_fog, {octaves} octave(s)", cmap="gray")
lesson.save(fig, "perlin_fog")

# %% [markdown]
# **Look for** detail at finer and finer scales as octaves are added, while the large blobs of the first
# octave stay where they are.

# %% [markdown]
# ## CT step by step
#
# The phantom holds linear attenuation coefficients in 1/cm: air 0, brain 0.198 (40 HU),
# bone 0.38 (+1000 HU) at about 70 keV. A parallel-beam scanner measures, for every angle
# theta and detector position s, the **line integral** p(theta, s) = int mu dt: the Radon transform.

# %%
head = ct.shepp_logan((N, N, 2), bounds=SLAB, supersample=2)
sino = ct.radon(head, lesson.size(180, 90))
fig, axes = plt.subplots(1, 2, figsize=(9, 3.6))
show(axes[0], head, 0, "Shepp-Logan phantom, mu (1/cm)", cmap="gray")
axes[1].imshow(sino.data[:, :, 0].T, aspect="auto", cmap="gray", origin="lower",
               extent=(0, 180, sino.detector_positions[0], sino.detector_positions[-1]))
axes[1].set_xlabel("angle (degrees)"), axes[1].set_ylabel("s (cm)"), axes[1].set_title("sinogram p(theta, s)", fontsize=9)
lesson.save(fig, "ct_sinogram")

# %% [markdown]
# **Look for** the sine curve each point of the head traces in the sinogram (hence the name); the bright skull
# draws the widest band.

# %% [markdown]
# **Back-projection** smears each projection back along its rays. Unfiltered, the sum is
# the object blurred by 1/r; the **ramp filter** |omega| (exercise 7, Kak & Slaney eq. 3.61)
# undoes exactly that blur. Below: back-projections of 1, 4 and all angles, without and with the filter.

# %%
def partial(sinogram, n, filtered):
    idx = np.linspace(0, sinogram.angles.size, n, endpoint=False).astype(int)
    sub = sinogram.replace(data=sinogram.data[idx], angles=sinogram.angles[idx])
    q = ct.ramp_filter(sub.data, sub.detector_spacing) if filtered else sub.data
    return ct.backproject(q, sub.angles, sub.detector_spacing, sub.center, head.shape, head.spacing, head.origin)


fig, axes = plt.subplots(2, 3, figsize=(9, 6))
for row, filtered in enumerate((False, True)):
    for ax, n in zip(axes[row], (1, 4, sino.angles.size)):
        img = partial(sino, n, filtered)
        ax.imshow(img[:, :, 0].T, origin="lower", cmap="gray")
        ax.set_title(f"{'filtered' if filtered else 'plain'} back-projection, {n} angle(s)", fontsize=8)
        ax.set_xticks([]), ax.set_yticks([])
lesson.save(fig, "ct_backprojection")

# %% [markdown]
# **Look for** the blur of plain back-projection, which more angles do not remove, against the sharp slice
# that the ramp filter gives once there are enough angles.

# %% [markdown]
# ## Angles, dose and artifacts
#
# Photons are counted: N ~ Poisson(I0 exp(-p)) with I0 the **dose** (photons per detector bin).
# Fewer photons, more noise; fewer angles, **streaks** (aliasing of the bright skull).
# The RMSE is measured inside the head against the known phantom.

# %%
inside = head.data > 0
rmse = lambda rec: float(np.sqrt(np.mean((rec.data - head.data)[inside] ** 2)))  # noqa: E731
angles = [8, 16, 32, 64, 128] if lesson.quick else [8, 16, 32, 64, 128, 256]
doses = [1e2, 1e3, 1e4, 1e5, None]
table = {}
import warnings  # noqa: E402

with warnings.catch_warnings():
    warnings.simplefilter("ignore")  # photon starvation at the lowest dose is expected here
    for n in angles:
        clean = ct.radon(head, n)
        for d in doses:
            s = clean if d is None else ct.add_photon_noise(clean, d, seed=0)
            table[n, d] = rmse(ct.fbp(s, "ramp"))
print("RMSE of mu (1/cm) inside the head; columns: dose (photons per bin)")
print("angles " + " ".join(f"{('inf' if d is None else f'{d:.0e}'):>9}" for d in doses))
for n in angles:
    print(f"{n:6d} " + " ".join(f"{table[n, d]:9.4f}" for d in doses))
fig, ax = plt.subplots(figsize=(5, 3.5))
for d in doses:
    ax.loglog(angles, [table[n, d] for n in angles], "o-", label="noise-free" if d is None else f"dose {d:.0e}")
ax.set_xlabel("number of angles"), ax.set_ylabel("RMSE (1/cm)"), ax.legend(fontsize=7)
lesson.save(fig, "ct_error_vs_angles_dose")

# %% [markdown]
# **Look for** the error falling with the number of angles until the photon noise of each dose takes over: the
# curves flatten, lower doses sooner and higher.

# %%
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    noisy = ct.add_photon_noise(ct.radon(head, 90), 3e3, seed=1)
fig, axes = plt.subplots(1, 4, figsize=(12, 3.2))
show(axes[0], ct.fbp(ct.radon(head, 8)), 0, "8 angles: streaks", cmap="gray", vmin=0.15, vmax=0.25)
from scipy.ndimage import binary_erosion  # noqa: E402

brain = binary_erosion(np.abs(ct.mu_to_hu(head.data) - 40) < 1, np.ones((3, 3, 1)), iterations=2)  # uniform 40 HU
for ax, f in zip(axes[1:], ("ramp", "shepp_logan", "hann")):
    rec = ct.fbp(noisy, f)
    show(ax, rec, 0, f"{f}\nRMSE {rmse(rec):.4f}, noise {rec.data[brain].std():.4f}", cmap="gray", vmin=0.15, vmax=0.25)
lesson.save(fig, "ct_artifacts_filters")

# %% [markdown]
# The apodised filters (Shepp-Logan, Hann) damp the high frequencies where the noise lives:
# the noise (standard deviation inside uniform brain tissue, at dose 3e3) falls, but the skull's
# edge blurs, and on this small grid the edge dominates the RMSE. Which filter is "best" depends
# on whether you look for small low-contrast lesions (less noise) or fine bone detail (sharpness).
#
# ## MRI: k-space
#
# The scanner samples the Fourier transform of the magnetisation. A spin echo weights
# proton density by T1 and T2: S = PD (1 - exp(-TR/T1)) exp(-TE/T2). Skipping every other
# phase-encoding line (R = 2) halves the field of view: the head **wraps around** (ghost
# copies shifted by FOV/2). Random skipping gives noise-like artifacts instead.

# %%
ph = mri.mri_phantom((N, N, 2), bounds=SLAB)
img = mri.spin_echo(ph, tr=500, te=15)
k = mri.add_complex_noise(mri.kspace(img), 0.005, seed=2)
masks = {
    "full": mri.undersampling_mask(k.data.shape, "full"),
    "regular R=2": mri.undersampling_mask(k.data.shape, "regular", 2),
    "random R=3 + centre": mri.undersampling_mask(k.data.shape, "random", 3, center_fraction=0.1, seed=3),
}
fig, axes = plt.subplots(1, 4, figsize=(12, 3.2))
axes[0].imshow(np.log10(np.abs(k.data[:, :, 1]).T + 1e-6), origin="lower", cmap="magma")
axes[0].set_title("log10 |k-space|", fontsize=9), axes[0].set_xticks([]), axes[0].set_yticks([])
for ax, (name, m) in zip(axes[1:], masks.items()):
    show(ax, mri.zero_filled(k, m), 1, f"zero-filled, {name}", cmap="gray")
lesson.save(fig, "mri_kspace")

# %% [markdown]
# **Look for** the bright centre of k-space (the coarse contrast) and the fine detail far from it; skipping
# every other line folds a ghost of the head half a field of view over it, random skipping leaves noise
# instead.

# %% [markdown]
# **Radial sampling.** Many fast sequences read k-space along spokes through the centre
# instead of lines. By the Fourier slice theorem each spoke is the 1D Fourier transform of
# one projection, as in CT. So the reconstruction weights each sample by the k-space area it
# stands for (the ramp |k|), then transforms back. This is "gridding", here done as an exact
# non-uniform DFT. About pi/2 N spokes sample k-space fully. With fewer, the artifacts are
# **streaks**, not the ghosts of skipped Cartesian lines.

# %%
fig, axes = plt.subplots(1, 4, figsize=(12, 3.2))
show(axes[0], img, 1, "spin echo (truth)", cmap="gray")
for ax, n_spokes in zip(axes[1:], (int(np.pi / 2 * N), 24, 12)):
    rec = mri.gridding(mri.radial_kspace(img, n_spokes))
    err = np.sqrt(np.mean((rec.data - img.data) ** 2))
    show(ax, rec, 1, f"radial, {n_spokes} spokes (RMSE {err:.3f})", cmap="gray", vmin=0, vmax=img.data.max())
lesson.save(fig, "mri_radial")

# %% [markdown]
# **Look for** the streaks that appear once there are fewer spokes than about pi/2 N, instead of the ghost
# copies of skipped Cartesian lines.

# %% [markdown]
# Scanners do not sum the non-uniform DFT directly: that costs M N^2 operations. They
# **grid**: spread each weighted sample onto a twice finer Cartesian grid with a
# Kaiser-Bessel kernel a few cells wide, run one FFT, and divide by the kernel's transform
# (Jackson et al. 1991). The error falls exponentially with the kernel width (`make bench`
# charts time against it).

# %%
k_full = mri.radial_kspace(img, int(np.pi / 2 * N))
timed = {}
for method, kw in (("exact", {}), ("kaiser_bessel", dict(width=4))):
    t0 = time.perf_counter()
    timed[method] = (mri.gridding(k_full, method=method, **kw), time.perf_counter() - t0)
diff = np.abs(timed["kaiser_bessel"][0].data - timed["exact"][0].data).max()
print(f"exact sum {timed['exact'][1]:.3f} s, Kaiser-Bessel (width 4) {timed['kaiser_bessel'][1]:.3f} s; "
      f"max |difference| {diff:.1e} (image max {img.data.max():.2f})")

# %% [markdown]
# ## PET: counting annihilation photons
#
# A PET tracer emits positrons. Each annihilation sends two 511 keV photons in opposite
# directions along one **line of response**, so PET also measures line integrals, like CT.
# Three things differ. It integrates the *activity*, not the attenuation. The attenuation
# only scales each line by `a = exp(-int mu)` over the whole line (PET/CT takes mu from the
# CT). And the counts are few, so they are Poisson. MLEM (Shepp and Vardi 1982) reconstructs
# the activity by maximising the likelihood: `lambda <- lambda / s * A^T (a y / ybar)`. Its
# early iterations give the shapes, its late ones the noise. Clinics stop early, or smooth.

# %%
P = lesson.size(96, 48)
act = pet.activity_phantom((P, P, 2), bounds=SLAB)
mu511 = pet.mu_511_from_ct(ct.shepp_logan((P, P, 2), bounds=SLAB))
scan = pet.pet_scan(act, mu511, counts=lesson.size(2e6, 5e5), angles=lesson.size(120, 60), seed=5)
naive = pet.PETScan(scan.counts, np.ones_like(scan.attenuation), 0.0, scan.scale, scan.A, scan.geometry,
                    scan.grid_shape, scan.grid_spacing, scan.grid_origin)
iters = (2, 10, 40)
recs, lls = {}, []
pet.mlem(scan, max(iters), callback=lambda k, lam: (lls.append(pet.log_likelihood(scan, lam)),
                                                    recs.__setitem__(k, lam.copy()) if k in iters else None))
fig, axes = plt.subplots(1, 6, figsize=(17, 3.2))
show(axes[0], act, 1, "activity (truth)", cmap="hot", vmin=0, vmax=6)
axes[1].imshow(scan.counts[:, :, 1].T, origin="lower", aspect="auto", cmap="gray")
axes[1].set_title("counts (sinogram)", fontsize=9), axes[1].set_xticks([]), axes[1].set_yticks([])
for ax, k in zip(axes[2:5], iters):
    show(ax, volkit.Volume(recs[k], act.spacing, act.origin), 1, f"MLEM, {k} iterations", cmap="hot", vmin=0, vmax=6)
inside = act.data > 0
flat = pet.mlem(naive, 10).data
flat = volkit.Volume(flat * act.data[inside].mean() / flat[inside].mean(), act.spacing, act.origin)  # the truth's mean
show(axes[5], flat, 1, "10 iterations without attenuation\ncorrection (rescaled): dark centre", cmap="hot", vmin=0, vmax=6)
lesson.save(fig, "pet_mlem")
for k in iters:
    err = np.sqrt(np.mean((recs[k] - act.data)[inside] ** 2))
    print(f"MLEM {k:2d} iterations: RMSE inside the head {err:.3f}, log-likelihood {lls[k - 1]:.1f}")

# %% [markdown]
# **Look for** the shapes appearing within the first MLEM iterations and the noise growing in the late ones:
# the reason clinics stop early or smooth.

# %% [markdown]
# ## Confocal microscopy
#
# The point-spread function of a confocal microscope is about three times longer along the
# optical axis z than across it, and photons are counted (Poisson noise). Round beads
# look like grains of rice in an x-z section.

# %%
beads = microscopy.fluorescent_beads((48, 48, 32) if lesson.quick else (80, 80, 48), n=10, radius=0.6, seed=4)
image = microscopy.confocal(beads, sigma=(0.15, 0.15, 0.5), photons=30, background=1, seed=5)
j = int(np.argmax(beads.data.sum(axis=(0, 2))))
fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
for ax, v, t in ((axes[0], beads, "beads (x-z section)"), (axes[1], image, "confocal photon counts")):
    lo, hi = v.bounds
    ax.imshow(v.data[:, j, :].T, origin="lower", cmap="gray", extent=(lo[0], hi[0], lo[2], hi[2]))
    ax.set_title(t, fontsize=9), ax.set_xlabel("x (um)"), ax.set_ylabel("z (um)")
lesson.save(fig, "confocal")

# %% [markdown]
# **Look for** round beads stretched along z into grains of rice in the x-z section: the point-spread function
# is about three times longer along the optical axis.

# %% [markdown]
# ## Electron tomography: the missing wedge
#
# Electron (and cryo-EM) tomography tilts the specimen in the beam and records projections,
# as CT does. But the holder cannot tilt beyond about +-60 degrees. By the Fourier slice
# theorem, each projection fills one line through the centre of the slice's spectrum. So a
# **wedge** of directions is never measured. The reconstruction smears along the beam, and
# edges parallel to the beam are lost.

# %%
phantom = ct.shepp_logan((N, N, 2), bounds=SLAB)
_, wedge60 = microscopy.electron_tomography(phantom, max_tilt=60, step=2)
_, full180 = microscopy.electron_tomography(phantom, max_tilt=90, step=2)
fig, axes = plt.subplots(1, 4, figsize=(13, 3.2))
for ax, v, t in ((axes[0], phantom, "specimen"), (axes[1], full180, "tilts -90..90 (full)"),
                 (axes[2], wedge60, "tilts -60..60: missing wedge")):
    show(ax, v, 1, t, cmap="gray", vmin=0, vmax=0.4)
spec = np.fft.fftshift(np.abs(np.fft.fft2(wedge60.data[:, :, 1])))
axes[3].imshow(np.log10(spec.T + 1e-6), origin="lower", cmap="magma")
axes[3].set_title("its spectrum: the empty wedge", fontsize=9), axes[3].set_xticks([]), axes[3].set_yticks([])
lesson.save(fig, "missing_wedge")

# %% [markdown]
# **Look for** the empty wedge in the spectrum and, in the reconstruction, the smearing along the beam and the
# edges parallel to the beam that are lost.

# %% [markdown]
# ## Ultrasound: echoes and speckle
#
# A probe sends a short pulse down the beam (z) and listens. Tissue holds many scatterers far
# smaller than the pulse, so each resolution cell adds up echoes with random phases. The
# envelope of the echo signal (its analytic-signal magnitude) is then Rayleigh-distributed:
# **speckle**. In uniform tissue, mean / standard deviation is sqrt(pi / (4 - pi)) = 1.91,
# however bright the tissue is. B-mode shows the envelope log-compressed. The anechoic
# cyst is black, and the bright inclusion is white with the same grainy texture.

# %%
us = ultrasound.cyst_phantom(lesson.size((96, 24, 192), (64, 12, 192)))
env = ultrasound.envelope(ultrasound.rf_signal(ultrasound.scatterers(us, seed=6)))
bm = ultrasound.log_compress(env, 45)
jy = us.shape[1] // 2
fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
lo, hi = us.bounds
for ax, v, t, kw in ((axes[0], us, "echogenicity", dict(vmin=0, vmax=3)), (axes[1], bm, "B-mode (45 dB)", dict(vmin=0, vmax=1))):
    ax.imshow(v.data[:, jy, :].T, origin="upper", cmap="gray", extent=(lo[0], hi[0], hi[2], lo[2]), **kw)
    ax.set_title(t, fontsize=9), ax.set_xlabel("x (mm)"), ax.set_ylabel("depth z (mm)")
tissue = us.data == 1
e = env.data[tissue] / env.data[tissue].mean()
xs = np.linspace(0, 4, 200)
sig = np.sqrt(2 / np.pi)  # Rayleigh with mean 1: scale sqrt(2 / pi)
axes[2].hist(e, bins=80, range=(0, 4), density=True, color="0.6", label="envelope in uniform tissue")
axes[2].plot(xs, xs / sig**2 * np.exp(-xs**2 / (2 * sig**2)), "r", label="Rayleigh")
axes[2].set_xlabel("envelope / mean"), axes[2].legend(fontsize=8)
axes[2].set_title(f"speckle: mean/std = {e.mean() / e.std():.3f} (Rayleigh {ultrasound.SPECKLE_SNR:.3f})", fontsize=9)
lesson.save(fig, "ultrasound")

# %% [markdown]
# **Look for** the same grainy speckle in bright and dull tissue alike, the black cyst, and the histogram of
# the envelope on the Rayleigh curve with mean / std near 1.91.

# %% [markdown]
# ## A simulation field: a fire plume
#
# The Morton-Taylor-Turner plume widens linearly with height while its temperature excess
# falls like z^(-5/3); soot is carried along with a conserved flux. Later lessons map soot to
# extinction and temperature to blackbody emission.

# %%
plume = simulation.plume_fields(shape=(40, 40, 56) if lesson.quick else (64, 64, 96), seed=6)
fig, axes = plt.subplots(1, 2, figsize=(7.5, 4), constrained_layout=True)
for ax, key, unit in ((axes[0], "soot", "kg/m^3"), (axes[1], "temperature", "K")):
    v = plume[key]
    lo, hi = v.bounds
    im = ax.imshow(v.data[:, v.shape[1] // 2, :].T, origin="lower", cmap="inferno", extent=(lo[0], hi[0], lo[2], hi[2]))
    ax.set_title(f"{key} ({unit}), x-z section", fontsize=9)
    fig.colorbar(im, ax=ax, shrink=0.8)
lesson.save(fig, "smoke_plume")

# %% [markdown]
# **Look for** the plume widening linearly with height while its temperature falls off quickly above the
# source; the soot is carried up with it.

# %% [markdown]
# ## Representations and resampling (slides 16-17)
#
# The same smooth field f stored three ways and resampled to a Cartesian grid:
#
# * a **curvilinear grid** (warped box), split into tetrahedra;
# * an **unstructured tetrahedral mesh** (Delaunay of scattered points): **barycentric
#   interpolation** (exercise 8), exact for linear fields;
# * a **point cloud** without topology: every grid node averages the samples within a radius,
#   found on the fly with a k-d tree (Gaussian kernel, as VTK's `vtkGaussianKernel`).
#
# The errors are measured inside |x|, |y|, |z| < 0.8: along the edges of the box the scattered
# samples are sparse (only the 8 corners lie on the edges), so the tetrahedra there are huge.

# %%
f = lambda p: np.sin(2 * p[..., 0]) * np.cos(p[..., 1]) + p[..., 2] ** 2  # noqa: E731
shape = (lesson.size(48, 32),) * 3
rng = np.random.default_rng(7)
corners = np.array(np.meshgrid(*[[-1, 1]] * 3, indexing="ij")).reshape(3, -1).T
scattered = np.vstack([corners, rng.uniform(-1, 1, (lesson.size(4000, 1500), 3))])
reps = {
    "curvilinear 12^3": grids.warped_grid(f, (12, 12, 12), amplitude=0.15),
    "tetrahedra (Delaunay)": grids.tetrahedralize(scattered, f(scattered)),
    "point cloud": grids.PointCloud(scattered, f(scattered)),
}
fig, axes = plt.subplots(1, 4, figsize=(12, 3.2))
truth = None
for ax, (name, rep) in zip(axes[1:], reps.items()):
    vol = rep.resample(shape, bounds=((-1, -1, -1), (1, 1, 1)))
    truth = f(vol.grid_points()) if truth is None else truth
    inner = np.all(np.abs(vol.grid_points()) < 0.8, axis=-1)  # near the hull the scattered data is thin
    err = np.sqrt(np.mean((vol.data - truth)[inner] ** 2))
    show(ax, vol, title=f"{name}: RMSE {err:.4f}", cmap="viridis", vmin=-1, vmax=1)
    print(f"{name:24s} RMSE {err:.5f}")
axes[0].imshow(truth[:, :, shape[2] // 2].T, origin="lower", cmap="viridis", vmin=-1, vmax=1)
axes[0].set_title("f on the grid (truth)", fontsize=9), axes[0].set_xticks([]), axes[0].set_yticks([])
lesson.save(fig, "representations")

# %% [markdown]
# **Look for** the RMSE in each title: how much of the smooth field each representation keeps when it is
# resampled to the grid, against the truth on the left. The point cloud's average over a radius blurs most.

# %% [markdown]
# All four representations convert to pyvista (`volkit.grids.to_pyvista`: ImageData,
# StructuredGrid, UnstructuredGrid, PolyData) and back (`from_pyvista`), so VTK filters work on
# volkit data; the tests check volkit's resampling against pyvista's `sample` and `interpolate`.
#
# **Exercises.** 7: write `ramp_filter` (solutions/ex07_ramp_filter.py) and pass it to
# `ct.fbp(sinogram, ramp=...)`. 8: write `barycentric` (ex08_barycentric.py) and pass it to
# `grids.resample_tetrahedra(mesh, shape, barycentric=...)`. 16: write one MLEM iteration,
# `mlem_update` (ex16_mlem.py), and pass it to `pet.mlem(scan, 20, update=...)`. 17: write
# envelope detection, `envelope(rf)` (ex17_envelope.py), the analytic-signal magnitude of the echoes.
# 18: write radial MRI's density compensation (ex18_density_compensation.py) and pass it to
# `mri.gridding(k, density=...)`. 19: write the angular weights of a tilt series with a missing
# wedge (ex19_angle_weights.py) and pass them to `ct.fbp(sinogram, weights=...)`.
