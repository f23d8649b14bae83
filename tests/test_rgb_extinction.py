"""Coloured extinction (RGB sigma_t, issue 12): a medium that tints what lies behind it, on both engines.

Closed form (slide 31, per channel): a homogeneous slab of extinction ``(a, b, c)``, radiance ``Lv`` and thickness
``d`` in front of a background ``B`` gives ``L_c = Lv_c (1 - exp(-sigma_c d)) + exp(-sigma_c d) B_c``. The marchers
multiply one ``exp(-sigma_c dt)`` per interval: in float64 that is the closed form to a few ulp per interval; in
float32 on the GPU each interval adds at most ~2 ulp for exp, 0.5 for the product and the rounding of dt
(~6e-8 absolute, times sigma), so n intervals stay within n * 6e-7 relative (measured ~1.1e-6 for n = 8, the bound
4.8e-6). An extinction (s, s, s) must render as the scalar s: the same numbers up to the order of the float64 sums.
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError, gpu
from volkit.acquire import constant, gaussian_blobs
from volkit.march import RGB_MARCHERS

from gpu_parity import assert_gpu_parity

SIG = np.array([0.3, 1.1, 2.5])
LV = np.array([0.2, 0.5, 0.9])
D = 0.8  # the slab's thickness along the camera rays
BG = (1.0, 1.0, 1.0)


def _slab(sigma=SIG, emission=LV, **kw):
    vol = constant(shape=(5, 5, 5), bounds=((-1.0, -1.0, -0.5 * D), (1.0, 1.0, 0.5 * D)))
    tf = TransferFunction.from_points([0, 2], [sigma, sigma], [emission, emission], **kw)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.0)
    return Scene(vol, tf, cam, background=BG)


def _closed_form(sigma=SIG, emission=LV):
    T = np.exp(-np.asarray(sigma) * D)
    return np.asarray(emission) * (1 - T) + T * np.asarray(BG), T


def _blobs(tf_sigma):
    vol = gaussian_blobs(shape=(12, 12, 12), centers=[[-0.2, 0.1, 0.0], [0.3, -0.2, 0.1]], sigmas=[0.25, 0.2])
    tf = TransferFunction.from_points([0, 0.1, 1], tf_sigma, [[0, 0, 0], [0.3, 0.2, 0.1], [0.9, 0.6, 0.2]])
    return Scene(vol, tf, Camera.orbit(distance=3.5, azimuth=30, elevation=20), background=(0.2, 0.3, 0.4))


def test_a_tinting_slab_transmits_exp_minus_sigma_d_per_channel_with_every_carrying_marcher():
    scene = _slab()
    assert scene.transfer.rgb_extinction
    want, T = _closed_form()
    assert set(RGB_MARCHERS) == {"front_to_back", "left_riemann", "trapezoid", "closed_form"}
    for march in RGB_MARCHERS:
        img = volkit.render(scene, 4, 4, march=march, threshold=0.0)
        assert img.transmittance.shape == (4, 4, 3)
        np.testing.assert_allclose(img.radiance, np.broadcast_to(want, (4, 4, 3)), rtol=1e-13, err_msg=march)
        np.testing.assert_allclose(img.transmittance, np.broadcast_to(T, (4, 4, 3)), rtol=1e-13, err_msg=march)
    # the tint: red passes 79 %, blue 14 %; no single extinction does both
    assert T[0] > 0.75 and T[2] < 0.14


def test_an_rgb_extinction_s_s_s_renders_as_the_scalar_s():
    s = [0.0, 0.5, 6.0]
    scalar, rgb = _blobs(s), _blobs(np.repeat(np.asarray(s)[:, None], 3, axis=1))
    assert not scalar.transfer.rgb_extinction and rgb.transfer.rgb_extinction
    for kw in (dict(seed=3), dict(threshold=0.2, march="trapezoid")):  # jitter; early termination mid-volume
        a, b = volkit.render(scalar, 12, 12, **kw), volkit.render(rgb, 12, 12, **kw)
        np.testing.assert_allclose(b.radiance, a.radiance, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(b.transmittance, np.repeat(a.transmittance[..., None], 3, axis=-1), rtol=1e-12,
                                   atol=1e-15)
        np.testing.assert_array_equal(b.samples, a.samples)
        np.testing.assert_array_equal(b.depth, a.depth)
    assert a.info["samples"] < volkit.render(scalar, 12, 12, threshold=0.0, march="trapezoid").info["samples"]


def test_early_termination_waits_for_the_last_channel_below_the_threshold():
    # red alone stays clear (T_r = 0.79): the ray goes on and red sees the background; blue's T = exp(-16) ~ 1e-7
    sigma = np.array([0.3, 12.0, 20.0])
    img = volkit.render(_slab(sigma), 4, 4, march="front_to_back", threshold=1e-3)
    want, _ = _closed_form(sigma)
    np.testing.assert_allclose(img.radiance, np.broadcast_to(want, (4, 4, 3)), rtol=1e-13)
    np.testing.assert_array_equal(img.samples, volkit.render(_slab(sigma), 4, 4, march="front_to_back", threshold=0.0).samples)
    # every channel below: the ray stops (no background); the dropped light is below threshold * max(Lv, B) = 1e-3
    sigma = np.array([20.0, 25.0, 30.0])
    img = volkit.render(_slab(sigma), 4, 4, march="front_to_back", threshold=1e-3)
    full = volkit.render(_slab(sigma), 4, 4, march="front_to_back", threshold=0.0)
    assert img.samples.max() < full.samples.min()
    assert np.all(img.transmittance.max(axis=-1) < 1e-3)
    assert 0 < np.abs(full.radiance - img.radiance).max() <= 1e-3


def test_trace_records_one_transmittance_per_channel_and_ends_at_the_rendered_pixel():
    scene = _blobs([[0, 0, 0], [0.2, 0.5, 1.0], [2.0, 4.0, 8.0]])
    img = volkit.render(scene, 8, 8)
    rec = volkit.trace_pixel(scene, 4, 3, 8, 8)
    assert rec.transmittance.shape == (len(rec), 3) and rec.sigma_t.shape == (len(rec), 3)
    np.testing.assert_allclose(rec.L, img.radiance[3, 4], rtol=1e-12)
    np.testing.assert_allclose(rec.T, img.transmittance[3, 4], rtol=1e-12)
    np.testing.assert_allclose(rec.transmittance[-1], rec.T, rtol=1e-12)
    header = rec.to_csv().splitlines()[0].split(",")
    assert {"sigma_t_r", "sigma_t_b", "transmittance_g"} <= set(header) and "sigma_t" not in header
    assert len(rec.to_json()["T"]) == 3


def test_the_ray_figure_draws_sigma_t_and_t_per_channel():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from volkit.figures import ray_figure

    scene = _blobs([[0, 0, 0], [0.2, 0.5, 1.0], [2.0, 4.0, 8.0]])
    img = volkit.render(scene, 8, 8)
    rec = volkit.trace_pixel(scene, 4, 3, 8, 8)
    fig = ray_figure(img, rec, (4, 3))
    try:
        ax_t = next(ax for ax in fig.axes if ax.get_ylabel() == "T after sample")
        steps = [ln for ln in ax_t.lines if len(ln.get_xdata()) == len(rec) + 1]
        assert len(steps) == 3  # one step curve per channel, each ending at that channel's T
        np.testing.assert_allclose([ln.get_ydata()[-1] for ln in steps], rec.T, rtol=1e-12)
    finally:
        plt.close(fig)


def test_an_analytic_transfer_function_may_return_an_rgb_extinction():
    points = _slab()
    tf = TransferFunction(lambda v: (np.multiply.outer(np.ones_like(v), SIG), np.multiply.outer(np.ones_like(v), LV)),
                          domain=(0, 2), name="tint")
    assert tf.rgb_extinction
    img = volkit.render(Scene(points.volume, tf, points.camera, background=BG), 4, 4)
    np.testing.assert_allclose(img.radiance, volkit.render(points, 4, 4).radiance, rtol=1e-13)


def test_a_classifier_of_ones_own_may_return_an_rgb_extinction():
    # the boundary's probe (volkit._validate.check_stages) sees sigma_t of shape (N, 3) and the render marches per
    # channel: the scalar slab's classifier with the extinction scaled per channel gives the closed form
    scene = _slab(sigma=1.0)
    assert not scene.transfer.rgb_extinction

    def tinted(volume, transfer, points, reconstruct):
        value, sigma, emission = volkit.classify.post(volume, transfer, points, reconstruct)
        return value, sigma[:, None] * SIG, emission

    img = volkit.render(scene, 4, 4, classify=tinted, march="front_to_back", threshold=0.0)
    want, T = _closed_form()
    np.testing.assert_allclose(img.radiance, np.broadcast_to(want, (4, 4, 3)), rtol=1e-13)
    with pytest.raises(VolkitError, match=r"^the classification gives one extinction .* march='mip' carries one"):
        volkit.render(scene, 4, 4, classify=tinted, march="mip")


def test_a_scene_file_gives_an_rgb_extinction_as_rgb_control_points(tmp_path):
    text = (volkit.scenes.scene_path("constant").read_text()
            .replace("sigma_t = [1.5, 1.5]", "sigma_t = [[0.3, 1.1, 2.5], [0.3, 1.1, 2.5]]"))
    path = tmp_path / "tint.toml"
    path.write_text(text)
    scene = volkit.scenes.load_scene(path)
    assert scene.transfer.rgb_extinction
    np.testing.assert_array_equal(scene.transfer(np.array([1.0]))[0], [SIG])


def test_what_cannot_carry_an_rgb_extinction_refuses_it_by_name():
    scene = _slab()
    blob = _blobs([[0, 0, 0], [0.2, 0.5, 1.0], [2.0, 4.0, 8.0]])
    cases = [
        (lambda: volkit.render(scene, 4, 4, march="mip"), r"march='mip' carries one transmittance per ray"),
        (lambda: volkit.render(blob, 4, 4, march=volkit.accel.adaptive()), r"march='adaptive' carries one"),
        (lambda: volkit.render(blob, 4, 4, march=volkit.iso.raycast_isosurface(0.5)), r"march='isosurface'"),
        (lambda: volkit.render(scene, 4, 4, classify="pre"), r"classify='pre' classifies with one extinction per voxel"),
        (lambda: volkit.render(blob, 4, 4, classify="preintegrated"), r"classify='preintegrated' classifies with one"),
        (lambda: volkit.render(blob, 4, 4, shading="phong"), r"gradient shading \(shading=\)"),
        (lambda: volkit.montecarlo.path_trace(scene, 2, 2, spp=1), r"the path tracer samples free flights"),
        (lambda: volkit.splat.render(scene, 4, 4), r"splatting composites one opacity per splat"),
        (lambda: volkit.classify.classified_volume(scene.volume, scene.transfer), r"use classify='post'"),
    ]
    for call, message in cases:
        with pytest.raises(VolkitError, match=r"gives one extinction per RGB channel .*" + message):
            call()


@pytest.mark.gpu
@pytest.mark.usefixtures("gpu_context")
def test_the_gpu_tints_like_the_closed_form_and_like_its_cpu_twin():
    scene = _slab()
    want, T = _closed_form()
    step = 0.1  # n = 8 intervals across the slab
    for march in RGB_MARCHERS:  # (skip_empty: one program with the blobs' below; a slab has no empty brick)
        img = volkit.render(scene, 4, 4, march=march, threshold=0.0, step=step, backend="gpu", skip_empty=True)
        n = 1 if march == "closed_form" else 8
        np.testing.assert_allclose(img.radiance, np.broadcast_to(want, (4, 4, 3)), rtol=n * 6e-7, err_msg=march)
        np.testing.assert_allclose(img.transmittance, np.broadcast_to(T, (4, 4, 3)), rtol=n * 6e-7, err_msg=march)
    # a heterogeneous coloured medium against the CPU twin (the parity bounds of docs/ARCHITECTURE.md), with the
    # GPU's exact empty-space skipping (its occupancy reads every channel); and (s, s, s) against the scalar GPU
    # render: the same float32 operations per channel, up to rounding (1e-5 relative, ~100 ulp of float32)
    rgb = _blobs([[0, 0, 0], [0.2, 0.5, 1.0], [2.0, 4.0, 8.0]])
    ref = volkit.render(gpu.cpu_twin(rgb), 16, 16)
    img = volkit.render(rgb, 16, 16, backend="gpu", skip_empty=True)
    assert img.info["skip_empty"]
    for got, cpu in ((img.radiance, ref.radiance), (img.transmittance, ref.transmittance)):
        assert_gpu_parity(got, cpu)
    assert (ref.transmittance[..., 0] - ref.transmittance[..., 2]).max() > 0.1  # the medium tints
    s = [0.0, 0.5, 6.0]
    a = volkit.render(_blobs(s), 16, 16, backend="gpu", skip_empty=True)
    b = volkit.render(_blobs(np.repeat(np.asarray(s)[:, None], 3, axis=1)), 16, 16, backend="gpu", skip_empty=True)
    np.testing.assert_allclose(b.radiance, a.radiance, rtol=1e-5, atol=1e-7)
    np.testing.assert_allclose(b.transmittance, np.repeat(a.transmittance[..., None], 3, axis=-1), rtol=1e-5, atol=1e-7)


@pytest.mark.gpu
@pytest.mark.usefixtures("gpu_context")
def test_the_gpu_refuses_an_rgb_extinction_where_the_cpu_does_and_in_scalar_slots():
    scene = _slab()
    blob = _blobs([[0, 0, 0], [0.2, 0.5, 1.0], [2.0, 4.0, 8.0]])
    composite = "void composite(inout vec3 L, inout float T, float s, vec3 Lv, float dt) { T *= exp(-s * dt); }"
    cases = [
        (lambda: volkit.render(scene, 4, 4, march="mip", backend="gpu"), r"march='mip' carries one transmittance"),
        (lambda: volkit.render(blob, 4, 4, classify="preintegrated", backend="gpu"), r"classify='preintegrated'"),
        (lambda: volkit.render(blob, 4, 4, classify="labels", backend="gpu"), r"classify='labels' classifies"),
        (lambda: volkit.render(blob, 4, 4, classify="pre", backend="gpu"), r"classify='pre' classifies with one"),
        (lambda: volkit.render(blob, 4, 4, march=volkit.accel.adaptive(), backend="gpu"), r"march='adaptive'"),
        (lambda: volkit.render(blob, 4, 4, backend="gpu", slots={"composite": composite}),
         r"a custom 'composite' slot has the scalar contract"),
    ]
    for call, message in cases:
        with pytest.raises(VolkitError, match=r"gives one extinction per RGB channel .*" + message):
            call()
