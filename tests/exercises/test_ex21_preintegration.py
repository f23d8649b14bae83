"""Exercise 21: one entry of a pre-integration table (public tests).

Expected values: Beer's law for a constant value, the exact optical depth of an affine sigma_t, an independent
ODE integration of emission-absorption along the segment, and the library's pre-integration table.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from volkit import TransferFunction
from volkit.course.feedback import assert_close

EX = "ex21_preintegration"
BLUE, YELLOW = [0.2, 0.5, 1.0], [1.0, 0.8, 0.3]
SPIKE = TransferFunction.from_points([0, 0.4, 0.5, 0.6, 1], [0, 0, 30, 0, 0], [BLUE, BLUE, YELLOW, BLUE, BLUE])


@pytest.mark.points(2)
def test_a_constant_value_is_beers_law(load_impl):
    mod = load_impl(EX)
    tau, colour = mod.segment(SPIKE, 0.45, 0.45, 0.2, 16)
    sigma, emission = SPIKE(np.array([0.45]))
    assert_close(tau, sigma[0] * 0.2, rtol=1e-12, name="tau of a constant value")
    assert_close(np.asarray(colour), emission[0] * -np.expm1(-sigma[0] * 0.2), rtol=1e-12, name="its colour, Lv (1 - e^-tau)")


@pytest.mark.points(2)
def test_an_affine_extinction_has_its_exact_optical_depth(load_impl):
    """sigma_t linear in the value, one colour: the middles sum to the exact integral, the colour is Lv (1 - e^-tau)."""
    mod = load_impl(EX)
    tf = TransferFunction.from_points([0, 1], [1.0, 9.0], [YELLOW, YELLOW])
    tau, colour = mod.segment(tf, 0.1, 0.9, 0.3, 7)
    exact = 0.3 * (1.0 + 8.0 * 0.5)  # length times sigma_t at the mean value 0.5
    assert_close(tau, exact, rtol=1e-12, name="tau, sigma_t from 1.8 to 8.2")
    assert_close(np.asarray(colour), np.array(YELLOW) * -np.expm1(-exact), rtol=1e-12, name="colour, one Lv")


def _ode(tf, front, back, length):
    def rhs(t, y):
        sigma, emission = tf(np.array([front + (back - front) * t / length]))
        return [sigma[0], *(sigma[0] * emission[0] * np.exp(-y[0]))]

    sol = solve_ivp(rhs, (0.0, length), [0.0, 0.0, 0.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13)
    return sol.y[0, -1], sol.y[1:, -1]


@pytest.mark.points(3)
def test_the_colour_converges_at_second_order(load_impl):
    """Against an ODE integrator (DOP853, rtol 1e-11) across the spike, both ways: doubling the pieces divides the
    colour's error by about 4 (3 to 5.5 allowed), and the ray's direction changes the colour, not tau."""
    mod = load_impl(EX)
    for front, back in ((0.3, 0.7), (0.7, 0.3)):
        tau_ref, c_ref = _ode(SPIKE, front, back, 0.1)
        e = [np.abs(np.asarray(mod.segment(SPIKE, front, back, 0.1, k)[1]) - c_ref).max() for k in (32, 64, 128)]
        assert 3 < e[0] / e[1] < 5.5 and 3 < e[1] / e[2] < 5.5, f"colour errors at 32, 64, 128 pieces: {e}"
        assert_close(mod.segment(SPIKE, front, back, 0.1, 128)[0], tau_ref, rtol=1e-4, name="tau at 128 pieces")
    a, b = np.asarray(mod.segment(SPIKE, 0.3, 0.55, 0.1)[1]), np.asarray(mod.segment(SPIKE, 0.55, 0.3, 0.1)[1])
    assert np.abs(a - b).max() > 1e-3, "entering at 0.55 (near the yellow peak) must look yellower than entering at 0.3"


@pytest.mark.points(1)
def test_it_agrees_with_the_library_table(load_impl):
    """The library's table (closed-form pieces, 8 per cell) holds the same entry: to the colour's error at 256 pieces."""
    from volkit.preintegrate import preintegration_table

    mod = load_impl(EX)
    tf = SPIKE.tabulate(33)
    table = preintegration_table(tf, 0.5, 33, 8)
    tau, colour = mod.segment(tf, 10 / 32, 22 / 32, 0.5, 256)
    assert_close(tau, table.sigma[10, 22] * 0.5, rtol=1e-4, name="tau against the table")
    alpha = -np.expm1(-table.sigma[10, 22] * 0.5)
    assert_close(np.asarray(colour), alpha * table.emission[10, 22, 1], atol=2e-4, name="colour against the table")
