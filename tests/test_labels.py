"""Label (segmentation) volumes: one colour and extinction per label (TransferFunction.labels), nearest reconstruction."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume, VolkitError

RED, BLUE = np.array([1.0, 0.1, 0.0]), np.array([0.0, 0.2, 1.0])


def _blocks():
    """Labels along x (nodes x = 0 .. 7, spacing 1): 0 0 1 1 1 2 2 0, constant in y and z."""
    labels = np.array([0, 0, 1, 1, 1, 2, 2, 0], dtype=float)
    vol = Volume(np.broadcast_to(labels[:, None, None], (8, 4, 4)).copy())
    tf = TransferFunction.labels([[0.5, 0.5, 0.5], RED, BLUE], [0.0, 0.4, 0.7])
    cam = Camera(eye=(-10, 1.5, 1.5), target=(3.5, 1.5, 1.5), projection="orthographic", ortho_height=1.0)
    return Scene(vol, tf, cam, background=(0.05, 0.05, 0.05))


def test_every_label_reads_its_own_entry():
    tf = TransferFunction.labels(np.eye(3)[[0, 1, 2, 0]], [0.0, 1.0, 2.0, 3.0])
    for t in (tf, tf.tabulate(256)):  # and the GPU's table
        s, e = t(np.arange(4.0))
        assert np.array_equal(s, [0.0, 1.0, 2.0, 3.0]) and np.array_equal(e, np.eye(3)[[0, 1, 2, 0]])
    with pytest.raises(VolkitError, match=r"\(K, 3\)"):
        TransferFunction.labels([[1, 0, 0]], [1.0, 2.0])


def test_a_ray_through_label_blocks_matches_beers_law():
    """Nearest reconstruction puts the label boundaries at the half-integers: label 1 over x in [1.5, 4.5] (length 3),
    label 2 over [4.5, 6.5] (length 2). At the grid's step 0.5 the interval edges fall on them, so each sample sees
    one label and the march is exact: L = Lv1 (1 - e^-3 s1) + e^-3 s1 Lv2 (1 - e^-2 s2) + T background."""
    scene = _blocks()
    img = volkit.render(scene, 3, 3, reconstruct="nearest", threshold=0, progress=False)
    assert img.info["step"] == 0.5
    t1, t2 = np.exp(-3 * 0.4), np.exp(-2 * 0.7)
    expected = RED * (1 - t1) + t1 * BLUE * (1 - t2) + t1 * t2 * np.array(scene.background)
    assert np.allclose(img.radiance, expected, rtol=0, atol=1e-12)
    assert np.allclose(img.transmittance, t1 * t2, rtol=0, atol=1e-12)


def test_gpu_labels(gpu_context):
    """The GPU's nearest reconstruction and 256-entry table read the same labels: the closed form to float32."""
    from volkit import gpu

    scene = _blocks()
    img = gpu.render(scene, 3, 3, reconstruct="nearest", threshold=0)
    ref = volkit.render(gpu.cpu_twin(scene), 3, 3, reconstruct="nearest", threshold=0, progress=False)
    assert np.abs(img.radiance - ref.radiance).max() <= 1e-5  # float32 exp and products of a dozen samples


# ---------------------------------------------------------------- smooth boundaries (classify="labels", volkit.labels)

from volkit import labels as vlabels  # noqa: E402
from volkit.classify import post  # noqa: E402
from volkit.reconstruct import nearest, trilinear  # noqa: E402

R, CENTRE = 5.3, np.array([8.3, 8.6, 8.45])  # in voxels (spacing 1), off the nodes so no direction is special


def _fibonacci(m):
    """``m`` nearly uniform unit directions (a Fibonacci lattice on the sphere: deterministic, no seed needed)."""
    k = np.arange(m) + 0.5
    phi, theta = np.arccos(1 - 2 * k / m), np.pi * (1 + 5 ** 0.5) * k
    return np.stack([np.cos(theta) * np.sin(phi), np.sin(theta) * np.sin(phi), np.cos(phi)], axis=-1)


@pytest.fixture(scope="module")
def sphere():
    """Two labels on an 18^3 grid: 1 on the nodes within R of the centre, 0 elsewhere; and 600 radial directions."""
    g = np.stack(np.meshgrid(*[np.arange(18.0)] * 3, indexing="ij"), axis=-1)
    vol = Volume((np.linalg.norm(g - CENTRE, axis=-1) <= R).astype(float), name="sphere")
    tf = TransferFunction.labels([[0, 0, 0], [1, 1, 1]], [0.0, 1.0])
    return vol, tf, _fibonacci(600)


def _boundary(label_at, dirs):
    """The radius where each radial line from the centre first leaves label 1: a scan at 0.05 over R -+ 1.8
    (the staircase's corners reach sqrt(3)/2 from it), then bisection."""
    r = np.arange(R - 1.8, R + 1.8, 0.05)
    inside = label_at(CENTRE + r[None, :, None] * dirs[:, None, :]) == 1
    j = np.argmax(~inside, axis=1)
    assert np.all(j > 0) and np.all(inside[:, 0]) and not np.any(inside[:, -1])
    lo, hi = r[j - 1], r[j]
    for _ in range(30):  # 0.05 / 2^30: far below any error measured here
        mid = 0.5 * (lo + hi)
        ins = label_at(CENTRE + mid[:, None] * dirs) == 1
        lo, hi = np.where(ins, mid, lo), np.where(ins, hi, mid)
    return 0.5 * (lo + hi)


def _angles(normals, dirs):
    return np.arccos(np.clip(np.sum(normals * dirs, axis=1), -1.0, 1.0))


def test_smooth_label_boundaries_follow_the_sphere_where_nearest_is_a_staircase(sphere):
    vol, tf, dirs = sphere
    # Nearest (the classic label render): the boundary is the faces of the voxel boxes.
    rn = _boundary(lambda p: post(vol, tf, p, nearest)[0], dirs)
    step = (np.floor(CENTRE + (rn + 1e-7)[:, None] * dirs + 0.5) - np.floor(CENTRE + (rn - 1e-7)[:, None] * dirs + 0.5))
    axis_aligned = np.count_nonzero(step, axis=1) == 1
    assert axis_aligned.mean() > 0.97  # the crossing is a face of a box (an edge or a corner: measure zero, rounding)
    normals_n = step[axis_aligned] / np.linalg.norm(step[axis_aligned], axis=1, keepdims=True)
    # Closed form of a staircase: around a point of the sphere with normal n the boxes' faces of axis i cover
    # |n_i| per unit area and a ray along n meets them with weight |n_i| again, so it sees axis i with
    # probability n_i^2 (they sum to 1), at the angle arccos|n_i|. Over uniform directions |n_i| is uniform on
    # [0, 1]: E = 3 int_0^1 u^2 arccos(u) du = 3 * 2/9 = 2/3 rad (38.2 degrees). 600 lattice directions: the
    # mean's sampling error is about std / sqrt(600) = 0.8 degrees; 3 degrees is four of those.
    assert abs(np.degrees(_angles(normals_n, dirs[axis_aligned]).mean() - 2 / 3)) < 3.0
    en = rn - R
    assert np.sqrt(np.mean(en ** 2)) > 0.25  # half a voxel either way: a uniform error has rms 1/sqrt(12) = 0.29

    def smooth(sigma):
        classify = vlabels.Labels(sigma)
        rs = _boundary(lambda p: classify(vol, tf, p, trilinear)[0], dirs)
        # The boundary is where the two indicators tie: its normal is the gradient of w0 - w1 (central differences).
        ind, p, h = vlabels.indicator_volume(vol, sigma), CENTRE + rs[:, None] * dirs, 1e-5
        grad = np.stack([np.diff(trilinear(ind, p - h * e) - trilinear(ind, p + h * e), axis=-1)[:, 0]
                         for e in np.eye(3)], axis=-1)  # d(w1 - w0) / dx, negated: points outward
        return rs - R, np.degrees(_angles(grad / np.linalg.norm(grad, axis=1, keepdims=True), dirs))

    e0, a0 = smooth(0.0)
    # Every node keeps its label, and between nodes the boundary is the trilinear 0.5 level set: within a
    # fraction of a voxel of the true radius (rms below 0.2, unbiased to 0.1), its normal within 0.6 of the
    # staircase's 2/3 rad on average (23 degrees; 38 for nearest).
    assert np.sqrt(np.mean(e0 ** 2)) < 0.2 and abs(e0.mean()) < 0.1
    assert a0.mean() < 0.6 * np.degrees(2 / 3)
    e7, a7 = smooth(0.7)
    # A blur of 0.7 voxel: the normal within a third of the staircase's (13 degrees), the radius still within
    # a fraction of a voxel (the blur's shrinking of a sphere, about sigma^2 / R = 0.09 voxel, included).
    assert np.sqrt(np.mean(e7 ** 2)) < 0.2 and a7.mean() < np.degrees(2 / 3) / 3
    print(f"rms radius error (voxels): nearest {np.sqrt(np.mean(en ** 2)):.3f}, labels {np.sqrt(np.mean(e0 ** 2)):.3f}, "
          f"labels(sigma=0.7) {np.sqrt(np.mean(e7 ** 2)):.3f}; mean normal error (degrees): nearest "
          f"{np.degrees(_angles(normals_n, dirs[axis_aligned]).mean()):.1f}, labels {a0.mean():.1f}, "
          f"labels(sigma=0.7) {a7.mean():.1f}")


def test_every_node_keeps_its_label_and_a_blur_loses_lone_voxels():
    data = np.random.default_rng(5).integers(0, 3, size=(5, 4, 6)).astype(float)
    vol = Volume(data)
    tf = TransferFunction.labels([[0, 0, 0], [1, 0, 0], [0, 0, 1]], [0.0, 1.0, 2.0])
    value, sigma_t, emission = vlabels.labels(vol, tf, vol.grid_points().reshape(-1, 3), trilinear)
    assert np.array_equal(value, data.reshape(-1)) and np.array_equal(sigma_t, data.reshape(-1))
    lone = np.zeros((7, 7, 7))
    lone[3, 3, 3] = 1.0
    one = Volume(lone)
    # Blurred by sigma = 0.7 voxel the lone voxel's indicator at its node is the Gaussian's central weight
    # cubed, about 0.55^3 = 0.17 < 1/2: the background wins. Unblurred it keeps its label.
    at = np.array([[3.0, 3.0, 3.0]])
    assert vlabels.Labels(0.7)(one, tf, at, trilinear)[0][0] == 0.0
    assert vlabels.labels(one, tf, at, trilinear)[0][0] == 1.0


def test_label_classification_renders_the_blocks_closed_form_where_interpolated_label_numbers_do_not():
    """In _blocks the labels change along x only, so each indicator is linear between nodes and the largest
    switches at the half-integers: classify="labels" with trilinear reconstruction puts the boundaries where
    nearest does and renders the same closed form. Interpolating the label numbers (post, trilinear) passes
    from label 2 to 0 through label 1's red between x = 5 and 7."""
    scene = _blocks()
    t1, t2 = np.exp(-3 * 0.4), np.exp(-2 * 0.7)
    expected = RED * (1 - t1) + t1 * BLUE * (1 - t2) + t1 * t2 * np.array(scene.background)
    img = volkit.render(scene, 3, 3, classify="labels", threshold=0, progress=False)
    assert img.info["step"] == 0.5  # the grid's rule: the transfer function is read at integers only
    assert np.allclose(img.radiance, expected, rtol=0, atol=1e-12)
    near = volkit.render(scene, 3, 3, classify="labels", reconstruct="nearest", threshold=0, progress=False)
    ref = volkit.render(scene, 3, 3, classify="post", reconstruct="nearest", threshold=0, progress=False)
    assert np.array_equal(near.radiance, ref.radiance)  # labels of nearest indicators: nearest labels, exactly
    blend = volkit.render(scene, 3, 3, classify="post", reconstruct="trilinear", step=0.5, threshold=0, progress=False)
    assert np.abs(blend.radiance - expected).max() > 0.01


def test_bad_label_volumes_are_refused():
    tf = TransferFunction.labels([[0, 0, 0], [1, 0, 0]], [0.0, 1.0])
    cam = Camera(eye=(-10, 0.5, 0.5), target=(0.5, 0.5, 0.5))
    with pytest.raises(VolkitError, match=r"integers 0 \.\. 255; node \(0, 0, 0\) holds 0\.5"):
        volkit.render(Scene(Volume(np.full((2, 2, 2), 0.5)), tf, cam), 2, 2, classify="labels", progress=False)
    with pytest.raises(VolkitError, match="sigma must be"):
        vlabels.Labels(-1.0)


def _three_labels():
    """A 12^3 label volume: a ball of label 1 (radius 3.4 voxels) cut by a slab of label 2 (x > 6.6), 0 elsewhere."""
    g = np.stack(np.meshgrid(*[np.arange(12.0)] * 3, indexing="ij"), axis=-1)
    data = np.where(np.linalg.norm(g - [5.2, 5.6, 5.4], axis=-1) <= 3.4, 1.0, 0.0)
    data[(g[..., 0] > 6.6) & (data == 1)] = 2.0
    tf = TransferFunction.labels([[0, 0, 0], RED, BLUE], [0.0, 0.6, 1.2])
    cam = Camera(eye=(24.0, -14.0, 10.0), target=(5.5, 5.5, 5.5), fov=30)
    return Scene(Volume(data, name="labels3"), tf, cam, background=(0.05, 0.05, 0.05))


@pytest.mark.parametrize("reconstruct", ["trilinear", "nearest"])
def test_gpu_smooth_labels_match_the_cpu_twin(gpu_context, reconstruct):
    """classify_labels.glsl against volkit.labels on the CPU twin, to the parity bounds of docs/ARCHITECTURE.md
    (max 2e-3, mean 1e-4 on radiance). A sample's label can differ only where two interpolated indicators tie
    to float32 rounding (about 1e-7), which none of these few thousand samples comes near; the rest is the
    float32 rounding of the composite."""
    from volkit import gpu

    scene = _three_labels()
    img = gpu.render(scene, 24, 24, classify="labels", reconstruct=reconstruct, threshold=0)
    ref = volkit.render(gpu.cpu_twin(scene), 24, 24, classify="labels", reconstruct=reconstruct, threshold=0,
                        progress=False)
    diff = np.abs(img.radiance - ref.radiance)
    assert img.info["step"] == ref.info["step"] == 0.5
    assert diff.max() <= 2e-3 and diff.mean() <= 1e-4, (diff.max(), diff.mean())
    assert ref.radiance[..., 0].max() > 0.2 and ref.radiance[..., 2].max() > 0.2  # both labels in view
    print(f"{reconstruct}: max {diff.max():.2e}, mean {diff.mean():.2e}")


def test_gpu_labels_refuse_more_than_four(gpu_context):
    from volkit import gpu

    scene = _three_labels()
    five = Scene(scene.volume.with_data(np.minimum(scene.volume.data * 2, 4)),
                 TransferFunction.labels(np.eye(3)[[0, 1, 2, 0, 1]], [0.0, 1, 1, 1, 1]), scene.camera)
    with pytest.raises(VolkitError, match="at most 4 labels"):
        gpu.render(five, 8, 8, classify="labels")


def test_the_blended_alternative_is_pre_classification():
    """The docstring's claim: pre-classification with trilinear reconstruction of a label volume is the blend of
    the labels' extinctions and (extinction-weighted) radiances by the interpolated indicators. Independent
    sums over the indicators against volkit.classify.pre, to rounding (1e-12 on O(1) values)."""
    from volkit.classify import pre

    data = np.random.default_rng(8).integers(0, 3, size=(6, 5, 4)).astype(float)
    vol = Volume(data)
    sig, emi = np.array([0.0, 1.0, 2.5]), np.array([[0, 0, 0], RED, BLUE])
    tf = TransferFunction.labels(emi, sig)
    pts = np.random.default_rng(9).uniform(0, 1, size=(200, 3)) * (np.array(vol.shape) - 1)
    w = trilinear(vlabels.indicator_volume(vol), pts)  # (200, 3)
    sigma = w @ sig
    lv = (w * sig) @ emi / np.where(sigma > 0, sigma, 1.0)[:, None]
    _, s_pre, e_pre = pre(vol, tf, pts, trilinear)
    assert np.abs(s_pre - sigma).max() < 1e-12 and np.abs(e_pre - lv).max() < 1e-12
