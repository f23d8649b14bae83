"""Exercise 03: ray-box intersection (public tests).

Expected values come from rays whose crossings are known by construction and
from an independent brute-force search along the ray.
"""

import numpy as np
import pytest

import volkit
from volkit.course.feedback import assert_close

EX = "ex03_raybox"
LO, HI = np.array([-1.0, -0.5, 0.0]), np.array([1.0, 0.5, 2.0])


def call(mod, o, d, lo=LO, hi=HI):
    result = mod.intersect_box(np.asarray(o, float), np.asarray(d, float), lo, hi)
    assert isinstance(result, tuple) and len(result) == 2, "intersect_box must return (t_enter, t_exit)"
    return np.asarray(result[0], dtype=float), np.asarray(result[1], dtype=float)


@pytest.mark.points(2)
def test_axis_aligned_rays(load_impl):
    mod = load_impl(EX)
    o = np.array([[-3.0, 0, 1], [0, 2.0, 1], [0, 0, -1.0], [3.0, 0.1, 0.5]])
    d = np.array([[1.0, 0, 0], [0, -1.0, 0], [0, 0, 1.0], [-1.0, 0, 0]])
    te, tx = call(mod, o, d)
    # Distances to the faces by hand: x from -3 to [-1, 1]; y from 2 down to [0.5, -0.5]; ...
    rays = np.concatenate([o, d], axis=1)
    assert_close(te, [2.0, 1.5, 1.0, 2.0], atol=1e-12, name="t_enter", inputs=rays, input_names=["origin, direction"])
    assert_close(tx, [4.0, 2.5, 3.0, 4.0], atol=1e-12, name="t_exit", inputs=rays, input_names=["origin, direction"])


@pytest.mark.points(2)
def test_zero_direction_components(load_impl):
    mod = load_impl(EX)
    # Rays parallel to two axes: inside those slabs they hit, outside they miss. No NaN.
    o = np.array([[-2.0, 0.2, 1.0], [-2.0, 0.7, 1.0], [0.5, 0.0, 5.0], [0.5, 0.0, -3.0], [-2.0, 0.5, 1.0]])
    d = np.array([[1.0, 0, 0], [1.0, 0, 0], [0, 0, -1.0], [0, 0, -1.0], [1.0, 0, 0]])
    te, tx = call(mod, o, d)
    assert not (np.isnan(te).any() or np.isnan(tx).any()), f"NaN for zero direction components: t_enter {te}, t_exit {tx}"
    hit = tx > te
    assert hit.tolist() == [True, False, True, False, True], (
        f"hit/miss wrong: t_exit > t_enter gives {hit.tolist()}, expected [True, False, True, False, True] "
        "(ray 2 runs parallel to the y faces outside them; ray 4 points away from the box; ray 5 grazes the face y = 0.5)")
    assert_close(te[[0, 2, 4]], [1.0, 3.0, 1.0], atol=1e-12, name="t_enter of the hitting rays")
    assert_close(tx[[0, 2, 4]], [3.0, 5.0, 3.0], atol=1e-12, name="t_exit of the hitting rays")


@pytest.mark.points(1)
def test_origin_inside_the_box_starts_at_zero(load_impl):
    mod = load_impl(EX)
    o = np.array([[0.0, 0.0, 1.0], [0.5, -0.25, 0.5]])
    d = np.array([[0.6, 0.0, 0.8], [0.0, 0.0, -1.0]])
    te, tx = call(mod, o, d)
    # First ray leaves through z = 2 at t = 1 / 0.8 = 1.25 (x = 0.75 is still inside); second through z = 0 at 0.5.
    assert_close(te, [0.0, 0.0], atol=0, name="t_enter (camera inside the box: clamp to 0)")
    assert_close(tx, [1.25, 0.5], atol=1e-12, name="t_exit")


@pytest.mark.points(2)
def test_random_rays_against_a_brute_force_search(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(11)
    n = 300
    o = rng.uniform(-3, 3, size=(n, 3)) + np.array([0, 0, 1.0])
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    te, tx = call(mod, o, d)
    # Independent check: sample the ray densely for t in [0, 12] (every ray's
    # chord lies in that range) and find where it is inside the box.
    t = np.linspace(0, 12, 24001)  # spacing 5e-4
    p = o[:, None, :] + t[None, :, None] * d[:, None, :]
    inside = np.all((p >= LO) & (p <= HI), axis=-1)
    found = inside.any(axis=1)
    hit = tx > te
    # A chord shorter than the sampling spacing can be missed by the search, so
    # only rays whose reported chord is longer than 2e-3 must be found.
    wrong = (found & ~hit) | (hit & (tx - te > 2e-3) & ~found)
    assert not wrong.any(), (f"{int(wrong.sum())} rays hit/miss wrongly, e.g. origin {o[wrong][0]}, direction {d[wrong][0]}: "
                             f"you report t_enter {te[wrong][0]:.6g}, t_exit {tx[wrong][0]:.6g}, the search "
                             f"{'finds' if found[wrong][0] else 'does not find'} points inside")
    first = np.where(found, t[np.argmax(inside, axis=1)], np.nan)
    last = np.where(found, t[inside.shape[1] - 1 - np.argmax(inside[:, ::-1], axis=1)], np.nan)
    # The search brackets the crossings to within one sample spacing (5e-4).
    both = found & hit
    assert_close(te[both], first[both], atol=6e-4, name="t_enter vs brute-force search",
                 inputs=(o[both], d[both]), input_names=["origin", "direction"])
    assert_close(tx[both], last[both], atol=6e-4, name="t_exit vs brute-force search",
                 inputs=(o[both], d[both]), input_names=["origin", "direction"])


@pytest.mark.points(1)
def test_camera_rays_match_the_reference(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    o, d = scene.camera.rays(32, 32)
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    lo, hi = scene.volume.bounds
    te, tx = call(mod, o, d, lo, hi)
    ref_te, ref_tx = volkit.march.intersect_box(o, d, lo, hi)
    ref_hit = ref_tx > ref_te
    assert np.array_equal(tx > te, ref_hit), f"{int(np.sum((tx > te) != ref_hit))} of {len(o)} camera rays hit/miss differently from the reference"
    # Same formula: rounding only (t < 10 -> 1e-12).
    assert_close(te[ref_hit], ref_te[ref_hit], atol=1e-12, name="t_enter vs volkit.march.intersect_box")
    assert_close(tx[ref_hit], ref_tx[ref_hit], atol=1e-12, name="t_exit vs volkit.march.intersect_box")
