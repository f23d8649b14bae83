"""Exercise 06, hidden tests (never shipped to students): a thin, high-contrast transfer function."""

import pytest

import volkit
from volkit.course.feedback import assert_images_close

EX = "ex06_composite"
pytestmark = pytest.mark.gpu


@pytest.mark.points(2)
def test_marschner_lobb_band(load_impl):
    from volkit import gpu

    ok, reason = gpu.available()
    if not ok:
        pytest.fail(f"no OpenGL context for the GPU exercise: {reason}")
    impl = load_impl(EX)
    scene = volkit.load_scene("marschner_lobb")
    got = impl.gpu_render(scene, 24, 24, slot="composite", threshold=0.0, march="front_to_back")
    ref = volkit.render(gpu.cpu_twin(scene), 24, 24, threshold=0.0, march="front_to_back", progress=False)
    # float32 rounding of each contribution (~1e-6 relative), contributions summing to < 1,
    # GLSL exp() to (3 + 2|x|) ulps: well below 1e-4 (see tests/exercises/test_ex06_composite.py).
    assert_images_close(got["radiance"], ref.radiance, atol=1e-4, name="marschner_lobb band, your composite()")
