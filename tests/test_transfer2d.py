"""2D transfer functions (value x gradient magnitude, Kniss, Kindlmann and Hansen 2001): ``classify="post2d"``.

Expected values come from closed forms: the gradient of a linear and of a quadratic field, the central
difference of a sine, the optical depth of a linear ramp through a widget, and the bound that ties any 1D
transfer function's A-C boundary to its B material in the showcase volume below.
"""

import numpy as np
import pytest

import volkit
from volkit import BoxWidget, Camera, Scene, TransferFunction, TransferFunction2D, TriangleWidget, VolkitError, Volume
from volkit.acquire.procedural import linear_ramp
from volkit.classify import post2d
from volkit.reconstruct import gradient, trilinear

YELLOW, BLUE = (1.0, 0.8, 0.2), (0.2, 0.5, 1.0)


def _random_table(seed, n=9, m=7):
    return np.random.default_rng(seed).uniform(0.0, 2.0, (n, m, 4))


# ---- the lookup and the gradient estimate against closed forms ------------------------------------------------
def test_a_linear_field_reads_the_table_at_its_exact_value_and_gradient():
    """f = a . p: trilinear reproduces f and the central (one-sided at the faces) differences reproduce a at every
    node, so post2d returns the table at (f(p), |a|) to rounding (1e-12 on values of order 1)."""
    a = np.array([0.3, -0.4, 1.2])  # |a| = 1.3, between the table's gradient nodes
    vol = linear_ramp(shape=(6, 7, 8), bounds=((-1, -1, -1), (1, 1, 1)), gradient=tuple(a), offset=0.5)
    tf = TransferFunction2D.from_table(_random_table(1), (-1.5, 2.5), (0.0, 2.0))
    p = np.random.default_rng(2).uniform(-1, 1, (200, 3))  # faces included: the one-sided differences are exact too
    value, sigma, emission = post2d(vol, tf, p, trilinear)
    ref_sigma, ref_emission = tf(p @ a + 0.5, np.full(len(p), np.linalg.norm(a)))
    np.testing.assert_allclose(value, p @ a + 0.5, atol=1e-12)
    np.testing.assert_allclose(sigma, ref_sigma, atol=1e-12)
    np.testing.assert_allclose(emission, ref_emission, atol=1e-12)


def test_a_quadratic_field_has_its_exact_gradient_and_a_bounded_value_error():
    """f = |p|^2 / 2, grad f = p: central differences are exact for a quadratic and trilinear interpolation for the
    linear gradient, so |grad| = |p| to rounding where every corner node is interior (one cell from the faces).
    The value is off by trilinear's error, sum over the axes of w (1 - w) h^2 / 2 * f_xx <= 3 h^2 / 8 (f_xx = 1),
    so sigma_t is off by at most that times the table's slope along the value axis (bilinear: its largest node
    difference over the node spacing)."""
    h = 0.1
    x = np.arange(-1.0, 1.0 + 1e-9, h)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    vol = Volume(0.5 * (X * X + Y * Y + Z * Z), spacing=(h, h, h), origin=(-1.0, -1.0, -1.0))
    p = np.random.default_rng(3).uniform(-1 + h, 1 - h, (300, 3))
    np.testing.assert_allclose(np.linalg.norm(gradient(vol, p), axis=-1), np.linalg.norm(p, axis=-1), atol=1e-12)
    table = _random_table(4, 11, 9)
    tf = TransferFunction2D.from_table(table, (0.0, 1.6), (0.0, 1.8))
    value, sigma, _ = post2d(vol, tf, p, trilinear)
    exact = 0.5 * np.sum(p * p, axis=-1)
    assert np.all(value - exact >= -1e-12) and np.all(value - exact <= 3 * h * h / 8 + 1e-12)  # convex: from above
    slope = np.abs(np.diff(table[..., 0], axis=0)).max() / (1.6 / 10)
    ref, _ = tf(exact, np.linalg.norm(p, axis=-1))
    assert np.max(np.abs(sigma - ref)) <= slope * 3 * h * h / 8 + 1e-12


def test_a_sine_reads_the_central_difference_of_its_gradient():
    """f = sin(k z) at the nodes: the central difference is k cos(k z) sin(k h) / (k h), the finite-difference
    error 1 - sinc of 2% at k h = 0.35 (about (k h)^2 / 6): post2d reads the table there, not at k |cos(k z)|."""
    h, k = 0.05, 7.0
    z = np.arange(0.0, 1.0 + 1e-9, h)
    vol = Volume(np.broadcast_to(np.sin(k * z), (3, 3, len(z))).copy(), spacing=(h, h, h))
    nodes = np.stack([np.full(len(z) - 2, h), np.full(len(z) - 2, h), z[1:-1]], axis=-1)  # interior nodes
    g_fd = k * np.abs(np.cos(k * z[1:-1])) * np.sin(k * h) / (k * h)
    tf = TransferFunction2D.from_widgets([TriangleWidget(0.0, 1.0, (0.0, 8.0), 5.0, YELLOW)], (-1, 1), (0, 8))
    value, sigma, _ = post2d(vol, tf, nodes, trilinear)
    np.testing.assert_allclose(sigma, tf(np.sin(k * z[1:-1]), g_fd)[0], atol=1e-12)
    assert np.max(np.abs(sigma - tf(np.sin(k * z[1:-1]), k * np.abs(np.cos(k * z[1:-1])))[0])) > 1e-3


def test_the_table_of_widgets_is_what_the_widgets_give_at_the_nodes():
    """Overlapping widgets add their extinctions and mix their colours by extinction (two media in one place);
    the tabulated function equals the analytic one at every node, and bilinear between them."""
    box = BoxWidget((0.3, 0.7), (0.0, 1.0), 2.0, YELLOW)
    tri = TriangleWidget(0.5, 0.2, (0.0, 2.0), 6.0, BLUE)
    tf = TransferFunction2D.from_widgets([box, tri], (0, 1), (0, 2))
    sigma, emission = tf(np.array([0.5, 0.5, 0.9]), np.array([1.0, 2.0, 0.5]))
    np.testing.assert_allclose(sigma, [2.0 + 6.0 * 1.0, 6.0, 0.0])  # on the triangle's centre line its weight is 1
    np.testing.assert_allclose(emission[0], (2.0 * np.array(YELLOW) + 6.0 * np.array(BLUE)) / 8.0)
    np.testing.assert_allclose(emission[2], 0.0)
    tab = tf.tabulate(33, 17)
    v, g = np.meshgrid(*tf.nodes_at(33, 17), indexing="ij")
    np.testing.assert_allclose(tab(v, g)[0], tf(v, g)[0], atol=1e-12)
    mid = tab(0.5 * (v[:-1, :-1] + v[1:, 1:]), 0.5 * (g[:-1, :-1] + g[1:, 1:]))[0]  # a cell's centre: the mean of four
    corners = tab.nodes[..., 0]
    np.testing.assert_allclose(mid, 0.25 * (corners[:-1, :-1] + corners[1:, :-1] + corners[:-1, 1:] + corners[1:, 1:]))


# ---- the showcase: a boundary through another material's value --------------------------------------------------
# Volume [-0.5, 0.5]^3, viewed along +z. For x < 0 the material B: v = 0.5 + 0.1 z, values 0.45 .. 0.55 (a gentle
# drift, as any scanned material has), |grad| = 0.1. For x > 0 the boundary from A (v = 0) to C (v = 1):
# v = clip((z + 0.25) / 0.5, 0, 1), a ramp of width W = 0.5 and |grad| = 2 that passes through every value of B.
# Kinks on nodes (h = 1/16), so trilinear interpolation reproduces both fields exactly along the two rays.
def _showcase_volume():
    x = np.linspace(-0.5, 0.5, 17)
    X, _, Z = np.meshgrid(x, np.linspace(-0.5, 0.5, 9), x, indexing="ij")
    data = np.where(X < 0, 0.5 + 0.1 * Z, np.clip((Z + 0.25) / 0.5, 0.0, 1.0))
    return Volume(data, spacing=(1 / 16, 1 / 8, 1 / 16), origin=(-0.5, -0.5, -0.5))


VOLUME = _showcase_volume()
# Two pixels, their rays along +z at x = -0.3 (the camera's right is -x: pixel 0 sees the boundary, pixel 1 B);
# both two voxels from the seam at x = 0, beyond the reach of its gradient (central differences, trilinear).
CAMERA = Camera(eye=(0, 0, -3), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=0.6)
STEP = 0.0025
BOX2D = TransferFunction2D.from_widgets([BoxWidget((0.4, 0.6), (0.0, 0.5), 3.0, YELLOW)], (0, 1), (0, 2.5))


def _depths(transfer, classify):
    img = volkit.render(Scene(VOLUME, transfer, CAMERA), 2, 1, classify=classify, step=STEP, threshold=0.0)
    tau = -np.log(img.transmittance[0])
    return tau[0], tau[1]  # (A-C boundary, B)


def test_any_1d_transfer_function_that_shows_b_lights_the_boundary():
    """Along the rays, tau_B = int sigma(0.5 + 0.1 z) dz = 10 int_{0.45}^{0.55} sigma dv, and
    tau_AC = 0.25 sigma(0) + 0.5 int_0^1 sigma dv + 0.25 sigma(1) >= 0.5 int_{0.45}^{0.55} sigma dv = tau_B / 20
    for every sigma >= 0: whatever a 1D transfer function does, the boundary gets at least 1/20 of B's optical
    depth (alpha_B = 0.9 forces alpha_AC >= 1 - 0.1^(1/20) = 0.109). The hat living on B's values alone is the
    extreme case (equality). Tolerance: the midpoint rule on a hat with kinks, error <= sum |slope jumps| step^2 / 8,
    about 2% of the boundary's depth at step 0.0025 (the hat is 0.05 wide along the ray there)."""
    rng = np.random.default_rng(5)
    hat = TransferFunction.from_points([0.0, 0.45, 0.5, 0.55, 1.0], [0, 0, 8, 0, 0], [YELLOW] * 5)
    box = TransferFunction.from_points([0.0, 0.39, 0.4, 0.6, 0.61, 1.0], [0, 0, 3, 3, 0, 0], [YELLOW] * 6)
    randoms = [TransferFunction.from_points(np.linspace(0, 1, 9), rng.uniform(0, 6, 9), [YELLOW] * 9) for _ in range(3)]
    ratios = []
    for tf in [hat, box, *randoms]:
        tau_ac, tau_b = _depths(tf, "post")
        assert tau_ac >= tau_b / 20 * (1 - 0.02), (tf.points[1], tau_ac, tau_b)
        ratios.append(tau_ac / tau_b)
    assert ratios[0] == pytest.approx(1 / 20, rel=0.02)  # the bound is attained: it cannot be improved
    # the box over [0.4, 0.6] of sigma 3 (what the 2D widget below does in B): the ramp spends 0.2 * W = 0.1 in it
    assert _depths(box, "post")[0] == pytest.approx(3.0 * 0.1 + 3.0 * 0.01 * 0.5, rel=0.02)  # + its 0.01-wide ramps


def test_the_2d_transfer_function_separates_b_from_the_boundary():
    """The box over B's values and small gradients (|grad| <= 0.5): B keeps its sigma 3 (tau = 3, alpha 0.95); the
    boundary's samples have |grad| = 2, where every table node is 0 (the box's edge is one 2.5/63 cell wide at
    0.5), so it stays dark: alpha < 1e-3 (it is 0)."""
    tau_ac, tau_b = _depths(BOX2D, "post2d")
    assert 1 - np.exp(-tau_b) > 0.9 and tau_b == pytest.approx(3.0, rel=1e-9)
    assert 1 - np.exp(-tau_ac) < 1e-3


def test_the_rendered_images_differ_over_the_boundary_region_only():
    """A 16 x 8 view of the whole slab: the columns over B (x < -0.19) and over the A-C boundary (x > 0.19; the seam's
    gradient reaches two nodes, 0.125, plus half a pixel) -- B is visible in both renders (alpha > 0.9: tau = 3 from
    the box's sigma 3 over B's unit depth), the A-C region at alpha = 1 - exp(-0.315) = 0.27 under the 1D box (the
    box's closed form above, 2% quadrature) and < 1e-3 under the 2D one."""
    cam = Camera(eye=(0, 0, -3), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=0.5)
    x = -(2 * (np.arange(16) + 0.5) / 16 - 1) * 0.5  # the pixel columns' x (the camera's right is -x)
    box = TransferFunction.from_points([0.0, 0.39, 0.4, 0.6, 0.61, 1.0], [0, 0, 3, 3, 0, 0], [YELLOW] * 6)
    alpha = {}
    for label, tf, classify in (("1d", box, "post"), ("2d", BOX2D, "post2d")):
        img = volkit.render(Scene(VOLUME, tf, cam), 16, 8, classify=classify, step=0.005, threshold=0.0)
        alpha[label] = 1 - img.transmittance
    b, ac = x < -0.19, x > 0.19
    assert alpha["1d"][:, b].min() > 0.9 and alpha["2d"][:, b].min() > 0.9
    np.testing.assert_allclose(alpha["1d"][:, ac], 1 - np.exp(-0.315), rtol=0.02)
    assert alpha["2d"][:, ac].max() < 1e-3


def test_a_triangle_widget_gives_a_boundary_the_same_thickness_whatever_its_contrast():
    """A linear ramp of slope g through the triangle (centre 0.5, half width 0.1 at the top gradient 4): the
    samples have |grad| = g, the tent spans 0.5 +- 0.1 g / 4 in value, 0.1 / 4 either side in z: tau = sigma * 0.025
    for slopes 1 and 3 alike (tent kinks: midpoint error under 1% at step 0.0025 over a 0.05 wide tent)."""
    tri = TransferFunction2D.from_widgets([TriangleWidget(0.5, 0.1, (0.0, 4.0), 40.0, BLUE)], (-1, 2), (0, 4))
    x = np.linspace(-0.5, 0.5, 17)
    X, _, Z = np.meshgrid(x, np.linspace(-0.5, 0.5, 9), x, indexing="ij")
    vol = Volume(np.where(X < 0, 0.5 + 1.0 * Z, 0.5 + 3.0 * Z), spacing=(1 / 16, 1 / 8, 1 / 16), origin=(-0.5,) * 3)
    img = volkit.render(Scene(vol, tri, CAMERA), 2, 1, classify="post2d", step=STEP, threshold=0.0)
    np.testing.assert_allclose(-np.log(img.transmittance[0]), [40.0 * 0.025] * 2, rtol=0.01)


# ---- the GPU twin ------------------------------------------------------------------------------------------------
def test_gpu_twin_matches_the_cpu_on_the_showcase():
    """The GPU reads the 256 x 64 texture of the table (transfer.tabulate()) and the float32 gradient volume; the
    CPU twin (gpu.cpu_twin) reads the same table in float64. Per sample the two differ by float32 rounding:
    ~1e-6 relative in the value and |grad| (a few operations at 6e-8), times the table's slope (sigma 3 over one
    0.04-wide gradient cell or 1/255 in value, ~1e3 per unit) gives ~1e-3 in sigma_t at a widget's edge and
    ~1e-7 elsewhere; times dt = 0.0076 and ~130 samples: a few 1e-4 at worst in radiance. Max 2e-3, mean 1e-4
    (the project's parity bounds, docs/ARCHITECTURE.md)."""
    from volkit import gpu

    tf = TransferFunction2D.from_widgets([BoxWidget((0.4, 0.6), (0.0, 0.5), 3.0, YELLOW),
                                          TriangleWidget(0.5, 0.15, (0.5, 2.5), 12.0, BLUE)], (0, 1), (0, 2.5))
    cam = Camera(eye=(2.2, 1.1, -2.6), target=(0, 0, 0), up=(0, 1, 0), fov=30)
    scene = Scene(VOLUME, tf, cam, background=(0.05, 0.05, 0.05))
    g = volkit.render(scene, 16, 16, classify="post2d", backend="gpu")
    c = volkit.render(gpu.cpu_twin(scene), 16, 16, classify="post2d")
    assert g.info["step"] == c.info["step"]
    diff = np.abs(g.radiance - c.radiance)
    assert diff.max() < 2e-3 and diff.mean() < 1e-4, (diff.max(), diff.mean())
    assert c.radiance[..., 2].max() > 0.1 and c.radiance[..., 0].max() > 0.1  # both widgets are on screen


def test_gpu_gradient_shading_of_a_2d_classification_matches_the_cpu():
    """shading='phong' over post2d: both read the one gradient texture (declared once in the shader); the parity
    bounds of the test above (the normals are float32 too: ~1e-6 relative, the shading factors of order 1)."""
    from volkit import gpu

    scene = Scene(VOLUME, BOX2D, Camera(eye=(2.2, 1.1, -2.6), target=(0, 0, 0), up=(0, 1, 0), fov=30))
    g = volkit.render(scene, 8, 8, classify="post2d", shading="phong", step=0.02, backend="gpu")
    c = volkit.render(gpu.cpu_twin(scene), 8, 8, classify="post2d", shading="phong", step=0.02)
    diff = np.abs(g.radiance - c.radiance)
    assert diff.max() < 2e-3 and diff.mean() < 1e-4 and c.radiance.max() > 0.1, (diff.max(), diff.mean())


def test_gpu_refuses_mismatched_transfer_functions():
    with pytest.raises(VolkitError, match="post2d"):
        volkit.render(Scene(VOLUME, BOX2D, CAMERA), 4, 4, backend="gpu")


# ---- bad input ---------------------------------------------------------------------------------------------------
@pytest.mark.parametrize("bad", [(0.0, 0.0), (1.0, 0.5), (-1.0, 2.0), (0.0, np.inf)])
def test_a_bad_gradient_range_is_refused(bad):
    with pytest.raises(VolkitError, match="gradient_range"):
        TransferFunction2D.from_widgets([BoxWidget((0, 1), (0, 1), 1.0)], (0, 1), bad)


@pytest.mark.parametrize("shape", [(0, 4, 4), (1, 5, 4), (5, 1, 4), (5, 5, 3), (5, 5)])
def test_an_empty_or_malformed_table_is_refused(shape):
    with pytest.raises(VolkitError, match=r"\(n, m, 4\)"):
        TransferFunction2D.from_table(np.zeros(shape), (0, 1), (0, 1))


def test_other_bad_input_is_refused():
    with pytest.raises(VolkitError, match="at least one widget"):
        TransferFunction2D.from_widgets([], (0, 1), (0, 1))
    with pytest.raises(VolkitError, match="finite and >= 0"):
        TransferFunction2D.from_table(np.full((2, 2, 4), np.nan), (0, 1), (0, 1))
    with pytest.raises(VolkitError, match="gradient"):
        BoxWidget((0, 1), (-0.5, 1), 1.0)
    with pytest.raises(VolkitError, match="half_width"):
        TriangleWidget(0.5, 0.0, (0, 1), 1.0)
    with pytest.raises(VolkitError, match="classify='post2d'"):  # the 2D function under a 1D classification
        volkit.render(Scene(VOLUME, BOX2D, CAMERA), 2, 1)
    with pytest.raises(VolkitError, match="TransferFunction2D"):  # and the other way round
        volkit.render(Scene(VOLUME, TransferFunction.preset("ramp"), CAMERA), 2, 1, classify="post2d")


# ---- scene files and the command line ----------------------------------------------------------------------------
SCENE2D = """
name = "two_d"
[volume]
generator = "gaussian_blobs"
shape = [10, 10, 10]
[transfer2d]
gradient_range = [0.0, 6.0]
[[transfer2d.widgets]]
type = "box"
value = [0.5, 1.0]
gradient = [0.0, 1.5]
sigma_t = 4.0
emission = [1.0, 0.8, 0.2]
[[transfer2d.widgets]]
type = "triangle"
center = 0.4
half_width = 0.3
gradient = [1.5, 6.0]
sigma_t = 6.0
emission = 0.7
[camera]
eye = [0, 0, 4]
"""


def test_a_scene_file_describes_a_2d_transfer_function_and_the_cli_renders_it(tmp_path):
    """[transfer2d] widgets become a TransferFunction2D and classify defaults to post2d: the command line's image is
    volkit.render's with classify='post2d', bit for bit."""
    from volkit.cli import main

    path = tmp_path / "two_d.toml"
    path.write_text(SCENE2D)
    scene = volkit.load_scene(path)
    assert isinstance(scene.transfer, TransferFunction2D) and scene.options["classify"] == "post2d"
    assert scene.transfer.gradient_range == (0.0, 6.0) and scene.transfer.domain == scene.volume.range
    box, tri = scene.transfer.widgets
    assert box == BoxWidget((0.5, 1.0), (0.0, 1.5), 4.0, (1.0, 0.8, 0.2)) and tri.emission == (0.7, 0.7, 0.7)
    out = tmp_path / "a.npy"
    assert main(["render", str(path), "--size", "8x6", "--out", str(out), "--quiet", "--step", "0.05"]) == 0
    ref = volkit.render(scene, 8, 6, classify="post2d", step=0.05)
    np.testing.assert_array_equal(np.load(out), ref.radiance)
    assert ref.radiance.max() > 0.05


@pytest.mark.parametrize("replace, match", [
    (("[transfer2d]", "[transfer]\npreset = \"ramp\"\n[transfer2d]"), "exactly one of \\[transfer\\]"),
    (("gradient_range = [0.0, 6.0]", "gradient_range = [0.0, 0.0]"), "gradient_range must be two finite numbers"),
    (("gradient_range = [0.0, 6.0]", "gradient_range = [0.0, 6.0]\ntable = []"), "exactly one of"),
    (('type = "box"', 'type = "disc"'), "type = one of \\['box', 'triangle'\\]"),
    (("half_width = 0.3", "half_widht = 0.3"), "unknown key\\(s\\) \\['half_widht'\\]"),
    (("sigma_t = 4.0", "sigma_t = -4.0"), "sigma_t and emission must be finite and >= 0"),
    (("[camera]", "[render]\nclassify = \"pre\"\n[camera]"), "classify = \"post2d\""),
])
def test_bad_2d_scene_files_are_refused(tmp_path, replace, match):
    path = tmp_path / "bad.toml"
    path.write_text(SCENE2D.replace(*replace, 1))
    with pytest.raises(VolkitError, match=match):
        volkit.load_scene(path)


def test_an_empty_table_in_a_scene_file_is_refused(tmp_path):
    text = SCENE2D.split("[[transfer2d.widgets]]")[0] + "table = []\n[camera]\neye = [0, 0, 4]\n"
    path = tmp_path / "empty.toml"
    path.write_text(text)
    with pytest.raises(VolkitError, match=r"empty or one-node table"):
        volkit.load_scene(path)


def test_the_planner_and_the_path_tracer_refuse_a_2d_function_by_name():
    """Both bound a 1D function (its radiance, its majorant): a 2D one is refused up front, not deep inside."""
    scene = Scene(VOLUME, BOX2D, CAMERA)
    with pytest.raises(VolkitError, match="planner bounds a 1D transfer function"):
        volkit.render(scene, 4, 4, classify="post2d", tolerance=1e-2)
    with pytest.raises(VolkitError, match="majorant .* 1D transfer"):
        volkit.montecarlo.path_trace(scene, 4, 4, spp=1, classify="post2d")


def test_the_explorer_refuses_a_2d_function_by_name():
    from volkit.gpu import explore

    with pytest.raises(VolkitError, match="explorer edits 1D transfer functions"):
        explore.Explorer(Scene(VOLUME, BOX2D, CAMERA))


def test_the_default_step_reads_each_gradient_row_at_its_own_gradient():
    """The box's edge jumps from 0 to 3 between two of the 256 value nodes: a feature w = 1/255 wide on the rows
    it covers (g_j <= 0.5, rows 0..12 of 64 over [0, 2.5]). Those rows are read up to the next row's gradient,
    g_13 = 2.5 * 13 / 63, so the step is w / g_13 = 0.0076, not w / G with the data's steepest gradient G (its 99th
    percentile, 3.8 at the seam between the halves), which a 1D function of the same box would need (0.001)."""
    from volkit._render import default_step, steepest_gradient

    assert steepest_gradient(VOLUME) > 3.0
    assert default_step(VOLUME, BOX2D, "post2d") == pytest.approx((1 / 255) / (2.5 * 13 / 63), rel=1e-9)
