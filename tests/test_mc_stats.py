"""The heavy-tail-safe agreement test of tests/mc_stats.py, checked on an estimator whose answer is known.

Synthetic "renders": each pixel's value is the mean of ``spp`` draws of a lognormal variable with log-sd
1.5 (skewness 33, kurtosis ~10^4: a few rare paths carry much of the mean, as next-event estimation near
a light does), mean ``exp(1.5^2 / 2)``. The tests count how often a correct estimate is rejected over many
independent replicates (the test's size, which must be alpha) and how often a biased one is (its power).
"""

import sys
from pathlib import Path

import numpy as np
from scipy import stats

sys.path.insert(0, str(Path(__file__).parent))
from mc_stats import pooled_pvalue  # noqa: E402
from test_montecarlo import ALPHA  # noqa: E402

LOG_SD = 1.5
MEAN = np.exp(LOG_SD**2 / 2)


def _paths(rng, reps, n, spp, pixels=(4, 4, 1)):
    """``reps`` replicates of n independent renders: every path's value, (reps, n, *pixels, spp)."""
    return rng.lognormal(0.0, LOG_SD, size=(reps, n) + pixels + (spp,))


def test_the_pooled_test_has_its_nominal_size_where_the_per_pixel_chi_square_fails():
    # 400 replicates of 8 renders x 64 paths x 16 pixels. At alpha = 0.05 the count of false failures of a
    # test of the right size is Binomial(400, 0.05): sd 0.011 in the rate, so |rate - 0.05| < 0.035 fails a
    # correct test with probability 1.4e-3. The per-pixel chi-square on each pixel's sample standard error
    # (all 512 paths of the pixel), the test this replaces, fails far more often on the same paths (> 0.3).
    rng = np.random.default_rng(0)
    reps, alpha = 400, 0.05
    x = _paths(rng, reps, 8, 64)
    means = x.mean(axis=-1)
    pooled = np.array([pooled_pvalue(means[r], np.full((4, 4, 1), MEAN)) for r in range(reps)])
    per_pixel = np.moveaxis(x, 1, -2).reshape(reps, 16, -1)  # each pixel's 512 paths
    z = (per_pixel.mean(-1) - MEAN) / (per_pixel.std(-1, ddof=1) / np.sqrt(per_pixel.shape[-1]))
    chi2 = stats.chi2.sf(np.sum(z * z, axis=1), df=16)
    assert abs(np.mean(pooled < alpha) - alpha) < 0.035, np.mean(pooled < alpha)
    assert np.mean(chi2 < alpha) > 0.3, np.mean(chi2 < alpha)


def test_the_pooled_test_finds_a_bias():
    # Power: one tile pools 4 pixels x 64 paths; a lognormal(1.5) path has relative sd 2.9, so a tile mean has
    # relative sd 2.9 / 16 = 0.18 per render, 0.064 over 8 renders. A 60 % bias is ~9 of those (t = 9 with 7
    # degrees of freedom: p = 4e-5 per tile), but the skewed tile means make the seeds' sample sd itself noisy
    # (sometimes one render holds a huge path), so not every replicate reaches ALPHA: most must.
    rng = np.random.default_rng(1)
    means = _paths(rng, 100, 8, 64).mean(axis=-1)
    p = np.array([pooled_pvalue(1.6 * means[r], np.full((4, 4, 1), MEAN)) for r in range(100)])
    assert np.mean(p < ALPHA) > 0.6


def test_the_pooled_test_compares_two_estimators_and_exact_pixels():
    rng = np.random.default_rng(2)
    a, b = _paths(rng, 1, 8, 256)[0].mean(-1), _paths(rng, 1, 6, 256)[0].mean(-1)
    assert pooled_pvalue(a, b) > ALPHA  # two correct estimators (Welch's test over their seeds)
    assert pooled_pvalue(a, 2.0 * b) < ALPHA
    const = np.full((5, 4, 4, 3), 0.25)  # noiseless tiles (a backdrop): exact agreement or failure
    assert pooled_pvalue(const, np.full((4, 4, 3), 0.25)) == 1.0
    assert pooled_pvalue(const, np.full((4, 4, 3), 0.26)) == 0.0
