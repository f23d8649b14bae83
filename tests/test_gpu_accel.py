"""GPU twin of the adaptive marcher (volkit.accel.adaptive) against the CPU.

Fails (does not skip) without an OpenGL context unless VOLKIT_ALLOW_NO_GPU=1.
Tolerances as in test_gpu.py (2e-3 max, 1e-4 mean): float32 rounding of each
contribution, and of T where it sets the next block's step (a relative change
of ~1e-7 in a step moves the samples by far less than the field varies).
"""

import numpy as np
import pytest

import volkit
from volkit import VolkitError, gpu
from volkit import accel as A

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]



@pytest.mark.parametrize("name, kw", [("blobs", dict(power=1.0, max_factor=4.0)),
                                      ("marschner_lobb", dict(power=0.5, max_factor=8.0, block=4)),
                                      ("fog", dict(power=1.0, max_factor=3.0))])
@pytest.mark.parametrize("threshold", [1e-3, 0.0])
def test_adaptive_parity(name, kw, threshold):
    scene = volkit.load_scene(name)
    march = A.adaptive(**kw)
    g = volkit.render(scene, 40, 40, backend="gpu", march=march, threshold=threshold)
    c = volkit.render(gpu.cpu_twin(scene), 40, 40, march=march, threshold=threshold)
    d = np.abs(g.radiance - c.radiance)
    assert d.max() <= 2e-3 and d.mean() <= 1e-4, (d.max(), d.mean())
    # the same samples are taken, except where termination ties round differently
    assert np.mean(g.samples != c.samples) <= 0.01


def test_unsupported_adaptive_configurations():
    with pytest.raises(VolkitError, match="adaptive"):
        volkit.render(volkit.load_scene("blobs"), 8, 8, backend="gpu", march=A.adaptive(), reconstruct="nearest")
    with pytest.raises(VolkitError, match="GPU lighting supports"):
        volkit.render(volkit.load_scene("smoke_lit"), 8, 8, backend="gpu", march=A.adaptive())
