"""Exercise 07: the ramp filter (public tests).

Expected values come from the closed-form kernel of Kak & Slaney (the
response to a single impulse), its zero sum, the reconstruction of a
Gaussian cylinder whose projections are known in closed form, and volkit's
reference :func:`volkit.acquire.ct.ramp_filter` for the apodised windows.
"""

import numpy as np
import pytest

from volkit import Volume
from volkit.acquire import ct
from volkit.acquire.procedural import grid
from volkit.course.feedback import assert_close, assert_close_to_one_of

EX = "ex07_ramp_filter"


def kernel(n, tau):
    """tau * h(n tau): the ramp filter's response to a unit impulse."""
    n = np.asarray(n)
    out = np.where(n % 2 == 1, -1.0 / (np.pi * np.maximum(np.abs(n), 1) * tau) ** 2, 0.0)
    out = np.where(n == 0, 1.0 / (4 * tau * tau), out)
    return tau * out


@pytest.mark.points(2)
def test_impulse_response_is_the_kak_slaney_kernel(load_impl):
    mod = load_impl(EX)
    tau, n_det = 0.5, 41
    p = np.zeros((3, n_det, 2))
    p[0, 20, 0] = 1.0  # an impulse in the middle of angle 0, slice 0
    p[2, 5, 1] = 2.0
    q = mod.ramp_filter(p, tau, "ramp")
    k = np.arange(n_det)
    expected = np.zeros_like(p)
    expected[0, :, 0] = kernel(k - 20, tau)
    expected[2, :, 1] = 2 * kernel(k - 5, tau)
    # A linear (not circular) convolution with the exact kernel: only FFT rounding (~1e-15 of 1/(4 tau)).
    assert_close(np.asarray(q), expected, atol=1e-12, name="ramp_filter(impulse)", inputs=None)


@pytest.mark.points(1)
def test_filter_removes_the_mean(load_impl):
    mod = load_impl(EX)
    # sum_n h(n) = 1/(4 tau^2) - 2 sum_{odd n} 1/(pi n tau)^2 = 0 (since sum 1/n^2 over odd n = pi^2/8):
    # the ramp has no DC. A long constant row therefore filters to ~0 in its middle; the truncated
    # tails beyond +-m bins contribute at most 2 sum_{n > m} 1/(pi^2 n^2) ~ 2/(pi^2 m) per unit value.
    n_det, m = 401, 150  # the middle 101 bins lie at least m = 150 bins from either end
    q = np.asarray(mod.ramp_filter(np.ones((1, n_det)), 1.0, "ramp"))[0]
    mid = q[n_det // 2 - 50:n_det // 2 + 51]
    assert np.abs(mid).max() < 2 / (np.pi**2 * m), mid


@pytest.mark.points(2)
def test_reconstructs_a_gaussian_cylinder(load_impl):
    mod = load_impl(EX)
    n, sigma = 47, 0.15
    pts, sp, org = grid((n, n, 2), ((-1, -1, -1), (1, 1, 1)))
    f = np.exp(-(pts[..., 0] ** 2 + (pts[..., 1] - 0.2) ** 2) / (2 * sigma**2))
    sino = ct.radon(Volume(f, sp, org), 90)
    rec = ct.fbp(sino, "ramp", ramp=mod.ramp_filter)
    ref = ct.fbp(sino, "ramp")
    # Against the reference filter: the same discrete algorithm, rounding only.
    assert_close(rec.data, ref.data, atol=1e-9, name="fbp(sinogram, ramp=ramp_filter)")
    # Against the truth: FBP of a smooth object sampled at 2.3 bins per sigma and 90 angles is within
    # a few percent of the peak (interpolation ~ h^2/(8 sigma^2) = 1 %, filtering and angular sampling);
    # 5 % of the peak 1 catches any wrong scale (tau factors) or sign.
    assert_close(rec.data, f, atol=0.05, name="fbp(Gaussian cylinder)")


def allowed_results(p, tau, window):
    """The windowed filter for each padded length the exercise allows (>= 2 n), keyed by that length.

    A window multiplies the response at the padded length's frequencies, so the result depends on the
    length chosen; every length from 2 n to 8 n and every power of two up to 2^14 is accepted.
    """
    n = p.shape[1]
    sizes = sorted(set(range(2 * n, 8 * n + 1)) | {2**k for k in range(6, 15) if 2**k >= 2 * n})
    return {s: ct.ramp_filter(p, tau, window, size=s) for s in sizes}


@pytest.mark.points(1)
@pytest.mark.parametrize("window", ["shepp_logan", "hann", "hamming", "cosine"])
def test_windows_match_the_reference(load_impl, window):
    mod = load_impl(EX)
    p = np.random.default_rng(7).random((4, 33, 3))
    # the same response times the same window, for the padded length you chose (rounding only)
    assert_close_to_one_of(np.asarray(mod.ramp_filter(p, 0.7, window)), allowed_results(p, 0.7, window), atol=1e-12,
                           name=f"ramp_filter(p, 0.7, {window!r})", what="padded length")
