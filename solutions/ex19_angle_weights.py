"""Exercise 19: angular weights for tomography with a missing wedge

Filtered back-projection approximates ``f(x) = int_0^pi Q_theta(x . e_theta) d theta`` by a sum over
the measured angles, each weighted by the stretch of angle it stands for. For a full scan that is
``pi / K``; an electron-microscope tilt series (lesson 01, the missing wedge) covers only about
-60..60 degrees, and the angles at the edges of the gap must not be weighted as if they filled it.
Write the weights, with the signature of :func:`volkit.acquire.ct.angle_weights`::

    from volkit.acquire import ct, microscopy
    sino = ct.radon(volume, microscopy.tilt_angles(60, 2))
    image = ct.fbp(sino, weights=angle_weights)

"""

import numpy as np

LESSON = "lessons/01_acquisition.py"


def angle_weights(angles):
    """The quadrature weight ``d theta`` of each projection angle (radians) in ``int_0^pi ... d theta``.

    Parameters
    ----------
    angles : (K,) array of angles in radians, in any order (a projection at ``theta + pi`` is the one at ``theta``)

    Returns
    -------
    (K,) weights, in the order of ``angles``

    Notes
    -----
    1. One angle: weight ``pi``.
    2. Take the angles modulo pi and sort them. The gap after each sorted angle is the distance to the
       next one, and the last gap wraps around: ``first + pi - last``.
    3. If every gap equals ``pi / K`` (within a relative 1e-9), return ``pi / K`` for all (a full scan).
    4. Otherwise let ``m`` be the median gap; a gap wider than ``1.5 m`` is a missing wedge and counts as ``m``.
    5. Each angle's weight is half the gap before it plus half the gap after it (around the circle).
    """
    theta = np.asarray(angles, dtype=np.float64).ravel()
    # BEGIN SOLUTION
    k = theta.size
    if k == 1:
        return np.array([np.pi])
    t = np.mod(theta, np.pi)
    order = np.argsort(t)
    ts = t[order]
    gaps = np.diff(np.concatenate([ts, [ts[0] + np.pi]]))
    if np.allclose(gaps, np.pi / k, rtol=1e-9, atol=0):
        return np.full(k, np.pi / k)
    m = float(np.median(gaps))
    gaps = np.where(gaps > 1.5 * m, m, gaps)
    w = np.empty(k)
    w[order] = 0.5 * (gaps + np.roll(gaps, 1))
    return w
    # END SOLUTION
