"""Exercise 16: one MLEM iteration (public tests).

Expected values: the update written out for a 2 x 2 system by hand, and the
properties every MLEM iteration has (Shepp and Vardi 1982): it keeps the
estimate non-negative, keeps the expected total counts equal to the measured
ones when there is no background, and never lowers the Poisson likelihood.
"""

import numpy as np
import pytest

from volkit.acquire import pet
from volkit.course.feedback import assert_close

EX = "ex16_mlem"
SLAB = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))


def small_scan(seed=0, background_fraction=0.0):
    act = pet.activity_phantom((16, 16, 2), bounds=SLAB)
    scan = pet.pet_scan(act, counts=2e4, angles=10, seed=seed, background_fraction=background_fraction)
    return scan, scan.A.toarray(), (scan.attenuation * scan.scale).reshape(-1, 2), scan.counts.reshape(-1, 2)


@pytest.mark.points(2)
def test_two_by_two_by_hand(load_impl):
    mod = load_impl(EX)
    A = np.array([[1.0, 0.0], [1.0, 2.0]])
    y, a, lam = np.array([4.0, 6.0]), np.array([1.0, 0.5]), np.array([1.0, 1.0])
    # ybar = a * (A lam) = (1, 1.5); s = A^T a = (1.5, 1); A^T (a y / ybar) = A^T (4, 2) = (6, 4)
    # -> lam' = (1 * 6 / 1.5, 1 * 4 / 1) = (4, 4)
    assert_close(mod.mlem_update(lam, A, y, a), [4.0, 4.0], atol=1e-12, name="mlem_update on a 2 x 2 system",
                 inputs=dict(estimate=lam, A=A, counts=y, factors=a))


@pytest.mark.points(2)
def test_matches_the_reference_on_a_scan(load_impl):
    mod = load_impl(EX)
    scan, A, a, y = small_scan(1, background_fraction=0.3)
    lam = np.random.default_rng(2).uniform(0.5, 1.5, (A.shape[1], 2))
    expected = pet.mlem_update(lam, A, y, a, scan.background)
    assert_close(mod.mlem_update(lam, A, y, a, scan.background), expected, rtol=1e-12, atol=1e-12,
                 name="mlem_update with a background")
    sens = A.T @ a
    assert_close(mod.mlem_update(lam, A, y, a, scan.background, sens), expected, rtol=1e-12, atol=1e-12,
                 name="mlem_update with the sensitivity given")


@pytest.mark.points(2)
def test_counts_kept_and_likelihood_raised(load_impl):
    mod = load_impl(EX)
    scan, A, a, y = small_scan(3)
    lam = np.ones((A.shape[1], 2))
    def ll(l):  # Poisson log-likelihood without the constant; lines with ybar = 0 have y = 0 and add 0
        ybar = a * (A @ l)
        return float(np.sum(y * np.log(np.where(y > 0, ybar, 1.0)) - ybar))

    for k in range(5):
        new = np.asarray(mod.mlem_update(lam, A, y, a))
        assert np.all(np.isfinite(new)) and new.min() >= 0, f"iteration {k + 1}: the estimate has NaN, inf or negative values"
        assert_close((a * (A @ new)).sum(axis=0), y.sum(axis=0), rtol=1e-10,
                     name=f"iteration {k + 1}: expected total counts (MLEM keeps them equal to the measured ones)")
        assert ll(new) >= ll(lam) - 1e-9 * abs(ll(lam)), f"iteration {k + 1}: the log-likelihood fell"
        lam = new
