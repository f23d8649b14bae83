"""The Examples sections of the public docstrings run (scikit-image style): they stay true as the code changes."""

import doctest
import importlib

import pytest

MODULES = ["volkit._volume", "volkit._transfer", "volkit.reconstruct", "volkit.grids", "volkit.accel", "volkit.acquire.pet",
           "volkit.acquire.ultrasound", "volkit.acquire.mri"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} docstring example(s) in {name} failed (run python -m doctest -v)"
    assert result.attempted > 0, f"{name} has no docstring examples"
