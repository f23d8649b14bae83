"""Exercise 28: an isosurface inside the lit medium, the composite of the medium over the hit (public tests).

Expected values from slide 36's ``L = L_medium + T * L_behind`` at chosen numbers (dyadic: exact in binary, so the
comparisons are exact), and in the renderer the closed form of a sphere inside a homogeneous emitting, absorbing box
under the headlight (the case of ``tests/test_iso_medium.py``, on an 8 x 8 image).
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume
from volkit import surface as S
from volkit.course.feedback import assert_close
from volkit.iso_medium import IsoInMedium

EX = "ex28_iso_in_medium"
BG = np.array([0.25, 0.5, 0.125])
L_MEDIUM = np.array([[0.125, 0.25, 0.5], [0.125, 0.25, 0.5]])
SURFACE = np.array([[0.5, 0.75, 1.0], [0.0, 0.0, 0.0]])


@pytest.mark.points(2)
def test_a_hit_and_a_miss_behind_fog(load_impl):
    """Ray 0 meets the surface through T = 1/4 of fog: L_medium + L_surface / 4, and T = 0 (opaque). Ray 1 meets
    none through T = 1/2: L_medium + background / 2, and T stays 1/2."""
    mod = load_impl(EX)
    T = np.array([0.25, 0.5])
    L, T_out = mod.composite_hit(L_MEDIUM, T, np.array([False, False]), np.array([True, False]), SURFACE, BG)
    assert_close(L, [[0.25, 0.4375, 0.75], [0.25, 0.5, 0.5625]], atol=0.0, name="L = L_medium + T * L_behind",
                 inputs=np.array([[1, 0.25], [0, 0.5]]), input_names=["found", "T"])
    assert_close(T_out, [0.0, 0.5], atol=0.0, name="the pixels' transmittance (0 on the opaque surface)",
                 inputs=np.array([[1], [0]]), input_names=["found"])


@pytest.mark.points(1)
def test_no_fog_in_front(load_impl):
    """Clear air in front (L_medium = 0, T = 1): the surface itself where it is found, the background elsewhere."""
    mod = load_impl(EX)
    L, T = mod.composite_hit(np.zeros((2, 3)), np.ones(2), np.array([False, False]), np.array([True, False]), SURFACE,
                             BG)
    assert_close(L, [SURFACE[0], BG], atol=0.0, name="the hit and the background through clear air")
    assert_close(T, [0.0, 1.0], atol=0.0, name="the transmittance through clear air")


@pytest.mark.points(2)
def test_a_terminated_ray_sees_nothing_behind(load_impl):
    """Early termination stopped both rays in the fog (T = 1/256 and 1/512 left): nothing behind is added, neither the
    surface ray 0 would have met nor ray 1's background, so L = L_medium; ray 0's T is still 0 (it meets the opaque
    surface), ray 1 keeps the medium's T."""
    mod = load_impl(EX)
    T = np.array([1 / 256, 1 / 512])
    L, T_out = mod.composite_hit(L_MEDIUM, T, np.array([True, True]), np.array([True, False]), SURFACE, BG)
    assert_close(L, L_MEDIUM, atol=0.0, name="terminated rays: the medium's radiance only",
                 inputs=np.array([[1, 1], [1, 0]]), input_names=["terminated", "found"])
    assert_close(T_out, [0.0, 1 / 512], atol=0.0, name="terminated rays' transmittance",
                 inputs=np.array([[1, 1], [1, 0]]), input_names=["terminated", "found"])


SIGMA, RHO, R = 1.0, 0.8, 0.5
LE = np.array([0.2, 0.1, 0.05])
RENDER_BG = np.array([0.1, 0.2, 0.3])


def _exact_radius(volume, points):
    """An analytic reconstruction: the exact |p|, so the isosurface is the exact sphere."""
    return np.linalg.norm(points, axis=-1)


@pytest.mark.points(2)
def test_a_sphere_in_a_fog_box_in_the_renderer(load_impl):
    """The box [-1, 1]^3 of constant extinction SIGMA and emission LE holds the sphere |p| = R = 0.5, lit by the
    headlight. Rays along +y enter at y = -1 and meet it at y_h = -sqrt(R^2 - r^2) after d = 1 + y_h of fog:
    L = LE (1 - e^{-SIGMA d}) + e^{-SIGMA d} RHO (n . v), n . v = -y_h / R, and T = 0; a ray that misses crosses
    d = 2 and sees the background: LE (1 - e^{-2 SIGMA}) + e^{-2 SIGMA} background, T = e^{-2 SIGMA}.
    Error budget (tests/test_iso_medium.py): the normal's central difference over 1e-3 leaves 3.6e-6 in the
    surface's radiance, the midpoint rule is exact in a constant medium; tolerance 1e-5."""
    mod = load_impl(EX)

    class Yours(IsoInMedium):  # the exercise's YourIsoInMedium, compositing with your composite_hit
        def composite(self, radiance, transmittance, terminated, found, surface, background):
            return mod.composite_hit(radiance, transmittance, terminated, found, surface, background)

    z = np.broadcast_to(np.linspace(-1, 1, 5), (5, 5, 5))
    vol = Volume(np.array(z), spacing=(0.5, 0.5, 0.5), origin=(-1, -1, -1))
    tf = TransferFunction.from_points([-1, 2], [SIGMA, SIGMA], [LE, LE])
    cam = Camera(eye=(0, -5, 0), target=(0, 0, 0), up=(0, 0, 1), projection="orthographic", ortho_height=1.4)
    scene = Scene(vol, tf, cam, background=tuple(RENDER_BG))
    w = 8
    img = volkit.render(scene, w, w, step=0.05, reconstruct=_exact_radius, threshold=0.0,
                        march=Yours(R, S.Lambert(RHO), 1e-3))
    o, _ = cam.rays(w, w)
    r2 = o[..., 0] ** 2 + o[..., 2] ** 2
    hit, miss = r2 < (R - 0.05) ** 2, r2 > (R + 0.05) ** 2
    assert hit.sum() == 24 and miss.sum() == 32  # the pixel centres at +-0.0875, +-0.2625, ...: none near the rim
    y_h = -np.sqrt(np.maximum(R * R - r2, 0.0))
    d = 1.0 + y_h
    want = LE * (1 - np.exp(-SIGMA * d))[..., None] + (np.exp(-SIGMA * d) * RHO * (-y_h / R))[..., None]
    assert_close(img.radiance[hit], want[hit], atol=1e-5, name="the pixels that see the sphere through the fog")
    assert_close(img.transmittance[hit], np.zeros(hit.sum()), atol=0.0, name="the sphere's pixels' T (opaque)")
    far = LE * (1 - np.exp(-2 * SIGMA)) + np.exp(-2 * SIGMA) * RENDER_BG
    assert_close(img.radiance[miss], np.broadcast_to(far, (miss.sum(), 3)), atol=1e-12,
                 name="the pixels that miss it: the fog over the background")
    assert_close(img.transmittance[miss], np.full(miss.sum(), np.exp(-2 * SIGMA)), atol=1e-12,
                 name="the pixels that miss it: T through the whole box")
