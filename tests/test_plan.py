"""The planner (volkit.plan, issue 13): the planned render's error against a converged reference is under the tolerance.

The reference is the front-to-back marcher without termination at steps h0/8 and h0/16 (h0/4 and h0/8 when lit),
Richardson-extrapolated with the midpoint rule's order 2; the extrapolation's own error is checked to be under a
twentieth of the tolerance, so a miss can only be the plan's. Images are 12x12 (the preview is the image itself
there): what is tested is the planner's a-posteriori error estimate, not the preview's sampling of a larger image
(benchmarks/bench_plan.py measures that, over many more scenes and sizes, with the hit rate and the speed-ups).
"""

import functools
import itertools
import math
import types
import warnings
from statistics import NormalDist

import numpy as np
import pytest

import volkit
from volkit import VolkitError, load_scene
from volkit._plan import (DEFAULT_MARGIN, MEASURE_REPEATS, MEASURE_ROUNDS, MEASURE_SECONDS, MEASURE_TOTAL,
                          MAX_MISS, MEASURED_MARGIN, PRUNE, _spp_for, _versus_default, converged,
                          image_error, plan)
from volkit._render import resolve_step
from volkit.cli import main
from volkit.plan_scenes import generated_scenes

SIZE = 12
TOL = 1e-3


def reference(scene, w, h, backend="cpu", tol=TOL):
    """The converged image (volkit._plan.converged: Richardson from h0/8 down until its error is under tol / 20)."""
    return converged(scene, w, h, tol, backend)


# the cheap presets and one scene of each generated kind (every preset and 100 generated scenes: benchmarks/bench_plan.py)
CASES = [load_scene(n) for n in ("blobs", "constant", "fog")] + generated_scenes(4, seed=13, n=16) + \
    generated_scenes(1, seed=13, n=12, kinds=["lit_smoke"])
LIT = CASES[-1]
BY_NAME = {s.name: s for s in CASES}


@functools.lru_cache(maxsize=None)
def planned(name, size=SIZE):
    """One plan per scene and size, shared by the tests that read it (planning renders a dozen previews).

    Single scattering: these tests check the marchers' model against the lit marcher's converged image
    (multiple scattering is tested on its own scenes below)."""
    return plan(BY_NAME[name], size, size, TOL, scattering="single")


@pytest.mark.parametrize("scene", CASES, ids=[s.name for s in CASES])
def test_the_planned_render_is_within_the_tolerance_of_the_converged_image(scene):
    size = 8 if scene.lit else SIZE  # shadow rays per sample: a lit render costs ~100x more per pixel
    p = planned(scene.name, size)
    image = p.render(scene)
    ref, ref_error = reference(scene, size, size)
    assert ref_error < TOL / 20  # the reference is converged: a miss is the plan's
    err = image_error(image.radiance, ref, "rmse")
    assert err <= TOL, p.table()
    # the prediction is an estimate of the same quantity, not a guess: within a factor 10 either way or both tiny
    assert err <= 10 * p.predicted_error + TOL / 10, p.table()


def test_max_metric_in_display_units_is_met():
    scene = generated_scenes(1, seed=5, n=16, kinds=["thin_shell"])[0]
    p = plan(scene, SIZE, SIZE, 3e-3, metric="max", units="display")
    ref, ref_error = reference(scene, SIZE, SIZE)
    post = volkit.post.get_post(None)
    assert ref_error < 1e-4  # linear; sRGB's slope is at most 12.92, so < 1.3e-3 / 10 in display units at worst
    assert image_error(post(p.render(scene).radiance), post(ref), "max") <= 3e-3, p.table()


def test_a_homogeneous_volume_keeps_the_closed_form_exact_and_no_shadow_rays():
    p = planned("constant")
    cf = next(c for c in p.candidates if c.name == "closed_form")
    assert cf.kept and "homogeneous: closed form exact" in cf.reason
    assert cf.error < 1e-12  # Beer's law over the chord is the answer itself (to rounding)
    assert "no lights: no shadow rays" in p.notes and p.shadow_step is None


def test_a_heterogeneous_volume_drops_the_closed_form_with_its_measured_error():
    p = planned("fog")
    cf = next(c for c in p.candidates if c.name == "closed_form")
    assert not cf.kept and "heterogeneous" in cf.reason and cf.error > TOL / 2


def test_a_lit_scene_plans_shadow_rays_and_weighs_the_path_tracer():
    p = planned(LIT.name, 8)
    assert p.shadow_step is not None and p.shadow_step >= p.step
    mc = next(c for c in p.candidates if c.name == "path_trace")
    assert mc.spp is not None and mc.spp >= 1  # the pilot's variance gave a sample count
    assert p.predicted_seconds > 0 and np.isfinite(p.predicted_error)


@pytest.mark.parametrize("name", ["fog", "blobs", LIT.name])
def test_the_default_render_is_a_candidate_and_gives_way_only_to_a_clearly_faster_one(name):
    # bench_plan measured 3 of 50 plans slower than volkit.render's defaults although the default met the
    # tolerance: the default was not a candidate, and a noisy time fit picked a plan predicted (wrongly) faster
    scene = BY_NAME[name]
    p = planned(name, 8 if scene.lit else SIZE)
    d = next(c for c in p.candidates if c.name == "default")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        assert d.step == resolve_step(scene)  # the default render's own step
    assert d.kept == (d.error <= TOL / 2)  # measured on the preview (+ the reference's termination bias)
    chosen = next(c for c in p.candidates if c.chosen)
    if d.kept:  # the plan is the default, or measured faster than it, or predicted at least DEFAULT_MARGIN faster
        assert (chosen is d or (chosen.measured_seconds is not None and d.measured_seconds is not None
                                and chosen.measured_seconds < (1 - MEASURED_MARGIN) * d.measured_seconds)
                or chosen.seconds <= (1 - DEFAULT_MARGIN) * d.seconds), p.table()
    if chosen is d:
        assert p.threshold == volkit.march.DEFAULT_THRESHOLD and p.step == d.step and p.method == "default"
        kw = p.render_kwargs()
        image = volkit.render(scene, p.width, p.height, **kw)
        np.testing.assert_array_equal(image.radiance, volkit.render(scene, p.width, p.height).radiance)


class FakeRenders:
    """Renders that only advance a fake clock by scripted seconds (no timing of this machine enters the test)."""

    def __init__(self, pick, default):
        self.now, self.calls = 0.0, []
        self.script = dict(pick=itertools.cycle(pick), default=itertools.cycle(default))

    def clock(self):
        return self.now

    def run(self, name):
        def render():
            self.calls.append(name)
            self.now += next(self.script[name])
        return render

    def decide(self, pick_predicted, default_predicted):
        return _versus_default(pick_predicted, default_predicted, self.run("pick"), self.run("default"), self.clock)


def test_where_direct_measurement_says_the_default_is_faster_the_default_is_chosen():
    # bench_plan --backend gpu: thin_shell-8's renders take ~5 ms, the time fit is noise there, and a pick predicted
    # 20% faster (the margin's rule) was measured 0.87x the default. Both predicted under the bound: both are timed.
    fake = FakeRenders(pick=[0.020, 0.011, 0.012], default=[0.015, 0.009, 0.010])  # a slow first (compile) each
    v = fake.decide(0.7 * MEASURE_SECONDS * 0.1, MEASURE_SECONDS * 0.1)  # predicted 30% faster: past the margin
    assert 0.7 < 1 - DEFAULT_MARGIN  # (the case the margin alone got wrong)
    # rounds of 35, 20, 22, 35, ... ms on the fake clock: at least MEASURE_REPEATS, then more until MEASURE_TOTAL
    # has passed
    n, elapsed = 0, 0.0
    for pair in itertools.cycle([0.035, 0.020, 0.022]):
        if n >= MEASURE_REPEATS and (n >= MEASURE_ROUNDS or elapsed >= MEASURE_TOTAL):
            break
        n, elapsed = n + 1, elapsed + pair
    assert fake.calls == ["pick", "default"] * n  # alternating, so they share the machine's load
    assert not v.use_pick and v.measured == pytest.approx((0.011, 0.009))  # the best of each, not the first one
    assert f"measured: 11 ms vs 9 ms (the default), best of {n}" in v.reason
    # renders so long that three rounds pass MEASURE_TOTAL: best of MEASURE_REPEATS
    fake = FakeRenders(pick=[0.5 * MEASURE_SECONDS], default=[MEASURE_SECONDS])
    assert fake.decide(0.9 * MEASURE_SECONDS, MEASURE_SECONDS).use_pick
    assert len(fake.calls) == 2 * MEASURE_REPEATS and 3 * MEASURE_SECONDS > MEASURE_TOTAL
    # and where the measurement says the pick is faster (by more than MEASURED_MARGIN), the pick is chosen
    fake = FakeRenders(pick=[0.008, 0.007, 0.009], default=[0.010, 0.011, 0.010])
    assert fake.decide(0.0095, 0.010).use_pick  # predicted only 5% faster: the margin alone kept the default
    fake = FakeRenders(pick=[0.0099] * 3, default=[0.010] * 3)  # 1% faster: within the measurement's margin
    assert not fake.decide(0.007, 0.010).use_pick and MEASURED_MARGIN > 0.01


def test_the_renders_are_timed_only_where_measuring_is_cheap():
    none = FakeRenders(pick=[], default=[])  # any render would fail: pop from an empty script
    # past the bound (both renders predicted over MEASURE_SECONDS): the prediction decides, with the margin
    assert none.decide(0.7 * 4 * MEASURE_SECONDS, 4 * MEASURE_SECONDS).use_pick
    assert not none.decide(0.9 * 4 * MEASURE_SECONDS, 4 * MEASURE_SECONDS).use_pick
    # a default predicted fastest: nothing to decide
    assert not none.decide(0.02, 0.01).use_pick
    # a pick predicted 10x faster is timed all the same under the bound (the fit is noise there, whatever it says)
    fake = FakeRenders(pick=[0.012], default=[0.010])
    assert not fake.decide(0.001, 0.010).use_pick and fake.calls
    assert none.calls == []


@pytest.mark.parametrize("name", ["fog", "blobs", "random_blobs-0"])
def test_a_measured_choice_follows_its_measurement_and_the_table_says_so(name):
    # the 12x12 CPU renders are predicted well under MEASURE_SECONDS: the pick and the default are timed there
    p = planned(name)
    timed = [c for c in p.candidates if c.measured_seconds is not None]
    assert len(timed) in (0, 2), p.table()
    for c in timed:
        assert c.seconds <= MEASURE_SECONDS and "best of" in c.reason, p.table()
    if timed:
        default = next(c for c in timed if c.name == "default")
        other = next(c for c in timed if c.name != "default")
        chosen = next(c for c in p.candidates if c.chosen)
        assert chosen is (other if other.measured_seconds < (1 - MEASURED_MARGIN) * default.measured_seconds
                          else default), p.table()


def test_where_the_measurement_keeps_the_default_both_timed_rows_say_so(monkeypatch):
    # the decision injected (its timing is tested above): the pick measured slower, so the default is chosen and
    # the pick's row gives the measurement as its reason (it said "0.82x the chosen time", the prediction)
    said = "measured: 2 ms vs 1 ms (the default), best of 3; not 5% faster"
    monkeypatch.setattr(volkit._plan, "_versus_default",
                        lambda *a, **k: volkit._plan._Verdict(False, said, (0.002, 0.001)))
    p = plan(BY_NAME["fog"], 4, 4, TOL, cache=False)
    timed = [c for c in p.candidates if c.measured_seconds is not None]
    assert [c.name == "default" for c in timed].count(True) == 1 and len(timed) == 2, p.table()
    chosen = next(c for c in p.candidates if c.chosen)
    assert chosen.name == "default" and chosen.measured_seconds == 0.001 and chosen.reason.endswith(said)
    other = next(c for c in timed if c.name != "default")
    assert other.measured_seconds == 0.002 and other.reason.endswith("not chosen: " + said), p.table()


def test_a_timed_path_tracer_traces_the_bounces_its_plan_will(monkeypatch):
    # what _versus_default times must be the render the plan makes: a multiple-scattering row's plan traces
    # MS_BOUNCES collisions per path (Plan.bounces), so its timed render must too (it traced one)
    calls = []
    monkeypatch.setattr(volkit.montecarlo, "path_trace", lambda *a, **k: calls.append(k["max_bounces"]))
    ctx = types.SimpleNamespace(scene=None, width=4, height=4, reconstruct="trilinear", classify="post", backend="cpu")
    volkit._plan._full_render(ctx, None, 8, volkit._plan.MS_BOUNCES)()
    volkit._plan._full_render(ctx, None, 8)()
    assert calls == [volkit._plan.MS_BOUNCES, 1]


def test_the_default_candidates_error_is_measured_not_assumed():
    scene = BY_NAME["fog"]
    d = next(c for c in planned("fog").candidates if c.name == "default")
    ref, ref_error = reference(scene, SIZE, SIZE)
    actual = image_error(volkit.render(scene, SIZE, SIZE).radiance, ref, "rmse")
    # the preview is the image at 12x12: the measured error is the actual one up to the reference limit's own
    # error (Richardson's, < TOL / 20 by the check) and the planner's termination bias bound it adds on top
    assert ref_error < TOL / 20
    assert actual <= d.error + TOL / 20


def test_a_candidate_is_cut_only_when_its_cheapest_preview_is_slower_than_a_kept_plan():
    # branch and bound: no planned step exceeds 2 h0 and the image has at least the preview's rays, so the
    # preview's time at 2 h0 bounds the candidate's render time from below; a cut one must exceed PRUNE times
    # the fastest kept candidate of its moment, which is at least the fastest kept one of the finished table
    for name in ("fog", "blobs", "random_blobs-0"):
        p = planned(name)
        fastest = min(c.seconds for c in p.candidates if c.kept)
        for c in p.candidates:
            if "cannot be the fastest" in c.reason:
                assert not c.kept and not c.chosen and c.seconds > PRUNE * fastest, p.table()


def test_an_equal_scene_reuses_its_plan_and_a_changed_one_does_not():
    first = plan(load_scene("fog"), 8, 8, TOL)
    again = plan(load_scene("fog"), 8, 8, TOL)  # loaded anew: other objects, the same content
    assert "reused the plan" in again.notes[-1] and again.candidates == first.candidates
    changed = load_scene("fog")
    changed.background = (0.2, 0.0, 0.0)
    other = plan(changed, 8, 8, TOL)
    assert not any("reused" in n for n in other.notes)
    assert not any("reused" in n for n in plan(load_scene("fog"), 8, 8, TOL, cache=False).notes)


def test_a_tighter_tolerance_never_plans_a_larger_step():
    scene = BY_NAME["fog"]
    loose, tight = plan(scene, SIZE, SIZE, 1e-2), planned("fog")
    same = [c for c in tight.candidates if c.name == "front_to_back"][0], \
        [c for c in loose.candidates if c.name == "front_to_back"][0]
    assert same[0].step <= same[1].step  # error ~ h^p grows with h: a smaller error needs a smaller (or equal) step


def test_render_with_a_tolerance_renders_the_plan():
    scene = BY_NAME["random_blobs-0"]
    image = volkit.render(scene, SIZE, SIZE, tolerance=TOL)
    p = image.info["plan"]
    again = volkit.render(scene, SIZE, SIZE, **p.render_kwargs())
    np.testing.assert_array_equal(image.radiance, again.radiance)  # the same settings: the same pixels


@pytest.mark.parametrize("kw, match", [(dict(step=0.1), "step"), (dict(march="trapezoid"), "march"),
                                       (dict(threshold=0.0), "threshold")])
def test_tolerance_and_the_settings_it_chooses_are_not_combined(kw, match):
    with pytest.raises(VolkitError, match=f"planner choose {match}"):
        volkit.render(load_scene("constant"), 8, 8, tolerance=TOL, **kw)


@pytest.mark.parametrize("kw, match", [(dict(tolerance=0.0), "tolerance"), (dict(tolerance=TOL, metric="l2"), "metric"),
                                       (dict(tolerance=TOL, units="srgb"), "units"),
                                       (dict(tolerance=TOL, scattering="double"), "scattering")])
def test_bad_planner_arguments_are_named(kw, match):
    with pytest.raises(VolkitError, match=match):
        plan(load_scene("constant"), 8, 8, **kw)


def test_the_command_line_prints_the_plan(tmp_path, capsys):
    assert main(["render", "constant", "--size", "8x8", "--tolerance", "1e-3", "--out", str(tmp_path / "c.png"),
                 "--quiet"]) == 0
    out = capsys.readouterr().out
    assert "plan for constant 8x8" in out and "homogeneous: closed form exact" in out and (tmp_path / "c.png").exists()
    assert main(["render", "constant", "--size", "8x8", "--tolerance", "1e-3", "--step", "0.1",
                 "--out", str(tmp_path / "d.png")]) == 2


@pytest.mark.gpu
def test_the_gpu_plan_is_within_the_tolerance_of_the_converged_gpu_image(gpu_context):
    scene = generated_scenes(1, seed=3, n=16, kinds=["random_blobs"])[0]
    p = plan(scene, SIZE, SIZE, TOL, backend="gpu")
    image = p.render(scene)
    # the GPU's converged answer is its CPU twin's (the transfer function as its 256-entry table), float32 aside
    ref, ref_error = reference(scene, SIZE, SIZE, backend="gpu")
    assert ref_error < TOL / 20 and image.info["backend"] == "gpu"
    assert image_error(image.radiance, ref, "rmse") <= TOL, p.table()


@pytest.mark.gpu
def test_a_gpu_plan_of_a_lit_scene_drops_the_marchers_the_gpu_does_not_light(gpu_context):
    # the GPU lights front-to-back marching only: the planner must drop the other candidates with the engine's
    # reason instead of failing (it raised "GPU lighting supports front_to_back marching ..." from a preview)
    p = plan(LIT, 8, 8, TOL, backend="gpu", scattering="single")
    dropped = {c.name: c.reason for c in p.candidates if not c.kept}
    assert "GPU lighting supports front_to_back" in dropped["trapezoid"]
    assert p.method in ("front_to_back", "default", "shadow_2x", "skip_empty", "path_trace")  # all front-to-back


def lit_cube(sigma, albedo, n=8):
    """A homogeneous cube of extinction ``sigma`` (optical depth 2 sigma across) and grey albedo under a
    directional light of irradiance 1: multiple scattering grows with albedo x optical depth."""
    vol = volkit.Volume(np.ones((n, n, n)), spacing=2 / (n - 1), origin=(-1, -1, -1))
    tf = volkit.TransferFunction.from_points([0.0, 1.0], [sigma, sigma], [[0, 0, 0]] * 2,
                                             albedo=[[albedo] * 3] * 2)
    return volkit.Scene(vol, tf, volkit.Camera.orbit(distance=4.0, azimuth=30, elevation=25),
                        lights=(volkit.light.DirectionalLight(direction=(0.3, -1.0, 0.2), irradiance=(1.0, 1.0, 1.0)),),
                        name="lit_cube")


DENSE = lit_cube(4.0, 0.95)


@functools.lru_cache(maxsize=None)
def dense_reference():
    """The dense cube's converged multiple-scattering image: 400 spp of up to MS_BOUNCES collisions (CPU)."""
    import volkit.montecarlo as mc

    return mc.path_trace(DENSE, 8, 8, spp=400, max_bounces=volkit._plan.MS_BOUNCES, seed=99)


def test_a_dense_high_albedo_medium_is_path_traced_with_multiple_scattering():
    # albedo 0.95, optical depth 8 across: a path scatters ~1 / (1 - 0.95) = 20 times before it is absorbed, so
    # single scattering (the marchers' model) misses most of the light
    scene, tol = DENSE, 0.02
    p = plan(scene, 8, 8, tol)
    assert p.method == "path_trace" and p.bounces == volkit._plan.MS_BOUNCES and p.spp >= 1, p.table()
    dropped = {c.name: c for c in p.candidates if not c.kept}
    assert "misses multiple scattering" in dropped["front_to_back"].reason
    ref = dense_reference()
    single, single_error = reference(scene, 8, 8, tol=tol)
    # the break is real: the converged single-scattering image is off by more than the tolerance (the converged
    # path trace's own noise, rms stderr ~0.004 at 400 spp, cannot account for it)
    assert single_error < tol / 20 and image_error(single, ref.radiance) > tol
    noise_ref = float(np.sqrt(np.mean(ref.info["stderr"] ** 2)))
    assert noise_ref < tol / 4
    image = p.render(scene, seed=5)
    # statistically: E[err^2] = sigma^2 / spp + noise_ref^2, with spp chosen for sigma / sqrt(spp) = tol / 2 from
    # the pilot's variance: ~0.56 tol expected; the tolerance leaves a factor 1.8 for the pilot's estimate of sigma
    assert image_error(image.radiance, ref.radiance) <= tol, p.table()


def test_a_thin_medium_keeps_single_scattering_and_says_by_how_much():
    import volkit.montecarlo as mc

    scene, tol = lit_cube(0.02, 0.9), 2e-3
    p = plan(scene, 8, 8, tol)
    assert p.bounces is None and p.method != "path_trace", p.table()
    note = next(n for n in p.notes if n.startswith("single scattering suffices: multiple scattering adds <"))
    bound = float(note.split("adds < ")[1].split(" ")[0])
    assert bound <= tol / 2  # what it claims is within what a candidate may spend
    # and the single-scattering plan is within the tolerance of the converged multiple-scattering answer
    # (optical depth 0.04: further bounces add ~ albedo x tau = 4% of the single-scattered light, ~1e-4 here;
    # the reference's noise at 256 spp is ~7e-4 rms)
    ref = mc.path_trace(scene, 8, 8, spp=256, max_bounces=volkit._plan.MS_BOUNCES, seed=99)
    assert image_error(p.render(scene).radiance, ref.radiance) <= tol, p.table()


@pytest.mark.gpu
def test_a_gpu_plan_of_the_dense_medium_path_traces_multiple_scattering_on_the_gpu(gpu_context):
    # the GPU path tracer estimates the same transport with its own random numbers (a constant transfer function:
    # its 256-entry table is exact), so the CPU's converged image is the reference; the tolerance as above
    tol = 0.02
    p = plan(DENSE, 8, 8, tol, backend="gpu")
    assert p.method == "path_trace" and p.bounces == volkit._plan.MS_BOUNCES, p.table()
    image = p.render(DENSE, seed=5)
    assert image.info["backend"].startswith("gpu")
    assert image_error(image.radiance, dense_reference().radiance) <= tol, p.table()


def test_a_plan_predicted_to_take_long_warns_before_it_renders_and_names_the_single_scattering_model():
    # smoke_lit: multiple scattering adds about 0.19 to the lit marcher's image, far above a 1e-3 tolerance, so the
    # "auto" plan path traces with hundreds of thousands of samples per pixel (predicted over an hour at 16 x 16).
    # The warning comes before the render: turned into an error it stops volkit.render before any path is traced.
    scene = load_scene("smoke_lit")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(UserWarning, match=r"predicted to take .* s; for less, ask for scattering='single'"):
            volkit.render(scene, 16, 16, tolerance=1e-3)
    plan = volkit.plan(scene, 16, 16, tolerance=1e-3, scattering="single")
    assert plan.method != "path_trace" and plan.predicted_seconds < volkit._dispatch.LONG_PLAN_SECONDS


def test_scattering_needs_a_tolerance():
    with pytest.raises(VolkitError, match="needs tolerance="):
        volkit.render(load_scene("constant"), 4, 4, scattering="single")


SIDE = 20  # 20x20 pixels, 1200 channels: one bright channel is under 0.1% of them


def _max_trials(dist, trials, seed):
    """Monte Carlo of metric='max' sample counts (volkit._plan._spp_for, no rendering): an image of 1200 pixel
    channels, one bright one of per-sample sd 1 among dim ones of sd 0.1; each trial draws a 16-spp pilot
    pair's variance estimates, plans spp for a max error of 0.01 and draws the render's errors. Returns the
    failures (max |error| > 0.01) and the planned spp of each trial."""
    rng = np.random.default_rng(seed)
    n, pilot_spp, target = SIDE * SIDE * 3, 16, 0.01
    ctx = types.SimpleNamespace(metric="max", units="linear", width=SIDE, height=SIDE)
    runs = (np.zeros((SIDE, SIDE, 3)),) * 2
    sd = np.full(n, 0.1)
    sd[0] = 1.0
    failures, spps = 0, []
    for _ in range(trials):
        if dist == "normal":  # the sample variance of normal samples: sd^2 chi2(dof) / dof, dof = 2 (spp - 1)
            dof = 2 * (pilot_spp - 1)
            var = sd**2 * rng.chisquare(dof, n) / dof
            spp, _ = _spp_for(ctx, runs, pilot_spp, target, var.reshape(SIDE, SIDE, 3))
            err = rng.normal(0.0, sd / np.sqrt(spp))
        else:  # a path tracer's samples: mostly zero, an exponential contribution with probability q
            q = 0.2
            theta = sd / math.sqrt(2 * q - q * q)  # E[x^2] - E[x]^2 = 2 q theta^2 - q^2 theta^2 = sd^2
            x = np.where(rng.random((2 * pilot_spp, n)) < q, rng.exponential(1.0, (2 * pilot_spp, n)) * theta, 0.0)
            var = 0.5 * (np.var(x[:pilot_spp], axis=0, ddof=1) + np.var(x[pilot_spp:], axis=0, ddof=1))
            spp, _ = _spp_for(ctx, runs, pilot_spp, target, var.reshape(SIDE, SIDE, 3))
            k = rng.binomial(spp, q, n)  # the render's mean: k exponentials among spp samples (a gamma sum)
            err = np.where(k > 0, rng.gamma(np.maximum(k, 1), 1.0), 0.0) * theta / spp - q * theta
        failures += bool(np.max(np.abs(err)) > target)
        spps.append(spp)
    return failures, spps


@pytest.mark.parametrize("dist", ["normal", "zero_inflated_exponential"])
def test_the_max_metrics_sample_count_holds_its_stated_confidence(dist):
    # _spp_for claims P(max error > target) <= 2 MAX_MISS (the variance under-estimated, or a pixel off by more
    # than the union bound allows). Before, spp used the 99.9th percentile of the variance: the one bright channel
    # (0.08%) fell outside it and was planned at the dim ones' spp (its error's sd 1.3 x the target): 96 (normal)
    # and 28 (exponential) of these 200 trials failed.
    trials = 200
    failures, spps = _max_trials(dist, trials, seed=11)
    # if the true failure rate is p <= 2 MAX_MISS = 0.02, the count is binomial(200, p): mean <= 4, sd <= 2;
    # 4 + 3 sd = 10 is exceeded with probability < 0.3% (the union bound makes p far smaller still)
    assert failures <= 2 * MAX_MISS * trials + 3 * math.sqrt(2 * MAX_MISS * trials), (failures, np.median(spps))
    if dist == "normal":  # and not vacuous: spp is the bound's (z sd_max / t)^2 x dof / chi2_0.01(dof), no more
        z = NormalDist().inv_cdf(1 - MAX_MISS / (2 * SIDE * SIDE * 3))
        # the bright channel's variance estimate has median 0.978 (chi2(30) / 30), its median over 200 trials a
        # standard error of ~0.023; times 30 / chi2_0.01(30) = 2.01: the median spp is 1.83-2.10 (z / t)^2 (3 s.e.)
        assert 1.8 <= np.median(spps) / (z / 0.01) ** 2 <= 2.15, np.median(spps) / (z / 0.01) ** 2


def test_a_max_error_plan_with_multiple_scattering_meets_it_against_a_converged_path_trace():
    import volkit.montecarlo as mc

    # a homogeneous cube of optical depth 2 across, albedo 0.5, at 4x4 (the preview is the image): multiple
    # scattering forced; the plan promises max error <= tol / 2 with probability >= 98% (_max_spp)
    scene, tol = lit_cube(1.0, 0.5), 0.01
    p = plan(scene, 4, 4, tol, metric="max", scattering="multiple", cache=False)
    assert p.method == "path_trace" and p.bounces == volkit._plan.MS_BOUNCES, p.table()
    assert "union bound" in next(c for c in p.candidates if c.chosen).reason
    ref = mc.path_trace(scene, 4, 4, spp=4000, max_bounces=volkit._plan.MS_BOUNCES, seed=99)
    # the reference's own max error, by the same union bound over its 48 values at 99% (its stderr from 4000
    # samples: the chi-square factor is ~1.05, taken as 1.1)
    z = NormalDist().inv_cdf(1 - 0.01 / (2 * 48))
    ref_bound = z * float(np.max(ref.info["stderr"])) * math.sqrt(1.1)
    assert ref_bound < tol / 4  # the reference is converged enough to check a promise of tol / 2
    for seed in (1, 2, 3):  # each render within the promise, up to the reference's own error (triangle inequality)
        err = image_error(p.render(scene, seed=seed).radiance, ref.radiance, "max")
        assert err <= tol / 2 + ref_bound, (seed, err, p.table())
