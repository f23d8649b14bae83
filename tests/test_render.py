"""The CPU reference renderer: images, per-ray traces, stage swapping, bad input."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, render, trace, trace_pixel
from volkit import reconstruct as R
from volkit.acquire import constant, gaussian_blobs


@pytest.fixture(scope="module")
def blobs():
    return volkit.load_scene("blobs")


def test_constant_box_image_matches_closed_form():
    # Every pixel against L = Lv (1 - e^{-sigma l}) + e^{-sigma l} L_bg. The chord
    # for an orthographic camera looking down -z onto [-1, 1]^3 is exactly 2 for
    # pixels whose ray hits the top face, and 0 (background) for the others.
    vol = constant(shape=(4, 4, 4), value=1.0)
    tf = TransferFunction.from_points([0, 2], [1.5, 1.5], [[0.8, 0.6, 0.4]] * 2)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=3.0)
    bg = (0.1, 0.2, 0.4)
    scene = Scene(vol, tf, cam, background=bg)
    o, _ = cam.rays(30, 30)
    hit = (np.abs(o[..., 0]) <= 1) & (np.abs(o[..., 1]) <= 1)
    T = np.where(hit, np.exp(-1.5 * 2.0), 1.0)[..., None]
    expect = np.array([0.8, 0.6, 0.4]) * (1 - T) + T * np.array(bg)
    for march in ("closed_form", "front_to_back"):
        img = render(scene, 30, 30, march=march, threshold=0)
        np.testing.assert_allclose(img.radiance, expect, rtol=1e-6, atol=1e-12)
        np.testing.assert_allclose(img.transmittance, T[..., 0], rtol=1e-6)
    assert hit.any() and (~hit).any()


@pytest.mark.parametrize("march", ["front_to_back", "left_riemann", "trapezoid", "closed_form"])
@pytest.mark.parametrize("stages", [dict(), dict(reconstruct="nearest", classify="pre"), dict(reconstruct="catmull_rom")])
def test_trace_equals_rendered_pixel(blobs, march, stages):
    # The trace uses the very sample positions of the render, so the pixel and
    # the traced L agree to rounding, also with jitter.
    img = render(blobs, 24, 20, march=march, seed=7, **stages)
    for (x, y) in [(12, 10), (5, 3), (20, 17), (0, 0)]:
        rec = trace_pixel(blobs, x, y, 24, 20, seed=7, march=march, **stages)
        np.testing.assert_allclose(rec.L, img.radiance[y, x], rtol=0, atol=1e-12)
        assert rec.T == pytest.approx(img.transmittance[y, x], abs=1e-12)
        assert len(rec) == img.samples[y, x]


def test_record_is_consistent(blobs):
    rec = trace_pixel(blobs, 128, 128, 256, 256)
    assert len(rec) > 10
    # accumulated radiance is the running sum of contributions and ends at L (minus background if any)
    np.testing.assert_allclose(rec.radiance[-1] + (0 if rec.terminated else rec.T * rec.background), rec.L, atol=1e-12)
    # contribution_i = T_{i-1} (1 - exp(-sigma_i dt_i)) Lv_i
    T_before = np.concatenate([[1.0], rec.transmittance[:-1]])
    np.testing.assert_allclose(rec.contribution, (T_before * (1 - np.exp(-rec.sigma_t * rec.dt)))[:, None] * rec.emission, atol=1e-14)
    assert np.all(np.diff(rec.transmittance) <= 0)
    np.testing.assert_allclose(rec.position, rec.origin + rec.t[:, None] * rec.direction, atol=1e-14)
    csv = rec.to_csv().splitlines()
    assert csv[0].startswith("i,t,dt,position_x") and len(csv) == len(rec) + 1


def test_chunking_does_not_change_the_image(blobs):
    a = render(blobs, 20, 16, chunk=7)
    b = render(blobs, 20, 16, chunk=100000)
    np.testing.assert_allclose(a.radiance, b.radiance, atol=1e-14)


def test_student_stage_functions_plug_in(blobs):
    calls = {"reconstruct": 0, "classify": 0}

    def my_trilinear(volume, points):
        calls["reconstruct"] += 1
        return R.trilinear(volume, points)

    def my_post(volume, transfer, points, reconstruct):
        calls["classify"] += 1
        v = reconstruct(volume, points)
        s, e = transfer(v)
        return v, s, e

    a = render(blobs, 16, 16, reconstruct=my_trilinear, classify=my_post)
    b = render(blobs, 16, 16)
    np.testing.assert_array_equal(a.radiance, b.radiance)
    assert calls["reconstruct"] > 0 and calls["classify"] > 0


def test_camera_inside_volume_and_background_for_misses():
    vol = gaussian_blobs(shape=(16, 16, 16))
    tf = TransferFunction.preset("ramp", density=2.0)
    inside = Scene(vol, tf, Camera(eye=(0.0, 0.0, 0.9), target=(0, 0, 0), up=(0, 1, 0), fov=100))
    img = render(inside, 16, 16)
    assert np.all(np.isfinite(img.radiance)) and np.all(img.samples > 0)  # every ray starts inside
    away = Scene(vol, tf, Camera(eye=(0, 0, 5), target=(0, 0, 10), up=(0, 1, 0)), background=(0.3, 0.2, 0.1))
    img = render(away, 8, 8)
    np.testing.assert_array_equal(img.radiance, np.broadcast_to([0.3, 0.2, 0.1], (8, 8, 3)))
    np.testing.assert_array_equal(img.transmittance, 1.0)


def test_jitter_offsets_are_reproducible_and_uniform():
    from volkit._render import jitter_offsets

    a, b = jitter_offsets(64, 64, 3), jitter_offsets(64, 64, 3)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, jitter_offsets(64, 64, 4))
    assert a.min() >= 0 and a.max() < 1
    # chi-square test of uniformity over 16 bins (4096 samples): p > 1e-3
    from scipy.stats import chisquare

    counts, _ = np.histogram(a, bins=16, range=(0, 1))
    assert chisquare(counts).pvalue > 1e-3


def test_jittered_render_is_unbiased_on_average():
    # Averaging jittered renders over seeds converges to the fine-step render:
    # with a coarse step the un-jittered image has a systematic error, the mean
    # of 16 jittered ones is closer to the reference.
    scene = volkit.load_scene("blobs")
    ref = render(scene, 12, 12, step=0.005, threshold=0).radiance
    coarse = render(scene, 12, 12, step=0.25, threshold=0).radiance
    mean = np.mean([render(scene, 12, 12, step=0.25, threshold=0, seed=s).radiance for s in range(16)], axis=0)
    assert np.abs(mean - ref).mean() < np.abs(coarse - ref).mean()


def test_post_processing_keeps_linear_radiance(blobs):
    img = render(blobs, 8, 8, post="reinhard")
    d = img.display
    assert d.min() >= 0 and d.max() <= 1
    np.testing.assert_allclose(d, volkit.post.srgb(img.radiance / (1 + img.radiance)))
    assert img.to_uint8().dtype == np.uint8


@pytest.mark.parametrize(
    "kwargs, match",
    [(dict(step=0), "step"), (dict(width=0), "image size"), (dict(reconstruct="cubic"), "reconstruction filter"),
     (dict(classify="mid"), "classification"), (dict(march="euler"), "marcher"), (dict(backend="tpu"), "backend"),
     (dict(post="hdr"), "post-processing"), (dict(threshold=2), "threshold")],
)
def test_render_bad_input(blobs, kwargs, match):
    args = dict(width=8, height=8)
    args.update(kwargs)
    w, h = args.pop("width"), args.pop("height")
    with pytest.raises(VolkitError, match=match):
        render(blobs, w, h, **args)


def test_nan_from_a_custom_stage_is_reported_not_rendered(blobs):
    def broken(volume, points):
        return np.full(points.shape[:-1], np.nan)

    with pytest.raises(VolkitError, match="non-finite"):
        render(blobs, 8, 8, reconstruct=broken)


def test_scene_validation():
    vol = gaussian_blobs(shape=(4, 4, 4))
    tf = TransferFunction.preset("ramp")
    with pytest.raises(VolkitError, match="background"):
        Scene(vol, tf, Camera(), background=(1, 2))
    with pytest.raises(VolkitError, match="Volume"):
        Scene(np.zeros((4, 4, 4)), tf, Camera())
    with pytest.raises(VolkitError, match="direction"):
        trace(Scene(vol, tf, Camera()), (0, 0, 3), (0, 0, 0))


def test_auto_march_uses_the_closed_form_only_where_it_is_exact(blobs):
    # "Model no more than a scene needs": a homogeneous box takes one sample per ray.
    box = volkit.load_scene("constant")
    auto = render(box, 16, 16)
    marched = render(box, 16, 16, march="front_to_back", threshold=0)
    assert auto.info["march"] == "closed_form" and auto.samples.max() == 1
    np.testing.assert_allclose(auto.radiance, marched.radiance, atol=1e-12)
    assert render(blobs, 8, 8).info["march"] == "front_to_back"
    # a custom stage might not preserve constants: no shortcut then
    assert render(box, 4, 4, reconstruct=R.trilinear).info["march"] == "front_to_back"


def test_gpu_only_options_are_checked(blobs):
    with pytest.raises(VolkitError, match="only apply to backend='gpu'"):
        render(blobs, 4, 4, hardware_filter=True)
    with pytest.raises(VolkitError, match="unknown option"):
        render(blobs, 4, 4, backend="gpu", colour="red")
