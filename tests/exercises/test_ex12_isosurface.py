"""Exercise 12: the ray-isosurface hit (public tests).

Expected hits come from closed forms: a plane field (exactly linear, so the
trilinear field crosses exactly where the plane does) and a sphere.
"""

import numpy as np
import pytest

import volkit
from volkit import iso
from volkit.course.feedback import assert_close

EX = "ex12_isosurface"
LO, HI = -np.ones(3), np.ones(3)


def plane_field(p):  # value = z: the isosurface value = c is the plane z = c
    return p[:, 2].copy(), np.zeros(len(p)), np.zeros((len(p), 3))


def sphere_field(p):
    r = np.linalg.norm(p, axis=1)
    return r, np.zeros(len(p)), np.zeros((len(p), 3))


def rays(n, seed):
    rng = np.random.default_rng(seed)
    o = np.column_stack([rng.uniform(-0.5, 0.5, n), rng.uniform(-0.5, 0.5, n), np.full(n, 3.0)])
    d = np.column_stack([rng.uniform(-0.1, 0.1, n), rng.uniform(-0.1, 0.1, n), -np.ones(n)])  # stays inside |x|, |y| < 1
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    te, tx = volkit.march.intersect_box(o, d, LO, HI)
    return o, d, te, tx


@pytest.mark.points(3)
def test_plane_crossing_is_exact(load_impl):
    mod = load_impl(EX)
    o, d, te, tx = rays(50, 1)
    hit, t = (np.asarray(a) for a in mod.isosurface_hit(plane_field, o, d, te, tx, 0.1, 0.25))
    # o_z + t d_z = 0.25; 40 bisection halvings of a 0.1 bracket leave < 1e-12
    assert hit.astype(bool).all(), "every ray crosses the plane z = 0.25"
    assert_close(t, (0.25 - o[:, 2]) / d[:, 2], atol=1e-10, name="hit distance", inputs=(o, d),
                 input_names=["origin", "direction"])


@pytest.mark.points(2)
def test_first_crossing_of_a_sphere(load_impl):
    mod = load_impl(EX)
    o, d, te, tx = rays(50, 2)
    hit, t = (np.asarray(a) for a in mod.isosurface_hit(sphere_field, o, d, te, tx, 0.05, 0.6))
    b = np.sum(o * d, axis=1)
    disc = b * b - (np.sum(o * o, axis=1) - 0.36)
    expect = disc > 0
    assert np.array_equal(hit.astype(bool), expect), "hit/miss differs from the exact ray-sphere test"
    # the FIRST crossing: the near root, not the far one
    assert_close(t[expect], (-b - np.sqrt(np.maximum(disc, 0)))[expect], atol=1e-9, name="hit distance (near side)")
    assert_close(t[~expect], tx[~expect], atol=0, name="t of missing rays (t_exit)")


@pytest.mark.points(2)
def test_in_the_renderer(load_impl):
    mod = load_impl(EX)
    scene = volkit.load_scene("blobs")
    ref = volkit.render(scene, 16, 16, march=iso.raycast_isosurface(0.5))
    mine = volkit.render(scene, 16, 16, march=iso.raycast_isosurface(0.5, hit=mod.isosurface_hit))
    # Same search and bisection: hits agree to ~1e-12, so the shading does too.
    assert_close(mine.depth, ref.depth, atol=1e-9, name="hit depth per pixel")
    assert_close(mine.radiance, ref.radiance, atol=1e-6, name="shaded image")
