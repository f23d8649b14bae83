"""Transfer functions and pre/post-classification (slides 22-25)."""

import numpy as np
import pytest

from volkit import TransferFunction, Volume, VolkitError
from volkit import classify as C
from volkit import reconstruct as R
from volkit.acquire import gaussian_blobs


def test_piecewise_linear_between_control_points():
    tf = TransferFunction.from_points([0.0, 0.5, 2.0], sigma_t=[0, 4, 1], emission=[[0, 0, 0], [1, 0, 0], [0, 0, 1]])
    s, e = tf(np.array([-1.0, 0.0, 0.25, 0.5, 1.25, 2.0, 3.0]))
    # Hand-computed: clamp below/above, linear in between.
    np.testing.assert_allclose(s, [0, 0, 2, 4, 2.5, 1, 1])
    np.testing.assert_allclose(e[:, 0], [0, 0, 0.5, 1, 0.5, 0, 0])
    np.testing.assert_allclose(e[:, 2], [0, 0, 0, 0, 0.5, 1, 1])
    assert e.shape == (7, 3)


def test_callable_transfer_function():
    tf = TransferFunction(lambda v: (2.0 * v, np.stack([v, v, v], -1)), domain=(0, 1), name="analytic")
    s, e = tf(np.array([0.25]))
    assert s[0] == 0.5 and e[0].tolist() == [0.25] * 3


@pytest.mark.parametrize(
    "args, match",
    [
        (([1.0, 0.0], [0, 1], [[0, 0, 0]] * 2), "strictly increasing"),
        (([0.0, 0.0], [0, 1], [[0, 0, 0]] * 2), "strictly increasing"),
        (([0.0], [0], [[0, 0, 0]]), "at least 2"),
        (([0.0, 1.0], [0, -1], [[0, 0, 0]] * 2), "sigma_t must be >= 0"),
        (([0.0, 1.0], [0, 1], [[0, 0, 0]] * 3), "emission must have shape"),
        (([0.0, np.nan], [0, 1], [[0, 0, 0]] * 2), "NaN"),
    ],
)
def test_bad_control_points(args, match):
    with pytest.raises(VolkitError, match=match):
        TransferFunction.from_points(*args)


def test_unknown_preset_lists_valid_names():
    with pytest.raises(VolkitError) as err:
        TransferFunction.preset("nope")
    for name in ("fire", "ramp", "ct_bone"):
        assert name in str(err.value)


def test_preset_rescaling_and_density():
    tf = TransferFunction.preset("ramp", domain=(10, 20), density=3.0)
    s, e = tf(np.array([10.0, 15.0, 20.0]))
    np.testing.assert_allclose(s, [0, 1.5, 3.0])
    np.testing.assert_allclose(e[:, 1], [0, 0.5, 1.0])


def test_table_and_tabulate_agree_at_nodes_and_converge():
    tf = TransferFunction.preset("fire")
    tab = tf.tabulate(256)
    x = np.linspace(0, 1, 256)
    np.testing.assert_allclose(tab(x)[0], tf(x)[0], atol=1e-14)
    # Between nodes the tabulated function deviates from the original only
    # where a control point falls between table nodes: at most slope * h / 2.
    xs = np.linspace(0, 1, 5001)
    slope = np.abs(np.diff(tf.points[1]) / np.diff(tf.points[0])).max()
    assert np.abs(tab(xs)[0] - tf(xs)[0]).max() <= slope * (1 / 255) / 2 + 1e-12


@pytest.mark.parametrize("filt", [R.trilinear, R.nearest])
def test_pre_and_post_agree_for_affine_transfer_functions(filt):
    # Linear filter and affine sigma_t: interpolating values then classifying equals classifying then
    # interpolating (linearity), up to rounding. The colour is opacity-weighted (sigma_t Lv / sigma_t, tests/
    # test_pre_weighted.py), a linear interpolation of Lv only where the weights are equal: constant sigma_t.
    vol = gaussian_blobs(shape=(12, 12, 12))
    pts = np.random.default_rng(0).uniform(-0.95, 0.95, (1000, 3))
    for sigma_t in ([0.5, 3.0], [2.0, 2.0]):
        tf = TransferFunction.from_points([0.0, 1.0], sigma_t=sigma_t, emission=[[0.1, 0.2, 0.3], [1.0, 0.5, 0.0]])
        v1, s1, e1 = C.post(vol, tf, pts, filt)
        v2, s2, e2 = C.pre(vol, tf, pts, filt)
        np.testing.assert_allclose(s1, s2, atol=1e-12)
        np.testing.assert_allclose(v1, v2, atol=0)
    np.testing.assert_allclose(e1, e2, atol=1e-12)


def test_pre_classification_misses_a_narrow_feature():
    # Where pre-classification breaks: a thin band around 0.5 between voxel values.
    # A 2-voxel ramp from 0 to 1: voxels are 0 and 1 (both transparent under
    # 'band'), so pre-classification sees sigma_t = 0 everywhere, while
    # post-classification finds the band in the middle of the cell.
    vol = Volume(np.stack([np.zeros((2, 2)), np.ones((2, 2))]), spacing=1.0)
    tf = TransferFunction.preset("band", density=1.0)  # peak sigma_t 6 at 0.5
    mid = np.array([[0.5, 0.5, 0.5]])
    assert C.pre(vol, tf, mid, R.trilinear)[1][0] == 0.0
    assert C.post(vol, tf, mid, R.trilinear)[1][0] == pytest.approx(6.0)


def test_classified_volume_cache_follows_the_transfer_function():
    vol = gaussian_blobs(shape=(8, 8, 8))
    a, b = TransferFunction.preset("ramp"), TransferFunction.preset("fire")
    ca, cb = C.classified_volume(vol, a), C.classified_volume(vol, b)
    assert ca is C.classified_volume(vol, a)
    assert not np.array_equal(ca.data, cb.data)
    assert ca.channels == 4


@pytest.mark.parametrize(
    "func, match",
    [
        (lambda v: (-v, np.stack([v, v, v], -1)), "negative"),
        (lambda v: (v * np.nan, np.stack([v, v, v], -1)), "NaN"),
        (lambda v: (v, v), "shapes"),
    ],
)
def test_analytic_transfer_function_output_is_checked(func, match):
    tf = TransferFunction(func, name="mine")
    with pytest.raises(VolkitError, match=match):
        tf(np.array([0.5, 1.0]))


def test_pre_classification_with_catmull_rom_stays_physical():
    # Where a method fails: Catmull-Rom's negative lobes overshoot below the voxel
    # values, so interpolated extinction could go negative and T exceed 1 (measured
    # before the clip: T up to 1.31 on ct_head). The clip keeps sigma_t, Lv >= 0.
    import volkit

    scene = volkit.load_scene("ct_head")
    img = volkit.render(scene, 24, 24, reconstruct="catmull_rom", classify="pre", threshold=0)
    assert img.transmittance.max() <= 1.0 and img.radiance.min() >= 0.0
    pts = np.random.default_rng(3).uniform(*scene.volume.bounds, (5000, 3))
    _, s, e = C.pre(scene.volume, scene.transfer, pts, R.catmull_rom)
    assert s.min() >= 0 and e.min() >= 0
    raw = R.catmull_rom(C.classified_volume(scene.volume, scene.transfer), pts)
    assert raw[..., 0].min() < 0  # the overshoot is real; the clip is what removes it
