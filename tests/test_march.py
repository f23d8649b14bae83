"""Ray marching accuracy, measured against closed forms (slides 30-36, 42)."""

import numpy as np
import pytest

from volkit import VolkitError
from volkit import march as M
from volkit.acquire.procedural import gaussian_optical_depth

LOWER, UPPER = np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 1.0])


def _inside(p):
    return np.all((p >= LOWER) & (p <= UPPER), axis=-1)


def chord_by_bisection(o, d, n=4001):
    """Independent chord through the box: dense scan for the inside part, then bisection of both ends."""
    ts = np.linspace(0, 10, n)
    ins = _inside(o + ts[:, None] * d)
    if not ins.any():
        return 0.0, 0.0
    i0, i1 = np.argmax(ins), n - 1 - np.argmax(ins[::-1])

    def bisect(a, b, inside_at_b):
        for _ in range(80):
            m = 0.5 * (a + b)
            if _inside(o + m * d) == inside_at_b:
                b = m
            else:
                a = m
        return 0.5 * (a + b)

    t_in = 0.0 if i0 == 0 else bisect(ts[i0 - 1], ts[i0], True)
    t_out = bisect(ts[i1 + 1], ts[i1], True) if i1 < n - 1 else ts[-1]
    return t_in, t_out


def _random_rays(n, seed):
    rng = np.random.default_rng(seed)
    o = rng.uniform(-3, 3, (n, 3))
    o[np.abs(o).max(axis=1) < 1.2] *= 2.5  # mostly outside the box
    target = rng.uniform(-0.9, 0.9, (n, 3))
    d = target - o
    return o, d / np.linalg.norm(d, axis=1, keepdims=True)


def test_intersect_box_matches_bisection():
    o, d = _random_rays(40, 0)
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    for i in range(len(o)):
        t_in, t_out = chord_by_bisection(o[i], d[i])
        assert te[i] == pytest.approx(t_in, abs=1e-9) and tx[i] == pytest.approx(t_out, abs=1e-9)


def test_intersect_box_zero_components_inside_and_miss():
    o = np.array([[0.2, 0.3, 5.0], [0.0, 0.0, 0.0], [2.0, 0.0, 5.0], [1.0, 1.0, 5.0], [0.5, -0.5, 0.25]])
    d = np.array([[0, 0, -1.0], [1.0, 0, 0], [0, 0, -1.0], [0, 0, -1.0], [0, 1.0, 0]])
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    assert (te[0], tx[0]) == (4.0, 6.0)  # axis-aligned, two zero components
    assert (te[1], tx[1]) == (0.0, 1.0)  # camera inside: march starts at the eye
    assert te[2] == tx[2] == 0.0  # outside the x slab, parallel to it: a miss, no NaN or inf
    assert (te[3], tx[3]) == (4.0, 6.0)  # grazing along an edge counts as inside
    assert (te[4], tx[4]) == (0.0, 1.5)
    assert np.all(np.isfinite(te)) and np.all(np.isfinite(tx))


def _field_const(sigma, lv):
    def field(p):
        n = p.shape[0]
        return np.ones(n), np.full(n, sigma), np.broadcast_to(lv, (n, 3)).copy()

    return field


@pytest.mark.parametrize("marcher", [M.front_to_back, M.left_riemann, M.trapezoid, M.closed_form])
def test_constant_medium_matches_beer_lambert(marcher):
    # L = Lv (1 - exp(-sigma l)) + exp(-sigma l) L_bg with l from the independent chord.
    # Every marcher is exact for a constant medium (the product of exp(-sigma dt)
    # is exp(-sigma sum dt) = exp(-sigma l)), so only rounding remains: 1e-12.
    o, d = _random_rays(30, 1)
    sigma, lv, bg = 1.7, np.array([0.9, 0.5, 0.2]), np.array([0.1, 0.2, 0.4])
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    res = marcher(_field_const(sigma, lv), o, d, te, tx, 0.037, bg, threshold=0.0)
    for i in range(len(o)):
        t_in, t_out = chord_by_bisection(o[i], d[i])
        T = np.exp(-sigma * (t_out - t_in))
        np.testing.assert_allclose(res.radiance[i], lv * (1 - T) + T * bg, rtol=1e-9, atol=1e-12)
        assert res.transmittance[i] == pytest.approx(T, rel=1e-9, abs=1e-12)


def test_constant_emission_telescopes():
    # For any sigma_t(t) and constant Lv, sum_i T_i (1 - b_i) = 1 - T_n, so
    # L = Lv (1 - T) + T L_bg exactly, whatever the step: a structural identity.
    o, d = _random_rays(20, 2)
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    lv, bg = np.array([0.3, 0.6, 0.9]), np.array([0.5, 0.0, 0.25])

    def field(p):
        s = 3 * np.exp(-np.sum((p - 0.2) ** 2, axis=1) / 0.3)
        return s, s, np.broadcast_to(lv, (len(p), 3)).copy()

    res = M.front_to_back(field, o, d, te, tx, 0.11, bg, threshold=0.0)
    T = res.transmittance[:, None]
    np.testing.assert_allclose(res.radiance, lv * (1 - T) + T * bg, atol=1e-13)


def _blob(k=4.0, a=1.0, s=0.3, c=np.array([0.1, -0.05, 0.0])):
    def field(p):
        v = a * np.exp(-np.sum((p - c) ** 2, axis=1) / (2 * s * s))
        return v, k * v, np.ones((len(p), 3))

    def tau(o, d, ta, tb):  # the erf closed form
        return gaussian_optical_depth(o, d, ta, tb, center=c, sigma=s, amplitude=a, density=k)

    return field, tau, k * a / s**2


def test_gaussian_blob_transmittance_against_erf():
    # Closed form of the optical depth of a Gaussian along a line (erf). The
    # midpoint rule errs by at most l h^2 max|sigma''| / 24 with
    # max|sigma''| = k a / s^2, and |exp(-x) - exp(-y)| <= |x - y| for x, y >= 0.
    field, tau, curv = _blob()
    o, d = _random_rays(25, 3)
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    h = 0.02
    res = M.front_to_back(field, o, d, te, tx, h, np.zeros(3), threshold=0.0)
    for i in range(len(o)):
        l = tx[i] - te[i]
        T = np.exp(-tau(o[i], d[i], te[i], tx[i]))
        bound = l * h * h * curv / 24 + 1e-13
        assert abs(res.transmittance[i] - T) <= bound, (i, res.transmittance[i], T, bound)


def _fog_setup():
    k, H, base = 1.5, 0.5, -1.0
    def field(p):
        v = k * np.exp(-(p[:, 2] - base) / H)
        return v, v, np.ones((len(p), 3))

    o = np.array([[-2.0, -0.3, -1.5]])
    d = np.array([[1.0, 0.2, 0.9]])
    d /= np.linalg.norm(d)
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    za, zb = o[0, 2] + te[0] * d[0, 2], o[0, 2] + tx[0] * d[0, 2]
    tau = k * H / d[0, 2] * (np.exp(-(za - base) / H) - np.exp(-(zb - base) / H))
    return field, o, d, te, tx, np.exp(-tau)


@pytest.mark.parametrize("marcher, order", [(M.front_to_back, 2), (M.left_riemann, 1), (M.trapezoid, 2)])
def test_convergence_order_on_exponential_fog(marcher, order):
    # Step-halving series on a smooth medium that is not contained in the segment
    # (the fog is non-zero at both ends of the chord, so no super-convergence).
    # Observed order log2(e(h) / e(h/2)) must be within 0.15 of the theory: the
    # leading error term dominates once h is below the fog's length scale H.
    field, o, d, te, tx, T_exact = _fog_setup()
    l = tx[0] - te[0]
    errs = []
    for n in (8, 16, 32, 64, 128):
        res = marcher(field, o, d, te, tx, l / n, np.zeros(3), threshold=0.0)
        errs.append(abs(res.transmittance[0] - T_exact))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(np.abs(orders - order) < 0.15), orders


def test_closed_form_is_wrong_for_heterogeneous_media():
    # Where the closed form breaks: one midpoint sample of a strongly varying fog.
    field, o, d, te, tx, T_exact = _fog_setup()
    res = M.closed_form(field, o, d, te, tx, 1.0, np.zeros(3))
    assert res.samples[0] == 1
    assert abs(res.transmittance[0] - T_exact) > 0.05


def test_early_termination_bias_is_bounded_by_threshold():
    # Dropping the rest of a ray once T < eps loses at most eps * max(Lv, L_bg)
    # (the remaining contributions sum to T_stop * (weighted mean of Lv and L_bg)).
    field, _, _ = _blob(k=40.0)
    o, d = _random_rays(200, 4)
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    bg = np.array([1.0, 1.0, 1.0])
    eps = 1e-2
    full = M.front_to_back(field, o, d, te, tx, 0.01, bg, threshold=0.0)
    cut = M.front_to_back(field, o, d, te, tx, 0.01, bg, threshold=eps)
    assert cut.terminated.any() and not full.terminated.any()
    assert np.all(cut.samples <= full.samples)
    err = np.abs(full.radiance - cut.radiance).max()
    assert err <= eps * 1.0 + 1e-12 and err > 0


def test_sample_positions_follow_slide_36():
    # Midpoints of [t, t + step] intervals from t_enter, the last one shortened to the exit.
    o, d = np.array([[0.0, 0.0, -3.0]]), np.array([[0.0, 0.0, 1.0]])
    te, tx = np.array([2.0]), np.array([4.0])  # chord of length 2
    rec = M.front_to_back(_field_const(0.1, np.ones(3)), o, d, te, tx, 0.3, np.zeros(3), record=True).record
    edges = np.array([2.0, 2.3, 2.6, 2.9, 3.2, 3.5, 3.8, 4.0])
    np.testing.assert_allclose(rec["t"], 0.5 * (edges[1:] + edges[:-1]), atol=1e-14)
    np.testing.assert_allclose(rec["dt"], np.diff(edges), atol=1e-14)
    assert rec["dt"].sum() == pytest.approx(2.0, abs=1e-14)


def test_jitter_shifts_the_grid_but_keeps_the_chord():
    o, d = np.array([[0.0, 0.0, -3.0]]), np.array([[0.0, 0.0, 1.0]])
    te, tx = np.array([2.0]), np.array([4.0])
    rec = M.front_to_back(_field_const(0.1, np.ones(3)), o, d, te, tx, 0.5, np.zeros(3), jitter=np.array([0.25]), record=True).record
    edges = np.array([2.0, 2.375, 2.875, 3.375, 3.875, 4.0])  # e_k = t_enter + (k - u) step, u = 0.25
    np.testing.assert_allclose(rec["t"], 0.5 * (edges[1:] + edges[:-1]), atol=1e-14)
    np.testing.assert_allclose(M.interval_edges(2.0, 4.0, 0.5, 0.25), edges, atol=1e-14)


def test_misses_return_background_exactly():
    o, d = np.array([[0.0, 5.0, 5.0]]), np.array([[0.0, 0.0, -1.0]])
    te, tx = M.intersect_box(o, d, LOWER, UPPER)
    bg = np.array([0.2, 0.3, 0.4])
    for marcher in M.MARCHERS.values():
        res = marcher(_field_const(1.0, np.ones(3)), o, d, te, tx, 0.1, bg)
        np.testing.assert_array_equal(res.radiance[0], bg)
        assert res.transmittance[0] == 1.0 and res.samples[0] == 0


@pytest.mark.parametrize(
    "kwargs, match",
    [(dict(step=0.0), "step"), (dict(step=-1), "step"), (dict(step=float("nan")), "step"),
     (dict(threshold=1.0), "threshold"), (dict(jitter=np.array([1.0])), "jitter")],
)
def test_march_bad_input(kwargs, match):
    o, d = np.array([[0.0, 0.0, -3.0]]), np.array([[0.0, 0.0, 1.0]])
    args = dict(step=0.1, threshold=1e-3, jitter=None)
    args.update(kwargs)
    with pytest.raises(VolkitError, match=match):
        M.front_to_back(_field_const(1, np.ones(3)), o, d, [2.0], [4.0], args["step"], np.zeros(3),
                        threshold=args["threshold"], jitter=args["jitter"])


def test_gaussian_optical_depth_closed_form_against_quadrature():
    # The erf closed form the other tests rely on, checked by adaptive quadrature.
    from scipy.integrate import quad

    rng = np.random.default_rng(9)
    c, s, a, k = np.array([0.1, -0.2, 0.3]), 0.27, 1.3, 2.5
    for _ in range(5):
        o = rng.uniform(-2, 2, 3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        ta, tb = sorted(rng.uniform(0, 4, 2))
        f = lambda t: k * a * np.exp(-np.sum((o + t * d - c) ** 2) / (2 * s * s))
        assert gaussian_optical_depth(o, d, ta, tb, center=c, sigma=s, amplitude=a, density=k) == pytest.approx(
            quad(f, ta, tb, epsabs=1e-13, epsrel=1e-12)[0], rel=1e-9, abs=1e-13)
