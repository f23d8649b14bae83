"""Filters: noise reduction, window/level, normalisation, non-finite cleaning, resampling, cropping."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from volkit import Volume, VolkitError, filters
from volkit.acquire import procedural


def test_clean_nonfinite_counts_and_methods():
    a = np.arange(27.0).reshape(3, 3, 3)
    a[0, 0, 0], a[1, 1, 1], a[2, 2, 2], a[2, 2, 1] = np.nan, np.inf, -np.inf, np.nan
    out, rep = filters.clean_nonfinite(a, "zero")
    assert rep.changed == 4 and rep.details["nan"] == 2 and rep.details["+inf"] == 1 and rep.details["-inf"] == 1
    assert np.isfinite(out).all() and out[1, 1, 1] == 0 and out[0, 1, 0] == a[0, 1, 0]
    out, _ = filters.clean_nonfinite(a, "nearest")
    assert out[0, 0, 0] in (a[1, 0, 0], a[0, 1, 0], a[0, 0, 1])  # a face neighbour, distance 1
    out, _ = filters.clean_nonfinite(a, "clip")
    finite = a[np.isfinite(a)]
    assert out[1, 1, 1] == finite.max() and out[2, 2, 2] == finite.min()
    out, _ = filters.clean_nonfinite(a, "mean")
    assert out[0, 0, 0] == pytest.approx(finite.mean())
    with pytest.raises(VolkitError, match="nothing to use"):
        filters.clean_nonfinite(np.full((2, 2, 2), np.nan), "mean")
    with pytest.raises(VolkitError, match="method"):
        filters.clean_nonfinite(a, "interpolate")
    assert "4 of 27" in str(rep)


def test_gaussian_reduces_white_noise_as_predicted():
    rng = np.random.default_rng(0)
    v = Volume(rng.normal(size=(48, 48, 48)), spacing=0.5)
    s = 1.0  # world units = 2 voxels
    out, rep = filters.gaussian(v, s, return_report=True)
    # A normalised Gaussian kernel of sigma_v voxels passes sum(k^2) = (2 sqrt(pi) sigma_v)^-3 of the
    # variance of white noise (continuous approximation, < 1 % off for sigma_v >= 1.5). The variance
    # estimate from 48^3 samples correlated over ~ (2 sqrt(pi) 2)^3 = 350 voxels has ~ 1/sqrt(316) ~
    # 6 % relative error; away from the border (mode "nearest" correlates the edge): accept 20 %.
    inner = out.data[8:-8, 8:-8, 8:-8]
    expected = (2 * np.sqrt(np.pi) * 2.0) ** -3
    assert inner.var() == pytest.approx(expected, rel=0.2)
    assert rep.details["sigma_voxels"] == (2.0, 2.0, 2.0)
    c = Volume(np.full((6, 6, 6), 3.0))
    np.testing.assert_allclose(filters.gaussian(c, 2.0).data, 3.0)


def test_gaussian_sigma_is_in_world_units():
    n = 33
    d = np.zeros((n, n, n))
    d[16, 16, 16] = 1.0
    sp = np.array([0.1, 0.2, 0.4])
    out = filters.gaussian(Volume(d, spacing=sp), 0.3).data
    x = (np.arange(n) - 16)[:, None] * sp[None, :]
    # the impulse response has second moment sigma^2 = 0.09 along every axis whatever the spacing
    # (sampled Gaussians: aliasing error ~ exp(-2 pi^2 sigma_v^2) < 2e-5 for sigma_v = 0.75 voxel on z;
    # truncation at 4 sigma removes ~ 1e-3 of the second moment; the support 4 sigma fits in the box)
    for a in range(3):
        m = out.sum(axis=tuple(b for b in range(3) if b != a))
        assert np.sum(m * x[:, a] ** 2) / m.sum() == pytest.approx(0.09, rel=2e-3)


def test_median_removes_impulses_and_keeps_edges():
    d = np.zeros((16, 16, 16))
    d[8:] = 1.0  # a step edge
    noisy = d.copy()
    idx = np.random.default_rng(1).integers(1, 15, size=(20, 3))
    noisy[tuple(idx.T)] = 5.0  # isolated outliers (at most a few touch: the median of 27 ignores < 14)
    out, rep = filters.median(Volume(noisy), 3, return_report=True)
    np.testing.assert_array_equal(out.data, d)
    assert rep.changed == np.count_nonzero(noisy != d)


def _bilateral_bruteforce(f, h, ss, sr):
    """Independent loop-per-voxel bilateral filter (clamped borders) for a tiny volume."""
    n = f.shape
    out = np.empty_like(f)
    r = int(np.ceil(2 * ss / h))
    for p in itertools.product(*(range(k) for k in n)):
        num = den = 0.0
        for o in itertools.product(range(-r, r + 1), repeat=3):
            d2 = h * h * sum(c * c for c in o)
            if d2 > (2 * ss) ** 2:
                continue
            q = tuple(min(max(p[a] + o[a], 0), n[a] - 1) for a in range(3))
            w = np.exp(-d2 / (2 * ss * ss) - (f[q] - f[p]) ** 2 / (2 * sr * sr))
            num, den = num + w * f[q], den + w
        out[p] = num / den
    return out


def test_bilateral_matches_bruteforce():
    f = np.random.default_rng(2).random((5, 6, 4))
    ref = _bilateral_bruteforce(f, 0.5, 0.6, 0.3)
    np.testing.assert_allclose(filters.bilateral(Volume(f, spacing=0.5), 0.6, 0.3).data, ref, rtol=1e-12)


def test_bilateral_preserves_edges_better_than_gaussian():
    rng = np.random.default_rng(3)
    d = np.zeros((24, 24, 24))
    d[12:] = 1.0
    v = Volume(d + rng.normal(0, 0.1, d.shape))
    b = filters.bilateral(v, 1.5, 0.25).data
    g = filters.gaussian(v, 1.5).data
    # noise: both average ~ 30 neighbours in flat regions; the bilateral keeps the step from 0 to 1
    # between the slabs x = 11 and x = 12 (the Gaussian spreads it over ~ 3 voxels, contrast ~ 0.5)
    flat = b[2:8]
    assert flat.std() < 0.5 * 0.1
    step_b = b[12].mean() - b[11].mean()
    step_g = g[12].mean() - g[11].mean()
    assert step_b > 0.9 and step_g < 0.6


def test_denoisers_lower_the_tissue_error_of_the_quick_lesson_ct():
    """Lesson 2's noise-reduction table in quick mode (64x64 Shepp-Logan, 90 angles, 2e4 photons; its two
    middle slices): each denoiser lowers the error against the clean phantom in the soft tissue. Over the
    whole head the Gaussian and the median raise it: the skull, one to three voxels thick at +1000 HU, is
    spread out by any blurring filter and its band dominates the head's RMSE, which is why the lesson once
    ranked them below the noisy scan (208 and 160 against 121 HU). The bilateral keeps that band as it was.
    Every comparison is between errors that differ by ten HU or more; over seeds 0..5 each RMSE moves by
    under 1 HU, so the seed chosen does not decide any of them."""
    import warnings

    from scipy.ndimage import binary_dilation

    from volkit.acquire import ct

    mu = ct.shepp_logan((64, 64, 2), bounds=((-10, -10, -0.5), (10, 10, 0.5)), supersample=2)
    truth = ct.mu_to_hu(mu.data)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        rec = ct.fbp(ct.add_photon_noise(ct.radon(mu, 90), 2e4, seed=0))
    scan = rec.with_data(ct.mu_to_hu(rec.data))
    h = scan.spacing[0]
    head = mu.data > 0
    skull = binary_dilation(truth > 300, np.ones((3, 3, 1))) & head
    tissue = head & ~skull
    rmse = {name: {region: np.sqrt(np.mean((v.data - truth)[mask] ** 2))
                   for region, mask in (("tissue", tissue), ("skull", skull), ("head", head))}
            for name, v in (("noisy", scan), ("gaussian", filters.gaussian(scan, h)),
                            ("median", filters.median(scan, 3)), ("bilateral", filters.bilateral(scan, 1.5 * h, 80.0)))}
    for name in ("gaussian", "median", "bilateral"):
        assert rmse[name]["tissue"] < rmse["noisy"]["tissue"], (name, rmse)
    for name in ("gaussian", "median"):  # the cause: blurred skull, dominating the head
        assert rmse[name]["skull"] > rmse["noisy"]["skull"] and rmse[name]["head"] > rmse["noisy"]["head"], (name, rmse)
    assert rmse["bilateral"]["skull"] < min(rmse["gaussian"]["skull"], rmse["median"]["skull"]), rmse


def test_window_level_closed_form_and_report():
    hu = Volume(np.linspace(-1000, 1000, 101).reshape(101, 1, 1).repeat(2, 1).repeat(2, 2))
    out, rep = filters.window_level(hu, preset="brain", return_report=True)  # W80 L40: 0..80 HU
    x = np.linspace(-1000, 1000, 101)
    np.testing.assert_allclose(out.data[:, 0, 0], np.clip(x / 80, 0, 1))
    assert rep.details["below"] == 4 * 50 and rep.details["above"] == 4 * 46
    with pytest.raises(VolkitError, match="valid presets"):
        filters.window_level(hu, preset="heart")
    with pytest.raises(VolkitError, match="window"):
        filters.window_level(hu)


def test_normalize_methods():
    v = Volume(np.random.default_rng(4).normal(5, 2, (10, 10, 10)))
    m = filters.normalize(v).data
    assert m.min() == 0 and m.max() == 1
    z = filters.normalize(v, "zscore").data
    assert abs(z.mean()) < 1e-12 and abs(z.std() - 1) < 1e-12
    p, rep = filters.normalize(v, "percentile", (5, 95), return_report=True)
    # 5 % below and 5 % above the percentiles are clipped (np.percentile interpolates: +-1 sample each)
    assert abs(rep.changed - 100) <= 2


def test_resample_trilinear_exact_on_linear_and_isotropic_grid():
    v = procedural.linear_ramp((9, 5, 3), gradient=(0.3, -1.2, 2.0), offset=0.5)  # spacing 0.25, 0.5, 1
    r, rep = filters.resample(v, "isotropic", return_report=True)
    np.testing.assert_allclose(r.spacing, 0.25)
    assert r.shape == (9, 9, 9)
    np.testing.assert_allclose(r.data, procedural.linear_ramp.field(r.grid_points(), (0.3, -1.2, 2.0), 0.5), atol=1e-12)
    assert rep.details["old_shape"] == (9, 5, 3)
    s = filters.resample(v, 0.3)
    assert s.shape == (7, 7, 7)  # floor(2 / 0.3) + 1 nodes stay inside [-1, 1]
    np.testing.assert_allclose(s.origin, v.origin)


def test_resample_with_catmull_rom_exact_on_quadratic():
    pts, sp, org = procedural.grid((8, 8, 8))
    q = lambda p: p[..., 0] ** 2 - 0.5 * p[..., 1] * p[..., 2] + p[..., 2]  # noqa: E731
    v = Volume(q(pts), sp, org)
    r = filters.resample(v, shape=(13, 11, 12), reconstruct="catmull_rom")
    g = r.grid_points()
    inner = np.all(np.abs(g) <= 1 - 2 * sp[0] + 1e-12, axis=-1)  # clamp-to-edge lowers the order in the outer cell
    np.testing.assert_allclose(r.data[inner], q(g)[inner], atol=1e-12)
    with pytest.raises(VolkitError, match="filter"):
        filters.resample(v, reconstruct="sinc")


def test_crop_sub_grid():
    v = procedural.linear_ramp((11, 11, 11))  # nodes at -1, -0.8, ..., 1
    c, rep = filters.crop(v, lower=(-0.5, None, 0.0), upper=(0.5, 0.0, None), return_report=True)
    assert c.shape == (5, 6, 6)
    np.testing.assert_allclose(c.origin, [-0.4, -1.0, 0.0])
    np.testing.assert_allclose(c.data, v.data[3:8, 0:6, 5:11])
    assert rep.changed == 11**3 - 5 * 6 * 6
    with pytest.raises(VolkitError, match="at least 2"):
        filters.crop(v, lower=(0.05, -1, -1), upper=(0.1, 1, 1))


def test_filters_reject_arrays():
    with pytest.raises(VolkitError, match="volkit.Volume"):
        filters.gaussian(np.zeros((4, 4, 4)))
