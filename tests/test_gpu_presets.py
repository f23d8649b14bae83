"""Every scene preset on the GPU against its CPU twin, and through each interval rule of the dispatch table.

Fails (never skips) without an OpenGL context; deselect knowingly with -m "not gpu".
Tolerances as in test_gpu.py, with the same derivation: float32 rounding of each
sample's contribution (~1e-6 relative, summed over a ray to at most ~1e-5), plus at
most threshold * max(Lv, background) where the two renderers stop a ray one sample
apart (T within rounding of the threshold, 1e-3 here; lit presets reach radiance ~1,
so 2e-3 covers camera and shadow rays). Such ties touch a few pixels, so the mean over
the image stays below 1e-4.
"""

import numpy as np
import pytest

import volkit
from volkit import gpu
from volkit.scenes import scene_names

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]
MAX_TOL, MEAN_TOL = 2e-3, 1e-4
W = H = 20


# presets whose acquisition is simulated (CT, PET, ultrasound) take seconds to load
SLOW = {"ct_head", "pet_head", "ultrasound"}


@pytest.mark.parametrize("name", [pytest.param(n, marks=pytest.mark.slow) if n in SLOW else n for n in scene_names()])
def test_preset_matches_its_cpu_twin(name):
    scene = volkit.load_scene(name)
    img = gpu.render(scene, W, H, seed=3)
    ref = volkit.render(gpu.cpu_twin(scene), W, H, seed=3)
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, (name, d.max(), d.mean())
    assert img.info["march"] == ref.info["march"]  # "auto" resolves the same way on both


@pytest.mark.parametrize("march", ["front_to_back", "left_riemann", "trapezoid", "closed_form"])
@pytest.mark.parametrize("reconstruct, classify", [("nearest", "pre"), ("catmull_rom", "post")])
def test_interval_rules_match_the_cpu(march, reconstruct, classify):
    scene = volkit.load_scene("marschner_lobb")
    kw = dict(march=march, reconstruct=reconstruct, classify=classify, seed=5)
    img = gpu.render(scene, W, H, **kw)
    ref = volkit.render(gpu.cpu_twin(scene), W, H, **kw)
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, (march, d.max(), d.mean())
    assert np.count_nonzero(img.samples != ref.samples) <= 2  # float32 ties of n = ceil(len / step + u)
