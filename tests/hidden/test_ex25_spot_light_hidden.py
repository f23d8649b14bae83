"""Exercise 25, hidden tests (never shipped to students): a hard edge, inner angle 0, a cone wider than a
hemisphere, random spots against volkit's SpotLight, shapes."""

import numpy as np
import pytest

from volkit import light as Lt
from volkit.course.feedback import assert_close

EX = "ex25_spot_light"


def _cos(deg):
    return np.cos(np.radians(np.asarray(deg, dtype=np.float64)))


@pytest.mark.points(1)
def test_equal_angles_make_a_hard_edge(load_impl):
    """inner == outer == 25 degrees: 1 inside, 0 outside, never NaN (no division by a zero width)."""
    mod = load_impl(EX)
    spot = Lt.SpotLight((0, 0, 0), (0, 0, -1), 1.0, inner_angle=25.0, outer_angle=25.0)
    s = mod.falloff(spot, _cos([0.0, 20.0, 24.9, 25.1, 40.0, 120.0]))
    assert_close(s, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0], atol=0.0, name="hard-edged cone of 25 degrees")
    # on the edge itself: 1 (cos_alpha >= cos outer), or 0 where a student's cos(25 degrees) rounds one ulp
    # above ours; never NaN (0 / 0 of a zero-width edge)
    edge = float(np.asarray(mod.falloff(spot, [np.cos(np.radians(25.0))])).reshape(-1)[0])
    assert edge in (0.0, 1.0), f"falloff exactly on a hard edge is 0 or 1, got {edge}"


@pytest.mark.points(1)
def test_inner_angle_zero_and_a_cone_wider_than_a_hemisphere(load_impl):
    """inner 0: the edge spans the whole cone, half at cos = (1 + cos outer) / 2; inner 70, outer 110: the plane of
    the light (alpha = 90) is at the edge's middle (cos 90 = 0 is the mean of cos 70 and cos 110 = -cos 70)."""
    mod = load_impl(EX)
    narrow = Lt.SpotLight((0, 0, 0), (0, 0, -1), 1.0, inner_angle=0.0, outer_angle=40.0)
    c = np.array([1.0, (1 + _cos(40.0)) / 2, _cos(40.0)])
    assert_close(mod.falloff(narrow, c), [1.0, 0.5, 0.0], atol=1e-14, name="inner angle 0, outer 40")
    wide = Lt.SpotLight((0, 0, 0), (0, 0, -1), 1.0, inner_angle=70.0, outer_angle=110.0)
    t = (_cos([60.0, 90.0, 100.0, 115.0]) - _cos(110.0)) / (_cos(70.0) - _cos(110.0))
    t = np.clip(t, 0, 1)
    assert_close(mod.falloff(wide, _cos([60.0, 90.0, 100.0, 115.0])), t * t * (3 - 2 * t), atol=1e-14,
                 name="a 110-degree cone (cos outer < 0)")


@pytest.mark.points(2)
def test_random_spots_against_the_reference(load_impl):
    """Random positions, axes, RGB intensities and angles, points all around: volkit's SpotLight.incident."""
    mod = load_impl(EX)
    rng = np.random.default_rng(25)
    for _ in range(4):
        inner = rng.uniform(0, 60)
        spot = Lt.SpotLight(rng.uniform(-1, 1, 3), rng.normal(size=3), rng.uniform(0.5, 5, 3), inner_angle=inner,
                            outer_angle=inner + rng.uniform(1, 40))
        pts = rng.uniform(-2, 2, (30, 3))
        want = spot.incident(pts)
        got = mod.incident(spot, pts)
        for name, a, b in zip(("to_light", "distance", "E"), got, want):
            # the same closed form in another order: a few roundings; E's edge slope ~ 1.5 / (cos i - cos o) <= 1e3
            assert_close(a, b, rtol=1e-10, atol=1e-12, name=f"{name} of a random spot", inputs=pts, input_names=["point"])


@pytest.mark.points(1)
def test_shapes(load_impl):
    """falloff keeps the shape of cos_alpha (a 2 x 3 array); incident returns (M, 3), (M,), (M, 3) for M = 1."""
    mod = load_impl(EX)
    spot = Lt.SpotLight((0, 0, 1), (0, 0, -1), 2.0, inner_angle=10.0, outer_angle=20.0)
    s = np.asarray(mod.falloff(spot, np.full((2, 3), 1.0)))
    assert s.shape == (2, 3), f"falloff of a (2, 3) array has shape (2, 3), got {s.shape}"
    to_light, distance, E = (np.asarray(a) for a in mod.incident(spot, [[0.0, 0.0, -1.0]]))
    assert to_light.shape == (1, 3) and distance.shape == (1,) and E.shape == (1, 3), (to_light.shape, distance.shape, E.shape)
    assert_close(E, [[0.5, 0.5, 0.5]], rtol=1e-14, name="E = 2 / 2^2 straight below the light")
