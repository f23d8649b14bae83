"""The GPU fragment-shader renderer against the numpy reference, sample for sample.

Every test here needs an OpenGL context. In CI that is Mesa llvmpipe through
EGL, so these tests must run, never skip: without a context they FAIL
(deselect them knowingly with ``pytest -m "not gpu"``).

The CPU reference is rendered from :func:`volkit.gpu.cpu_twin` (the scene
with ``transfer.tabulate(256)``, what the GPU's lookup table computes), so
the two renderers compute the same function of the same samples and differ
only by float32 rounding and by the early-termination decision, see
``MAX_TOL`` and ``MEAN_TOL`` (tests/gpu_parity.py, with their derivation).
"""

import os
import subprocess
import sys

import numpy as np
import pytest

import volkit
from volkit import gpu
from volkit.march import intersect_box

from gpu_parity import MAX_TOL, MEAN_TOL

pytestmark = pytest.mark.gpu

W = H = 64



@pytest.fixture(scope="module")
def gpu_ok(gpu_context):
    """The shared context check of tests/conftest.py (fails without a context, never skips)."""
    return gpu_context


@pytest.fixture(scope="module")
def scene():
    return volkit.load_scene("blobs")


def cpu_gpu(scene, volume_format="float32", size=(W, H), hardware_filter=False, **stages):
    w, h = size
    img = gpu.render(scene, w, h, hardware_filter=hardware_filter, volume_format=volume_format, **stages)
    ref = volkit.render(gpu.cpu_twin(scene, volume_format), w, h, **stages)
    return img, ref


def report(img, ref):
    d = np.abs(img.radiance - ref.radiance)
    y, x = np.unravel_index(np.argmax(d.max(axis=-1)), d.shape[:2])
    return (f"max {d.max():.3g} mean {d.mean():.3g}; worst pixel ({x}, {y}): gpu {img.radiance[y, x]} "
            f"cpu {ref.radiance[y, x]}, samples gpu {img.samples[y, x]} cpu {ref.samples[y, x]}")


@pytest.mark.parametrize("threshold", [1e-3, 0.0], ids=["early-termination", "no-termination"])
@pytest.mark.parametrize("classify", ["post", "pre"])
@pytest.mark.parametrize("reconstruct", ["nearest", "trilinear"])
@pytest.mark.parametrize("seed", [None, 11], ids=["no-jitter", "jitter"])
def test_parity_with_cpu_reference(gpu_ok, scene, reconstruct, classify, threshold, seed):
    img, ref = cpu_gpu(scene, reconstruct=reconstruct, classify=classify, threshold=threshold, seed=seed)
    assert img.info["backend"] == "gpu" and ref.info["backend"] == "cpu"
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(img, ref)
    # Transmittance obeys the same argument (T <= 1, its own rounding and the same ties).
    assert np.abs(img.transmittance - ref.transmittance).max() <= MAX_TOL
    # Same sample count per pixel except where n = ceil(len / step + u) or the termination test is a
    # float32 tie: those are measure-zero coincidences, a few pixels out of 4096 at most.
    assert np.count_nonzero(img.samples != ref.samples) <= 0.005 * W * H


def test_image_buffers_and_info(gpu_ok, scene):
    img = volkit.render(scene, 40, 24, backend="gpu", seed=3)
    assert img.radiance.shape == (24, 40, 3) and img.radiance.dtype == np.float64
    assert img.transmittance.shape == (24, 40) and img.samples.shape == (24, 40) and img.depth.shape == (24, 40)
    assert img.info["backend"] == "gpu" and img.info["seed"] == 3 and img.info["samples"] == img.samples.sum()
    assert img.info["seconds"] >= img.info["draw_seconds"] > 0
    assert img.display.min() >= 0 and img.display.max() <= 1
    assert np.all((img.transmittance >= 0) & (img.transmittance <= 1))


def test_diagnostics_match_cpu(gpu_ok, scene):
    """Termination depth: t_exit for rays that finish, the end of the stopping interval otherwise."""
    img, ref = cpu_gpu(scene, seed=5)
    hit = (ref.samples > 0) & (img.samples == ref.samples)
    # depth is a ray parameter ~ 4 world units computed in float32: a few ulps of 4 (5e-7 each).
    assert np.abs(img.depth - ref.depth)[hit].max() <= 1e-5
    assert np.array_equal(img.samples > 0, ref.samples > 0)
    off = gpu.render(scene, 16, 16, diagnostics=False)
    assert not off.samples.any() and off.info["diagnostics"] is False


def test_rays_match_the_camera_and_rows_start_at_the_top(gpu_ok):
    """A lone blob at the top-left of an orthographic view shows up at the top-left of the image."""
    vol = volkit.acquire.generate("gaussian_blobs", shape=(24, 24, 24), centers=[[-0.5, 0.0, 0.5]], sigmas=[0.2])
    cam = volkit.Camera(eye=(0, -4, 0), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=2.0)
    sc = volkit.Scene(vol, volkit.TransferFunction.preset("ramp", density=8.0), cam)
    img, ref = cpu_gpu(sc, size=(32, 32), threshold=0.0)
    lum = img.radiance.sum(axis=-1)
    y, x = np.unravel_index(np.argmax(lum), lum.shape)
    assert y < 16 and x < 16, (x, y)
    assert np.abs(img.radiance - ref.radiance).max() <= MAX_TOL, report(img, ref)
    # Chord lengths: samples * step ~ t_exit - t_enter of the CPU's intersection.
    o, d = cam.rays(32, 32)
    te, tx = intersect_box(o, d, *vol.bounds)
    n_cpu = volkit.march.interval_count(te, tx, img.info["step"])
    assert np.count_nonzero(img.samples != n_cpu) <= 0.005 * 32 * 32


def test_jitter_offsets_are_bit_exact(gpu_ok):
    """The GLSL PCG hash reproduces volkit._render.jitter_offsets bit for bit (24-bit values are exact floats)."""
    ctx = gpu.get_context()
    with ctx:  # make it current: renders restore whatever was current before them
        frag = ("#version 330 core\nuniform uint u_seed; uniform ivec2 u_size; out vec4 c;\n" + gpu.glsl("jitter_pcg.glsl")
                + "\nvoid main() { int x = int(gl_FragCoord.x), y = u_size.y - 1 - int(gl_FragCoord.y);"
                  " c = vec4(jitter_offset(uint(y * u_size.x + x), u_seed)); }\n")
        prog = ctx.program(vertex_shader="#version 330 core\n" + gpu.glsl("fullscreen_vert.glsl"), fragment_shader=frag)
        w, h = 37, 21
        fbo = ctx.framebuffer(color_attachments=[ctx.renderbuffer((w, h), 4, dtype="f4")])
        vao = ctx.vertex_array(prog, [])
        try:
            for seed in (0, 1, 12345, 2**32 - 1):
                prog["u_seed"].value, prog["u_size"].value = seed, (w, h)
                fbo.use()
                vao.render(vertices=3)
                got = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32).reshape(h, w, 4)[::-1, :, 0]
                assert np.array_equal(got.astype(np.float64), volkit._render.jitter_offsets(w, h, seed)), seed
        finally:
            for obj in (vao, fbo, prog):
                obj.release()


def test_traced_pixel_equals_gpu_pixel(gpu_ok, scene):
    """The per-ray view of the lessons: trace_pixel's final L is the GPU pixel (same samples, same jitter)."""
    twin = gpu.cpu_twin(scene)
    img = gpu.render(scene, W, H, seed=4)
    for x, y in [(32, 32), (20, 40), (45, 25)]:
        rec = volkit.trace_pixel(twin, x, y, W, H, seed=4)
        assert np.abs(rec.L - img.radiance[y, x]).max() <= MAX_TOL, (x, y, rec.L, img.radiance[y, x])
        assert len(rec) == img.samples[y, x]


@pytest.mark.parametrize("seed", [None, 8], ids=["no-jitter", "jitter"])
def test_short_chords_take_the_cpus_intervals(gpu_ok, seed):
    """Rays through the box's corners have 1 .. 8 intervals: the general loop's cases (n <= 2) and the
    fast interior path's (n - 2 intervals in groups of four plus a remainder) all give the CPU's samples."""
    vol = volkit.acquire.generate("gaussian_blobs", shape=(20, 20, 20), centers=[[0.1, -0.1, 0.2]], sigmas=[0.5])
    cam = volkit.Camera(eye=(3, -2.5, 2), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=3.6)
    sc = volkit.Scene(vol, volkit.TransferFunction.preset("fire", density=3.0), cam)
    step = 0.37  # about 3.5 voxels: a 2.0 box has at most ~10 intervals along its diagonal
    img, ref = cpu_gpu(sc, size=(48, 48), step=step, threshold=0.0, seed=seed)
    counts = set(np.unique(ref.samples).tolist())
    assert set(range(1, 9)) <= counts, sorted(counts)
    assert np.count_nonzero(img.samples != ref.samples) <= 0.005 * 48 * 48
    same = img.samples == ref.samples
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(img, ref)
    # where the counts agree there is no termination tie either: rounding only (see MAX_TOL's first point)
    assert d[same].max() <= 1e-5, report(img, ref)


@pytest.mark.parametrize("seed", [None, 9], ids=["no-jitter", "jitter"])
def test_termination_stops_at_the_cpus_sample_in_every_group_position(gpu_ok, scene, seed):
    """The fast path tests termination once per four samples and redoes a crossing group one by one:
    rays that stop at sample k for every k mod 4 stop at the same sample as on the CPU, at its depth."""
    dense = volkit.Scene(scene.volume, volkit.TransferFunction.preset("fire", density=40.0), scene.camera, scene.background)
    img, ref = cpu_gpu(dense, seed=seed, threshold=0.05)
    stopped = ref.transmittance < 0.05  # the CPU stops right after the sample that takes T below the threshold
    assert np.array_equal(img.info["terminated"], img.transmittance < 0.05)
    assert stopped.sum() > 400  # hundreds of stopping rays, so every group position occurs many times
    assert set((ref.samples[stopped] % 4).tolist()) == {0, 1, 2, 3}
    assert np.count_nonzero(img.samples != ref.samples) <= 0.005 * W * H
    same = stopped & (img.samples == ref.samples)
    assert np.abs(img.depth - ref.depth)[same].max() <= 1e-5
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(img, ref)


@pytest.mark.parametrize("march", ["left_riemann", "trapezoid", "closed_form"])
def test_other_marchers_match_cpu(gpu_ok, scene, march):
    img, ref = cpu_gpu(scene, march=march, seed=2, size=(32, 32))
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(img, ref)


def test_closed_form_is_beers_law(gpu_ok):
    """Homogeneous box (slides 30-31): L = Lv (1 - exp(-sigma l)) + exp(-sigma l) L_bg with l the chord."""
    sc = volkit.load_scene("constant")
    img = gpu.render(sc, 32, 32, march="closed_form")
    o, d = sc.camera.rays(32, 32)
    te, tx = intersect_box(o, d, *sc.volume.bounds)
    chord = np.maximum(tx - te, 0.0)
    T = np.exp(-1.5 * chord)
    expected = 0.8 * (1 - T)[..., None] + T[..., None] * np.asarray(sc.background)
    # float32: exp and the chord carry relative errors of a few 1e-7.
    assert np.abs(img.radiance - expected).max() <= 1e-5
    assert np.abs(img.transmittance - T).max() <= 1e-5


def test_catmull_rom_matches_cpu(gpu_ok, scene):
    img, ref = cpu_gpu(scene, reconstruct="catmull_rom", size=(32, 32))
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(img, ref)


@pytest.mark.parametrize("volume_format", ["uint16", "uint8"])
@pytest.mark.parametrize("reconstruct", ["nearest", "trilinear"])
def test_normalized_textures_match_their_quantized_volume(gpu_ok, scene, volume_format, reconstruct):
    img, ref = cpu_gpu(scene, volume_format=volume_format, reconstruct=reconstruct, size=(32, 32), seed=9)
    d = np.abs(img.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(img, ref)
    q = gpu.quantize(scene.volume, volume_format)
    bits = 16 if volume_format == "uint16" else 8
    lo, hi = scene.volume.range
    # Round-to-nearest quantization: at most half a step of the value scale.
    assert np.abs(q.data - scene.volume.data).max() <= 0.5 * (hi - lo) / (2**bits - 1) * (1 + 1e-9)


def test_hardware_filter_error_is_within_the_fixed_point_bound(gpu_ok, scene):
    """The texture unit's filtering against the manual path, bounded for 8-bit fixed-point weights.

    Hardware interpolation weights may be rounded to 8 fractional bits (NVIDIA), an
    error of at most 2**-9 per weight. For the volume that moves each value by at most
    eps_v = 3 * 2**-9 * D (three axes, D the largest difference of neighbouring voxels);
    for the table, sigma_t and Lv by 2**-9 of their largest texel step. With
    sum T (1 - b) <= 1 and |dL / dsigma_i| <= dt (Lmax + background), the radiance moves by
    at most dLv + chord * (Lmax + bg) * dsigma (plus the termination tie, threshold * 1).
    """
    manual = gpu.render(scene, 48, 48)
    hw = gpu.render(scene, 48, 48, hardware_filter=True)
    data = scene.volume.data
    D = max(np.abs(np.diff(data, axis=a)).max() for a in range(3))
    eps_v = 3 * 2.0**-9 * D
    table = scene.transfer.table(gpu.TABLE_SIZE)
    dv = (scene.transfer.domain[1] - scene.transfer.domain[0]) / (gpu.TABLE_SIZE - 1)
    slope = np.abs(np.diff(table, axis=0)).max(axis=0) / dv  # Lipschitz constants of sigma_t, r, g, b
    step_tab = np.abs(np.diff(table, axis=0)).max(axis=0)
    d_sigma = slope[0] * eps_v + 2.0**-9 * step_tab[0]
    d_lv = slope[1:].max() * eps_v + 2.0**-9 * step_tab[1:].max()
    chord = float(np.linalg.norm(scene.volume.extent))
    lmax = table[:, 1:].max() + max(scene.background)
    bound = d_lv + chord * lmax * d_sigma + 1e-3 + MAX_TOL
    err = np.abs(hw.radiance - manual.radiance)
    assert err.max() <= bound, (err.max(), bound)
    assert hw.info["hardware_filter"] is True


def test_composite_slot_replaced_by_a_student_snippet(gpu_ok, scene):
    """A composite written another way (the exercise's contract) gives the same image; a broken one names its slot."""
    mine = """
void composite(inout vec3 L, inout float T, float sigma_t, vec3 Lv, float dt) {
    float b = exp(-sigma_t * dt);
    L = L + T * (1.0 - b) * Lv;
    T = T * b;
}
"""
    a = gpu.render(scene, 24, 24)
    b = gpu.render(scene, 24, 24, slots={"composite": mine})
    assert np.array_equal(a.radiance, b.radiance)
    # A composite that ignores absorption (T stays 1) must change the image: the slot is really used.
    c = gpu.render(scene, 24, 24, slots={"composite": mine.replace("T = T * b;", "")})
    assert np.abs(c.radiance - a.radiance).max() > 0.05
    with pytest.raises(gpu.GPUError, match="slot 'composite'"):
        gpu.render(scene, 8, 8, slots={"composite": "void composite(inout vec3 L, inout float T, float s, vec3 Lv, float dt) { L += oops; }"})
    with pytest.raises(volkit.VolkitError, match="unknown shader slot"):
        gpu.render(scene, 8, 8, slots={"compsite": mine})


def test_python_stage_gives_a_clear_error(gpu_ok, scene):
    with pytest.raises(volkit.VolkitError, match="slots="):
        gpu.render(scene, 8, 8, reconstruct=volkit.reconstruct.trilinear)
    with pytest.raises(volkit.VolkitError, match="march"):
        gpu.render(scene, 8, 8, march="simpson")
    with pytest.raises(volkit.VolkitError, match="threshold"):
        gpu.render(scene, 8, 8, threshold=1.5)
    with pytest.raises(volkit.VolkitError, match="volume_format"):
        gpu.render(scene, 8, 8, volume_format="float16")


def test_objects_are_cached_and_released(gpu_ok, scene):
    r = gpu.Renderer()
    try:
        r.render(scene, 16, 16)
        n_prog, n_vol = len(r.programs.items), len(r.volumes.items)
        r.render(scene, 16, 16, step=0.05, seed=1, threshold=0.0)  # uniforms only
        assert (len(r.programs.items), len(r.volumes.items)) == (n_prog, n_vol)
        r.render(scene, 16, 16, reconstruct="nearest")
        assert len(r.programs.items) == n_prog + 1
    finally:
        r.release()
    assert not r.programs.items and not r.volumes.items and not r.targets.items


def test_shader_source_shows_the_filled_template(gpu_ok):
    src = gpu.shader_source(reconstruct="nearest", classify="pre")
    assert src.startswith("#version") and not any(line.startswith("//@slot") for line in src.splitlines())
    assert "texelFetch(tex, i, 0)" in src and "reconstruct(u_classified, g)" in src
    for name in gpu.SLOTS:
        assert f"slot {name}:" in src


def test_no_context_gives_a_clear_error_and_cpu_still_works():
    """In a process where EGL cannot be used, available() says why, render raises GPUError, the CPU renders."""
    code = (
        "import volkit, volkit.gpu as g\n"
        "ok, why = g.available(); assert ok is False and 'OpenGL' in why, why\n"
        "sc = volkit.load_scene('constant')\n"
        "try:\n    g.render(sc, 4, 4)\nexcept g.GPUError as e:\n    assert 'backend=' in str(e)\nelse:\n    raise SystemExit('no error')\n"
        "assert volkit.render(sc, 4, 4).radiance.shape == (4, 4, 3)\n"
    )
    env = dict(os.environ, VOLKIT_GL_BACKEND="no-such-backend")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr


@pytest.mark.parametrize("reconstruct,classify", [("trilinear", "post"), ("nearest", "pre")])
def test_empty_space_skipping_is_exact(gpu_ok, scene, reconstruct, classify):
    """Skipping bricks whose voxels classify to sigma_t = 0 changes the work, not the image.

    Such samples add T (1 - exp(-0 * dt)) Lv = 0 exactly and multiply T by exp(0) = 1, so the
    images with and without skipping must agree bit for bit, and with the CPU as before.
    """
    sc = volkit.Scene(scene.volume, volkit.TransferFunction.preset("ct_bone", density=6.0), scene.camera, scene.background)
    kw = dict(reconstruct=reconstruct, classify=classify, seed=6)
    on = gpu.render(sc, W, H, skip_empty=True, **kw)
    off = gpu.render(sc, W, H, skip_empty=False, **kw)
    assert on.info["skip_empty"] and not off.info["skip_empty"]
    assert np.array_equal(on.radiance, off.radiance) and np.array_equal(on.transmittance, off.transmittance)
    assert np.array_equal(on.samples, off.samples)
    assert on.info["evaluated"] < 0.8 * off.info["evaluated"]  # most of these bricks are air
    ref = volkit.render(gpu.cpu_twin(sc), W, H, **kw)
    d = np.abs(on.radiance - ref.radiance)
    assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(on, ref)


def test_brick_ranges_cover_the_filter_footprint():
    """Each brick's range includes every voxel trilinear reads within one voxel of the brick."""
    from volkit.gpu._renderer import brick_ranges

    rng = np.random.default_rng(0)
    data = rng.random((19, 17, 9))
    mn, mx = brick_ranges(data, 4)
    assert mn.shape == (5, 4, 2)
    b = (2, 1, 1)
    sl = tuple(slice(max(4 * i - 1, 0), min(4 * (i + 1) + 3, n)) for i, n in zip(b, data.shape))
    assert mn[b] == data[sl].min() and mx[b] == data[sl].max()


def test_cli_renders_on_the_gpu(gpu_ok, tmp_path):
    from volkit.cli import main

    out = tmp_path / "gpu.npz"
    assert main(["render", "blobs", "--size", "24x20", "--backend", "gpu", "--seed", "2", "--quiet", "--out", str(out)]) == 0
    data = np.load(out)
    assert data["radiance"].shape == (20, 24, 3) and data["samples"].sum() > 0
    img = gpu.render(volkit.load_scene("blobs"), 24, 20, seed=2)
    assert np.array_equal(data["radiance"], img.radiance)


def test_quad_texture_gives_the_eight_fetch_result_bit_for_bit(gpu_ok, scene):
    """The shipped trilinear reads the scalar volume through the 2-fetch "quad" texture; same lerps, same bits."""
    src = gpu.glsl("reconstruct_trilinear.glsl")
    generic = src[:src.index("\n#define VOLKIT_RECONSTRUCT_VOLUME")]
    for fmt in ("float32", "uint8"):
        quad = gpu.render(scene, 32, 32, seed=1, volume_format=fmt, skip_empty=False)
        eight = gpu.render(scene, 32, 32, seed=1, volume_format=fmt, slots={"reconstruct": generic})
        assert np.array_equal(quad.radiance, eight.radiance) and np.array_equal(quad.transmittance, eight.transmittance)


@pytest.mark.parametrize("reconstruct", ["nearest", "trilinear"])
def test_anisotropic_grid_and_camera_inside_the_volume(gpu_ok, reconstruct):
    """Per-axis spacing, an offset origin, and an eye inside the box (t_enter clamped to 0)."""
    rng = np.random.default_rng(3)
    vol = volkit.Volume(rng.random((12, 20, 7)), spacing=(0.15, 0.08, 0.3), origin=(-1.0, 0.3, 2.0))
    tf = volkit.TransferFunction.preset("coolwarm", density=3.0)
    cam = volkit.Camera(eye=vol.center + np.array([0.1, -0.2, 0.05]), target=vol.center + np.array([1.0, 0.5, 0.3]),
                        up=(0, 0, 1), fov=70)
    sc = volkit.Scene(vol, tf, cam, background=(0.1, 0.0, 0.2))
    for seed in (None, 8):
        img, ref = cpu_gpu(sc, size=(40, 30), reconstruct=reconstruct, seed=seed)
        d = np.abs(img.radiance - ref.radiance)
        assert d.max() <= MAX_TOL and d.mean() <= MEAN_TOL, report(img, ref)


def test_close_releases_and_a_later_render_starts_again(gpu_ok, scene):
    a = gpu.render(scene, 16, 16)
    gpu.close()
    b = gpu.render(scene, 16, 16)  # a fresh context, program and textures
    assert np.array_equal(a.radiance, b.radiance)
    assert gpu.available()[0]


def test_scene_step_option_is_the_default_as_on_the_cpu(gpu_ok, scene):
    sc = volkit.Scene(scene.volume, scene.transfer, scene.camera, scene.background, options={"step": 0.05})
    img = gpu.render(sc, 16, 16)
    assert img.info["step"] == 0.05
    ref = volkit.render(gpu.cpu_twin(sc), 16, 16)
    assert ref.info["step"] == 0.05 and np.abs(img.radiance - ref.radiance).max() <= MAX_TOL


def test_unsupported_lit_configuration_is_refused_with_a_pointer_to_the_cpu(gpu_ok):
    # Lit scenes render on the GPU (tests/test_gpu_light.py); other marchers do not light.
    sc = volkit.load_scene("smoke_lit")
    assert sc.lit
    with pytest.raises(volkit.VolkitError, match="backend='cpu'"):
        gpu.render(sc, 8, 8, march="left_riemann")


def test_misspelt_options_and_seeds_get_clear_errors(gpu_ok, scene):
    with pytest.raises(volkit.VolkitError, match="did you mean 'step'"):
        gpu.render(scene, 8, 8, stepp=0.1)
    for bad in (-1, 1.5, "3", True):
        with pytest.raises(volkit.VolkitError, match="seed must be a non-negative integer"):
            gpu.render(scene, 8, 8, seed=bad)
