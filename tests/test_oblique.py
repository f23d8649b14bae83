"""Oblique volumes: a direction matrix, rays met in the volume's own frame on the CPU, a named refusal elsewhere."""

import numpy as np
import pytest

from volkit import Camera, Scene, TransferFunction, Volume, VolkitError, render, trace
from volkit import reconstruct as R


def _rotation(az_deg, tilt_deg):
    a, b = np.radians(az_deg), np.radians(tilt_deg)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return rz @ rx


@pytest.fixture(scope="module")
def pair():
    """The same samples on an axis-aligned grid and on the grid rotated by `rot` about its first node."""
    rng = np.random.default_rng(3)
    data = rng.random((9, 8, 7))
    origin = np.array([0.5, -1.0, 0.25])
    rot = _rotation(35.0, 20.0)
    aligned = Volume(data, spacing=(0.25, 0.3, 0.35), origin=origin)
    oblique = Volume(data, spacing=(0.25, 0.3, 0.35), origin=origin, direction=rot)
    return aligned, oblique, rot, origin


def test_index_and_world_are_inverse_and_the_box_is_rotated(pair):
    aligned, oblique, rot, origin = pair
    idx = np.random.default_rng(0).random((50, 3)) * (np.asarray(oblique.shape) - 1)
    np.testing.assert_allclose(oblique.world_to_index(oblique.index_to_world(idx)), idx, atol=1e-12)
    # a sample sits at origin + R (index * spacing)
    np.testing.assert_allclose(oblique.grid_points()[2, 3, 4], origin + rot @ (np.array([2, 3, 4]) * oblique.spacing))
    corners = oblique.grid_points()[[0, -1]][:, [0, -1]][:, :, [0, -1]].reshape(-1, 3)
    lower, upper = oblique.bounds
    np.testing.assert_allclose(lower, corners.min(axis=0))
    np.testing.assert_allclose(upper, corners.max(axis=0))
    # reconstruction at a world point equals the aligned volume at the point rotated back about the first node
    pts = oblique.index_to_world(idx)
    back = origin + (pts - origin) @ rot
    np.testing.assert_allclose(R.trilinear(oblique, pts), R.trilinear(aligned, back), atol=1e-12)
    with pytest.raises(VolkitError, match="rotation"):
        Volume(np.zeros((2, 2, 2)), direction=np.diag([1.0, 1.0, -1.0]))


def test_a_rotated_volume_renders_as_the_aligned_one_seen_by_the_rotated_camera(pair):
    """A rigid motion of volume and camera together changes no image: render the oblique volume with a camera,
    and the aligned volume with that camera rotated back about the first node (R^T). The samples sit at the same
    index-space positions in both, so the images agree to rounding (1e-12)."""
    aligned, oblique, rot, origin = pair
    tf = TransferFunction.preset("fire", domain=(0.0, 1.0), density=3.0)
    eye, target = np.array([4.0, 3.0, 2.5]), oblique.center
    up = np.array([0.0, 0.0, 1.0])
    cam = Camera(eye=eye, target=target, up=up, fov=40)
    cam_back = Camera(eye=origin + (eye - origin) @ rot, target=origin + (target - origin) @ rot, up=up @ rot, fov=40)
    for stages in (dict(), dict(classify="pre", reconstruct="nearest"), dict(march="trapezoid", seed=4)):
        a = render(Scene(oblique, tf, cam), 20, 16, **stages)
        b = render(Scene(aligned, tf, cam_back), 20, 16, **stages)
        assert np.any(a.transmittance < 0.9)  # the volume is in view
        np.testing.assert_allclose(a.radiance, b.radiance, atol=1e-12)
        np.testing.assert_allclose(a.transmittance, b.transmittance, atol=1e-12)
    # the per-ray record is in world units: its positions lie on the world ray
    rec = trace(Scene(oblique, tf, cam), eye, target - eye)
    d = (target - eye) / np.linalg.norm(target - eye)
    np.testing.assert_allclose(rec.position, eye + rec.t[:, None] * d, atol=1e-12)
    assert len(rec) > 0


def test_the_gradient_of_an_oblique_volume_is_in_world_axes(pair):
    _, oblique, rot, origin = pair
    g = np.array([0.7, -1.3, 0.4])  # f(p) = g . p in world coordinates, linear: central differences are exact
    lin = oblique.with_data(oblique.grid_points() @ g)
    np.testing.assert_allclose(R.gradient_volume(lin).data[4, 4, 3], g, atol=1e-12)


def test_the_gpu_refuses_an_oblique_volume_with_the_snap_error_in_world_units(pair):
    _, oblique, rot, origin = pair
    scene = Scene(oblique, TransferFunction.preset("fire"), Camera(eye=(4, 3, 2.5), target=oblique.center, up=(0, 0, 1)))
    with pytest.raises(VolkitError, match=r"GPU renderer needs an axis-aligned volume.*rotated \d+\.\d+ degrees.*"
                                          r"backend='cpu'.*up to (\S+) world units") as info:
        render(scene, 8, 8, backend="gpu")
    shift = float(str(info.value).rsplit("up to ", 1)[1].split(" ")[0])
    # the corner opposite the first node, at distance |(n - 1) * spacing|, moves by at most twice that times sin(angle/2)
    n = (np.asarray(oblique.shape) - 1) * oblique.spacing
    angle = np.arccos((np.trace(rot) - 1) / 2)
    assert 0 < shift <= 2 * np.linalg.norm(n) * np.sin(angle / 2) + 1e-9


def test_stages_that_need_an_axis_aligned_grid_refuse_by_name(pair):
    from volkit import accel, filters, splat

    _, oblique, _, _ = pair
    scene = Scene(oblique, TransferFunction.preset("fire"), Camera(eye=(4, 3, 2.5), target=oblique.center, up=(0, 0, 1)))
    for call, what in ((lambda: accel.MacroGrid(scene), "bricks"), (lambda: splat.render(scene, 8, 8), "splatting"),
                       (lambda: filters.crop(oblique), "crop"), (lambda: filters.resample(oblique), "resample")):
        with pytest.raises(VolkitError, match=f"{what}.*needs an axis-aligned volume"):
            call()
