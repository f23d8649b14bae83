"""Bulk integration (StepGrid(bulk=True), march_bricks) on lit scenes: correct or refused, never silently wrong.

A homogeneous brick has constant sigma_t and emission, so one interval's Beer's law is exact there for an
unlit medium. Under a directional light the in-scattered radiance albedo * E * T_shadow(x) varies inside the
brick (the shadow ray's transmittance falls with depth into the cube), so one midpoint sample is not exact:
measured on this cube (sigma_t 10, albedo 0.9) bulk stored steps were off by RMSE 1.8e-3, max 12% of the peak,
against 3.3e-5 for per-step stored steps; march_bricks ignored the lights entirely (100% off).
"""

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, light
from volkit import accel as A

STEP = 0.02


def cube_scene(lights):
    n = 33
    g = np.abs(np.linspace(-1, 1, n))
    inside = (g[:, None, None] <= 0.5) & (g[None, :, None] <= 0.5) & (g[None, None, :] <= 0.5)
    vol = volkit.Volume(inside.astype(float), (2 / (n - 1),) * 3, (-1, -1, -1), name="cube")
    tf = TransferFunction.from_points([0.0, 0.2, 1.0], [0.0, 2.5, 10.0], [[0, 0, 0], [0.0, 0.0, 0.0], [0.02, 0.01, 0.0]],
                                      albedo=[[0.9] * 3] * 3)
    return Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=25, elevation=30), background=(0.0, 0.0, 0.05),
                 lights=lights)


@pytest.fixture(scope="module")
def sun():
    return cube_scene((light.DirectionalLight((1.0, -0.6, -0.4), (3.0, 3.0, 3.0)),))


def test_bulk_stored_steps_are_refused_under_a_shadowing_light(sun):
    assert A.shadowed(sun)
    grid = A.StepGrid(sun, tau_max=0.05, brick=4, bulk=True)
    assert grid.bulk.any()
    with pytest.raises(volkit.VolkitError, match=r"bulk integration .* build the grid with bulk=False"):
        volkit.render(sun, 8, 8, step=STEP, threshold=0, march=A.stored_steps(grid))
    # the per-step grid of the same scene renders, and agrees with a fine-step reference
    ref = volkit.render(sun, 12, 12, step=STEP / 10, threshold=0).radiance
    img = volkit.render(sun, 12, 12, step=STEP, threshold=0, march=A.stored_steps(A.StepGrid(sun, tau_max=0.05, brick=4)))
    # Per-step marching is second order in the step: at 0.02 its largest error here is about 1.3e-3 of the peak
    # (a pixel grazing the lit faces). The bound 1e-2 of the peak lies a factor ~8 above that and a factor ~12
    # below the error of the refused bulk render (0.12 of the peak): it separates right from wrong with margin.
    assert np.abs(img.radiance - ref).max() < 1e-2 * ref.max()


def test_bulk_stays_exact_under_ambient_light_alone():
    """Ambient light is unshadowed: Lv = Le + albedo * L_a is constant in a homogeneous brick, so bulk and
    per-step stored steps telescope to the same numbers (rounding only, as in the unlit case)."""
    amb = cube_scene((light.AmbientLight((0.3, 0.3, 0.3)),))
    assert amb.lit and not A.shadowed(amb)
    bulk = A.StepGrid(amb, tau_max=0.05, brick=4, bulk=True)
    plain = A.StepGrid(amb, tau_max=0.05, brick=4)
    a = volkit.render(amb, 16, 16, step=STEP, threshold=0, march=A.stored_steps(bulk))
    b = volkit.render(amb, 16, 16, step=STEP, threshold=0, march=A.stored_steps(plain))
    np.testing.assert_allclose(a.radiance, b.radiance, atol=1e-13)
    assert a.samples.sum() < 0.9 * b.samples.sum()


def test_march_bricks_lights_a_lit_scene(sun):
    """march_bricks marches a lit scene's bricks with the lit field: the same accuracy as front-to-back at the
    same step against a fine-step reference (it splits intervals at brick faces, so not the same numbers)."""
    o, d = sun.camera.ray(12, 12, 24, 24)
    ref = volkit.trace(sun, o, d, step=STEP / 20, threshold=0).L
    plain = volkit.trace(sun, o, d, step=STEP, threshold=0).L
    L, T, evals = A.march_bricks(sun, o, d, STEP, grid=A.MacroGrid(sun, brick=4))
    err_plain, err_bricks = np.abs(plain - ref).max(), np.abs(L - ref).max()
    assert ref.max() > 1e-3  # the pixel sees lit medium (the in-scattered light is the whole signal here)
    # both are O(step^2) midpoint errors of one ray; a factor 3 allows for the different interval layout
    assert err_bricks <= 3 * err_plain + 1e-12, (err_bricks, err_plain)
    assert err_bricks < 1e-2 * ref.max()


def test_march_bricks_still_uses_the_closed_form_where_it_is_exact():
    unlit = cube_scene(())
    o, d = unlit.camera.ray(12, 12, 24, 24)
    grid = A.MacroGrid(unlit, brick=4)
    L, T, evals = A.march_bricks(unlit, o, d, STEP, grid=grid)
    plain = volkit.trace(unlit, o, d, step=STEP, threshold=0)
    # homogeneous bricks cost one evaluation each: fewer evaluations than samples of plain marching
    assert evals < len(plain)
    # rounding only inside homogeneous bricks; the marched face bricks differ by O(step^2)
    assert np.abs(L - plain.L).max() < 1e-3 * max(plain.L.max(), 1e-3)
