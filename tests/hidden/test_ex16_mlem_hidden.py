"""Exercise 16: hidden tests (never shipped to students): the divisions by zero, sparse matrices, and a
whole reconstruction with the student's update inside volkit.acquire.pet.mlem."""

import numpy as np
import pytest

from volkit.acquire import pet
from volkit.course.feedback import assert_close

EX = "ex16_mlem"


@pytest.mark.points(1)
def test_unseen_pixels_and_empty_lines_give_zero_not_nan(load_impl):
    mod = load_impl(EX)
    A = np.array([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 0.0]])  # pixel 2 is seen by no line
    y = np.array([3.0, 0.0, 5.0])  # line 2 expects nothing (a zero row) but counted 5
    out = np.asarray(mod.mlem_update(np.array([1.0, 0.0, 2.0]), A, y, np.ones(3)))
    assert np.all(np.isfinite(out)), f"NaN or inf in {out}"
    # pixel 0: 1 * 3 / 1; pixel 1: its estimate is 0 and its line expects 0 -> 0; pixel 2 unseen -> 0
    assert_close(out, [3.0, 0.0, 0.0], atol=1e-12, name="mlem_update with an unseen pixel and an empty line")


@pytest.mark.points(2)
def test_inside_mlem_on_the_head(load_impl):
    mod = load_impl(EX)
    SLAB = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))
    act = pet.activity_phantom((24, 24, 2), bounds=SLAB)
    scan = pet.pet_scan(act, counts=5e4, angles=16, seed=7, background_fraction=0.1)
    A = scan.A.toarray()
    dense = pet.PETScan(scan.counts, scan.attenuation, scan.background, scan.scale, A, scan.geometry,
                        scan.grid_shape, scan.grid_spacing, scan.grid_origin)
    expected = pet.mlem(scan, 8).data
    actual = pet.mlem(dense, 8, update=mod.mlem_update).data
    assert_close(actual, expected, rtol=1e-9, atol=1e-12, name="8 MLEM iterations with your update")
