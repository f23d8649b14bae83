"""Student stages checked at the render boundary: one clear error naming the stage, its contract, the bad sample."""

import numpy as np
import pytest

from volkit import Camera, Scene, TransferFunction, VolkitError, render, trace
from volkit import reconstruct as R
from volkit.acquire import gaussian_blobs
from volkit.march import MarchResult, front_to_back


@pytest.fixture(scope="module")
def scene():
    vol = gaussian_blobs(shape=(12, 12, 12))
    return Scene(vol, TransferFunction.preset("fire", density=2.0), Camera(eye=(0, 0, 4), up=(0, 1, 0)))


def post_with(sigma=None, emission=None, value=None, count=None):
    """A post-classification whose outputs can be replaced, to make a stage that breaks one rule."""

    def my_classify(volume, transfer, points, reconstruct):
        if count is not None:
            count.append(len(points))
        v = reconstruct(volume, points)
        s, e = transfer(v)
        return (v if value is None else value(v)), (s if sigma is None else sigma(s)), (e if emission is None else emission(e))

    return my_classify


def test_a_classify_with_negative_sigma_is_refused_naming_the_first_sample(scene):
    # before: sigma_t = -1 everywhere rendered T = e^{+chord} > 1 and a negative radiance, without a word
    with pytest.raises(VolkitError, match=r"classify stage my_classify returned sigma_t < 0 at sample 0 of 16 "
                                          r"\(point \[.*\]: sigma_t = -1\.0\); extinction is a density.*classify\(volume, transfer, points, reconstruct\)"):
        render(scene, 8, 8, classify=post_with(sigma=lambda s: np.full_like(s, -1.0)))


def test_a_nan_names_the_first_bad_sample(scene):
    def one_nan(e):
        e = e.copy()
        e[5, 1] = np.nan
        return e

    with pytest.raises(VolkitError, match=r"emission non-finite \(NaN or inf\) at sample 5 of 16"):
        render(scene, 8, 8, classify=post_with(emission=one_nan))


@pytest.mark.parametrize("bad, match", [
    (lambda points: points[..., 0], r"reconstruct stage bad\(points\) cannot be called.*expected reconstruct\(volume, points\)"),
    (lambda volume, points: R.trilinear(volume, points)[:, None], r"reconstruct stage bad returned values of shape \(16, 1\) "
                                                                  r"for 16 points; expected \(16,\)"),
    (lambda volume, points: R.trilinear(volume, points).reshape(-1)[:-1], r"shape \(15,\)"),
    (lambda volume, points: "text", r"not numbers"),
])
def test_reconstruct_of_the_wrong_signature_or_shape(scene, bad, match):
    bad.__name__ = "bad"
    with pytest.raises(VolkitError, match=match):
        render(scene, 8, 8, reconstruct=bad)


@pytest.mark.parametrize("bad, match", [
    (lambda volume, transfer, points: None, r"classify stage bad\(volume, transfer, points\) cannot be called"),
    (lambda volume, transfer, points, reconstruct: (reconstruct(volume, points), 1.0), r"returned a 2-tuple"),
    (lambda volume, transfer, points, reconstruct: transfer(reconstruct(volume, points)), r"returned a 2-tuple"),
    (lambda volume, transfer, points, reconstruct: (points, *transfer(reconstruct(volume, points))),
     r"classify stage bad returned value of shape \(16, 3\) for 16 points; expected \(16,\)"),
    (lambda volume, transfer, points, reconstruct: (np.zeros(16), np.zeros(16), np.zeros((16, 4))),
     r"emission of shape \(16, 4\) for 16 points; expected \(16, 3\)"),
    (lambda volume, transfer, points, reconstruct: volume.spacings, r"classify stage bad raised AttributeError: .*spacings"),
])
def test_classify_of_the_wrong_signature_or_output(scene, bad, match):
    bad.__name__ = "bad"
    with pytest.raises(VolkitError, match=match) as info:
        render(scene, 8, 8, classify=bad)
    assert "classify(volume, transfer, points, reconstruct)" in str(info.value)


def test_a_stage_error_keeps_the_students_traceback_as_its_cause(scene):
    def my_reconstruct(volume, points):
        return volume.data[points]  # an IndexError in the student's own line

    with pytest.raises(VolkitError, match="reconstruct stage my_reconstruct raised IndexError") as info:
        render(scene, 8, 8, reconstruct=my_reconstruct)
    assert isinstance(info.value.__cause__, IndexError)


def test_exercise_stubs_and_library_errors_pass_through(scene):
    def stub(volume, points):
        raise NotImplementedError("Exercise 1: implement trilinear in exercises/ex01_trilinear.py")

    with pytest.raises(NotImplementedError, match="Exercise 1"):
        render(scene, 8, 8, reconstruct=stub)


def test_a_marcher_of_the_wrong_signature_or_result(scene):
    def no_background(field, origins, directions, t_enter, t_exit, step):
        return None

    with pytest.raises(VolkitError, match=r"march stage no_background\(field, .*\) cannot be called.*expected march\("):
        render(scene, 8, 8, march=no_background)

    def tuple_march(field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None, record=False):
        return np.zeros((len(origins), 3)), np.ones(len(origins))

    with pytest.raises(VolkitError, match=r"march stage tuple_march returned a tuple without \['radiance'"):
        render(scene, 8, 8, march=tuple_march)

    def growing(field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None, record=False):
        res = front_to_back(field, origins, directions, t_enter, t_exit, step, background, threshold=threshold, jitter=jitter)
        return MarchResult(res.radiance, res.transmittance * 15.0, res.samples, res.terminated, res.depth)

    with pytest.raises(VolkitError, match=r"returned transmittance T = 1[45]\.\d+ for ray 0.*sigma_t < 0"):
        render(scene, 8, 8, march=growing)


def test_the_probe_costs_one_call_per_render_not_one_per_sample(scene):
    # A marcher that evaluates the field exactly once per chunk of rays: with 64 rays in chunks of 16 that is
    # 4 calls, so every call beyond them is validation. Exactly one extra call (16 probe points) is allowed.
    calls = []

    def once(field, origins, directions, t_enter, t_exit, step, background, *, threshold=0.0, jitter=None, record=False):
        _, s, e = field(origins + 0.5 * (t_enter + t_exit)[:, None] * directions)
        T = np.exp(-s * (t_exit - t_enter))
        n = len(origins)
        return MarchResult((1 - T)[:, None] * e, T, np.ones(n, dtype=np.int64), np.zeros(n, dtype=bool), t_exit)

    render(scene, 8, 8, march=once, classify=post_with(count=calls), chunk=16)
    assert calls == [16] + [16] * 4  # the probe, then one call per chunk


def test_a_four_channel_volume_with_post_names_the_classifiers_that_take_channels(scene):
    vol = scene.volume.with_data(np.repeat(scene.volume.data[..., None], 4, axis=-1))
    four = Scene(vol, scene.transfer, scene.camera)
    for classify in ("post", "pre"):
        with pytest.raises(VolkitError, match=r"4 channels.*volkit\.physical\.classify") as info:
            render(four, 8, 8, classify=classify, march="front_to_back")
        assert "reshape" not in str(info.value).split(";")[-1]


def test_trace_checks_its_stages_too(scene):
    with pytest.raises(VolkitError, match="sigma_t < 0"):
        trace(scene, (0, 0, 4), (0, 0, -1), classify=post_with(sigma=lambda s: s - 1.0))


def test_valid_custom_stages_render_as_the_library(scene):
    a = render(scene, 8, 8, classify=post_with(), reconstruct=lambda volume, points: R.trilinear(volume, points))
    b = render(scene, 8, 8)
    np.testing.assert_array_equal(a.radiance, b.radiance)
