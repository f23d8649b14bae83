"""GPU twin of the ray-cast isosurface (volkit.iso.raycast_isosurface) against the CPU.

Fails (never skips) without an OpenGL context; deselect knowingly with -m "not gpu".
Tolerances: both sample at t_enter + k step and bisect 40 times, so the hit
distance differs by float32 rounding of the value (~1e-7 relative) divided
by the value's slope along the ray, plus the float32 resolution of t (~5e-7
at t ~ 4): 1e-4 covers all but grazing hits. A hit found by one renderer and
not the other needs a sample within float32 rounding of the level -- rare,
allowed on at most 0.5% of the pixels. The shading uses central differences
over two steps; float32 rounding moves the normal by ~1e-6, so where both hit
the colours agree within the parity tolerance 2e-3.
"""

import numpy as np
import pytest

import volkit
from volkit import VolkitError, gpu, iso

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]



@pytest.mark.parametrize("name, level, kw", [
    ("blobs", 0.5, dict()),
    ("marschner_lobb", 0.5, dict()),
    ("marschner_lobb", 0.4, dict(light_dir=(1.0, -0.5, -1.0), color=(0.3, 0.8, 0.4))),
    ("smoke_lit", 0.3, dict()),  # lights do not shade an isosurface: the same on both
])
def test_isosurface_parity(name, level, kw):
    scene = volkit.load_scene(name)
    march = iso.raycast_isosurface(level, **kw)
    g = volkit.render(scene, 48, 48, backend="gpu", march=march)
    c = volkit.render(gpu.cpu_twin(scene), 48, 48, march=march)
    hg, hc = g.transmittance == 0, c.transmittance == 0
    assert hc.sum() > 50
    assert np.mean(hg != hc) <= 0.005
    both = hg & hc
    assert np.abs(g.depth - c.depth)[both].max() <= 1e-4
    assert np.abs(g.radiance - c.radiance)[both].max() <= 2e-3
    # misses show the background, stored once in float32 (relative rounding 6e-8)
    np.testing.assert_allclose(g.radiance[~hg & ~hc], c.radiance[~hg & ~hc], rtol=1.2e-7, atol=0)


def test_custom_hit_functions_stay_on_the_cpu():
    march = iso.raycast_isosurface(0.5, hit=lambda *a, **k: iso.isosurface_hit(*a, **k))
    with pytest.raises(VolkitError, match="CPU only"):
        volkit.render(volkit.load_scene("blobs"), 8, 8, backend="gpu", march=march)
