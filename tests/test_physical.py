"""Physical mapping: Planck's law, CIE colour matching, soot optics (slide 23)."""

import numpy as np
import pytest
from scipy.integrate import quad

import volkit
from volkit import Camera, Scene
from volkit import physical as P
from volkit.acquire.simulation import plume_fields

SIGMA_SB = 5.670374419e-8  # Stefan-Boltzmann constant, W / (m^2 K^4)
WIEN_B = 2.897771955e6  # Wien's displacement constant, nm K


@pytest.mark.parametrize("T", [1000.0, 3000.0, 6500.0])
def test_planck_obeys_stefan_boltzmann_and_wien(T):
    # pi * integral of B over all wavelengths = sigma T^4 (Lambertian emitter);
    # the peak of B(lambda) sits at b / T.
    total = np.pi * quad(lambda lam: P.planck(lam, T), 10.0, 1e6, limit=400, points=[WIEN_B / T])[0]
    assert total == pytest.approx(SIGMA_SB * T**4, rel=1e-4)
    lam = np.linspace(0.5, 2.0, 200001) * WIEN_B / T
    assert lam[np.argmax(P.planck(lam, T))] == pytest.approx(WIEN_B / T, rel=1e-4)


@pytest.mark.parametrize("T, x, y", [(2856.0, 0.4476, 0.4074), (6500.0, 0.3135, 0.3236)])
def test_blackbody_chromaticity_on_the_planckian_locus(T, x, y):
    # Reference chromaticities: CIE illuminant A (a 2856 K black body) and the
    # Planckian locus at 6500 K. The analytic CMF fit deviates from the CIE
    # tables by ~1% of the peak (Wyman et al. 2013), i.e. ~0.003 in x, y.
    X, Y, Z = P.blackbody_xyz(T)
    assert X / (X + Y + Z) == pytest.approx(x, abs=0.004)
    assert Y / (X + Y + Z) == pytest.approx(y, abs=0.004)


def test_colour_goes_from_red_to_blue_with_temperature():
    rgb = P.blackbody_rgb(np.array([1200.0, 6500.0, 15000.0]))
    assert rgb[0, 0] > 10 * rgb[0, 2]  # a glowing ember: red, almost no blue
    assert np.ptp(rgb[1] / rgb[1].max()) < 0.15  # near white
    assert rgb[2, 2] > rgb[2, 0]  # hot stars are blue
    Y = P.blackbody_xyz(np.linspace(500, 3000, 20))[:, 1]
    assert np.all(np.diff(Y) > 0)


def test_smoke_material_maps_soot_and_temperature():
    mat = P.SmokeMaterial(mass_extinction=8.7e3, albedo=0.25)
    vals = np.array([[0.0, 300.0], [1e-3, 1500.0], [2e-3, 1500.0]])
    s, e = mat(vals)
    np.testing.assert_allclose(s, [0.0, 8.7, 17.4])
    # Lv = (1 - albedo) B_rgb(T) from a table linear in T (1024 entries over 300-3000 K, h = 2.64 K).
    # Linear interpolation errs by h^2 / 8 |f''|; for Wien's tail f ~ exp(-c / T), f'' / f ~ (c / T^2)^2
    # with c = hc / (lambda k) <= 36000 K at 400 nm: relative error <= 2.64^2 / 8 * (36000 / 1500^2)^2 = 2.2e-4.
    np.testing.assert_allclose(e[1], 0.75 * P.blackbody_rgb(1500.0), rtol=2.2e-4 * 1.1)
    np.testing.assert_array_equal(e[1], e[2])
    with pytest.raises(volkit.VolkitError, match="two-channel|shape"):
        mat(np.array([0.1, 0.2, 0.3]))


def test_render_a_physical_plume():
    fields = plume_fields(shape=(16, 16, 22), turbulence=0.0)
    vol = P.smoke_volume(fields)
    cam = Camera(eye=(0.0, -3.0, 0.8), target=(0, 0, 0.8), up=(0, 0, 1), fov=40)
    scene = Scene(vol, P.SmokeMaterial(emission_scale=0.3), cam)
    img = volkit.render(scene, 12, 12, classify=P.classify)
    assert np.all(np.isfinite(img.radiance)) and img.radiance.max() > 0
    rec = volkit.trace_pixel(scene, 6, 9, 12, 12, classify=P.classify)
    np.testing.assert_allclose(rec.L, img.radiance[9, 6], atol=1e-12)
    # the hot core near the source glows redder than blue
    assert img.radiance[..., 0].sum() > img.radiance[..., 2].sum()
