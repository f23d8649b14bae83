"""GPU twin of the volumetric path tracer, checked statistically against the CPU.

The GPU draws its own random numbers, so agreement is statistical: independent
seeded renders compared with tests/mc_stats.py's ``pooled_pvalue`` (t-tests of
tile means over the seeds, valid for heavy-tailed paths) at alpha = 1e-3.
Seeded, so each run is deterministic.
Fails (never skips) without an OpenGL context; deselect knowingly with -m "not gpu".
"""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

import volkit
from volkit import VolkitError, gpu
from volkit import montecarlo as MC

sys.path.insert(0, str(Path(__file__).parent))
from mc_stats import pooled_pvalue  # noqa: E402
from test_montecarlo import ALPHA, _peaked_scene, _small_scene, seeded_renders  # noqa: E402

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]



@pytest.mark.parametrize("lit, factor", [(False, 1.0), (True, 1.0), (True, 3.0)])
def test_one_bounce_gpu_path_tracer_against_the_marcher(lit, factor):
    # As on the CPU (test_montecarlo): one bounce estimates what the lit marcher
    # integrates; the marcher at a fine step is exact to far below the noise.
    # factor 3: an over-estimated majorant adds null collisions only, the mean stays.
    scene = _small_scene(lit)
    smax = factor * MC.majorant(gpu.cpu_twin(scene))
    ims = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=75, max_bounces=1, seed=s, backend="gpu", sigma_max=smax),
                         range(5, 13))
    ref = volkit.render(gpu.cpu_twin(scene), 6, 6, step=0.005, threshold=0.0, shadow_step=0.005)
    assert pooled_pvalue(ims, ref.radiance) > ALPHA


def test_a_peaked_phase_and_a_light_inside_on_the_gpu():
    # test_montecarlo's heavy-tailed case (g = 0.95, a point light inside the medium) on the GPU twin,
    # the same 8 seeds x 128 spp against the marcher, the same power against a 6 % bias.
    scene = _peaked_scene()
    ims = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=128, max_bounces=1, seed=s, backend="gpu"), range(40, 48))
    ref = volkit.render(gpu.cpu_twin(scene), 6, 6, step=0.01, threshold=0.0, shadow_step=0.01).radiance
    assert pooled_pvalue(ims, ref) > ALPHA
    assert pooled_pvalue(ims, 0.94 * ref) < ALPHA


def test_multiple_scattering_gpu_against_cpu_path_tracer():
    # 8 bounces: paths of many collisions, a long-tailed estimate. 8 GPU seeds against 8 CPU seeds,
    # 100 spp each (Welch's test per tile, pooled_pvalue).
    scene = _small_scene(True)
    twin = gpu.cpu_twin(scene)
    g = seeded_renders(lambda s: MC.path_trace(scene, 8, 8, spp=100, max_bounces=8, seed=s, backend="gpu"), range(5, 13))
    c = seeded_renders(lambda s: MC.path_trace(twin, 8, 8, spp=100, max_bounces=8, seed=s), range(105, 113))
    assert pooled_pvalue(g, c) > ALPHA
    assert MC.path_trace(scene, 2, 2, spp=1, seed=1, backend="gpu").info["backend"] == "gpu-montecarlo"


def test_local_majorants_on_the_gpu_give_the_global_image():
    # smoke_lit (three puffs: bricks of very different majorants), 8 bounces: the GPU with local majorants
    # (a DDA over the bricks in march_path.glsl) against the GPU with the global one, 8 seeds each
    # (Welch per tile, pooled_pvalue); it evaluates the field far less often, the mean is the same.
    scene = volkit.load_scene("smoke_lit")
    loc = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=48, max_bounces=8, seed=s, backend="gpu"), range(20, 28))
    glo = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=48, max_bounces=8, seed=s, backend="gpu",
                                                 majorants="global"), range(30, 38))
    assert pooled_pvalue(loc, glo) > ALPHA
    img = MC.path_trace(scene, 2, 2, spp=1, seed=1, backend="gpu")
    assert img.info["majorants"] == "local" and img.info["majorant_ratio"] <= 1 + 1e-5


@pytest.mark.parametrize("classify, recon", [("post", "trilinear"), ("pre", "trilinear"), ("post", "catmull_rom")])
def test_the_gpu_refuses_a_brick_majorant_below_the_extinction(classify, recon):
    # The shader reports the largest sigma_t / (its brick's majorant) it met. With the grid the GPU builds
    # (gpu_majorant_grid: the twin's transfer table, a one-voxel apron, float32 slack) it stays <= 1 and
    # comes close to 1 (the bricks are tight where the smoke is dense); with half of it, the image is refused.
    scene = volkit.load_scene("smoke_lit")
    twin = gpu.cpu_twin(scene)
    grid = MC.gpu_majorant_grid(scene, twin, classify, recon)
    assert grid.sigma.size > 1 and grid.sigma.mean() < 0.5 * grid.maximum
    img = MC._gpu_path_trace(scene, 8, 8, 8, 4, 1, recon, classify, grid)
    assert 0.5 < img.info["majorant_ratio"] <= 1 + 1e-5
    low = MC.MajorantGrid(0.5 * grid.sigma, grid.brick, grid.volume)
    with pytest.raises(VolkitError, match="times the majorant of its brick"):
        MC._gpu_path_trace(scene, 8, 8, 8, 4, 1, recon, classify, low)


def test_gpu_path_tracer_is_seeded():
    scene = _small_scene(True)
    a = MC.path_trace(scene, 5, 5, spp=16, max_bounces=4, seed=2, backend="gpu")
    b = MC.path_trace(scene, 5, 5, spp=16, max_bounces=4, seed=2, backend="gpu")
    c = MC.path_trace(scene, 5, 5, spp=16, max_bounces=4, seed=3, backend="gpu")
    np.testing.assert_array_equal(a.radiance, b.radiance)
    assert not np.array_equal(a.radiance, c.radiance)


@pytest.mark.parametrize("factor", [0.25, 0.5])
def test_an_under_estimated_majorant_is_refused_on_the_gpu(factor):
    # Regression: on smoke_lit at 0.25 x the majorant the GPU returned a mean 0.84 of
    # the correct one with negative pixels, at 0.5 x -1.9 % (3 sigma), without an error.
    scene = volkit.load_scene("smoke_lit")
    smax = MC.majorant(gpu.cpu_twin(scene))
    with pytest.raises(VolkitError, match="raise sigma_max to at least"):
        MC.path_trace(scene, 4, 4, spp=4, max_bounces=2, seed=1, backend="gpu", sigma_max=factor * smax)


@pytest.mark.parametrize("factor", [0.25, 0.5])
def test_the_gpu_reports_an_extinction_above_its_majorant(factor):
    # Past the up-front check (as a custom slot or a filter without a bound would be),
    # the shader records the largest sigma_t its trackers met and Python refuses the image.
    scene = volkit.load_scene("smoke_lit")
    smax = MC.majorant(gpu.cpu_twin(scene))
    with pytest.raises(VolkitError, match="exceeds the majorant.*raise sigma_max"):
        MC._gpu_path_trace(scene, 8, 8, 8, 2, 1, "trilinear", "post", factor * smax)
    img = MC._gpu_path_trace(scene, 8, 8, 8, 2, 1, "trilinear", "post", smax)
    assert 0.5 * smax < img.info["sigma_seen"] <= smax * (1 + 1e-5)  # it met dense smoke, none above the bound


def test_python_stages_stay_on_the_cpu():
    with pytest.raises(VolkitError, match="stage names"):
        MC.path_trace(_small_scene(False), 4, 4, spp=2, backend="gpu", reconstruct=volkit.reconstruct.trilinear)


def test_many_samples_per_pixel_stay_unbiased():
    # Regression: llvmpipe ends a loop after 65535 iterations per pixel; at 1024 spp
    # and 16 bounces the tracking loop passed that and the smoke came out ~30% too
    # dark. The GPU path tracer now splits the samples into passes.
    scene = volkit.load_scene("smoke_lit")
    g = MC.path_trace(scene, 10, 10, spp=1024, max_bounces=16, seed=1, backend="gpu")
    c = MC.path_trace(gpu.cpu_twin(scene), 10, 10, spp=512, max_bounces=16, seed=2)
    assert g.info["passes"] > 1
    se = np.sqrt(g.info["stderr"] ** 2 + c.info["stderr"] ** 2)
    ok = se > 1e-9
    z = (g.radiance[ok] - c.radiance[ok]) / se[ok]
    assert stats.chi2.sf(np.sum(z * z), df=z.size) > ALPHA


def _pass(scene, seed, first, n, smax):
    """Samples first .. first + n - 1 of every pixel in one pass: their per-pixel sum of L."""
    spec = MC.PathTracePass(spp=first + n, max_bounces=4, seed=seed, sigma_max=smax, first=np.full((6, 6), first),
                            budget=gpu.default_renderer().loop_budget())
    info = gpu.render(scene, 6, 6, march=spec).info
    assert np.all(info["done"] == n)
    return info["sums"]


def test_neighbouring_seeds_do_not_share_random_streams():
    # Regression: pass p of seed s was seeded with s * 7919 + p, so seed 0's pass 7919 drew
    # exactly seed 1's pass-0 numbers (bitwise equal images). Streams now come from a
    # bijective hash of (pixel, sample index, seed, counter): seed 0's samples 7919.. and
    # seed 1's samples 0.. are different paths, and a sample is the same whichever pass runs it.
    scene = _small_scene(True)
    smax = MC.majorant(gpu.cpu_twin(scene))
    a, b = _pass(scene, 0, 7919, 4, smax), _pass(scene, 1, 0, 4, smax)
    np.testing.assert_array_equal(a, _pass(scene, 0, 7919, 4, smax))  # deterministic
    backdrop = 4 * np.asarray(scene.background)  # four escaped camera rays: the same in any stream
    seen = ~(np.isclose(a, backdrop) & np.isclose(b, backdrop)).all(axis=-1)
    assert seen.sum() > 10 and np.mean((a != b).any(axis=-1)[seen]) > 0.9  # shared streams: 0
    both = _pass(scene, 0, 7919, 2, smax) + _pass(scene, 0, 7921, 2, smax)  # the same samples in two passes
    np.testing.assert_allclose(both, a, rtol=1e-5, atol=1e-6)  # float32 sums in another order


def test_passes_cut_by_the_loop_budget_give_the_same_estimate():
    # A pass stops a pixel when its loop budget is spent, drops the sample in flight and
    # redoes it next pass from the same index and random stream: every sample is computed
    # once, so a budget of 300 iterations (many passes) gives the one-pass image up to
    # float32 summation order.
    scene = _small_scene(True)
    smax = MC.majorant(gpu.cpu_twin(scene))
    one = MC._gpu_path_trace(scene, 5, 5, 64, 8, 3, "trilinear", "post", smax)
    many = MC._gpu_path_trace(scene, 5, 5, 64, 8, 3, "trilinear", "post", smax, budget=300)
    assert one.info["passes"] == 1 and many.info["passes"] > 3
    np.testing.assert_allclose(many.radiance, one.radiance, rtol=1e-5, atol=1e-7)
    with pytest.raises(VolkitError, match="lower max_bounces"):  # a budget no single path fits in
        MC._gpu_path_trace(scene, 5, 5, 4, 8, 3, "trilinear", "post", smax, budget=2)


@pytest.mark.slow
def test_a_dense_scene_at_64_bounces_is_rendered_and_matches_the_cpu():
    # Regression: passes were sized by a bound 600-1300x the measured loop count, so this
    # scene (sigma_t up to 25, albedo 0.95) was refused at 64 bounces ("~34000 tracking
    # steps per sample"). Now passes end where the shader's own iteration count reaches
    # the driver's cap, and the estimate matches the CPU's (per-pixel chi-square: light-tailed here, the light is
    # outside the medium and roulette keeps every weight <= 1; pooled_pvalue would need 8 renders per engine,
    # 4x the time of this slow test). One z per pixel, not per channel: the channels come from the same paths
    # (here nearly the same numbers), so 27 channel z-scores are 9 independent ones counted three times and
    # their chi-square with 27 degrees of freedom fails a correct renderer far more often than alpha. The
    # channels' mean has a standard error of at most the mean of theirs (the triangle inequality): conservative.
    base = _small_scene(True)
    tf = volkit.TransferFunction.from_points([0, 1], [0, 25.0], [[0.0] * 3] * 2, albedo=[[0.95] * 3] * 2)
    scene = volkit.Scene(base.volume, tf, base.camera, background=base.background, lights=base.lights, phase=base.phase)
    g = MC.path_trace(scene, 3, 3, spp=512, max_bounces=64, seed=5, backend="gpu")
    c = MC.path_trace(gpu.cpu_twin(scene), 3, 3, spp=512, max_bounces=64, seed=6)
    se = np.sqrt(g.info["stderr"].mean(axis=-1) ** 2 + c.info["stderr"].mean(axis=-1) ** 2)
    z = (g.radiance.mean(axis=-1) - c.radiance.mean(axis=-1)) / se
    assert stats.chi2.sf(np.sum(z * z), df=z.size) > ALPHA


def test_residual_ratio_tracking_on_the_gpu_agrees_with_numpy():
    # Residual ratio-tracked shadow rays (march_path.glsl, u_residual) against the numpy twin
    # (residual_ratio_tracking_transmittance) on test_residual_tracking's thick smoke, 4 bounces, 6 seeds
    # each (Welch per tile, pooled_pvalue). (Residual = ratio tracking's image: test_residual_tracking, numpy.)
    from test_residual_tracking import thick_smoke

    scene = thick_smoke()
    twin = gpu.cpu_twin(scene)
    g = seeded_renders(lambda s: MC.path_trace(scene, 6, 6, spp=24, max_bounces=4, seed=s, backend="gpu",
                                               transmittance="residual"), range(5, 11))
    c = seeded_renders(lambda s: MC.path_trace(twin, 6, 6, spp=24, max_bounces=4, seed=s, transmittance="residual"),
                       range(105, 111))
    assert pooled_pvalue(g, c) > ALPHA
    img = MC.path_trace(scene, 2, 2, spp=1, seed=1, backend="gpu", transmittance="residual", majorants="global")
    assert img.info["transmittance"] == "residual" and "residual_ratio" not in img.info


def test_the_gpu_refuses_a_residual_majorant_below_the_deviation():
    # The shader reports the largest |sigma_t - sigma_c| / sigma_r of its shadow rays where it exceeds 1. With the
    # GPU's own residuals (gpu_tracking_residuals: minorants, float32 margins) nothing is refused; with half of
    # each residual the deviation exceeds it at some collision and the image is refused by name.
    # (Pre-classification and Catmull-Rom bounds: test_residual_tracking, on the CPU.)
    from test_residual_tracking import thick_smoke

    classify, recon = "post", "trilinear"
    scene = thick_smoke()
    twin = gpu.cpu_twin(scene)
    grid = MC.gpu_majorant_grid(scene, twin, classify, recon)
    control, residual = MC.gpu_tracking_residuals(scene, twin, grid, classify, recon)
    assert np.all(control.sigma > 0) and np.all(residual.sigma < 0.5 * grid.sigma)  # thick, little variation
    img = MC._gpu_path_trace(scene, 6, 6, 8, 2, 1, recon, classify, grid, residuals=(control, residual))
    assert np.all(np.isfinite(img.radiance)) and img.info["transmittance"] == "residual"
    low = MC.MajorantGrid(0.5 * residual.sigma, residual.brick, residual.volume)
    with pytest.raises(VolkitError, match="times the residual majorant of its brick"):
        MC._gpu_path_trace(scene, 6, 6, 8, 2, 1, recon, classify, grid, residuals=(control, low))
