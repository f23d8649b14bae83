"""Exercise 11: delta tracking (public tests).

Random estimators are checked statistically: a chi-square test of the
collision distances against the exact free-flight distribution, a t-test of
the escape fraction against the closed-form transmittance. Each test has a
false-alarm probability of 1e-3 for a correct implementation; passing is
evidence, not proof, of correctness.
"""

import numpy as np
import pytest
from scipy import stats

import volkit
from volkit.acquire.procedural import gaussian_optical_depth
from volkit.course.feedback import assert_close

EX = "ex11_delta_tracking"
ALPHA = 1e-3


def blob(k=3.0, s=0.3):
    def field(p):
        v = np.exp(-np.sum(p**2, axis=1) / (2 * s * s))
        return v, k * v, np.stack([v, 0.5 * v, 0 * v], axis=1)

    def tau(o, d, ta, tb):  # erf closed form
        return gaussian_optical_depth(o, d, ta, tb, sigma=s, density=k)

    return field, tau, k


def rays(n):
    o, d = np.array([-2.0, 0.1, -0.05]), np.array([1.0, 0.0, 0.0])
    te, tx = volkit.march.intersect_box(o, d, -np.ones(3), np.ones(3))
    return o, d, float(te), float(tx), np.tile(o, (n, 1)), np.tile(d, (n, 1)), np.full(n, te), np.full(n, tx)


def run(mod, n, seed, k=3.0):
    field, tau, smax = blob(k)
    o, d, te, tx, O, D, TE, TX = rays(n)
    out = mod.free_flight(field, O, D, TE, TX, smax * 1.5, np.random.default_rng(seed))
    assert isinstance(out, tuple) and len(out) == 5, "free_flight must return (collided, t, value, sigma_t, emission)"
    return field, tau, (o, d, te, tx), [np.asarray(a) for a in out]


@pytest.mark.points(3)
def test_collision_distances_follow_the_free_flight_distribution(load_impl):
    mod = load_impl(EX)
    n = 30000
    field, tau, (o, d, te, tx), (hit, t, *_ ) = run(mod, n, 1)
    hit = hit.astype(bool)
    edges = np.linspace(te, tx, 16)
    cdf = 1 - np.exp(-np.array([tau(o, d, te, e) for e in edges]))
    probs = np.append(np.diff(cdf), 1 - cdf[-1])  # 15 distance bins + "escaped"
    counts = np.append(np.histogram(t[hit], bins=edges)[0], np.count_nonzero(~hit))
    p = stats.chisquare(counts, probs * n).pvalue
    table = "\n".join(f"  [{a:.3f}, {b:.3f}): observed {c:6d}  expected {e:8.1f}"
                      for a, b, c, e in zip(edges[:-1], edges[1:], counts, probs * n))
    assert p > ALPHA, (f"chi-square test of collision distances failed (p = {p:.2e}); "
                       f"escaped: observed {counts[-1]}, expected {probs[-1] * n:.1f}\n{table}")


@pytest.mark.points(2)
def test_escape_fraction_is_the_transmittance(load_impl):
    mod = load_impl(EX)
    n = 20000
    field, tau, (o, d, te, tx), (hit, *_ ) = run(mod, n, 2)
    T = np.exp(-tau(o, d, te, tx))
    escaped = (~hit.astype(bool)).astype(float)
    p = stats.ttest_1samp(escaped, T).pvalue
    assert p > ALPHA, f"escape fraction {escaped.mean():.4f} vs transmittance {T:.4f} (t-test p = {p:.2e})"


@pytest.mark.points(2)
def test_collision_records_and_escapes(load_impl):
    mod = load_impl(EX)
    field, tau, (o, d, te, tx), (hit, t, value, sigma, emission) = run(mod, 2000, 3)
    hit = hit.astype(bool)
    assert hit.any() and (~hit).any()
    x = o + t[hit, None] * d
    v, s, e = field(x)
    assert_close(value[hit], v, atol=1e-12, name="value at the collision point")
    assert_close(sigma[hit], s, atol=1e-12, name="sigma_t at the collision point")
    assert_close(emission[hit], e, atol=1e-12, name="emission at the collision point")
    assert_close(t[~hit], np.full(np.count_nonzero(~hit), tx), atol=1e-12, name="t of escaped rays (must be t_exit)")
    assert np.all((t[hit] >= te) & (t[hit] < tx)), "collisions must lie inside [t_enter, t_exit)"


@pytest.mark.points(1)
def test_same_seed_same_result(load_impl):
    mod = load_impl(EX)
    a = run(mod, 500, 9)[3]
    b = run(mod, 500, 9)[3]
    for x, y in zip(a, b):
        assert np.array_equal(x, y), "use only the rng passed in: the same seed must give the same samples"
