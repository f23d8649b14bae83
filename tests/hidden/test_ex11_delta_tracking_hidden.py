"""Exercise 11, hidden tests (never shipped to students): a homogeneous slab and a loose majorant."""

import numpy as np
import pytest
from scipy import stats

EX = "ex11_delta_tracking"
ALPHA = 1e-3


@pytest.mark.points(2)
def test_exponential_free_flight_with_a_loose_majorant(load_impl):
    # Homogeneous sigma = 1.5 with a majorant of 6 (3/4 of the tentative collisions
    # are null): distances are still Exp(1.5) truncated to [0, 2], escapes exp(-3).
    mod = load_impl(EX)
    n = 20000

    def field(p):
        return np.ones(len(p)), np.full(len(p), 1.5), np.zeros((len(p), 3))

    o = np.tile([0.0, 0.0, 0.0], (n, 1))
    d = np.tile([0.0, 0.0, 1.0], (n, 1))
    hit, t, *_ = mod.free_flight(field, o, d, np.zeros(n), np.full(n, 2.0), 6.0, np.random.default_rng(4))
    hit = np.asarray(hit, dtype=bool)
    edges = np.linspace(0, 2, 11)
    cdf = 1 - np.exp(-1.5 * edges)
    probs = np.append(np.diff(cdf), np.exp(-3.0))
    counts = np.append(np.histogram(np.asarray(t)[hit], bins=edges)[0], np.count_nonzero(~hit))
    p = stats.chisquare(counts, probs * n).pvalue
    assert p > ALPHA, f"chi-square of distances with a loose majorant failed (p = {p:.2e}); counts {counts.tolist()}"
