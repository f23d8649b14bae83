"""The lit marcher warns when its steps are optically thick (sigma_max * step > 1), and the warning is earned.

The scene has a closed form: a homogeneous box (extinction sigma, albedo a) seen by an
orthographic camera along +y and lit by a directional light travelling along +y too, so
a point at depth u behind the entry face is reached by light that crossed the same depth
u: ``L = a E / (4 pi) * sigma * int_0^l exp(-2 sigma u) du = a E (1 - exp(-2 sigma l)) / (8 pi)``.
The midpoint march holds the in-scattered light at its mid-interval value, so each
interval of optical depth x is weighted by ``2 exp(-x/2) / (1 + exp(-x)) = 1 / cosh(x/2)``
of its exact share: 31 % at the issue's x = 3.7, 99.2 % at x = 1/4.
"""

import warnings

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction
from volkit import light as Lt
from volkit import montecarlo as MC
from volkit.acquire import constant

SIGMA, ALBEDO, E = 20.0, 0.9, 5.0


def _lit_box():
    vol = constant(shape=(9, 9, 9), value=1.0)
    tf = TransferFunction.from_points([0, 1], [SIGMA, SIGMA], [[0.0] * 3] * 2, albedo=[[ALBEDO] * 3] * 2)
    cam = Camera(eye=(0, -4, 0), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=1.0)
    return Scene(vol, tf, cam, background=(0, 0, 0), lights=(Lt.DirectionalLight(direction=(0, 1, 0), irradiance=(E,) * 3),))


def _relative_error(img):
    length = 2.0  # the box [-1, 1]^3 along y
    exact = ALBEDO * E * (1 - np.exp(-2 * SIGMA * length)) / (8 * np.pi)
    return float(np.max(np.abs(img.radiance - exact)) / exact)


@pytest.mark.parametrize("backend", ["cpu", pytest.param("gpu", marks=pytest.mark.gpu)])
def test_optically_thick_steps_warn_and_name_the_fix(backend, request):
    if backend == "gpu":
        request.getfixturevalue("gpu_context")  # fails (never skips) without a context
    scene = _lit_box()
    smax = MC.majorant(scene)
    assert smax == pytest.approx(SIGMA)
    thick, fine = 3.7 / smax, 0.25 / smax
    with pytest.warns(UserWarning, match=r"optically thick.*step and shadow_step below "):
        coarse = volkit.render(scene, 4, 4, step=thick, threshold=0.0, backend=backend)
    assert _relative_error(coarse) > 0.5  # 1 - 1/cosh(1.85) = 0.69: the warning is earned
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # at the advised step: silent
        good = volkit.render(scene, 4, 4, step=fine, threshold=0.0, backend=backend)
    assert _relative_error(good) < 0.01  # 1 - 1/cosh(1/8) = 0.0078 (plus float32 on the GPU)
    with pytest.warns(UserWarning, match="shadow_step = "):
        volkit.render(scene, 2, 2, step=fine, shadow_step=thick, threshold=0.0, backend=backend)


def test_the_warning_threshold():
    assert not Lt.warn_thick_steps(2.0, 0.5, 0.5)
    with pytest.warns(UserWarning, match=r"sigma_max \* step = 1\.2"):
        assert Lt.warn_thick_steps(2.0, 0.6, 0.1)


def test_thickest_handles_multichannel_and_user_classifiers():
    """The warning's extinction estimate works where no majorant is known (lesson 11's lit soot).

    A two-channel soot/temperature volume under volkit.physical.classify used to crash the
    lit render inside the majorant (a 4D array handed to the transfer function as values).
    The estimate is the field's largest sigma_t at the voxel nodes; for a constant soot
    field it equals the exact extinction of the material.
    """
    from volkit import physical as P
    from volkit._render import _thickest

    soot, temp = 1e-3, 1200.0  # kg/m^3 and K, constant over the grid
    grid = constant(shape=(6, 6, 6), value=0.0)
    data = np.stack([np.full(grid.shape, soot), np.full(grid.shape, temp)], axis=-1)
    vol = grid.with_data(data)
    mat = P.SmokeMaterial()
    cam = Camera(eye=(0, -4, 0), target=(0, 0, 0), up=(0, 0, 1))
    scene = Scene(vol, mat, cam, lights=(Lt.DirectionalLight(direction=(0, 1, 0), irradiance=(1.0,) * 3),))
    exact = float(np.max(P.classify(vol, mat, np.zeros((1, 3)), volkit.reconstruct.trilinear)[1]))
    assert _thickest(scene, P.classify, "trilinear") == pytest.approx(exact, rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error" if exact * 0.05 <= 1 else "ignore")
        img = volkit.render(scene, 4, 4, classify=P.classify, step=0.05)
    assert np.all(np.isfinite(img.radiance))
