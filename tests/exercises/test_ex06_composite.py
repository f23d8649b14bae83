"""Exercise 06: the GLSL compositing slot (public tests).

The student's ``composite`` snippet fills the slot of volkit's fragment-shader
ray marcher (:mod:`volkit.gpu`); the image is compared with the CPU
reference renderer on the scene the GPU sees (:func:`volkit.gpu.cpu_twin`:
the tabulated transfer function), an independent float64 implementation.

Tolerance: the GPU computes in float32. Each sample's contribution carries a
relative error of a few float32 ulps (~1e-6) and a ray's contributions sum to
at most ~1, so rounding stays below ~1e-5 per pixel (the bound the GPU
parity tests use); GLSL's ``exp`` is only specified to (3 + 2|x|) ulps, so we
allow 1e-4. Without early termination there are no threshold ties.
"""

import pytest

import volkit
from volkit.course.feedback import assert_images_close

EX = "ex06_composite"
pytestmark = pytest.mark.gpu


@pytest.fixture(scope="module")
def gpu_ok():
    from volkit import gpu

    ok, reason = gpu.available()
    if not ok:
        pytest.fail(f"no OpenGL context for the GPU exercise: {reason}")


def cpu_reference(scene, w, h, **kw):
    from volkit import gpu

    return volkit.render(gpu.cpu_twin(scene), w, h, march="front_to_back", progress=False, **kw)


@pytest.mark.points(3)
def test_blobs_match_the_cpu_reference(load_impl, gpu_ok):
    impl = load_impl(EX)
    scene = volkit.load_scene("blobs")
    got = impl.gpu_render(scene, 32, 32, slot="composite", threshold=0.0, march="front_to_back")
    ref = cpu_reference(scene, 32, 32, threshold=0.0)
    assert_images_close(got["radiance"], ref.radiance, atol=1e-4, name="GPU render with your composite() vs CPU reference")
    assert_images_close(got["transmittance"], ref.transmittance, atol=1e-4, name="transmittance with your composite()")


@pytest.mark.points(2)
def test_fog_matches_the_cpu_reference(load_impl, gpu_ok):
    impl = load_impl(EX)
    scene = volkit.load_scene("fog")
    got = impl.gpu_render(scene, 24, 24, slot="composite", threshold=0.0, march="front_to_back")
    ref = cpu_reference(scene, 24, 24, threshold=0.0)
    assert_images_close(got["radiance"], ref.radiance, atol=1e-4, name="fog: GPU with your composite() vs CPU reference")
