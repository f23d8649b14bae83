"""Exercise 21: one entry of a pre-integration table (hidden tests).

The reference is volkit.preintegrate.segment, the same midpoint pieces: a correct solution matches it to rounding
(a sum of at most a few hundred products, relative 1e-12).
"""

import numpy as np
import pytest

from volkit import TransferFunction
from volkit.course.feedback import assert_close
from volkit.preintegrate import segment as reference

EX = "ex21_preintegration"


def _random_tf(rng):
    v = np.concatenate([[0.0], np.sort(rng.uniform(0.05, 0.95, 4)), [1.0]])
    return TransferFunction.from_points(v, rng.uniform(0, 20, 6), rng.uniform(0, 1, (6, 3)))


@pytest.mark.points(2)
def test_matches_the_reference_on_random_segments(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(21)
    for _ in range(6):
        tf = _random_tf(rng)
        front, back = rng.uniform(-0.1, 1.1, 2)  # the transfer function clamps outside [0, 1]
        length, pieces = float(rng.uniform(0.01, 0.5)), int(rng.integers(1, 200))
        tau, colour = mod.segment(tf, front, back, length, pieces)
        ref_tau, ref_colour = reference(tf, front, back, length, pieces)
        assert_close(tau, ref_tau, rtol=1e-12, atol=1e-14, name=f"tau ({front:.3f} -> {back:.3f}, {pieces} pieces)")
        assert_close(np.asarray(colour), ref_colour, rtol=1e-12, atol=1e-14,
                     name=f"colour ({front:.3f} -> {back:.3f}, {pieces} pieces)")


@pytest.mark.points(1)
def test_one_piece_is_one_composite_step(load_impl):
    """pieces = 1: the midpoint value, b = exp(-sigma L), colour (1 - b) Lv."""
    mod = load_impl(EX)
    tf = TransferFunction.from_points([0, 1], [2.0, 6.0], [[1, 0, 0], [0, 0, 1]])
    tau, colour = mod.segment(tf, 0.2, 0.6, 0.5, 1)
    sigma, emission = tf(np.array([0.4]))
    assert_close(tau, sigma[0] * 0.5, rtol=1e-12, name="tau of one piece")
    assert_close(np.asarray(colour), -np.expm1(-sigma[0] * 0.5) * emission[0], rtol=1e-12, name="colour of one piece")


@pytest.mark.points(1)
def test_a_zero_length_segment_is_empty(load_impl):
    mod = load_impl(EX)
    tf = TransferFunction.preset("fire")
    tau, colour = mod.segment(tf, 0.3, 0.9, 0.0, 8)
    assert_close(tau, 0.0, atol=0, name="tau of a zero-length segment")
    assert_close(np.asarray(colour), np.zeros(3), atol=0, name="its colour")


@pytest.mark.points(1)
def test_opaque_pieces_hide_what_lies_behind(load_impl):
    """A dense red front and a blue back: the first pieces absorb everything, the colour is red to 1e-12."""
    mod = load_impl(EX)
    tf = TransferFunction.from_points([0, 0.5, 0.51, 1], [400, 400, 1, 1], [[1, 0, 0], [1, 0, 0], [0, 0, 1], [0, 0, 1]])
    tau, colour = mod.segment(tf, 0.0, 1.0, 1.0, 100)
    assert tau > 150 and abs(colour[2]) < 1e-12 and colour[0] == pytest.approx(1.0, abs=1e-12)
