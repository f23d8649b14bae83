"""Exercise 09: the bilateral filter (public tests).

Expected values come from an independent voxel-by-voxel implementation of
the formula, from invariances (a constant volume is unchanged), and from the
statistics of noise removed on both sides of a step edge that must survive.
"""

import itertools

import numpy as np
import pytest

from volkit import Volume
from volkit.course.feedback import assert_close

EX = "ex09_denoise"


def bruteforce(f, h, ss, sr):
    """The bilateral formula evaluated one voxel at a time (clamped borders)."""
    out = np.empty_like(f)
    r = [int(np.ceil(2 * ss / hi)) for hi in h]
    for p in itertools.product(*(range(k) for k in f.shape)):
        num = den = 0.0
        for o in itertools.product(*(range(-ri, ri + 1) for ri in r)):
            d2 = sum((o[a] * h[a]) ** 2 for a in range(3))
            if d2 > (2 * ss) ** 2:
                continue
            q = tuple(min(max(p[a] + o[a], 0), f.shape[a] - 1) for a in range(3))
            w = np.exp(-d2 / (2 * ss * ss) - (f[q] - f[p]) ** 2 / (2 * sr * sr))
            num, den = num + w * f[q], den + w
        out[p] = num / den
    return out


@pytest.mark.points(3)
def test_matches_the_formula(load_impl):
    mod = load_impl(EX)
    f = np.random.default_rng(0).random((5, 4, 6))
    h = (0.5, 0.5, 0.25)  # anisotropic spacing: the radius differs per axis
    vol = Volume(f, spacing=h)
    out = mod.bilateral(vol, 0.6, 0.2)
    assert isinstance(out, Volume), "bilateral must return a volkit.Volume (volume.with_data(...))"
    np.testing.assert_allclose(out.spacing, h)
    # the same sums in another order: rounding only
    assert_close(out.data, bruteforce(f, h, 0.6, 0.2), rtol=1e-12, atol=1e-14, name="bilateral(volume, 0.6, 0.2)")


@pytest.mark.points(1)
def test_constant_volume_is_unchanged(load_impl):
    mod = load_impl(EX)
    vol = Volume(np.full((6, 5, 4), 2.5), spacing=0.3)
    # every weight multiplies the same value: the normalised mean is that value to rounding
    assert_close(mod.bilateral(vol, 0.5, 0.1).data, vol.data, rtol=1e-14, name="bilateral(constant)")


@pytest.mark.points(2)
def test_denoises_but_keeps_the_edge(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(1)
    clean = np.zeros((20, 20, 20))
    clean[10:] = 1.0
    noisy = clean + rng.normal(0, 0.1, clean.shape)
    out = mod.bilateral(Volume(noisy), 1.5, 0.25).data
    # Inside the flat halves the filter averages ~30 neighbours with weights > 0.3 each: the noise
    # standard deviation 0.1 must drop below 0.05. Across the step (10 sigma_range) the range weight
    # is exp(-8) ~ 3e-4, so the edge keeps > 0.9 of its height of 1.
    assert out[2:8].std() < 0.05 and out[12:18].std() < 0.05
    step = out[10].mean() - out[9].mean()
    assert step > 0.9, f"the edge between x = 9 and x = 10 dropped to {step:.3f} (from 1)"
