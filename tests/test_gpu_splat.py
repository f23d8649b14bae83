"""The GPU twin of object-order splatting against the numpy loop (volkit.splat.render(..., backend="gpu"))."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, gpu, splat
from volkit.acquire import constant

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]


@pytest.mark.parametrize("projection", ["perspective", "orthographic"])
def test_gpu_splatting_matches_the_numpy_loop(projection):
    """Same splats, same windows, same footprints: the two differ by float32 rounding. Each pixel sums a few
    hundred footprints of size <= 1 per sheet and composites tens of sheets, so with float32's 6e-8 relative
    rounding the result stays within 1e-5."""
    base = volkit.load_scene("blobs")
    cam = base.camera if projection == "perspective" else Camera(eye=(3, -2, 1.5), target=(0, 0, 0), up=(0, 0, 1),
                                                                  projection="orthographic", ortho_height=2.6)
    scene = Scene(base.volume, base.transfer, cam, base.background)
    c = splat.render(scene, 48, 40)
    g = splat.render(scene, 48, 40, backend="gpu")
    assert g.info["backend"] == "gpu-splatting" and g.info["splats"] == c.info["splats"]
    assert np.abs(g.radiance - c.radiance).max() <= 1e-5
    assert np.abs(g.transmittance - c.transmittance).max() <= 1e-5


def test_gpu_splatting_of_a_box_is_beers_law_and_leaves_no_blending_behind():
    vol = constant(shape=(9, 9, 9))
    tf = TransferFunction.from_points([0, 2], [0.8, 0.8], [[0.9, 0.6, 0.3]] * 2)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=2.5)
    scene = Scene(vol, tf, cam, background=(0.1, 0.2, 0.3))
    before = gpu.render(volkit.load_scene("blobs"), 16, 16)
    img = splat.render(scene, 40, 40, backend="gpu")
    o, _ = cam.rays(40, 40)
    interior = (np.abs(o[..., 0]) < 0.28) & (np.abs(o[..., 1]) < 0.28)
    # the bound of tests/test_splat.py's CPU test (footprint ripple and window truncation): 7e-4
    np.testing.assert_allclose(img.transmittance[interior], np.exp(-1.6), rtol=7e-4)
    after = gpu.render(volkit.load_scene("blobs"), 16, 16)  # the ray marcher does not blend: state restored
    np.testing.assert_array_equal(after.radiance, before.radiance)


def test_gpu_splatting_refuses_what_the_cpu_refuses():
    with pytest.raises(VolkitError, match="emission-absorption only"):
        splat.render(volkit.load_scene("smoke_lit"), 8, 8, backend="gpu")
    with pytest.raises(VolkitError, match="footprint"):
        splat.render(volkit.load_scene("blobs"), 8, 8, backend="gpu", footprint=0)
    with pytest.raises(VolkitError, match="backend"):
        splat.render(volkit.load_scene("blobs"), 8, 8, backend="tpu")
