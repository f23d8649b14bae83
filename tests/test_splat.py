"""Object-order splatting: exact for a homogeneous box, skips empty voxels."""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, VolkitError
from volkit import splat
from volkit.acquire import constant, gaussian_blobs


def test_constant_box_matches_beer_lambert():
    # Orthographic view down -z onto a 9x9x9 box of constant sigma: every interior
    # pixel composites 9 sheets whose thicknesses sum to the box depth (half
    # slabs at the faces), so T = exp(-sigma * 2) and L = Lv (1 - T) + T L_bg --
    # up to the footprint-sum error: ripple 2 exp(-2 pi^2 0.7^2) = 1.3e-4 per axis plus the
    # window's truncated mass (< 1.3e-4), so each sheet's opacity is off by at most
    # eps = 4e-4 relative; ln T = sum ln(1 - alpha_k) then moves by at most
    # sum eps alpha_k / (1 - alpha_k) = 8 * 4e-4 * 0.22 = 7e-4 (alpha = 1 - e^{-0.2}).
    vol = constant(shape=(9, 9, 9))
    tf = TransferFunction.from_points([0, 2], [0.8, 0.8], [[0.9, 0.6, 0.3]] * 2)
    cam = Camera(eye=(0, 0, 5), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=2.5)
    scene = Scene(vol, tf, cam, background=(0.1, 0.2, 0.3))
    img = splat.render(scene, 40, 40)
    o, _ = cam.rays(40, 40)
    # pixels at least 4 footprint sigmas (0.7 world units) inside the box edges: the lattice of
    # footprints around them is complete
    interior = (np.abs(o[..., 0]) < 0.28) & (np.abs(o[..., 1]) < 0.28)
    T = np.exp(-0.8 * 2.0)
    expect = np.array([0.9, 0.6, 0.3]) * (1 - T) + T * np.array([0.1, 0.2, 0.3])
    np.testing.assert_allclose(img.transmittance[interior], T, rtol=7e-4)
    np.testing.assert_allclose(img.radiance[interior], np.broadcast_to(expect, (interior.sum(), 3)), rtol=7e-4)
    outside = (np.abs(o[..., 0]) > 1.3) | (np.abs(o[..., 1]) > 1.3)
    np.testing.assert_allclose(img.radiance[outside], np.broadcast_to([0.1, 0.2, 0.3], (outside.sum(), 3)), atol=1e-12)


def test_only_voxels_with_extinction_are_splatted():
    vol = gaussian_blobs(shape=(16, 16, 16), sigmas=(0.2,))
    tf = TransferFunction.from_points([0, 0.1, 1], [0, 0, 5], [[0, 0, 0], [1, 0, 0], [1, 1, 1]])
    scene = Scene(vol, tf, Camera.orbit(distance=4, azimuth=20, elevation=10))
    img = splat.render(scene, 24, 24)
    assert img.info["splats"] == int(np.count_nonzero(tf(vol.data)[0] > 0))
    assert np.all(np.isfinite(img.radiance))


def test_lit_scenes_are_refused():
    s = volkit.load_scene("smoke_lit")
    with pytest.raises(VolkitError, match="emission-absorption only"):
        splat.render(s, 8, 8)
