"""GPU twins of the adaptive marcher (volkit.accel.adaptive) and the stored-steps marcher
(volkit.accel.stored_steps) against the CPU.

Fails (never skips) without an OpenGL context; deselect knowingly with -m "not gpu".
Tolerances as in test_gpu.py (2e-3 max, 1e-4 mean): float32 rounding of each
contribution, and of T where it sets the next block's step (a relative change
of ~1e-7 in a step moves the samples by far less than the field varies).
"""

import numpy as np
import pytest

import volkit
from volkit import VolkitError, gpu
from volkit import accel as A

from gpu_parity import assert_gpu_parity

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
    assert_gpu_parity(g.radiance, c.radiance)
    # the same samples are taken, except where termination ties round differently
    assert np.mean(g.samples != c.samples) <= 0.01


def test_unsupported_adaptive_configurations():
    with pytest.raises(VolkitError, match="adaptive"):
        volkit.render(volkit.load_scene("blobs"), 8, 8, backend="gpu", march=A.adaptive(), reconstruct="nearest")
    with pytest.raises(VolkitError, match="GPU lighting supports"):
        volkit.render(volkit.load_scene("smoke_lit"), 8, 8, backend="gpu", march=A.adaptive())


@pytest.fixture(scope="module")
def sparse():
    # empty, thin and dense bricks: values below 0.05 are exactly transparent
    vol = volkit.acquire.gaussian_blobs(shape=(48, 48, 48), centers=[[-0.4, -0.3, 0.0], [0.45, 0.3, 0.2]], sigmas=[0.18, 0.15])
    tf = volkit.TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 12.0], [[0, 0, 0], [0.2, 0.1, 0.0], [1.0, 0.7, 0.3]])
    return volkit.Scene(vol, tf, volkit.Camera.orbit(distance=4.0, azimuth=30, elevation=20), background=(0.1, 0.1, 0.2))


@pytest.mark.parametrize("classify", ["post", "pre"])
@pytest.mark.parametrize("tau, threshold", [(0.1, 0.0), (0.02, 1e-3)])
def test_stored_steps_parity(sparse, classify, tau, threshold):
    """Same bricks, same intervals: the GPU walks them with a DDA in float32, the CPU looks them up in float64.
    Besides the contributions' rounding (test_gpu.py), the GPU leaves rounding slivers under 1e-4 step unmarched:
    sigma_t * 1e-4 * 0.02 <= 12 * 2e-6 per brick face, far inside 2e-3."""
    march = A.stored_steps(A.StepGrid(sparse, tau_max=tau, brick=6, classify=classify), max_factor=4.0)
    g = volkit.render(sparse, 48, 48, backend="gpu", march=march, threshold=threshold, step=0.02, classify=classify)
    c = volkit.render(gpu.cpu_twin(sparse), 48, 48, march=march, threshold=threshold, step=0.02, classify=classify)
    assert_gpu_parity(g.radiance, c.radiance)
    assert np.mean(g.samples != c.samples) <= 0.01
    plain = volkit.render(sparse, 48, 48, backend="gpu", threshold=threshold, step=0.02, classify=classify, skip_empty=False)
    assert g.samples.sum() < plain.samples.sum()  # no samples in empty bricks, long steps in thin ones


def test_unsupported_stored_steps_configurations(sparse):
    march = A.stored_steps(A.StepGrid(sparse))
    with pytest.raises(VolkitError, match="stored-steps"):
        volkit.render(sparse, 8, 8, backend="gpu", march=march, reconstruct="nearest")
    with pytest.raises(VolkitError, match="jitter"):
        volkit.render(sparse, 8, 8, backend="gpu", march=march, seed=3)


def test_stored_steps_bulk_parity():
    """Bulk bricks on the GPU: one interval per homogeneous brick, as on the CPU."""
    vol = volkit.acquire.generate("constant", shape=(33, 33, 33))
    g = np.abs(np.linspace(-1, 1, 33))
    inside = (g[:, None, None] <= 0.5) & (g[None, :, None] <= 0.5) & (g[None, None, :] <= 0.5)
    vol = volkit.Volume(inside.astype(float), vol.spacing, vol.origin)
    tf = volkit.TransferFunction.from_points([0.0, 0.2, 1.0], [0.0, 0.5, 2.0], [[0, 0, 0], [0.2, 0.3, 0.9], [1.0, 0.8, 0.3]])
    cube = volkit.Scene(vol, tf, volkit.Camera.orbit(distance=4.0, azimuth=25, elevation=30), background=(0.05, 0.05, 0.1))
    march = A.stored_steps(A.StepGrid(gpu.cpu_twin(cube), tau_max=0.05, brick=4, bulk=True))
    gimg = volkit.render(cube, 40, 40, backend="gpu", march=march, threshold=0.0, step=0.02)
    cimg = volkit.render(gpu.cpu_twin(cube), 40, 40, march=march, threshold=0.0, step=0.02)
    assert_gpu_parity(gimg.radiance, cimg.radiance)
    assert np.mean(gimg.samples != cimg.samples) <= 0.01
    plain = volkit.render(cube, 40, 40, backend="gpu", march=A.stored_steps(A.StepGrid(gpu.cpu_twin(cube), tau_max=0.05, brick=4)),
                          threshold=0.0, step=0.02)
    assert gimg.samples.sum() < 0.9 * plain.samples.sum()
