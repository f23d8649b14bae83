"""GPU twin of the volumetric path tracer, checked statistically against the CPU.

The GPU draws its own random numbers, so agreement is statistical: per-pixel
z-scores (difference over the combined standard error) must pass a
chi-square test at alpha = 1e-3. Seeded, so each run is deterministic.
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
from test_montecarlo import ALPHA, _small_scene  # noqa: E402

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]



@pytest.mark.parametrize("lit, factor", [(False, 1.0), (True, 1.0), (True, 3.0)])
def test_one_bounce_gpu_path_tracer_against_the_marcher(lit, factor):
    # As on the CPU (test_montecarlo): one bounce estimates what the lit marcher
    # integrates; the marcher at a fine step is exact to far below the noise.
    # factor 3: an over-estimated majorant adds null collisions only, the mean stays.
    scene = _small_scene(lit)
    smax = factor * MC.majorant(gpu.cpu_twin(scene))
    img = MC.path_trace(scene, 6, 6, spp=600, max_bounces=1, seed=5, backend="gpu", sigma_max=smax)
    ref = volkit.render(gpu.cpu_twin(scene), 6, 6, step=0.005, threshold=0.0, shadow_step=0.005)
    se = img.info["stderr"]
    ok = se > 1e-9
    z = (img.radiance[ok] - ref.radiance[ok]) / se[ok]
    assert ok.sum() > 50
    assert stats.chi2.sf(np.sum(z * z), df=z.size) > ALPHA


def test_multiple_scattering_gpu_against_cpu_path_tracer():
    scene = _small_scene(True)
    g = MC.path_trace(scene, 8, 8, spp=800, max_bounces=8, seed=5, backend="gpu")
    c = MC.path_trace(gpu.cpu_twin(scene), 8, 8, spp=800, max_bounces=8, seed=6)
    z = (g.radiance - c.radiance) / np.sqrt(g.info["stderr"] ** 2 + c.info["stderr"] ** 2)
    assert stats.chi2.sf(np.sum(z * z), df=z.size) > ALPHA
    assert g.info["backend"] == "gpu-montecarlo"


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
