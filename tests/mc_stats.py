"""One statistical test for Monte Carlo images that holds for heavy-tailed estimators.

Why not per pixel. A per-pixel z-score ``(mean - reference) / stderr`` with the
sample standard error of that pixel's paths, summed into a chi-square, assumes the
pixel mean is normal and its standard error accurate. For heavy-tailed estimators
(a peaked phase function, g = 0.95; a point light inside the medium, whose
next-event weight ``1 / r^2`` has infinite variance) neither holds at a few
thousand paths: the sample variance is mostly small and occasionally huge, and it
is correlated with the mean (right skew: a pixel without its rare large path is
both low and falsely precise), so z has a negative mean and rms above 1 and the
chi-square fails a correct renderer far more often than alpha. Batch means per
pixel (a t-statistic over a few batches of one pixel) have the same flaw at the
batch size of a pixel.

What instead. Independent renders, one per seed, each pooled over many pixels: the
mean over a region of the image of (render - reference) averages ``pixels x spp``
paths, so across seeds it is close to normal (the central limit theorem over paths
for finite variance; for the 1/r^2 tail, index 3/2, the pooled mean's skew still
shrinks with the number of paths pooled), and the renders are independent by
construction. A one-sample t-test over the seeds (Student, n - 1 degrees of
freedom; Welch's two-sample test when the reference is itself a set of seeded
renders) per tile of the image (channels summed), Sidak-combined over the tiles
(exact for independent tiles), reaches its nominal size as the pooled means approach
normality, trusting no per-pixel standard error. The tiles (``blocks x blocks``)
keep power against a bias in part of the image only. Measured on the heavy-tailed
case its size is alpha within the noise of 800 replicates (below).

Limits. No test of a mean holds its size for every distribution with a finite mean at a fixed
sample count (Bahadur & Savage, Ann. Math. Statist. 27, 1956): with a tail heavy enough, the seeds
rarely see the paths that carry the mean. So the size is measured on the heavy-tailed case itself
(benchmarks/mc_test_size.py: tests/test_montecarlo.py's ``_peaked_scene``, g = 0.95 and a point light
inside the medium, 6 x 6 pixels, one bounce, 8 seeds x 128 spp against the marcher; 800 replicates,
the runs ``--reps 300 --first 1000`` and ``--reps 500 --first 500000`` together):

=========================  =========  ==========  ==========  ===========
fraction rejected          alpha 0.1  alpha 0.05  alpha 0.01  alpha 0.001
=========================  =========  ==========  ==========  ===========
pooled (this module)       0.088      0.039       0.010       0.001
per-pixel chi-square       0.239      0.180       0.086       0.033
per-pixel batch means      0.231      0.168       0.090       0.033
=========================  =========  ==========  ==========  ===========

(binomial sd of a rate at 0.05 over 800 replicates: 0.008; the pooled p-values are uniform, KS
p = 0.51 and 0.74 in the two runs, the others not, KS p < 1e-5). tests/test_mc_stats.py checks the size on a synthetic
skewed estimator in every run.
"""

import numpy as np
from scipy import stats

__all__ = ["pooled_pvalue", "region_means"]


def region_means(images, blocks=2):
    """Per-render means over ``blocks x blocks`` tiles of the image, summed over channels: (n, blocks * blocks)."""
    x = np.asarray(images, dtype=np.float64)
    n, h, w = x.shape[:3]
    x = x.reshape(n, h, w, -1).sum(axis=-1)
    rows = np.array_split(np.arange(h), blocks)
    cols = np.array_split(np.arange(w), blocks)
    return np.stack([x[:, r][:, :, c].mean(axis=(1, 2)) for r in rows for c in cols], axis=1)


def pooled_pvalue(images, reference, blocks=2):
    """p-value of "the renders' expectation is ``reference``", valid for heavy-tailed estimators.

    Parameters
    ----------
    images : (n, H, W, C) array
        ``n >= 3`` independent renders (different seeds) of one scene.
    reference : (H, W, C) array or (m, H, W, C) array
        The expected image (a closed form or a converged reference), or ``m >= 3``
        independent renders of another estimator (then Welch's two-sample test).
    blocks : int
        The image is tiled ``blocks x blocks``; one test per tile, on the tile's mean
        summed over channels.

    Returns
    -------
    float
        The tiles' p-values combined by Sidak's rule ``1 - (1 - min p)^k``, exact for
        independent tests (the tiles hold different pixels, whose paths are independent).
        A tile whose difference is exactly constant across seeds (the backdrop seen
        directly) gives 0 if that constant is not 0 and is otherwise left out.
    """
    a = region_means(images, blocks)
    ref = np.asarray(reference, dtype=np.float64)
    two = ref.ndim == np.asarray(images).ndim
    b = region_means(ref, blocks) if two else region_means(ref[None], blocks)[0]
    if len(a) < 3 or (two and len(b) < 3):
        raise ValueError("pooled_pvalue needs at least 3 independent renders per estimator")
    if two:
        spread = np.ptp(a, axis=0) + np.ptp(b, axis=0)
        diff = a.mean(axis=0) - b.mean(axis=0)
    else:
        spread, diff = np.ptp(a, axis=0), a.mean(axis=0) - b
    scale = np.maximum(np.maximum(np.abs(a).max(axis=0), np.abs(b).max(axis=0) if two else np.abs(b)), 1e-300)
    exact = spread <= 1e-12 * scale  # no noise at all (the backdrop seen directly): exact agreement required
    if np.any(np.abs(diff[exact]) > 1e-9 * scale[exact]):
        return 0.0
    if exact.all():
        return 1.0
    a = a[:, ~exact]
    if two:
        p = stats.ttest_ind(a, b[:, ~exact], axis=0, equal_var=False).pvalue
    else:
        p = stats.ttest_1samp(a, b[~exact], axis=0).pvalue
    return float(-np.expm1(p.size * np.log1p(-p.min())))  # Sidak: 1 - (1 - min p)^k without cancellation
