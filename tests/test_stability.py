"""The stability atlas (volkit.stability, issue 13): each method breaks where its theory says, and the fix removes it.

One test per entry, each on the entry's quick sweep (milliseconds to a second). Reference values are the
closed forms the entries state: Poisson summation for aliasing, float32's exponent range and rounding bound,
termination's bias bracket, the Catmull-Rom kernel's extremes, the trackers' moments.
"""

import math

import numpy as np
import pytest

import volkit
from volkit import stability as S


def test_a_step_larger_than_the_feature_aliases_as_poisson_summation_says():
    b = S.step_vs_feature()
    # the marched optical depth of a Gaussian sheet is a uniform-rule sum: its worst offset error is Poisson's
    # 2 sum exp(-2 pi^2 k^2 / x^2) exactly, up to the phase resolution of 16 offsets (cos(pi / 16) = 0.98 of it)
    assert np.all(b.error <= b.theory * 1.001 + 1e-12)
    assert np.all(b.error >= b.theory * 0.95 - 1e-7)
    assert b.predicted == pytest.approx(2.567, abs=2e-3) and b.observed == pytest.approx(b.predicted, rel=0.03)
    assert np.all(b.fixed < 1e-12)  # half the width: exp(-8 pi^2) ~ 1e-34 by the same formula, rounding only


def test_a_sharp_transfer_function_aliases_past_its_width_and_pre_integration_does_not():
    b = S.sharp_tf()
    # a hat of half width w/G sampled every x w/G: exact for x <= 1 (hats at their half width sum to one), then
    # Poisson's 2 sum sinc^2(k / x) cos(2 pi k phase): at most the worst phase's, and exactly the sum at the phases
    # the 8 jitter offsets take (4000 terms: the tail is below x^2 / (2 pi^2 4000) < 1e-4)
    assert np.all(b.error[b.x <= 1] <= 1e-12)  # (the curve is floored at 1e-12 for the log chart)
    assert np.all(b.error <= b.theory * 1.001 + 1e-4)
    np.testing.assert_allclose(b.error[b.x > 1], b.extra["at_offsets"][b.x > 1], atol=2e-4)
    assert 1.0 < b.predicted < 1.25 and b.observed == pytest.approx(b.predicted, rel=0.15)
    # pre-integration: exact for a linear field between samples, up to its 256-entry table (the hat spans ~10)
    assert np.all(b.fixed < 1e-3)


def test_the_gpu_loses_the_optical_depth_past_float32s_exp_range_and_its_drr_keeps_it(gpu_context):
    b = S.float32_exp()
    assert "numpy" not in b.extra["engine"]  # the GPU renderer ran (llvmpipe in CI)
    normal = b.x < b.extra["subnormal"]  # 126 ln 2 = 87.3: exp(-tau) is a normal float32 below it
    # 40 steps of 0.05, each a float32 exp (a few ulp in GLSL) and a product: |log(1 + eps)| <= 40 x 8 ulp = 2e-5
    # absolute, relative to tau >= 1
    assert np.all(b.error[normal] < 2e-5)
    assert np.all(b.error[b.x > b.extra["underflow"]] == 1.0)  # T rounds to 0 past 150 ln 2 = 104.0: -log T is inf
    with np.errstate(divide="ignore"):
        assert np.exp(np.float32(-103.9)) > 0 and np.exp(np.float32(-104.0)) == 0  # the theory's edge, to 0.1
    spacing = 2.0  # the sweep's resolution above 84
    assert b.extra["subnormal"] <= b.observed <= b.extra["underflow"] + spacing
    if "llvmpipe" in b.extra["engine"]:  # llvmpipe flushes subnormals: the depth is lost at 87.3
        assert b.observed <= b.extra["subnormal"] + spacing
    assert np.all(b.fixed < 1e-5)  # the DRR carries tau = k x (value 1 over the chord 2): float32 rounding only


def test_the_gpu_loop_cap_cuts_loops_where_the_renderer_refuses_and_passes_run_them_whole(gpu_context):
    from volkit import gpu
    from volkit.gpu._marchers import LOOP_LIMIT

    b = S.llvmpipe_loop_cap()
    if "llvmpipe" in b.extra["renderer"]:
        # the cap as documented: min(n, 65535) iterations run, silently
        np.testing.assert_array_equal(b.extra["ran"], np.minimum(b.x, LOOP_LIMIT))
        np.testing.assert_allclose(b.error, b.theory, atol=1e-12)
        assert b.predicted == b.observed == LOOP_LIMIT
        assert b.refused and f"loop limit of {LOOP_LIMIT}" in b.refused
        scene = S._exp_slab(1.0)  # and the renderer itself: a step that would pass the cap is refused, not cut
        with pytest.raises(volkit.VolkitError, match="loop limit"):
            gpu.render(scene, 2, 2, step=float(np.linalg.norm(scene.volume.extent)) / (2 * LOOP_LIMIT))
    else:  # no cap on this driver
        np.testing.assert_array_equal(b.extra["ran"], b.x)
    np.testing.assert_array_equal(b.extra["passes"], b.x)  # the fix: passes of loop_budget() iterations run all


def test_plain_pre_classification_bleeds_by_the_interpolation_weight_and_opacity_weighting_does_not():
    b = S.pre_bleeding()
    # trilinear between a blue node (sigma_t 8) and a transparent red one: Lv = (1 - t) blue + t red, red share t
    inside = b.x > 0
    np.testing.assert_allclose(b.error[inside], b.x[inside], rtol=1e-12)
    assert b.observed == pytest.approx(b.predicted, rel=1e-9)
    assert np.all(b.fixed <= 1e-12)  # weighted by sigma_t: the red node weighs 0
    # the rendered cube: a third of the light red (test_pre_weighted measured 34% at 32x32) against none
    assert b.extra["image_red_share"] > 0.1 and b.extra["fixed_image_red_share"] <= 1e-12


def test_float32_transmittance_products_drift_within_the_rounding_bound_and_the_sum_does_not():
    b = S.float32_products()
    assert np.all(b.error <= b.theory)  # n (|delta_b| + u): each of n factors and products rounds once
    assert b.error[-1] > 1e-4  # 1e5 steps: the drift is real, over 100x float32's unit roundoff
    assert b.observed >= b.predicted  # it cannot cross 1e-4 before the bound does
    assert np.all(b.fixed < 1e-6)  # pairwise sum of tau (error ~ log2(n) u) and one exp


def test_early_termination_bias_lies_in_its_bracket_and_the_fixed_threshold_meets_the_tolerance():
    b = S.termination()
    ratio = b.error / b.theory  # dropped radiance T_stop * 1, T_stop in [b * thr, thr), b = exp(-sigma step)
    assert np.all(ratio <= 1.0) and np.all(ratio >= b.extra["lower"] * (1 - 1e-12))
    assert np.all(b.fixed <= b.level)  # threshold = tolerance / L_max
    assert b.level <= b.observed <= b.level / b.extra["lower"]


def test_catmull_rom_overshoots_by_two_27ths_a_third_of_a_cell_past_the_edge():
    b = S.catmull_rom_overshoot()
    # 1 - w_{-1}(1/3) with w_{-1}(t) = -t (1 - t)^2 / 2: 1 + 2/27 at node 6 + 1/3; symmetric undershoot at 4 + 2/3
    assert b.extra["overshoot"] == pytest.approx(2 / 27, abs=1e-12) and b.observed == pytest.approx(6 + 1 / 3, abs=1e-9)
    assert b.extra["undershoot"] == pytest.approx(-2 / 27, abs=1e-12) and b.extra["at_min"] == pytest.approx(4 + 2 / 3, abs=1e-9)
    assert b.fixed.max() == 1.0 and b.fixed.min() == 0.0  # trilinear stays in the nodes' range


def test_catmull_rom_ghost_shell_appears_and_trilinear_shows_none():
    s = S.ghost_scene(n=12)
    ghost = volkit.render(s, 12, 12, reconstruct="catmull_rom", threshold=0)
    clean = volkit.render(s, 12, 12, threshold=0)
    assert ghost.transmittance.min() < 0.99  # values above 1.0 exist only by the overshoot
    assert np.all(clean.transmittance == 1.0)  # trilinear never exceeds the data's maximum 1.0: sigma_t is 0


def test_an_underestimated_majorant_is_refused_and_an_overestimated_one_costs_only():
    b = S.majorant()
    assert b.refused and "exceeds the majorant" in b.refused
    under = b.x < 1
    # what the refusal prevents: clamped acceptance estimates exp(-f tau), biased by exp((1 - f) tau) - 1
    np.testing.assert_allclose(b.error[under], b.theory[under], rtol=0.25)
    over = b.x >= 1
    se = b.extra["stderr"] / math.exp(-2.0)  # relative standard error of the mean of 4000 binary estimates
    assert np.all(b.error[over] < 4 * se)  # unbiased: within 4 standard errors (a 6e-5 chance each)
    # tentative collisions per ray: f (1 - e^-tau), to the counts' Poisson noise (~1.5% at f = 1)
    np.testing.assert_allclose(b.extra["cost"][over], b.extra["expected_cost"][over], rtol=0.05)
    scene = volkit.load_scene("fog")
    m = volkit.montecarlo.majorant(scene)
    for f in (0.5, 0.9):
        with pytest.raises(volkit.VolkitError, match="below this scene's majorant"):
            volkit.montecarlo.checked_majorant(scene, f * m)
    assert volkit.montecarlo.checked_majorant(scene, 10 * m) == 10 * m


def test_ratio_tracking_variance_grows_as_exp_tau_over_c():
    b = S.ratio_tracking()
    c, n = b.extra["c"], b.extra["n"]
    tau = b.x
    q = 1 - 1 / c
    # E[T^2] = exp(-c tau (1 - q^2)) (Poisson tentative collisions, each multiplying by q); its standard error from E[T^4]
    m2 = np.exp(-c * tau * (1 - q**2))
    m4 = np.exp(-c * tau * (1 - q**4))
    assert np.all(np.abs(b.extra["second_moment"] - m2) < 5 * np.sqrt((m4 - m2**2) / n))
    assert b.observed == pytest.approx(b.predicted, rel=0.15)  # relative variance 1 at tau = c ln 2
    # the fix, residual ratio tracking with control f sigma and residual majorant c (1 - f) sigma: T = exp(-f tau) T_r,
    # T_r ratio tracking of the residual optical depth (1 - f) tau, so E[T^2] = exp(-2 f tau) exp(-c (1 - f) tau (1 - q^2))
    f = b.extra["f"]
    m2 = np.exp(-2 * f * tau - c * (1 - f) * tau * (1 - q**2))
    m4 = np.exp(-4 * f * tau - c * (1 - f) * tau * (1 - q**4))
    assert np.all(np.abs(b.extra["fixed_second_moment"] - m2) < 5 * np.sqrt((m4 - m2**2) / n))
    np.testing.assert_allclose(b.extra["fixed_theory"], np.exp((1 - f) * tau / c) - 1, rtol=1e-12)
    assert np.all(b.fixed < 0.4)  # exp(0.1 tau / 1.5) - 1 <= 0.31 at tau = 4, where ratio tracking's is 13
    # the tentative collisions in a slab are Poisson counts of mean c tau per ray (ratio tracking: 4000 x 1.5 x 12.25
    # = 7.4e4 over the sweep) and c (1 - f) tau for the residual (7.4e3, noise 1.2%): ratio 1 - f, 5% is 4 sigma
    assert b.extra["fixed_collisions"] / b.extra["collisions"] == pytest.approx(1 - f, rel=0.05)


def test_adaptive_steps_alias_a_thin_sheet_as_the_grown_step_says():
    b = S.adaptive_sheet()
    # the grown step h / T behind the veil samples the sheet like a fixed step: Poisson's worst case bounds it
    # (the step changes by the sheet's 0.2% of T inside it: a 2e-5 floor)
    assert np.all(b.error <= b.theory * 1.05 + 2e-5)
    assert b.predicted <= b.observed <= 1.25 * b.predicted  # 12 offsets resolve the worst phase to ~20%
    assert np.all(b.fixed < 2e-5)  # growth capped at the width: x <= 1, Poisson 5e-9 plus the same floor


def test_stored_steps_without_their_cap_cross_a_bright_brick_in_one_sample():
    b = S.stored_steps_cap()
    # every interval is min(cap * step, brick): the midpoint rule of the 2-cell sheet at that spacing (Poisson)
    np.testing.assert_allclose(b.error[b.theory > 1e-3], b.theory[b.theory > 1e-3], rtol=0.1)
    assert b.error[-1] > 0.3  # uncapped: one sample per 8-cell brick
    assert b.error[b.x == 4.0][0] < 1e-4  # the default cap of 4 steps: 2 cells, Poisson 5e-9, trilinear rounding
    assert b.observed == pytest.approx(b.predicted, rel=0.2)


def test_bulk_integration_is_refused_when_lit_and_per_step_stored_steps_converge():
    b = S.bulk_lit()
    assert b.refused and "bulk" in b.refused
    # per-step stored steps are the midpoint rule: halving tau_max halves the steps, and the error falls at least
    # as first order (the cube's faces are discontinuities; smooth media give the ratio 4); small against the peak
    assert b.error[0] / b.error[1] > 1.8 and b.error[0] < 1e-3 * b.extra["peak"]


def test_mlem_semi_converges_on_noisy_counts_and_converges_on_exact_ones():
    b = S.mlem()
    best = b.extra["best"]
    assert 3 < best < len(b.x) / 2  # an interior minimum
    assert b.error[-1] > 1.3 * b.error[best - 1]  # then MLEM fits the noise
    assert np.all(np.diff(b.fixed) < 1e-12)  # noise-free counts: the error falls at every iteration
    assert b.fixed[-1] < b.error[best - 1]


def test_fbp_streaks_until_the_angular_nyquist_rate():
    b = S.fbp_angles()
    assert b.observed <= b.predicted  # saturated by (pi / 2) N angles
    assert b.error[b.x == 12][0] > 1.2 * b.error[-1]  # a quarter of that: streaks, 20% more error at least
    assert np.all(np.diff(b.error) <= 1e-3)  # more angles never hurt (to rounding)


def test_the_command_writes_one_figure_per_entry(tmp_path, capsys):
    from volkit.cli import main

    assert main(["stability", "--quick", "--only", "termination", "step_vs_feature", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "stability_termination.png").exists() and (tmp_path / "stability_step_vs_feature.png").exists()
    assert "predicted break" in capsys.readouterr().out
    assert main(["stability", "--only", "nope", "--out", str(tmp_path)]) == 2  # one line naming the entries
