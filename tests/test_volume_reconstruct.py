"""Volume data model and reconstruction filters (slides 16-20)."""

import numpy as np
import pytest

from volkit import Volume, VolkitError
from volkit import reconstruct as R

RNG = np.random.default_rng(1234)


def _random_volume(shape=(5, 6, 7), spacing=(0.5, 1.25, 2.0), origin=(-1.0, 0.3, 2.0), channels=None, seed=0):
    rng = np.random.default_rng(seed)
    data = rng.random(shape if channels is None else shape + (channels,))
    return Volume(data, spacing=spacing, origin=origin)


def _inside_points(vol, n=500, seed=1):
    rng = np.random.default_rng(seed)
    return vol.origin + rng.random((n, 3)) * vol.extent


def test_volume_geometry_and_readonly():
    v = Volume(np.zeros((4, 5, 6)), spacing=(1.0, 0.5, 2.0), origin=(1, 2, 3))
    assert v.shape == (4, 5, 6)
    np.testing.assert_array_equal(v.upper, [1 + 3, 2 + 2.0, 3 + 10.0])
    np.testing.assert_array_equal(v.grid_points()[3, 4, 5], v.upper)
    with pytest.raises(ValueError):
        v.data[0, 0, 0] = 1.0  # read-only so caches stay valid


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(data=np.zeros((1, 4, 4))), "at least 2 samples"),
        (dict(data=np.zeros((4, 4))), "shape"),
        (dict(data=np.full((2, 2, 2), np.nan)), "non-finite"),
        (dict(data=np.zeros((2, 2, 2)), spacing=(1, 0, 1)), "spacing must be positive"),
        (dict(data=np.zeros((2, 2, 2)), spacing=(1, 1)), "spacing"),
        (dict(data="abc"), "numeric"),
    ],
)
def test_volume_bad_input(kwargs, match):
    with pytest.raises(VolkitError, match=match):
        Volume(**kwargs)


def test_linear_fields_are_reproduced_exactly():
    # f = a + g . p sampled on an anisotropic grid: trilinear is exact for
    # (multi)linear fields, so only rounding (~1e-15 relative) remains.
    vol0 = _random_volume()
    g = np.array([0.7, -1.3, 0.4])
    vol = vol0.with_data(0.25 + vol0.grid_points() @ g)
    pts = _inside_points(vol)
    np.testing.assert_allclose(R.trilinear(vol, pts), 0.25 + pts @ g, rtol=0, atol=1e-12)


def test_catmull_rom_reproduces_quadratics_away_from_the_border():
    # Catmull-Rom tangents (f[i+1] - f[i-1]) / 2 are exact for quadratics and a
    # cubic Hermite segment with exact values and tangents reproduces them, so the
    # error is rounding only -- in cells whose 4x4x4 stencil lies inside the grid.
    # In the outermost cells clamp-to-edge breaks this (shown by the last assert).
    vol0 = _random_volume(shape=(8, 8, 8))
    quad = lambda p: 0.3 + p @ [0.7, -1.3, 0.4] + 0.5 * p[..., 0] ** 2 - 0.2 * p[..., 1] * p[..., 2]
    vol = vol0.with_data(quad(vol0.grid_points()))
    rng = np.random.default_rng(2)
    inner = vol.origin + vol.spacing * (1 + rng.random((400, 3)) * (np.array(vol.shape) - 3))
    np.testing.assert_allclose(R.catmull_rom(vol, inner), quad(inner), rtol=0, atol=1e-11)
    border = vol.origin + vol.spacing * rng.random((400, 3)) * 0.9  # first cell
    assert np.abs(R.catmull_rom(vol, border) - quad(border)).max() > 1e-3


def test_trilinear_matches_slide_19_sum_of_eight_weights():
    # Independent formula: the explicit 8-term weighted sum of slide 19.
    vol = _random_volume(seed=3)
    pts = _inside_points(vol, 300, seed=4)
    g = (pts - vol.origin) / vol.spacing
    i0 = np.minimum(np.floor(g).astype(int), np.array(vol.shape) - 2)
    w = g - i0
    d = vol.data
    expect = np.zeros(len(pts))
    for dx in (0, 1):
        for dy in (0, 1):
            for dz in (0, 1):
                wt = (w[:, 0] if dx else 1 - w[:, 0]) * (w[:, 1] if dy else 1 - w[:, 1]) * (w[:, 2] if dz else 1 - w[:, 2])
                expect += wt * d[i0[:, 0] + dx, i0[:, 1] + dy, i0[:, 2] + dz]
    np.testing.assert_allclose(R.trilinear(vol, pts), expect, rtol=0, atol=1e-13)


def test_trilinear_weights_sum_to_one_and_are_convex():
    # A constant field reconstructs to the constant (weights sum to 1); the
    # result of random data lies within the min/max of the 8 corners (weights >= 0).
    vol = _random_volume(seed=5)
    pts = _inside_points(vol, 400, seed=6)
    np.testing.assert_allclose(R.trilinear(vol.with_data(np.full(vol.shape, 3.5)), pts), 3.5, atol=1e-14)
    vals = R.trilinear(vol, pts)
    assert vals.min() >= vol.data.min() - 1e-15 and vals.max() <= vol.data.max() + 1e-15


def test_nearest_is_cell_centred():
    # Every point within half a spacing of node i (per axis) gets node i's value.
    vol = _random_volume(seed=7)
    rng = np.random.default_rng(8)
    idx = np.stack([rng.integers(0, n, 200) for n in vol.shape], axis=1)
    offset = (rng.random((200, 3)) - 0.5) * 0.999 * vol.spacing  # strictly inside the half-cell
    pts = np.clip(vol.origin + idx * vol.spacing + offset, vol.origin, vol.upper)
    np.testing.assert_array_equal(R.nearest(vol, pts), vol.data[idx[:, 0], idx[:, 1], idx[:, 2]])


@pytest.mark.parametrize("filt", [R.nearest, R.trilinear, R.catmull_rom])
def test_zero_outside_bounds_and_exact_at_nodes(filt):
    vol = _random_volume(seed=9)
    outside = np.array([vol.origin - 1e-6, vol.upper + [0, 0, 1e-3], [vol.center[0], vol.upper[1] + 0.1, vol.center[2]]])
    np.testing.assert_array_equal(filt(vol, outside), 0.0)
    nodes = vol.grid_points().reshape(-1, 3)
    np.testing.assert_allclose(filt(vol, nodes), vol.data.reshape(-1), atol=1e-12)  # interpolating filters


def test_multichannel_volumes_reconstruct_per_channel():
    vol = _random_volume(channels=4, seed=10)
    pts = _inside_points(vol, 50)
    out = R.trilinear(vol, pts)
    assert out.shape == (50, 4)
    for c in range(4):
        np.testing.assert_allclose(out[:, c], R.trilinear(vol.with_data(vol.data[..., c]), pts), atol=1e-14)


def _convergence(filt, ns):
    # Smooth periodic-free test field; interior points only so border clamping
    # of Catmull-Rom does not enter.
    f = lambda p: np.sin(2.1 * p[..., 0]) * np.cos(1.7 * p[..., 1]) + 0.5 * np.sin(1.3 * p[..., 2])
    pts = np.random.default_rng(11).uniform(-0.5, 0.5, (2000, 3))
    errs = []
    for n in ns:
        ax = np.linspace(-1, 1, n)
        P = np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), -1)
        vol = Volume(f(P), spacing=2 / (n - 1), origin=(-1, -1, -1))
        errs.append(np.abs(filt(vol, pts) - f(pts)).max())
    return np.log2(np.array(errs[:-1]) / np.array(errs[1:]))


def test_reconstruction_orders():
    # Halving the spacing: trilinear error falls like h^2 (order 2), Catmull-Rom
    # like h^3, nearest like h. Measured orders must be within 0.35 of theory
    # (the max-norm estimate fluctuates with where the worst point lands in a cell).
    ns = [9, 17, 33, 65]
    assert np.all(np.abs(_convergence(R.trilinear, ns) - 2) < 0.35)
    assert np.all(np.abs(_convergence(R.catmull_rom, ns) - 3) < 0.35)
    assert np.all(np.abs(_convergence(R.nearest, ns) - 1) < 0.35)


def test_gradient_exact_for_linear_fields():
    vol0 = _random_volume()
    g = np.array([0.7, -1.3, 0.4])
    vol = vol0.with_data(vol0.grid_points() @ g)
    grads = R.gradient(vol, _inside_points(vol, 100))
    np.testing.assert_allclose(grads, np.broadcast_to(g, grads.shape), atol=1e-12)


def test_points_shape_errors_and_filter_lookup():
    vol = _random_volume()
    with pytest.raises(VolkitError, match=r"\(\.\.\., 3\)"):
        R.trilinear(vol, np.zeros((4, 2)))
    with pytest.raises(VolkitError, match="catmull_rom"):
        R.get_filter("cubic")
    assert R.get_filter("nearest") is R.nearest
    assert R.trilinear(vol, np.zeros((2, 5, 3)) + vol.center).shape == (2, 5)


@pytest.mark.parametrize("filt", [R.nearest, R.trilinear, R.catmull_rom])
@pytest.mark.parametrize("channels", [None, 4])
def test_volume_stores_c_order_and_reconstruction_does_not_copy_it(filt, channels):
    """A Fortran-ordered array (what the file loaders produce) is stored in C order, so the filters' flat view
    of the samples is a view: reconstructing 20 points allocates far less than one copy of the volume."""
    import tracemalloc

    rng = np.random.default_rng(7)
    shape = (40, 30, 20) if channels is None else (40, 30, 20, channels)
    data = np.asfortranarray(rng.random(shape))
    vol = Volume(data, spacing=(0.5, 1.0, 2.0))
    assert vol.data.flags.c_contiguous
    np.testing.assert_array_equal(vol.data, data)
    pts = _inside_points(vol, n=20)
    filt(vol, pts)  # warm up (imports, caches)
    tracemalloc.start()
    try:
        filt(vol, pts)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    # 20 points x 64 taps of float64 and int64 temporaries stay below ~100 kB; a copy of the volume is
    # 40 * 30 * 20 * 8 = 192 kB (x 4 channels), so a tenth of it separates "view" from "copy" with margin.
    assert peak < vol.data.nbytes / 10 + 120_000 and peak < vol.data.nbytes, (peak, vol.data.nbytes)


def test_volume_is_immutable_and_replace_makes_a_changed_copy():
    v = Volume(np.arange(24.0).reshape(2, 3, 4), spacing=(1.0, 2.0, 3.0), origin=(1, 2, 3), name="a")
    for key, value in (("spacing", np.ones(3)), ("origin", np.zeros(3)), ("data", np.zeros((2, 3, 4))), ("name", "b")):
        with pytest.raises(AttributeError, match="replace"):
            setattr(v, key, value)
    for arr in (v.data, v.spacing, v.origin):
        with pytest.raises(ValueError, match="read-only"):
            arr[0] = 5.0
    w = v.replace(spacing=2.0, name="b")
    assert w is not v and w.name == "b" and v.name == "a"
    np.testing.assert_array_equal(w.upper, [1 + 2.0, 2 + 4.0, 3 + 6.0])
    np.testing.assert_array_equal(v.upper, [1 + 1.0, 2 + 4.0, 3 + 9.0])
    np.testing.assert_array_equal(w.data, v.data)
    with pytest.raises(VolkitError, match="spacing must be positive"):
        v.replace(spacing=0)
    with pytest.raises(VolkitError, match="unknown field"):
        v.replace(shape=(2, 2, 2))
    import copy
    import pickle

    for c in (pickle.loads(pickle.dumps(v)), copy.deepcopy(v)):
        assert not c.data.flags.writeable and not c.spacing.flags.writeable
        np.testing.assert_array_equal(c.data, v.data)


def test_editing_a_rendered_volume_raises_and_replace_renders_the_new_grid():
    """The pre-classification and gradient caches are keyed by the volume object: with the grid editable, a
    render after an edit used the old grid. Now the edit raises, and the replaced volume renders on its own grid."""
    from volkit import Camera, Scene, TransferFunction, render
    from volkit.reconstruct import gradient_volume

    x = np.linspace(0.0, 1.0, 9)
    vol = Volume(np.broadcast_to(x[:, None, None], (9, 9, 9)), spacing=0.125)  # f = x on [0, 1]^3
    tf = TransferFunction.preset("fire", domain=(0.0, 1.0))
    cam = Camera(eye=(0.5, 0.5, 3.0), target=(0.5, 0.5, 0.5), projection="orthographic", ortho_height=2.0)
    scene = Scene(vol, tf, cam)
    render(scene, 8, 8, classify="pre", progress=False)
    np.testing.assert_allclose(gradient_volume(vol).data[4, 4, 4], [1.0, 0.0, 0.0], atol=1e-12)
    with pytest.raises(AttributeError):
        vol.spacing = np.full(3, 0.25)
    with pytest.raises(ValueError):
        vol.origin[0] = 10.0
    moved = vol.replace(spacing=0.25, origin=(-0.5, 0.0, 0.0))  # f = (x + 0.5) / 2 over [-0.5, 1.5]
    # central differences of a linear field are exact: df/dx = 1 / (8 * 0.25) = 0.5 on the new grid
    np.testing.assert_allclose(gradient_volume(moved).data[4, 4, 4], [0.5, 0.0, 0.0], atol=1e-12)
    a = render(Scene(moved, tf, cam), 8, 8, classify="pre", progress=False)
    b = render(Scene(Volume(np.array(moved.data), 0.25, (-0.5, 0.0, 0.0)), tf, cam), 8, 8, classify="pre",
               progress=False)  # a fresh volume on the same grid: no cache shared with `vol`
    np.testing.assert_array_equal(a.radiance, b.radiance)


def test_complex_data_is_refused_with_an_abs_hint():
    with pytest.raises(VolkitError, match=r"complex.*np\.abs"):
        Volume(np.ones((2, 2, 2)) * (1 + 1j))
