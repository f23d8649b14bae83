"""Exercise 21: one entry of a pre-integration table

Pre-integrated classification (lesson 04, ``classify="preintegrated"``) looks each ray interval up whole in
a table over (front value, back value): the emission and absorption of the transfer function along a
segment whose data value runs linearly from ``front`` to ``back``. Compute one entry by brute force, with
the signature of :func:`volkit.preintegrate.segment`: cut the segment into ``pieces`` equal parts and
composite them front to back (slide 36), each with the transfer function at its middle::

    tau, colour = segment(transfer, 0.2, 0.8, 0.05)
    # the segment lets exp(-tau) of the light behind it through and adds colour
"""

import numpy as np

from volkit import VolkitError

LESSON = "lessons/04_classification.py"


def segment(transfer, front: float, back: float, length: float, pieces: int = 64):
    """Emission and absorption of ``transfer`` along one segment whose value runs linearly from ``front`` to ``back``.

    Parameters
    ----------
    transfer : volkit.TransferFunction
        ``transfer(values) -> (sigma_t, emission)`` with shapes ``(M,)`` and ``(M, 3)``.
    front, back : float
        The data value where the ray enters the segment and where it leaves it.
    length : float
        The segment's length in world units, >= 0.
    pieces : int
        Equal parts the segment is cut into, >= 1.

    Returns
    -------
    tau : float
        The optical depth: ``exp(-tau)`` is the segment's transmittance.
    colour : (3,) array
        The radiance the segment sends towards the ray's origin (its own attenuation included).

    Notes
    -----
    1. Piece ``k`` (0 .. pieces - 1) has the value at its middle, ``front + (back - front) (k + 1/2) / pieces``,
       and the length ``dt = length / pieces``; classify all the middles with one call of ``transfer``.
    2. ``b_k = exp(-sigma_k dt)``; the transmittance in front of piece k is ``T_k = b_0 b_1 ... b_(k-1)``
       (``T_0 = 1``).
    3. ``colour = sum_k T_k (1 - b_k) Lv_k`` and ``tau = sum_k sigma_k dt``.
    """
    pieces, length = int(pieces), float(length)
    if pieces < 1 or not (np.isfinite(length) and length >= 0):
        raise VolkitError(f"segment: pieces must be >= 1 and length a finite number >= 0, got {pieces}, {length!r}")
    # BEGIN SOLUTION
    t = (np.arange(pieces) + 0.5) / pieces
    sigma, emission = transfer(front + (back - front) * t)
    dt = length / pieces
    b = np.exp(-sigma * dt)
    before = np.concatenate([[1.0], np.cumprod(b)[:-1]])
    return float(np.sum(sigma) * dt), (before * (1.0 - b)) @ emission
    # END SOLUTION
