"""PET (slides 9, 14): the system matrix against the Radon transform, attenuation against a closed form,
Poisson counts by a chi-square test, and the MLEM properties that hold for any data (Shepp and Vardi 1982)."""

import numpy as np
import pytest
from scipy import stats

import volkit
from volkit import Volume, VolkitError
from volkit.acquire import ct, pet

SLAB = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))


@pytest.fixture(scope="module")
def head():
    act = pet.activity_phantom((40, 40, 2), bounds=SLAB)
    mu = pet.mu_511_from_ct(ct.shepp_logan((40, 40, 2), bounds=SLAB))
    return act, mu


def test_system_matrix_is_the_radon_transform(head):
    act, _ = head
    A, geo = pet.system_matrix(act, 36)
    sino = ct.radon(act, 36)
    proj = (A @ act.data.reshape(-1, 2)).reshape(sino.data.shape)
    # the same bilinear samples, summed in another order: rounding only
    assert np.abs(proj - sino.data).max() <= 1e-12 * sino.data.max()
    assert A.shape == (36 * geo["n_detector"], 40 * 40) and np.all(A.data > 0)


def test_attenuation_of_a_gaussian_matches_its_line_integral():
    """mu = m exp(-r^2 / 2 s^2): every line at distance d from the centre integrates to p(d) = m s sqrt(2 pi) exp(-d^2 / 2 s^2).

    Bilinear interpolation errs by at most (h^2 / 8)(|mu_xx| + |mu_yy|) (the second derivatives near the
    sample). |mu_xx| <= (m / s^2)(1 + r^2 / s^2) exp(-r^2 / 2 s^2), whose integral along the line is
    s sqrt(2 pi)(2 + d^2 / s^2) exp(-d^2 / 2 s^2) (m / s^2) <= 2 s sqrt(2 pi) m / s^2. So |error of p| <=
    (h^2 / 8) * 2 * 2 sqrt(2 pi) m / s = (h^2 / 2 s^2) p(0). (Measured: about a third of that.) The Riemann
    sum of this smooth, decaying integrand at half a pixel adds far less. exp(-p) errs by at most p's error.
    """
    pts, spacing, origin = volkit.acquire.procedural.grid((48, 48, 2), SLAB)
    m, s = 0.1, 3.0
    mu = Volume(m * np.exp(-(pts[..., 0] ** 2 + pts[..., 1] ** 2) / (2 * s**2)), spacing, origin)
    act = Volume(np.ones(mu.shape), spacing, origin)
    scan = pet.pet_scan(act, mu, angles=12, noise=False)
    d = (np.arange(scan.geometry["n_detector"]) - (scan.geometry["n_detector"] - 1) / 2) * scan.geometry["detector_spacing"]
    p = m * s * np.sqrt(2 * np.pi) * np.exp(-d**2 / (2 * s**2))
    h = spacing[0]
    bound = h**2 / (2 * s**2) * p.max()
    err = np.abs(-np.log(scan.attenuation) - p[None, :, None])
    assert err.max() <= bound, (err.max(), bound)
    assert np.abs(scan.attenuation - np.exp(-p)[None, :, None]).max() <= bound


def test_counts_are_poisson_around_the_expected_values(head):
    act, mu = head
    scan = pet.pet_scan(act, mu, counts=5e5, background_fraction=0.2, angles=24, seed=3)
    ybar = scan.expected(act.data)
    big = ybar > 20  # where the normal approximation of the Poisson law holds
    chi2 = float((((scan.counts - ybar) ** 2) / ybar)[big].sum())
    p = stats.chi2.sf(chi2, int(big.sum())) if chi2 > big.sum() else stats.chi2.cdf(chi2, int(big.sum()))
    assert p > 1e-3, (chi2, int(big.sum()))  # two-sided at alpha = 2e-3
    assert abs(scan.counts.sum() / ybar.sum() - 1) < 5 / np.sqrt(ybar.sum())


def test_mlem_keeps_counts_raises_the_likelihood_and_stays_non_negative(head):
    act, mu = head
    scan = pet.pet_scan(act, mu, counts=1e5, angles=24, seed=4)
    lls, totals, mins = [], [], []

    def watch(k, lam):
        lls.append(pet.log_likelihood(scan, lam))
        totals.append(scan.expected(lam).sum())
        mins.append(lam.min())

    pet.mlem(scan, 25, callback=watch)
    assert np.all(np.diff(lls) >= -1e-10 * abs(lls[-1]))  # EM never lowers the likelihood
    np.testing.assert_allclose(totals, scan.counts.sum(), rtol=1e-10)  # sum of ybar = sum of y (no background)
    assert min(mins) >= 0


def test_mlem_converges_on_consistent_data_and_needs_the_attenuation(head):
    act, mu = head
    exact = pet.pet_scan(act, mu, angles=36, noise=False)
    err = lambda rec: float(np.sqrt(np.mean((rec.data - act.data) ** 2)))
    early, late = pet.mlem(exact, 5), pet.mlem(exact, 60)
    assert err(late) < 0.6 * err(early)
    # the same data reconstructed as if nothing attenuated: the centre of the head comes out too dark
    naive = pet.PETScan(exact.counts, np.ones_like(exact.attenuation), 0.0, exact.scale, exact.A, exact.geometry,
                        exact.grid_shape, exact.grid_spacing, exact.grid_origin)
    wrong = pet.mlem(naive, 60)
    centre = np.s_[15:25, 15:25, :]
    assert wrong.data[centre].mean() < 0.8 * late.data[centre].mean()
    assert err(wrong) > 2 * err(late)


def test_bad_pet_input_is_refused(head):
    act, mu = head
    with pytest.raises(VolkitError, match=">= 0"):
        pet.pet_scan(Volume(-act.data, act.spacing, act.origin))
    with pytest.raises(VolkitError, match="grid"):
        pet.pet_scan(act, Volume(np.zeros((4, 4, 4))))
    with pytest.raises(VolkitError, match="counts"):
        pet.pet_scan(act, counts=0)
    with pytest.raises(VolkitError, match="seed"):
        pet.pet_scan(act, seed=None)
    with pytest.raises(VolkitError, match="no counts"):
        pet.pet_scan(Volume(np.zeros(act.shape), act.spacing, act.origin))
    with pytest.raises(VolkitError, match="iterations"):
        pet.mlem(pet.pet_scan(act, angles=8), -1)


def test_mlem_on_noisy_counts_turns_back_up_where_it_fits_the_noise(head):
    """Where MLEM breaks: the likelihood keeps rising, but past some iterations the estimate fits the Poisson noise,
    and its error grows again (the reason clinics stop early or smooth). Shown for three seeds."""
    act, mu = head
    for seed in (1, 2, 3):
        scan = pet.pet_scan(act, mu, counts=2e5, angles=36, seed=seed)
        errs = {}
        pet.mlem(scan, 150, callback=lambda k, lam: errs.__setitem__(k, float(np.sqrt(np.mean((lam - act.data) ** 2)))))
        best = min(errs, key=errs.get)
        assert 3 <= best <= 60 and errs[150] > 1.2 * errs[best], (seed, best, errs[best], errs[150])
