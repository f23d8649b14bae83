"""Errors and argument checks shared by every stage.

All checks happen at the API boundary and raise :class:`VolkitError` with a
message that names the argument, what was wrong and how to fix it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["VolkitError", "check_finite", "check_positive", "check_points", "check_nonnegative"]


class VolkitError(ValueError):
    """Raised for invalid input to a volkit function. The message names the argument and the fix."""


def check_finite(arr: np.ndarray, name: str) -> None:
    """Refuse NaN and inf in ``arr`` (named ``name`` in the message).

    Parameters
    ----------
    arr : array
    name : str

    Returns
    -------
    None
        Raises :class:`VolkitError` naming the count and the fix.
    """
    if not np.all(np.isfinite(arr)):
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise VolkitError(
            f"{name} contains {bad} non-finite value(s) (NaN or inf); clean them first, "
            "e.g. volkit.filters.clean_nonfinite or np.nan_to_num"
        )


def check_nonnegative(arr: np.ndarray, name: str) -> None:
    """Refuse non-finite and negative values in ``arr`` (a density).

    Parameters
    ----------
    arr : array
    name : str

    Returns
    -------
    None
    """
    check_finite(arr, name)
    if np.any(arr < 0):
        raise VolkitError(f"{name} must be >= 0 (it is a density), got a minimum of {float(np.min(arr)):.6g}")


def check_positive(value, name: str, hint: str = "") -> float:
    """``value`` as a positive finite float, else a :class:`VolkitError` naming ``name`` (and ``hint``).

    Parameters
    ----------
    value : number
    name : str
    hint : str
        Appended to the message: what a good value looks like.

    Returns
    -------
    float
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise VolkitError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v <= 0:
        raise VolkitError(f"{name} must be a positive finite number, got {value!r}" + (f"; {hint}" if hint else ""))
    return v


def check_seed(seed, name: str = "seed") -> int:
    """A seed as a non-negative int; None, floats with a fraction, bools and negatives are refused (results must be reproducible)."""
    if isinstance(seed, (bool, np.bool_)) or seed is None:
        raise VolkitError(f"{name} must be a non-negative integer (every random choice takes a seed), got {seed!r}")
    try:
        value = int(seed)
    except (TypeError, ValueError):
        raise VolkitError(f"{name} must be a non-negative integer, got {seed!r}") from None
    if value != seed or value < 0:
        raise VolkitError(f"{name} must be a non-negative integer, got {seed!r}")
    return value


def check_threshold(threshold) -> float:
    """The early-termination threshold on transmittance, in [0, 1) (0 disables early termination).

    Parameters
    ----------
    threshold : float

    Returns
    -------
    float
    """
    threshold = float(threshold)
    if not (0.0 <= threshold < 1.0):
        raise VolkitError(f"threshold must be in [0, 1) (0 disables early termination), got {threshold!r}")
    return threshold


def check_points(points, name: str = "points") -> np.ndarray:
    """``points`` as a float64 array of shape ``(..., 3)``, else a :class:`VolkitError`.

    Parameters
    ----------
    points : array-like
    name : str

    Returns
    -------
    ndarray
    """
    try:
        pts = np.asarray(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise VolkitError(f"{name} must be a numeric array of shape (..., 3)") from None
    if pts.ndim == 0 or pts.shape[-1] != 3:
        raise VolkitError(f"{name} must have shape (..., 3) (world x, y, z on the last axis), got {pts.shape}")
    return pts
