"""The default step follows the transfer function under post-classification (volkit._render.default_step)."""

import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import volkit
from volkit import TransferFunction
from volkit._render import MAX_REFINEMENT, default_step, feature_width, resolve_step

sys.path.insert(0, str(Path(__file__).parent))
from test_preintegrate import _ramp_scene as _ramp  # noqa: E402 - data x / (nx - 1) on nodes 0 .. nx - 1: gradient 1 / (nx - 1)

YELLOW = [1.0, 0.8, 0.3]


def _spike(half_nodes, peak=8.0):
    """A hat of sigma_t with half width half_nodes / 255 around 128 / 255, its control points on the 256 table nodes."""
    c, h = 128 / 255, half_nodes / 255
    return TransferFunction.from_points([0, c - h, c, c + h, 1], [0, 0, peak, 0, 0], [YELLOW] * 5)


def test_smooth_presets_keep_the_grid_step():
    """The preset scenes keep half their smallest spacing (so their images are unchanged), except marschner_lobb,
    whose thin band (sigma_t 0 -> 16 over 0.03) is a sharp transfer function (its error at the grid step: 0.011
    RMSE against a converged render, 32 x 32). The scenes that take seconds to generate are left out here; measured,
    the rule asks for these multiples of the grid's step: ct_head 1.003 (at the limit), pet_head 8.9, smoke 13.9,
    ultrasound 6.2 (all kept), and blobs 25, fog 17, smoke_lit 20 (its scene file sets the step)."""
    changed = []
    for name in ("blobs", "constant", "fog", "marschner_lobb", "smoke_lit"):
        scene = volkit.load_scene(name)
        grid = 0.5 * float(scene.volume.spacing.min())
        if resolve_step(scene) != (scene.options.get("step") or grid):
            changed.append(name)
    assert changed == ["marschner_lobb"]


def test_the_new_default_integrates_a_spike_exactly_where_the_old_one_missed_it():
    """The rule's step w / G for a hat of half width w crossed at gradient G: the midpoint samples, whatever their
    offset, sum a hat to its area exactly (hats at the spacing of their half width sum to one), so the optical depth
    is exact: tau = 16 * peak * w in closed form, radiance Lv (1 - T) + T background. The old default (the grid's
    0.5, samples at the values (k + 1/2) / 32) sees T 0.60 against the true 0.13."""
    tf = _spike(4)
    scene = _ramp(tf)
    w = 4 / 255
    assert feature_width(tf) == pytest.approx(w, rel=1e-12)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no cap here
        step = resolve_step(scene)
    assert step == pytest.approx(16 * w, rel=1e-12) and step < 0.5
    tau = 16.0 * 8.0 * w
    new = volkit.render(scene, 4, 4, threshold=0, progress=False)
    old = volkit.render(scene, 4, 4, step=0.5, threshold=0, progress=False)
    assert np.allclose(new.transmittance, np.exp(-tau), rtol=0, atol=1e-12)
    expected = np.array(YELLOW) * (1 - np.exp(-tau)) + np.exp(-tau) * np.array(scene.background)
    assert np.allclose(new.radiance, expected, rtol=0, atol=1e-12)
    assert np.abs(old.transmittance - np.exp(-tau)).max() > 0.2


def test_the_rule_is_capped_and_says_why():
    """A spike one table cell wide on a steep ramp asks for more than MAX_REFINEMENT times the grid's samples."""
    scene = _ramp(_spike(1, peak=1.0), nx=5)  # gradient 1 / 4: the rule asks for (1 / 255) * 4, grid / 32
    grid = 0.5
    with pytest.warns(UserWarning, match="capped at .*preintegrated"):
        step = default_step(scene.volume, scene.transfer)
    assert step == grid / MAX_REFINEMENT


def test_preintegration_and_nearest_reconstruction_keep_the_grid_step():
    """Pre-integration integrates whole segments; nearest reconstruction is constant per voxel, so no transfer-function
    feature lies between two voxels' samples. Pre-classification takes the rule like post-classification (and like a
    classifier of one's own, which renders as the library's does)."""
    scene = _ramp(_spike(4))
    for classify in ("preintegrated", volkit.preintegrate.Preintegrated(n=64)):
        assert resolve_step(scene, classify=classify) == 0.5
    assert volkit.render(scene, 2, 2, reconstruct="nearest", progress=False).info["step"] == 0.5
    assert default_step(scene.volume) == 0.5  # no transfer function: the grid's rule
    rule = 16 * 4 / 255
    for classify in ("post", "pre", volkit.classify.pre):
        assert volkit.render(scene, 2, 2, classify=classify, progress=False).info["step"] == pytest.approx(rule, rel=1e-12)


def test_gpu_takes_the_same_default_step(gpu_context):
    """The GPU reads the rule on its 256-entry table, the CPU twin's transfer function: the same step."""
    from volkit import gpu

    scene = _ramp(_spike(4))
    img = gpu.render(scene, 4, 4, threshold=0)
    ref = volkit.render(gpu.cpu_twin(scene), 4, 4, threshold=0, progress=False)
    assert img.info["step"] == ref.info["step"] == pytest.approx(16 * 4 / 255, rel=1e-12)
    assert np.abs(img.radiance - ref.radiance).max() <= 2e-3
