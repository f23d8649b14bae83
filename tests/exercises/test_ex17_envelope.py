"""Exercise 17: envelope detection (public tests).

Expected values: closed forms (the envelope of a constant-amplitude cosine is its
amplitude; of a Gaussian-windowed cosine, the window) and scipy.signal.hilbert
on a simulated echo volume.
"""

import numpy as np
import pytest

from volkit.acquire import ultrasound as U
from volkit.course.feedback import assert_close

EX = "ex17_envelope"


@pytest.mark.points(2)
def test_cosine_with_whole_periods_has_a_flat_envelope(load_impl):
    mod = load_impl(EX)
    for n in (64, 65):  # even and odd lengths
        t = np.arange(n)
        x = 2.5 * np.cos(2 * np.pi * 5 * t / n + 0.3)  # 5 whole periods: one FFT bin, exactly
        assert_close(mod.envelope(x), np.full(n, 2.5), atol=1e-12, name=f"envelope of 2.5 cos(...) with n = {n}")


@pytest.mark.points(2)
def test_gabor_pulse_envelope_is_its_window(load_impl):
    mod = load_impl(EX)
    z = (np.arange(801) - 400) * 0.01
    lam = 0.5
    window = np.exp(-0.5 * (z / lam) ** 2)
    # two cycles (s = lambda): the window's spectrum below 0 Hz is exp(-(2 pi)^2 / 2) = 3e-9 of its peak
    x = np.stack([np.cos(2 * np.pi * z / lam) * window, np.sin(2 * np.pi * z / lam) * window])
    assert_close(mod.envelope(x), np.stack([window, window]), atol=1e-6,
                 name="envelope of Gaussian-windowed cosines and sines along the last axis")


@pytest.mark.points(2)
def test_a_simulated_rf_volume_matches_scipy(load_impl):
    mod = load_impl(EX)
    ph = U.cyst_phantom((48, 12, 192))
    rf = U.rf_signal(U.scatterers(ph, seed=5)).data
    env = np.asarray(mod.envelope(rf))
    assert env.shape == rf.shape and np.all(env >= 0)
    ref = U.envelope(U.rf_signal(U.scatterers(ph, seed=5))).data
    assert_close(env, ref, rtol=1e-9, atol=1e-12, name="envelope of a simulated RF volume (scipy.signal.hilbert)")
