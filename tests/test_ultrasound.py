"""Ultrasound B-mode (slide 9): the pulse-echo envelope of one scatterer against its closed form, fully
developed speckle against the Rayleigh law (a t-test over seeds), and an anechoic cyst."""

import numpy as np
import pytest
from scipy import stats
from scipy.ndimage import binary_erosion

import volkit
from volkit import Volume, VolkitError
from volkit.acquire import ultrasound as U


def test_one_scatterer_echoes_the_pulse_envelope():
    """A lone scatterer's RF line is cos(2 pi z / lambda) exp(-z^2 / 2 s^2); its analytic-signal magnitude is the
    Gaussian window up to the part of the spectrum below 0 Hz, a relative exp(-(2 pi s / lambda)^2 / 2) = 3e-9 for
    two cycles (s = lambda). The FFT-based Hilbert transform adds no error while the echo stays far from the ends."""
    ph = Volume(np.zeros((9, 9, 601)), (0.3, 0.3, 0.02), (0, 0, 0))
    amp = np.zeros(ph.shape)
    amp[4, 4, 300] = 1.0
    rf = U.rf_signal(Volume(amp, ph.spacing, ph.origin), frequency=3.0, cycles=2.0, beam_width=0.6)
    env = U.envelope(rf).data[4, 4]
    lam = 1.54 / 3.0
    z = (np.arange(601) - 300) * 0.02  # +-6 mm: the echo (cut at 6 s = 3.1 mm) stays far from the ends
    window = np.exp(-0.5 * (z / lam) ** 2)
    line = rf.data[4, 4] / rf.data[4, 4, 300]
    np.testing.assert_allclose(line, np.cos(2 * np.pi * z / lam) * window, atol=2e-8)  # the PSF is cut at 6 s
    np.testing.assert_allclose(env / env[300], window, atol=1e-6)


def test_speckle_is_rayleigh_whatever_the_brightness():
    """mean / std of the envelope in uniform tissue is sqrt(pi / (4 - pi)) = 1.913 (Rayleigh), for a brightness of
    1 and of 3 alike. Seeds are independent replicates, so a t-test of the per-seed ratios against 1.913 applies."""
    ph = U.cyst_phantom()
    core = binary_erosion(ph.data == 1, iterations=8)
    for gain in (1.0, 3.0):
        ratios = []
        for seed in range(8):
            env = U.envelope(U.rf_signal(U.scatterers(Volume(ph.data * gain, ph.spacing, ph.origin), seed))).data[core]
            ratios.append(env.mean() / env.std())
        p = stats.ttest_1samp(ratios, U.SPECKLE_SNR).pvalue
        assert p > 1e-3, (gain, np.mean(ratios), np.std(ratios), p)


def test_cyst_is_dark_and_bmode_is_bounded():
    """The anechoic cyst's centre only sees the beam's tails: within 0.3 radii of its axis the tissue is at least
    0.7 r = 2.5 mm = 3.2 lateral beam widths (and 4.9 axial pulse widths) away, where the Gaussian beam amplitude
    has fallen to exp(-3.2^2 / 2) = 6e-3; summed over the scatterers beyond the edge it stays below 2% of the
    tissue's mean envelope."""
    ph = U.cyst_phantom()
    env = U.envelope(U.rf_signal(U.scatterers(ph, 1))).data
    pts = volkit.acquire.procedural.grid(ph.shape, U.US_BOUNDS)[0]
    lo, hi = (np.asarray(b, float) for b in U.US_BOUNDS)
    centre, r = 0.5 * (lo + hi) + [-0.2 * (hi - lo)[0], 0, 0], 0.12 * (hi - lo)[0]
    axis = np.hypot(pts[..., 0] - centre[0], pts[..., 2] - centre[2]) <= 0.3 * r
    tissue = binary_erosion(ph.data == 1, iterations=8)
    assert np.all(ph.data[axis] == 0)
    assert env[axis].mean() < 0.02 * env[tissue].mean(), env[axis].mean() / env[tissue].mean()
    b = volkit.acquire.generate("bmode", seed=2)
    assert b.data.min() >= 0 and b.data.max() == 1.0 and np.isfinite(b.data).all()


def test_bad_ultrasound_input_is_refused():
    ph = U.cyst_phantom((16, 8, 32), ((-5, -5, 0), (5, 5, 20)))
    with pytest.raises(VolkitError, match="does not resolve"):
        U.rf_signal(U.scatterers(ph, 0), frequency=3.0)
    with pytest.raises(VolkitError, match=">= 0"):
        U.scatterers(Volume(-np.ones((4, 4, 4))))
    with pytest.raises(VolkitError, match="seed"):
        U.scatterers(ph, seed=None)
    with pytest.raises(VolkitError, match="nothing echoes"):
        U.log_compress(Volume(np.zeros((4, 4, 4))))


def test_ultrasound_stages_name_the_volume_they_need():
    for stage in (U.scatterers, U.rf_signal, U.envelope, U.log_compress):
        with pytest.raises(VolkitError, match="scalar volkit.Volume"):
            stage(np.ones((4, 4, 4)))
