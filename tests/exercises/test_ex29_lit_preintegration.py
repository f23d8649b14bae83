"""Exercise 29: lit pre-integration, the light a segment scatters (public tests).

Expected values from ``Lv_eff = Le_eff + a_eff (S_f + S_b) / 2`` at chosen numbers (dyadic: exact in binary, so the
comparisons are exact), and in the renderer the closed form of a ramp through a spike lit from the eye's side (the
case of ``tests/test_preintegrate.py``), for which the mean of the segment ends is exact.
"""

import warnings

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume
from volkit.course.feedback import assert_close
from volkit.preintegrate import LitPreintegratedField, Preintegrated

EX = "ex29_lit_preintegration"
LE = np.array([[0.25, 0.5, 0.125]])


@pytest.mark.points(2)
def test_a_constant_light(load_impl):
    """The same S at both ends: Lv = Le + a S, channel by channel."""
    mod = load_impl(EX)
    a, S = np.array([[0.5, 0.25, 1.0]]), np.array([[1.0, 2.0, 0.5]])
    out = mod.lit_emission(LE, a, S, S)
    assert_close(out, [[0.75, 1.0, 0.625]], atol=0.0, name="Lv_eff under a light constant along the segment")


@pytest.mark.points(2)
def test_the_mean_of_the_two_ends(load_impl):
    """S = (1, 0, 2) at the front and (3, 0, 0) at the back: their mean (2, 0, 1) is scattered; a second segment
    lit at its back only gets half of it."""
    mod = load_impl(EX)
    a = np.array([[0.25, 0.5, 1.0], [1.0, 1.0, 1.0]])
    Sf = np.array([[1.0, 0.0, 2.0], [0.0, 0.0, 0.0]])
    Sb = np.array([[3.0, 0.0, 0.0], [0.5, 1.0, 2.0]])
    out = mod.lit_emission(np.zeros((2, 3)), a, Sf, Sb)
    assert_close(out, [[0.5, 0.0, 1.0], [0.25, 0.5, 1.0]], atol=0.0, name="a_eff (S_front + S_back) / 2",
                 inputs=np.concatenate([Sf, Sb], axis=1), input_names=["Sf_r", "Sf_g", "Sf_b", "Sb_r", "Sb_g", "Sb_b"])


@pytest.mark.points(1)
def test_no_albedo_keeps_the_emission(load_impl):
    """a_eff = 0 (a segment that does not scatter): Lv_eff is the emission, whatever the light."""
    mod = load_impl(EX)
    out = mod.lit_emission(LE, np.zeros((1, 3)), np.array([[5.0, 6.0, 7.0]]), np.array([[1.0, 1.0, 1.0]]))
    assert_close(out, LE, atol=0.0, name="Lv_eff without albedo")


@pytest.mark.points(2)
def test_a_lit_ramp_through_a_spike_in_the_renderer(load_impl):
    """Data value x / 16 along rays parallel to x through a spike of extinction (peak 8, half width 1/64, so
    tau = 16 * 8 / 64 = 2), albedo A = 0.7 and emission Le, lit by a directional light E = 3 travelling with the rays:
    a point at depth x scatters S(x) = E / (4 pi) e^{-tau(x)} and is seen through the same e^{-tau(x)}, so the
    radiance is Le (1 - e^{-tau}) + A E / (4 pi) (1 - e^{-2 tau}) / 2 + e^{-tau} background in closed form. The
    mean of each segment's ends is exact for this S (the segments' terms telescope); the table is exact on its nodes.
    What remains is the shadow rays' midpoint rule across the spike's kinks, at most A E / (4 pi) (e^{16 h^2} - 1)
    at the shadow step h = 0.004 (tests/test_preintegrate.py), plus 1e-12 of rounding."""
    mod = load_impl(EX)

    class Field(LitPreintegratedField):  # the exercise's YourLitPreintegratedField, scattering with yours
        def scatter(self, emission, albedo, S_front, S_back):
            return mod.lit_emission(emission, albedo, S_front, S_back)

    class Yours(Preintegrated):
        def lit_field(self, lit, segments, step):
            f = super().lit_field(lit, segments, step)
            return Field(f.lit, f.segments, f.albedo)

    peak, half, A, E = 8.0, 1.0 / 64.0, 0.7, 3.0
    colour = [0.2, 0.1, 0.05]
    tf = TransferFunction.from_points([0, 0.5 - half, 0.5, 0.5 + half, 1], [0, 0, peak, 0, 0], [colour] * 5,
                                      albedo=[[A] * 3] * 5)
    x = np.arange(17) / 16.0
    vol = Volume(np.broadcast_to(x[:, None, None], (17, 5, 5)).copy())
    cam = Camera(eye=(-10, 2, 2), target=(8, 2, 2), projection="orthographic", ortho_height=2.0)
    scene = Scene(vol, tf, cam, background=(0.1, 0.2, 0.3), lights=(volkit.light.DirectionalLight((1, 0, 0), E),))
    tau, c, h = 16.0 * peak * half, E / (4 * np.pi), 0.004
    want = (np.array(colour) * (1 - np.exp(-tau)) + A * c * (1 - np.exp(-2 * tau)) / 2
            + np.exp(-tau) * np.array(scene.background))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # "optically thick": the warning's bound is for samples
        img = volkit.render(scene, 2, 2, classify=Yours(n=65), threshold=0, progress=False, shadow_step=h)
    tol = A * c * np.expm1(16 * h * h) + 1e-12
    assert_close(img.radiance.reshape(-1, 3), np.broadcast_to(want, (4, 3)), atol=tol,
                 name="the lit ramp through the spike, pre-integrated with your lit_emission")
