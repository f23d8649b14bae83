"""Exercise 17: the envelope of an ultrasound echo

Write envelope detection, the step of :func:`volkit.acquire.ultrasound.envelope`
that turns the radio-frequency echo signal into what a B-mode image shows:
the magnitude of the analytic signal along the beam (the last axis).
Pass yours to the B-mode chain::

    from volkit.acquire import ultrasound as us
    env = envelope(us.rf_signal(us.scatterers(us.cyst_phantom(), seed=0)).data)

"""

import numpy as np

LESSON = "lessons/01_acquisition.py"


def envelope(rf):
    """Magnitude of the analytic signal of ``rf`` along its last axis.

    Parameters
    ----------
    rf : array, real; the last axis is the beam (depth)

    Returns
    -------
    array of the same shape, >= 0

    Notes
    -----
    The analytic signal keeps a real signal's positive frequencies and drops the
    negative ones: take the FFT along the last axis (``np.fft.fft``), multiply
    frequency bin ``j`` of ``n`` by ``h_j`` with ``h_0 = 1``, ``h_j = 2`` for
    ``0 < j < n / 2``, ``h_{n/2} = 1`` if ``n`` is even, and ``h_j = 0`` for the
    rest, transform back (``np.fft.ifft``) and take the absolute value
    (Marple 1999, "Computing the discrete-time analytic signal via FFT").
    """
    x = np.asarray(rf, dtype=np.float64)
    n = x.shape[-1]
    # BEGIN SOLUTION
    h = np.zeros(n)
    h[0] = 1.0
    if n % 2 == 0:
        h[n // 2] = 1.0
        h[1:n // 2] = 2.0
    else:
        h[1:(n + 1) // 2] = 2.0
    return np.abs(np.fft.ifft(np.fft.fft(x, axis=-1) * h, axis=-1))
    # END SOLUTION
