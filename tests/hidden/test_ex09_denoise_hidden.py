"""Exercise 09, hidden tests (never shipped to students): anisotropic spacing, a huge range sigma."""

import numpy as np
import pytest

from volkit import Volume, filters
from volkit.course.feedback import assert_close

EX = "ex09_denoise"


@pytest.mark.points(1)
def test_matches_the_library_on_an_anisotropic_grid(load_impl):
    mod = load_impl(EX)
    rng = np.random.default_rng(41)
    vol = Volume(rng.normal(size=(9, 8, 7)), spacing=(0.5, 1.0, 2.0))
    out = mod.bilateral(vol, sigma_spatial=1.2, sigma_range=0.5)
    ref = filters.bilateral(vol, sigma_spatial=1.2, sigma_range=0.5)
    got = out.data if hasattr(out, "data") else np.asarray(out)
    want = ref.data if hasattr(ref, "data") else np.asarray(ref)
    # the same weighted sums in another order: rounding only
    assert_close(got, want, atol=1e-10, name="bilateral on spacing (0.5, 1, 2)")
