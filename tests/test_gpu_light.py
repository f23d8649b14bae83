"""GPU lighting (single scattering with shadow rays) in parity with the CPU's volkit.light.

Runs on llvmpipe in CI and fails (never skips) without an OpenGL context. Tolerances as in test_gpu.py: float32 rounding
of each sample's contribution (~1e-6 relative) summed over a ray, plus at
most threshold * max radiance where the two renderers terminate a camera ray
or a shadow ray one sample apart (T within rounding of the threshold): with
radiance up to ~1.2 here, 2e-3 per pixel; such ties are rare, so the mean
stays below 1e-4.
"""

import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, gpu
from volkit import light as Lt
from volkit.acquire import constant, gaussian_blobs

from gpu_parity import assert_gpu_parity

pytestmark = [pytest.mark.gpu, pytest.mark.usefixtures("gpu_context")]



def _compare(scene, w=40, h=40, **kw):
    img = volkit.render(scene, w, h, backend="gpu", **kw)
    ref = volkit.render(gpu.cpu_twin(scene), w, h, **kw)
    assert_gpu_parity(img.radiance, ref.radiance)
    return img, ref


def _lit_blobs(lights, phase=None):
    vol = gaussian_blobs(shape=(24, 24, 24), centers=[[-0.3, 0, 0], [0.35, 0.2, 0.1]], sigmas=[0.25, 0.2])
    tf = TransferFunction.from_points([0, 0.05, 1], [0, 0, 8], [[0, 0, 0], [0.02, 0.01, 0], [0.1, 0.05, 0.0]],
                                      albedo=[[0.9, 0.8, 0.7]] * 3)
    return Scene(vol, tf, Camera.orbit(distance=4, azimuth=25, elevation=15), background=(0.05, 0.05, 0.1),
                 lights=tuple(lights), phase=phase)


@pytest.mark.parametrize("kw", [dict(), dict(threshold=0.0), dict(seed=3), dict(classify="pre"),
                                dict(shadow_step=0.1)])
def test_point_and_ambient_light_parity(kw):
    scene = _lit_blobs([Lt.PointLight(position=(1.5, -1.5, 2.0), intensity=(30, 25, 20)),
                        Lt.AmbientLight(radiance=(0.05, 0.06, 0.08))], phase=Lt.henyey_greenstein(0.4))
    img, ref = _compare(scene, **kw)
    assert ref.radiance.max() > 0.1  # the light really contributes


def test_directional_lights_and_backward_scattering():
    scene = _lit_blobs([Lt.DirectionalLight(direction=(0, 0, -1), irradiance=(2, 2, 2)),
                        Lt.DirectionalLight(direction=(1, 0, 0), irradiance=(0.5, 0.2, 0.1))],
                       phase=Lt.henyey_greenstein(-0.5))
    _compare(scene)


def test_homogeneous_box_uses_the_closed_form_on_both():
    vol = constant(shape=(6, 6, 6))
    tf = TransferFunction.from_points([0, 2], [1.2, 1.2], [[0, 0, 0]] * 2, albedo=[[0.8] * 3] * 2)
    scene = Scene(vol, tf, Camera.orbit(distance=4, azimuth=30, elevation=25),
                  lights=(Lt.PointLight(position=(0.5, 0.5, 2.5), intensity=(8, 8, 8)),))
    _compare(scene, threshold=0.0)


def test_the_smoke_lit_preset():
    _compare(volkit.load_scene("smoke_lit"), 32, 32)


def test_unsupported_lit_configurations_are_refused():
    scene = volkit.load_scene("smoke_lit")
    with pytest.raises(VolkitError, match="GPU lighting supports"):
        volkit.render(scene, 8, 8, backend="gpu", reconstruct="nearest")
    with pytest.raises(VolkitError, match="CPU only"):
        volkit.render(scene, 8, 8, backend="gpu", shadow=Lt.shadow_transmittance)


def test_renders_beyond_llvmpipes_loop_limit_are_refused_not_wrong():
    # llvmpipe silently ends a shader loop after 65535 iterations per pixel; a lit
    # render that could reach it is refused with the fix (measured: a 0.006 step on
    # smoke_lit came out 2e-2 off before the shadow loop was unrolled and guarded).
    # Other drivers have no such limit, and there the same render must go through.
    scene = volkit.load_scene("smoke_lit")
    if "llvmpipe" in gpu.default_renderer().ctx.info.get("GL_RENDERER", ""):
        with pytest.raises(VolkitError, match="loop"):
            volkit.render(scene, 8, 8, backend="gpu", step=0.002, shadow_step=0.002)
        with pytest.raises(VolkitError, match="loop limit"):
            volkit.render(volkit.load_scene("blobs"), 4, 4, backend="gpu", step=1e-5)
    else:
        _compare(scene, 4, 4, step=0.002, shadow_step=0.002, threshold=0.0)
    # a fine step that stays within the limit still matches the CPU
    _compare(scene, 16, 16, step=0.008, shadow_step=0.008, threshold=0.0)
