"""Acceleration (slide 42): 3D DDA, empty-space skipping, brick-wise bulk integration, adaptive steps."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, render
from volkit import accel as A
from volkit import march as M
from volkit.acquire import constant, gaussian_blobs


@pytest.fixture(scope="module")
def sparse():
    # Blobs whose tails fall below 0.05, where the transfer function is exactly
    # transparent: most bricks are empty and skippable.
    vol = gaussian_blobs(shape=(48, 48, 48), centers=[[-0.4, -0.3, 0.0], [0.45, 0.3, 0.2]], sigmas=[0.18, 0.15])
    tf = TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 12.0], [[0, 0, 0], [0.2, 0.1, 0.0], [1.0, 0.7, 0.3]])
    return Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=30, elevation=20), background=(0.1, 0.1, 0.2))


def test_dda_visits_the_cells_a_dense_search_finds():
    # Independent check: sample the segment densely, map points to cells, and
    # compare the ordered list of distinct cells (short clips at corners can be
    # skipped by the dense search, so we compare only cells with chords > 1e-3).
    rng = np.random.default_rng(0)
    lower, cell, dims = np.array([-1.0, -1.0, -1.0]), np.array([0.25, 0.5, 0.4]), (8, 4, 5)
    upper = lower + cell * dims
    for _ in range(30):
        o = rng.uniform(-3, 3, 3)
        d = rng.normal(size=3)
        d /= np.linalg.norm(d)
        te, tx = M.intersect_box(o[None], d[None], lower, upper)
        cells, t0, t1 = A.dda(o, d, lower, cell, dims, te[0], tx[0])
        if tx[0] <= te[0]:
            assert len(cells) == 0
            continue
        np.testing.assert_allclose(t0[1:], t1[:-1])  # contiguous
        assert t0[0] == pytest.approx(te[0]) and t1[-1] == pytest.approx(tx[0])
        ts = np.linspace(te[0], tx[0], 20001)[1:-1]
        idx = np.clip(np.floor((o + ts[:, None] * d - lower) / cell).astype(int), 0, np.array(dims) - 1)
        change = np.r_[True, np.any(idx[1:] != idx[:-1], axis=1)]
        dense = idx[change]
        long = (t1 - t0) > 1e-3
        # every long DDA cell appears in the dense list, in the same order
        pos = [int(np.flatnonzero(np.all(dense == c, axis=1))[0]) for c in cells[long]]
        assert pos == sorted(pos)
        # midpoint of each DDA interval lies in its cell
        mid = o + (0.5 * (t0 + t1))[:, None] * d
        np.testing.assert_array_equal(np.floor((mid - lower) / cell).astype(int), cells)


def test_dda_axis_parallel_ray():
    cells, t0, t1 = A.dda([-2.0, 0.1, 0.1], [1.0, 0.0, 0.0], [-1, -1, -1], [0.5, 0.5, 0.5], (4, 4, 4), 1.0, 3.0)
    assert cells[:, 0].tolist() == [0, 1, 2, 3] and np.all(cells[:, 1:] == 2)
    np.testing.assert_allclose(t0, [1.0, 1.5, 2.0, 2.5])


def test_macro_grid_bounds_hold(sparse):
    grid = A.MacroGrid(sparse, brick=6)
    pts = np.random.default_rng(1).uniform(-1, 1, (50000, 3))
    _, s, _ = volkit.classify.post(sparse.volume, sparse.transfer, pts, volkit.reconstruct.trilinear)
    i = grid.brick_index(pts)
    assert np.all(s <= grid.sigma_max[i[:, 0], i[:, 1], i[:, 2]] + 1e-12)
    assert np.all(s >= grid.sigma_min[i[:, 0], i[:, 1], i[:, 2]] - 1e-12)
    assert 0.3 < grid.empty_fraction < 1.0


def test_empty_space_skipping_gives_the_same_image_with_less_work(sparse):
    grid = A.MacroGrid(sparse, brick=6)
    ref = render(sparse, 24, 24)
    fast = render(sparse, 24, 24, march=A.skip_empty(grid))
    # identical sample positions; skipped samples have sigma_t = 0 exactly
    np.testing.assert_allclose(fast.radiance, ref.radiance, atol=1e-14)
    o, d = sparse.camera.rays(24, 24)
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    te, tx = M.intersect_box(o, d, *sparse.volume.bounds)
    field = lambda p: volkit.classify.post(sparse.volume, sparse.transfer, p, volkit.reconstruct.trilinear)
    res = A.skip_empty(grid)(field, o, d, te, tx, 0.02, np.zeros(3))
    full = M.front_to_back(field, o, d, te, tx, 0.02, np.zeros(3))
    assert res.evaluated < 0.6 * full.samples.sum()


def test_brick_marching_matches_front_to_back_and_uses_closed_forms():
    # In a homogeneous box every brick is homogeneous: one evaluation per brick, exact.
    vol = constant(shape=(17, 17, 17), value=1.0)
    tf = TransferFunction.from_points([0, 2], [1.2, 1.2], [[0.5, 0.4, 0.3]] * 2)
    scene = Scene(vol, tf, Camera(eye=(0.3, 0.2, 4), up=(0, 1, 0)), background=(0.1, 0.1, 0.1))
    o, d = np.array([0.3, 0.2, 4.0]), np.array([-0.1, -0.05, -1.0])
    L, T, evals = A.march_bricks(scene, o, d, 0.01, grid=A.MacroGrid(scene, brick=4))
    ref = volkit.trace(scene, o, d, step=0.01, threshold=0, march="front_to_back")
    np.testing.assert_allclose(L, ref.L, atol=1e-12)
    assert evals <= 12 < len(ref)


def test_adaptive_step_error_is_bounded_and_it_saves_samples(sparse):
    # Steps grow at most 4x, so the adaptive image is no worse than marching with
    # 4x the step everywhere (midpoint error ~ h^2); and it is closer to the fine
    # reference than that uniformly coarse image.
    ref = render(sparse, 20, 20, step=0.005, threshold=0)
    ada = render(sparse, 20, 20, step=0.02, march=A.adaptive(power=1.0, max_factor=4.0), threshold=0)
    base = render(sparse, 20, 20, step=0.02, threshold=0)
    coarse = render(sparse, 20, 20, step=0.08, threshold=0)
    e_ada, e_coarse = np.abs(ada.radiance - ref.radiance).max(), np.abs(coarse.radiance - ref.radiance).max()
    assert e_ada < e_coarse
    assert ada.samples.sum() < base.samples.sum()
    rec = volkit.trace_pixel(sparse, 10, 10, 20, 20, step=0.02, march=A.adaptive(power=1.0, max_factor=4.0), threshold=0)
    np.testing.assert_allclose(rec.L, ada.radiance[10, 10], atol=1e-12)


def test_stored_steps_bound_the_optical_depth_of_every_interval(sparse):
    """Slide 42's stored maximum step: sigma_t dt <= tau_max in every interval, since sigma_t <= the brick's bound
    and dt <= tau_max / bound; intervals never cross a brick face; empty bricks get no sample."""
    grid = A.StepGrid(sparse, tau_max=0.05, brick=6)
    march = A.stored_steps(grid, max_factor=8.0)
    checked = 0
    for x, y in [(12, 12), (8, 14), (15, 9), (11, 6)]:
        rec = volkit.trace_pixel(sparse, x, y, 24, 24, step=0.02, march=march, threshold=0)
        assert len(rec) > 0
        assert np.all(rec.sigma_t * rec.dt <= 0.05 * (1 + 1e-12))
        assert np.all(rec.dt <= 8.0 * 0.02 * (1 + 1e-12))
        starts, ends = rec.t - 0.5 * rec.dt, rec.t + 0.5 * rec.dt
        b0 = grid.macro.brick_index(rec.origin + (starts + 1e-9)[:, None] * rec.direction)
        b1 = grid.macro.brick_index(rec.origin + (ends - 1e-9)[:, None] * rec.direction)
        assert np.array_equal(b0, b1)  # each interval inside one brick
        assert np.all(grid.steps[b0[:, 0], b0[:, 1], b0[:, 2]] < np.inf)  # none in an empty brick
        checked += len(rec)
    assert checked > 50


def test_stored_steps_are_exact_in_a_constant_medium():
    # Constant sigma_t and Lv: every midpoint rule is exact, whatever the steps, so Beer's law holds to rounding.
    vol = constant(shape=(17, 17, 17), value=1.0)
    tf = TransferFunction.from_points([0, 2], [2.5, 2.5], [[0.6, 0.4, 0.2]] * 2)
    scene = Scene(vol, tf, Camera(eye=(0.4, -0.3, 4), target=(0, 0, 0), up=(0, 1, 0)), background=(0.1, 0.2, 0.3))
    img = render(scene, 16, 16, march=A.stored_steps(A.StepGrid(scene, tau_max=0.3, brick=4)), threshold=0)
    o, d = scene.camera.rays(16, 16)
    te, tx = M.intersect_box(o.reshape(-1, 3), d.reshape(-1, 3), *vol.bounds)
    T = np.exp(-2.5 * np.maximum(tx - te, 0)).reshape(16, 16)
    np.testing.assert_allclose(img.transmittance, T, rtol=1e-12, atol=1e-15)
    L = (1 - T)[..., None] * np.array([0.6, 0.4, 0.2]) + T[..., None] * np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(img.radiance, L, rtol=1e-12, atol=1e-15)


def test_stored_steps_error_falls_with_tau_max_and_thin_bricks_take_fewer_samples(sparse):
    ref = render(sparse, 20, 20, step=0.004, threshold=0)
    errors, samples = [], []
    for tau in (0.4, 0.1, 0.025):
        img = render(sparse, 20, 20, step=0.02, march=A.stored_steps(A.StepGrid(sparse, tau_max=tau, brick=6), max_factor=8.0),
                     threshold=0)
        errors.append(np.sqrt(np.mean((img.radiance - ref.radiance) ** 2)))
        samples.append(img.samples.sum())
        rec = volkit.trace_pixel(sparse, 10, 10, 20, 20, step=0.02, threshold=0,
                                 march=A.stored_steps(A.StepGrid(sparse, tau_max=tau, brick=6), max_factor=8.0))
        np.testing.assert_allclose(rec.L, img.radiance[10, 10], atol=1e-12)  # the traced ray is the pixel's
    assert errors[0] > errors[1] > errors[2], errors
    assert samples[0] < samples[1] < samples[2], samples
    base = render(sparse, 20, 20, step=0.02, threshold=0)
    assert samples[0] < base.samples.sum()  # long steps in thin bricks, none in empty ones


def test_stored_steps_refuse_bad_arguments(sparse):
    with pytest.raises(volkit.VolkitError, match="tau_max"):
        A.StepGrid(sparse, tau_max=0)
    with pytest.raises(volkit.VolkitError, match="max_factor"):
        A.stored_steps(A.StepGrid(sparse), max_factor=0.5)
    with pytest.raises(volkit.VolkitError, match="jitter"):
        render(sparse, 8, 8, march=A.stored_steps(A.StepGrid(sparse)), seed=1)


@pytest.fixture(scope="module")
def cube():
    # A dense cube of value 1 in air: bricks inside it are homogeneous, bricks on its faces are not.
    vol = volkit.acquire.generate("constant", shape=(33, 33, 33))
    g = np.linspace(-1, 1, 33)
    inside = (np.abs(g)[:, None, None] <= 0.5) & (np.abs(g)[None, :, None] <= 0.5) & (np.abs(g)[None, None, :] <= 0.5)
    vol = volkit.Volume(inside.astype(float), vol.spacing, vol.origin)
    tf = TransferFunction.from_points([0.0, 0.2, 1.0], [0.0, 0.5, 2.0], [[0, 0, 0], [0.2, 0.3, 0.9], [1.0, 0.8, 0.3]])
    return Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=25, elevation=30), background=(0.05, 0.05, 0.1))


def test_bulk_integration_crosses_homogeneous_bricks_in_one_interval(cube):
    """Constant sigma_t and Lv in a brick: the telescoping product of exp(-sigma dt) and the sum of
    T (1 - b) Lv equal one interval's exp(-sigma l) and (1 - exp(-sigma l)) Lv exactly, so bulk and
    per-step marching agree to rounding, with fewer samples."""
    grid = A.StepGrid(cube, tau_max=0.05, brick=4, bulk=True)
    plain = A.StepGrid(cube, tau_max=0.05, brick=4)
    # nodes 8..24 of 33 per axis are inside (|g| <= 0.5): the bricks of nodes 4i..4i+4 for i = 2..5, 4^3 of them
    assert grid.bulk.sum() == 64 and np.all(grid.bulk[2:6, 2:6, 2:6]) and not plain.bulk.any()
    assert np.all(grid.macro.sigma_max[grid.bulk] == 2.0)
    a = render(cube, 24, 24, step=0.02, march=A.stored_steps(grid), threshold=0)
    b = render(cube, 24, 24, step=0.02, march=A.stored_steps(plain), threshold=0)
    np.testing.assert_allclose(a.radiance, b.radiance, atol=1e-13)
    np.testing.assert_allclose(a.transmittance, b.transmittance, atol=1e-13)
    assert a.samples.sum() < 0.9 * b.samples.sum()


def test_grids_and_marchers_name_what_they_expect(sparse):
    with pytest.raises(volkit.VolkitError, match="volkit.Scene"):
        A.StepGrid(np.zeros((4, 4, 4)))
    with pytest.raises(volkit.VolkitError, match="StepGrid"):
        A.stored_steps(sparse)
    with pytest.raises(volkit.VolkitError, match="MacroGrid"):
        A.skip_empty(A.StepGrid(sparse))


def test_stored_steps_break_down_in_thin_glowing_media_unless_capped():
    """Where the method fails: tau_max bounds the optical depth per interval, not the variation of the emission.
    A thin medium (sigma_t <= 0.05) that glows with a strongly varying colour gets stored steps of 2 world units,
    whole bricks per sample; only the cap max_factor * step brings the error back to that of plain marching."""
    vol = gaussian_blobs(shape=(33, 33, 33), centers=[[0.2, -0.1, 0.0]], sigmas=[0.3])
    tf = TransferFunction.from_points([0.0, 0.5, 1.0], [0.02, 0.035, 0.05], [[0, 0, 0], [8, 2, 0], [2, 8, 8]])
    scene = Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=20, elevation=10))
    ref = render(scene, 16, 16, step=0.002, threshold=0)
    err = {}
    for cap in (64.0, 1.0):
        img = render(scene, 16, 16, step=0.02, threshold=0, march=A.stored_steps(A.StepGrid(scene, tau_max=0.1, brick=4), max_factor=cap))
        err[cap] = np.abs(img.radiance - ref.radiance).max()
    plain = np.abs(render(scene, 16, 16, step=0.02, threshold=0).radiance - ref.radiance).max()
    assert err[64.0] > 20 * plain  # uncapped: one sample per brick crossing
    assert err[1.0] < 3 * plain  # capped at the render step: as good as front-to-back (intervals end at brick faces)
