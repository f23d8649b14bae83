"""Acquisition simulation: noise, CT, MRI, microscopy, smoke plume.

Expected values come from closed forms (projections of a Gaussian, MRI
aliasing of regular undersampling, Gaussian moments, plume fluxes), from an
independent implementation (scikit-image's radon / iradon) or from statistics.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from volkit import Volume, VolkitError, acquire
from volkit.acquire import ct, microscopy, mri, noise, simulation
from volkit.acquire.procedural import grid

# two slices 1 cm apart through the middle of the head (ventricles, tumours), 20 cm field of view
SLAB = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))


# ---------------------------------------------------------------- noise


def test_perlin_zero_on_lattice_and_seeded():
    rng = np.random.default_rng(1)
    nodes = rng.integers(-50, 50, size=(200, 3)).astype(float)
    # gradient noise is a blend of g . (p - node): exactly zero on every node (up to rounding)
    assert np.abs(noise.perlin(nodes / 2.0, frequency=2.0, seed=3)).max() < 1e-12
    p = rng.uniform(-3, 3, size=(500, 3))
    a, b = noise.perlin(p, seed=3), noise.perlin(p, seed=3)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - noise.perlin(p, seed=4)).max() > 0.1


def test_perlin_gradient_at_node_is_corner_gradient():
    # With the quintic fade (f'(0) = 0) only the corner's own ramp g . (p - node) has a non-zero
    # first derivative at the node, so grad n(node) = g_node. Central differences of step e have
    # error O(e^2 |n'''|); |n'''| is O(10) for the quintic blend, so e = 1e-4 gives ~1e-7.
    perm, grads = noise._tables(7)
    node = np.array([3.0, 5.0, 11.0])
    g_expected = grads[perm[perm[perm[3] + 5] + 11]]
    e = 1e-4
    g = [(noise.perlin(node + e * d, seed=7) - noise.perlin(node - e * d, seed=7)) / (2 * e) for d in np.eye(3)]
    np.testing.assert_allclose(g, g_expected, atol=1e-6)


def test_perlin_bound_and_mean():
    p = np.random.default_rng(2).uniform(0, 40, size=(20000, 3))
    n = noise.perlin(p, seed=0)
    # sqrt(3)/2 is the supremum of 3D gradient noise with unit gradients
    assert np.abs(n).max() <= noise.PERLIN_BOUND + 1e-12
    # Zero mean: the gradients are isotropic, so E[n] = 0. Noise at points more than a lattice cell
    # apart is nearly uncorrelated, and 20000 points in 64000 cells rarely share one, so the standard
    # error is about std / sqrt(n); 5 standard errors, doubled for the residual correlation.
    assert abs(n.mean()) < 2 * 5 * n.std() / np.sqrt(n.size)


def test_perlin_fog_registered_and_nonnegative():
    v = acquire.generate("perlin_fog", shape=(16, 16, 16), seed=5, contrast=1.0)
    assert v.data.min() >= 0
    w = acquire.generate("perlin_fog", shape=(16, 16, 16), seed=5, contrast=1.0)
    np.testing.assert_array_equal(v.data, w.data)


# ---------------------------------------------------------------- CT


def _gaussian_cylinder(n=47, c0=(0.3, -0.2), sigma=0.12):
    pts, sp, org = grid((n, n, 2), ((-1, -1, -1), (1, 1, 1)))
    f = np.exp(-((pts[..., 0] - c0[0]) ** 2 + (pts[..., 1] - c0[1]) ** 2) / (2 * sigma**2))
    return Volume(f, sp, org), np.asarray(c0), sigma


def test_radon_matches_closed_form_of_gaussian():
    v, c0, sig = _gaussian_cylinder()
    s = ct.radon(v, 36)
    sd = s.detector_positions
    shift = np.cos(s.angles)[:, None] * c0[0] + np.sin(s.angles)[:, None] * c0[1]
    exact = np.sqrt(2 * np.pi) * sig * np.exp(-((sd[None, :] - shift) ** 2) / (2 * sig**2))
    # Linear interpolation errs by at most h^2/8 |f''| <= h^2/(8 sig^2) (peak 1) at a point, over a
    # support of about 6 sig: |error| <= 6 h^2 / (8 sig), i.e. 0.3 h^2/sig^2 of the peak sqrt(2 pi) sig.
    h = v.spacing[0]
    bound = 0.3 * h**2 / sig**2
    err = np.abs(s.data - exact[..., None]).max() / exact.max()
    assert err < bound
    assert s.data.shape == (36, s.detector_positions.size, 2)


def test_radon_agrees_with_scikit_image():
    import skimage.transform as skt
    v, c0, sig = _gaussian_cylinder()
    s = ct.radon(v, 36)
    img = v.data[:, :, 0].T  # scikit-image: rows are y, columns x
    # scikit-image measures the angle the other way round: its theta is our -theta (in degrees);
    # its sinogram is in pixel units, ours in world units (times the spacing h).
    sk = skt.radon(img, -np.rad2deg(s.angles), circle=False).T * v.spacing[0]
    assert sk.shape == s.data[..., 0].shape
    # both are within the interpolation bound of the closed form (test above), so within twice of each other
    bound = 2 * 0.3 * v.spacing[0] ** 2 / sig**2
    assert np.abs(sk - s.data[..., 0]).max() / s.data.max() < bound


@pytest.mark.parametrize("name,skname", [("ramp", "ramp"), ("shepp_logan", "shepp-logan"), ("cosine", "cosine")])
def test_fbp_equals_scikit_image_iradon(name, skname):
    import skimage.transform as skt
    # N = 61 makes both detectors 87 bins wide with the centre on a bin, so the geometries coincide.
    v = ct.shepp_logan((61, 61, 2), SLAB, supersample=2)
    s = ct.radon(v, 90)
    h = v.spacing[0]
    theta = -np.rad2deg(s.angles)
    sk = skt.radon(v.data[:, :, 0].T, theta, circle=False)
    ref = skt.iradon(sk, theta, circle=False, filter_name=skname).T
    mine = ct.fbp(s.replace(data=np.repeat((sk.T * h)[..., None], 2, axis=2)), name)
    # The same discrete algorithm (Kak-Slaney spatial ramp, zero padding, linear interpolation):
    # equal up to floating-point rounding of FFT sums (~1e-15 relative).
    np.testing.assert_allclose(mine.data[..., 0], ref, atol=1e-10)
    np.testing.assert_allclose(mine.spacing, v.spacing)


@pytest.mark.parametrize("name,skname", [("hann", "hann"), ("hamming", "hamming")])
def test_fbp_windows_close_to_scikit_image(name, skname):
    import skimage.transform as skt
    v = ct.shepp_logan((61, 61, 2), SLAB, supersample=2)
    s = ct.radon(v, 90)
    theta = -np.rad2deg(s.angles)
    sk = skt.radon(v.data[:, :, 0].T, theta, circle=False)
    ref = skt.iradon(sk, theta, circle=False, filter_name=skname).T
    mine = ct.fbp(s.replace(data=np.repeat((sk.T * v.spacing[0])[..., None], 2, axis=2)), name)
    # scikit-image samples np.hanning(P) (denominator P - 1) where we use cos(2 pi f) with f = k / P:
    # the windows differ by at most pi / (P - 1) = 1.2 % (P = 256 here) of the filter response, so the
    # images differ by at most ~1.2 % of the high-pass content, well below 1 % of the bone value 0.38.
    assert np.abs(mine.data[..., 0] - ref).max() < 0.01 * 0.38


def test_fbp_error_falls_with_angles_and_dose():
    v = ct.shepp_logan((48, 48, 2), SLAB, supersample=2)
    head = v.data > 0.0
    rmse = lambda r: float(np.sqrt(np.mean((r.data - v.data)[head] ** 2)))  # noqa: E731
    by_angles = [rmse(ct.fbp(ct.radon(v, n))) for n in (6, 12, 24, 48, 96)]
    assert all(a > b for a, b in zip(by_angles, by_angles[1:])), by_angles
    clean = ct.radon(v, 60)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        by_dose = [rmse(ct.fbp(ct.add_photon_noise(clean, d, seed=1))) for d in (1e2, 1e3, 1e4, 1e5)]
    by_dose.append(rmse(ct.fbp(clean)))
    assert all(a > b for a, b in zip(by_dose, by_dose[1:])), by_dose


def test_photon_noise_variance_scales_with_inverse_dose():
    v = ct.shepp_logan((32, 32, 2), SLAB)
    clean = ct.radon(v, 30)
    r0 = ct.fbp(clean).data
    var = []
    for dose in (1e4, 1e5):
        r = ct.fbp(ct.add_photon_noise(clean, dose, seed=2)).data
        var.append(np.var(r - r0))
    # var(-log N / I0) ~ 1 / (I0 e^-p) (delta method), FBP is linear: the image noise variance scales
    # as 1 / dose. The variance estimate from ~2000 correlated pixels has a relative error of a few
    # percent; at 1e4 the second-order (non-Gaussian) term adds < 5 %: accept 10 +- 25 %.
    assert 7.5 < var[0] / var[1] < 12.5


def test_few_angles_cause_streaks_in_air():
    v = ct.shepp_logan((48, 48, 2), SLAB, supersample=2)
    pts = v.grid_points()
    r = np.hypot(pts[..., 0], pts[..., 1])
    air = (r > 9.5) & (r < 10.0)  # outside the skull (semi-axes 6.9, 9.2 cm) but inside the disc
    few = np.abs(ct.fbp(ct.radon(v, 8)).data[air]).mean()
    many = np.abs(ct.fbp(ct.radon(v, 128)).data[air]).mean()
    # with 8 angles the aliasing streaks of the bright skull reach the air; with 128 they are gone
    assert few > 3 * many


def test_shepp_logan_physical_values_and_spacing():
    v = ct.shepp_logan((20, 24, 16), units="hu")
    assert v.data.min() == -1000.0 and v.data.max() == 1000.0  # air and cortical bone
    np.testing.assert_allclose(v.spacing, [20 / 19, 20 / 23, 20 / 15])
    np.testing.assert_allclose(ct.hu_to_mu(ct.mu_to_hu(0.3)), 0.3)
    assert ct.hu_to_mu(0.0) == ct.MU_WATER
    # a slab with anisotropic z spacing reconstructs on the scanned grid
    rec = ct.fbp(ct.radon(ct.shepp_logan((24, 24, 3)), 8))
    assert rec.shape == (24, 24, 3)
    np.testing.assert_allclose(rec.spacing, [20 / 23, 20 / 23, 10.0])


def test_ct_bad_input():
    with pytest.raises(VolkitError, match="units"):
        ct.shepp_logan((8, 8, 8), units="kelvin")
    s = ct.radon(ct.shepp_logan((8, 8, 2), SLAB), 4)
    with pytest.raises(VolkitError, match="FBP filter"):
        ct.fbp(s, "gauss")
    with pytest.raises(VolkitError, match="dose"):
        ct.add_photon_noise(s, 0)


def test_photon_starvation_is_reported():
    s = ct.radon(ct.shepp_logan((24, 24, 2), SLAB), 6)
    with pytest.warns(UserWarning, match="no photons"):
        n = ct.add_photon_noise(s, 2.0, seed=0)
    assert n.photon_floor > 0


# ---------------------------------------------------------------- MRI


def test_regular_undersampling_ghost_closed_form():
    img = mri.spin_echo(mri.mri_phantom((32, 32, 8)))  # the whole head: ghosts overlap the skull
    k = mri.kspace(img)
    np.testing.assert_allclose(mri.zero_filled(k).data, img.data, atol=1e-12)
    for r in (2, 4):
        z = mri.zero_filled(k, mri.undersampling_mask(k.data.shape, "regular", r))
        # keeping k_y = 0 mod R is multiplying by a comb: the image becomes the mean of R copies
        # shifted by FOV / R along y (Poisson summation), exactly for N divisible by R.
        exp = np.abs(sum(np.roll(img.data, j * 32 // r, axis=1) for j in range(r)) / r)
        np.testing.assert_allclose(z.data, exp, atol=1e-12)


def test_rician_background_is_rayleigh():
    ph = mri.mri_phantom((32, 32, 16))
    img = mri.spin_echo(ph)
    sigma = 0.02
    z = mri.zero_filled(mri.add_complex_noise(mri.kspace(img), sigma, seed=3))
    bg = z.data[ph.pd.data == 0]
    # Rayleigh(sigma): mean sigma sqrt(pi/2), std sigma sqrt(2 - pi/2); 5 standard errors
    n = bg.size
    assert abs(bg.mean() - sigma * np.sqrt(np.pi / 2)) < 5 * sigma * np.sqrt(2 - np.pi / 2) / np.sqrt(n)
    # second moment of a Rician variable is A^2 + 2 sigma^2 (exact): check on the whole image
    m2 = np.mean(z.data**2) - np.mean(img.data**2)
    assert abs(m2 - 2 * sigma**2) < 0.1 * 2 * sigma**2


def test_spin_echo_contrast_and_masks():
    ph = mri.mri_phantom((24, 24, 24))
    t1w, t2w = mri.spin_echo(ph, 500, 15), mri.spin_echo(ph, 4000, 100)
    csf = ph.t2.data == mri.TISSUES["csf"][2]
    wm = ph.t1.data == mri.TISSUES["white_matter"][1]
    assert t1w.data[csf].mean() < t1w.data[wm].mean()  # CSF dark on T1-weighted images
    assert t2w.data[csf].mean() > t2w.data[wm].mean()  # bright on T2-weighted
    m = mri.undersampling_mask((8, 200, 4), "random", 4, seed=1)
    frac = m[0, :, 0].mean()
    assert abs(frac - 0.25) < 5 * np.sqrt(0.25 * 0.75 / 200)  # binomial, 5 sigma
    m = mri.undersampling_mask((8, 64, 4), "regular", 4, center_fraction=0.25)
    assert m[0, 24:40, 0].all() and m[0, :, 0].sum() == 16 + 12
    with pytest.raises(VolkitError, match="pattern"):
        mri.undersampling_mask((8, 8, 8), "spiral")


# ---------------------------------------------------------------- microscopy


def test_psf_blur_second_moments():
    n = 41
    pts, sp, org = grid((n, n, n), ((-4, -4, -4), (4, 4, 4)))
    d = np.zeros((n, n, n))
    d[20, 20, 20] = 1.0
    v = Volume(d, sp, org)
    sig = (0.3, 0.3, 0.9)
    b = microscopy.blur_psf(v, sig).data
    assert abs(b.sum() - 1) < 1e-6  # normalised kernel, support inside the grid
    for a in range(3):
        m2 = np.sum(b * pts[..., a] ** 2)
        # a sampled Gaussian of sigma >= 1.5 voxels has second moment sigma^2 to < 1e-6 relative
        np.testing.assert_allclose(m2, sig[a] ** 2, rtol=1e-3)


def test_confocal_poisson_statistics():
    v = Volume(np.full((24, 24, 24), 0.5), spacing=0.1)
    c = microscopy.confocal(v, sigma=0.0, photons=40.0, background=2.0, seed=4).data
    lam = 0.5 * 40 + 2
    n = c.size
    # Poisson: mean = variance = lambda; standard errors sqrt(lam/n) and lam sqrt(2/n) (+ kurtosis ~ 1/lam)
    assert abs(c.mean() - lam) < 5 * np.sqrt(lam / n)
    assert abs(c.var() - lam) < 5 * lam * np.sqrt((2 + 1 / lam) / n)
    assert np.all(c == np.round(c))
    w = microscopy.confocal(v, sigma=0.0, photons=40.0, background=2.0, seed=4).data
    np.testing.assert_array_equal(c, w)
    sxy, sz = microscopy.confocal_psf_sigma()
    assert 2.5 < sz / sxy < 4.5  # the axial PSF of a confocal microscope is ~3x longer


# ---------------------------------------------------------------- smoke plume


def test_plume_conserves_fluxes_and_follows_mtt_scaling():
    f = simulation.plume_fields(shape=(65, 65, 20), turbulence=0.0, soot_rate=3e-4, heat_release=25e3)
    c, w, t = f["soot"].data, f["velocity"].data, f["temperature"].data
    dA = f["soot"].spacing[0] * f["soot"].spacing[1]
    flux = (c * w).sum(axis=(0, 1)) * dA
    # the Gaussian profiles are truncated by the box (|x| <= 0.6 m, b <= 0.26 m: exp(-5) tails)
    # and integrated with the midpoint rule on a 1.9 cm grid: 1e-3 relative covers both.
    np.testing.assert_allclose(flux, 3e-4, rtol=1e-3)
    buoy = (w * (t - 293.0) / 293.0 * 9.81).sum(axis=(0, 1)) * dA
    f0 = 9.81 * 25e3 / (simulation.RHO_AIR * simulation.CP_AIR * 293.0)
    np.testing.assert_allclose(buoy, f0, rtol=1e-3)
    z = f["soot"].grid_points()[32, 32, :, 2] + 0.5
    dt = t[32, 32, :] - 293.0
    np.testing.assert_allclose(dt * z ** (5 / 3), dt[0] * z[0] ** (5 / 3), rtol=1e-9)  # MTT: dT ~ z^-5/3


def test_smoke_plume_generator_seeded():
    a = acquire.generate("smoke_plume", shape=(12, 12, 16), quantity="temperature", seed=1)
    b = acquire.generate("smoke_plume", shape=(12, 12, 16), quantity="temperature", seed=1)
    c = acquire.generate("smoke_plume", shape=(12, 12, 16), quantity="temperature", seed=2)
    np.testing.assert_array_equal(a.data, b.data)
    assert not np.array_equal(a.data, c.data)
    assert a.data.min() >= 293.0 - 1e-9
    with pytest.raises(VolkitError, match="quantity"):
        simulation.smoke_plume(quantity="pressure")


@pytest.mark.parametrize("name", ["shepp_logan", "ct_scan", "mri_spin_echo", "confocal_beads", "smoke_plume", "perlin_fog"])
def test_new_generators_registered(name):
    v = acquire.generate(name, shape=(8, 8, 8))
    assert isinstance(v, Volume) and v.shape == (8, 8, 8)


def test_ct_scan_generator_is_fbp_of_the_phantom():
    v = acquire.generate("ct_scan", shape=(24, 24, 2), bounds=SLAB, angles=12, units="hu")
    ref = ct.fbp(ct.radon(ct.shepp_logan((24, 24, 2), SLAB, supersample=2), 12))
    np.testing.assert_allclose(v.data, ct.mu_to_hu(ref.data), atol=1e-9)
    a = acquire.generate("ct_scan", shape=(16, 16, 2), bounds=SLAB, angles=8, dose=1e3, seed=3)
    b = acquire.generate("ct_scan", shape=(16, 16, 2), bounds=SLAB, angles=8, dose=1e3, seed=3)
    np.testing.assert_array_equal(a.data, b.data)


def test_every_random_acquisition_needs_a_seed():
    """seed=None would draw from the OS: refused everywhere, so every result is reproducible."""
    from volkit.acquire import ct, microscopy, mri, noise

    sino = ct.radon(ct.shepp_logan(shape=(16, 16, 4)), angles=8)
    calls = [lambda: ct.add_photon_noise(sino, 1e3, seed=None),
             lambda: mri.undersampling_mask((16, 16, 4), pattern="random", seed=None),
             lambda: microscopy.fluorescent_beads(shape=(8, 8, 8), seed=None),
             lambda: noise.perlin(np.zeros((4, 3)), seed=-1),
             lambda: noise.fbm(np.zeros((4, 3)), seed=1.5)]
    for call in calls:
        with pytest.raises(VolkitError, match="seed must be a non-negative integer"):
            call()


def test_missing_wedge_of_a_limited_tilt_series():
    """Fourier slice theorem: projections at angles theta fill the slice's spectrum along e_s = (cos, sin)(theta).
    Tilts within +-60 degrees never measure directions within 30 degrees of the y axis: the reconstruction's
    spectrum there holds only interpolation leakage, while a full half turn recovers it."""
    from volkit.acquire import ct, microscopy

    bounds = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))
    vol = ct.shepp_logan((64, 64, 2), bounds=bounds)
    _, limited = microscopy.electron_tomography(vol, 60, 2)
    _, full = microscopy.electron_tomography(vol, 90, 2)
    k = np.fft.fftfreq(64)
    kx, ky = np.meshgrid(k, k, indexing="ij")
    ang = np.degrees(np.arctan2(ky, kx)) % 180  # direction of each frequency, modulo a half turn
    wedge = (np.abs(ang - 90) < 25) & (np.hypot(kx, ky) > 0.05) & (np.hypot(kx, ky) < 0.3)
    power = lambda v: float(np.sum(np.abs(np.fft.fft2(v.data[:, :, 1])[wedge]) ** 2))
    truth = power(vol)
    assert power(limited) < 0.05 * truth and 0.5 * truth < power(full) < 1.5 * truth
    # the weights of a full half turn are pi / K; a limited range keeps its angular step at the edges
    np.testing.assert_allclose(ct.angle_weights(microscopy.tilt_angles(90, 2)), np.pi / 90)
    np.testing.assert_allclose(ct.angle_weights(microscopy.tilt_angles(60, 2)), np.deg2rad(2))
    with pytest.raises(VolkitError, match="at most 90"):
        microscopy.tilt_angles(120)


def test_radial_mri_nudft_adjoint_and_streaks():
    from volkit.acquire import mri

    slab = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))
    img = mri.spin_echo(mri.mri_phantom((48, 48, 2), bounds=slab), 500, 15)
    # at the Cartesian frequencies k / n the NUDFT is the centred orthonormal FFT of each slice
    k = np.arange(48) - 24
    nu = np.stack(np.meshgrid(k / 48, k / 48, indexing="ij"), -1).reshape(-1, 2)
    fft = np.fft.fftshift(np.fft.fft2(np.fft.ifftshift(img.data, axes=(0, 1)), axes=(0, 1), norm="ortho"), axes=(0, 1))
    np.testing.assert_allclose(mri.nudft(img.data, nu).reshape(fft.shape), fft, atol=1e-12)
    # the adjoint: <E x, y> = <x, E^H y> for random x, y
    rng = np.random.default_rng(0)
    nu_r = mri.radial_trajectory(7, 30, golden=True).reshape(-1, 2)
    x = rng.standard_normal((48, 48, 1)) + 1j * rng.standard_normal((48, 48, 1))
    y = rng.standard_normal((nu_r.shape[0], 1)) + 1j * rng.standard_normal((nu_r.shape[0], 1))
    lhs, rhs = np.vdot(y, mri.nudft(x, nu_r)), np.vdot(mri.nudft_adjoint(y, nu_r, 48, 48), x)
    assert abs(lhs - rhs) <= 1e-12 * abs(lhs)
    # fewer spokes, more streaks; past about pi / 2 N spokes the angular quadrature has converged
    err = {n: float(np.sqrt(np.mean((mri.gridding(mri.radial_kspace(img, n)).data - img.data) ** 2))) for n in (12, 24, 48, 150, 300)}
    assert err[12] > err[24] > err[48] > err[150]
    assert abs(err[150] - err[300]) < 1e-3 * err[150]
    with pytest.raises(VolkitError, match="n_spokes"):
        mri.radial_trajectory(0, 10)


def test_kaiser_bessel_gridding_converges_to_the_exact_adjoint():
    """Kaiser-Bessel gridding approximates the exact adjoint NUDFT with an error that falls exponentially with the
    kernel width (Jackson et al. 1991; Beatty et al. 2005). So each extra cell of width must cut it several times
    (measured: about ten), and a 6-cell kernel at 2x oversampling leaves well under 1e-4."""
    from volkit.acquire import mri

    nu = mri.radial_trajectory(60, 96).reshape(-1, 2)
    rng = np.random.default_rng(0)
    y = rng.standard_normal((nu.shape[0], 2)) + 1j * rng.standard_normal((nu.shape[0], 2))
    exact = mri.nudft_adjoint(y, nu, 48, 40)
    err = [np.linalg.norm(mri.kaiser_bessel_adjoint(y, nu, 48, 40, w) - exact) / np.linalg.norm(exact) for w in (2, 3, 4, 5, 6)]
    assert all(b < a / 4 for a, b in zip(err, err[1:])), err
    assert err[-1] < 1e-4
    slab = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))
    k = mri.radial_kspace(mri.spin_echo(mri.mri_phantom((32, 32, 2), bounds=slab), 500, 15), 50)
    np.testing.assert_allclose(mri.gridding(k, method="kaiser_bessel", width=6).data, mri.gridding(k).data,
                               atol=1e-4 * mri.gridding(k).data.max())
    with pytest.raises(VolkitError, match="gridding method"):
        mri.gridding(k, method="nufft")
