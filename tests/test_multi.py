"""Overlapping volumes: extinctions add, radiance is extinction-weighted (slide 11)."""

import numpy as np
import pytest

import volkit
from volkit import Camera, TransferFunction, VolkitError
from volkit import multi
from volkit.acquire import constant, gaussian_blobs


def test_two_overlapping_boxes_match_the_piecewise_closed_form():
    # Box A on x in [-1, 0.5], box B on x in [-0.5, 1]; a ray along +x crosses
    # A alone (0.5), A+B (1.0), B alone (0.5). Beer-Lambert per segment,
    # composited front to back, with sigma = sA + sB and Lv = (sA LA + sB LB) / sigma
    # in the overlap. Every segment is homogeneous, so the marcher is exact up to
    # the midpoint sample that straddles a box face: use a step that divides them.
    a = constant(shape=(4, 4, 4), bounds=((-1, -1, -1), (0.5, 1, 1)))
    b = constant(shape=(4, 4, 4), bounds=((-0.5, -1, -1), (1, 1, 1)))
    sA, LA, sB, LB = 1.0, np.array([1.0, 0.2, 0.0]), 2.5, np.array([0.0, 0.3, 1.0])
    ta = TransferFunction.from_points([0, 2], [sA, sA], [LA, LA])
    tb = TransferFunction.from_points([0, 2], [sB, sB], [LB, LB])
    layers = [(a, ta), (b, tb)]
    sc = multi.scene(layers, Camera(eye=(-3, 0, 0), target=(0, 0, 0), up=(0, 0, 1)), background=(0.1, 0.1, 0.1))
    rec = volkit.trace(sc, (-3, 0.1, 0.2), (1, 0, 0), step=0.05, threshold=0, classify=multi.classifier(layers))
    segs = [(0.5, sA, LA), (1.0, sA + sB, (sA * LA + sB * LB) / (sA + sB)), (0.5, sB, LB)]
    L, T = np.zeros(3), 1.0
    for length, s, lv in segs:
        b_ = np.exp(-s * length)
        L += T * (1 - b_) * lv
        T *= b_
    L += T * 0.1
    np.testing.assert_allclose(rec.L, L, atol=1e-12)


def test_a_volume_mixed_with_itself_at_half_density_is_the_volume():
    v = gaussian_blobs(shape=(16, 16, 16))
    full = TransferFunction.preset("fire", density=4.0)
    half = TransferFunction.preset("fire", density=2.0)
    cam = Camera(eye=(0, -4, 0.5), target=(0, 0, 0), up=(0, 0, 1))
    ref = volkit.render(volkit.Scene(v, full, cam), 12, 12)
    layers = [(v, half), (v, half)]
    mixed = volkit.render(multi.scene(layers, cam), 12, 12, classify=multi.classifier(layers))
    np.testing.assert_allclose(mixed.radiance, ref.radiance, atol=1e-12)


def test_bad_layers():
    with pytest.raises(VolkitError, match="at least one"):
        multi.classifier([])
    with pytest.raises(VolkitError, match="pair"):
        multi.classifier([(np.zeros((2, 2, 2)), TransferFunction.preset("ramp"))])
