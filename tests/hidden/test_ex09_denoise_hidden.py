"""Exercise 09, hidden tests (never shipped to students): anisotropic spacing, a huge range sigma."""

import numpy as np
import pytest

from volkit import Volume, filters
from volkit.course.feedback import assert_close

EX = "ex09_denoise"


@pytest.mark.points(1)
def test_matches_the_library_on_an_anisotropic_grid(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(41)
    vol = Volume(rng.normal(size=(9, 8, 7)), spacing=(0.5, 1.0, 2.0))
    out = mod.bilateral(vol, sigma_spatial=1.2, sigma_range=0.5)
    ref = filters.bilateral(vol, sigma_spatial=1.2, sigma_range=0.5)
    got = out.data if hasattr(out, "data") else np.asarray(out)
    want = ref.data if hasattr(ref, "data") else np.asarray(ref)
    # the same weighted sums in another order: rounding only
    assert_close(got, want, atol=1e-10, name="bilateral on spacing (0.5, 1, 2)")


def _bilateral_by_definition(f, h, ss, sr):
    """The formula voxel by voxel, clamped borders; offsets from a generous box, kept when |offset| <= 2 sigma."""
    import itertools

    out = np.empty_like(f)
    big = int(2 * ss / min(h)) + 2  # more voxels than 2 sigma spans on any axis; the distance test decides
    span = [range(-big, big + 1)] * 3
    offsets = [o for o in itertools.product(*span) if sum((o[a] * h[a]) ** 2 for a in range(3)) <= (2 * ss) ** 2]
    for p in itertools.product(*(range(k) for k in f.shape)):
        num = den = 0.0
        for o in offsets:
            q = tuple(min(max(p[a] + o[a], 0), f.shape[a] - 1) for a in range(3))
            d2 = sum((o[a] * h[a]) ** 2 for a in range(3))
            w = np.exp(-d2 / (2 * ss * ss) - (f[q] - f[p]) ** 2 / (2 * sr * sr))
            num, den = num + w * f[q], den + w
        out[p] = num / den
    return out


@pytest.mark.points(1)
def test_neighbours_at_exactly_two_sigma_count(load_impl):
    mod = load_impl(EX)
    # spacing 0.5 and sigma 0.5: offsets (+-2, 0, 0), (0, +-2, 0), (0, 0, +-2) lie at exactly 2 sigma = 1 (exact in
    # floating point); |p - q| <= 2 sigma includes them.
    f = np.random.default_rng(42).random((4, 4, 4))
    out = mod.bilateral(Volume(f, spacing=(0.5, 0.5, 0.5)), 0.5, 0.3)
    got = out.data if hasattr(out, "data") else np.asarray(out)
    # the same sums in another order: rounding only
    assert_close(got, _bilateral_by_definition(f, (0.5, 0.5, 0.5), 0.5, 0.3), rtol=1e-12, atol=1e-14,
                 name="bilateral with neighbours at exactly 2 sigma_spatial")


@pytest.mark.points(1)
def test_wide_spatial_sigma_reaches_far_neighbours(load_impl):
    mod = load_impl(EX)
    # sigma 1.5 on spacing 0.5: neighbours up to 2 sigma = 3 = 6 voxels away count (a radius ceil(2 sigma / h) = 6;
    # a smaller one, e.g. from 2 / sigma / h, misses them). A smooth field and a wide range sigma keep them weighty.
    x = np.arange(7.0)
    f = np.sin(x)[:, None, None] + 0.1 * x[None, :5, None] + 0.05 * x[None, None, :3]
    out = mod.bilateral(Volume(f, spacing=(0.5, 0.5, 0.5)), 1.5, 2.0)
    got = out.data if hasattr(out, "data") else np.asarray(out)
    assert_close(got, _bilateral_by_definition(f, (0.5, 0.5, 0.5), 1.5, 2.0), rtol=1e-12, atol=1e-14,
                 name="bilateral with sigma_spatial 1.5 on spacing 0.5")
