"""Exercise 16: one MLEM iteration for PET

Write the update of maximum-likelihood expectation maximisation (Shepp and
Vardi 1982) with the signature of :func:`volkit.acquire.pet.mlem_update`.
:func:`volkit.acquire.pet.mlem` repeats it, and takes yours as ``update=``::

    from volkit.acquire import pet
    rec = pet.mlem(scan, 20, update=mlem_update)

"""

import numpy as np

LESSON = "lessons/01_acquisition.py"


def mlem_update(estimate, A, counts, factors, background=0.0, sensitivity=None):
    """One MLEM iteration for the model: expected counts = factors times (A @ estimate), plus the background.

    Parameters
    ----------
    estimate : (n_pixels,) or (n_pixels, n_slices) array, the current activity (>= 0)
    A : (n_lors, n_pixels) system matrix (a numpy array or scipy.sparse matrix: use ``@`` and ``.T``)
    counts : (n_lors,) or (n_lors, n_slices) measured counts ``y``
    factors : like counts: per-LOR factors ``a`` (the attenuation times the counts scale)
    background : expected randoms + scatter per LOR (a scalar or like counts)
    sensitivity : ``A.T @ factors`` if the caller computed it already, else None

    Returns
    -------
    The new estimate, same shape: ``estimate / s * A.T @ (factors * counts / ybar)`` with
    ``s = A.T @ factors``.

    Notes
    -----
    Two places divide. Where ``s == 0`` (a pixel no line of response sees) the new
    estimate is 0. Where ``ybar == 0`` (a line that expects no counts) that line
    contributes 0. Never produce NaN or inf.
    """
    # BEGIN SOLUTION
    sens = A.T @ factors if sensitivity is None else sensitivity
    ybar = factors * (A @ estimate) + background
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ybar > 0, counts / ybar, 0.0)
    seen = sens > 0
    return np.where(seen, estimate * (A.T @ (factors * ratio)) / np.where(seen, sens, 1.0), 0.0)
    # END SOLUTION
