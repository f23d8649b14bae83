"""Exercise 07: the ramp filter of filtered back-projection

Write the filtering stage of CT reconstruction, ``ramp_filter(projections,
detector_spacing, window)``: convolve every projection (along axis 1, the
detector) with the band-limited ramp filter of Kak & Slaney (eq. 3.61),

    h(0) = 1 / (4 tau^2),   h(n) = 0 for even n,   h(n) = -1 / (n pi tau)^2 for odd n,

scaled by the bin width: ``Q(n tau) = tau sum_k h((n - k) tau) p(k tau)``. It
has exactly the signature of :func:`volkit.acquire.ct.ramp_filter`, so it
drops into the reconstruction::

    volkit.acquire.ct.fbp(sinogram, filter="ramp", ramp=ramp_filter)
"""

import numpy as np

LESSON = "lessons/01_acquisition.py"


def _window(name, f):
    """Apodisation at frequency ``f`` in cycles per sample (|f| <= 1/2); given, not part of the exercise."""
    windows = {
        "ramp": lambda f: np.ones_like(f),
        "shepp_logan": np.sinc,
        "shepp-logan": np.sinc,
        "cosine": lambda f: np.cos(np.pi * f),
        "hamming": lambda f: 0.54 + 0.46 * np.cos(2 * np.pi * f),
        "hann": lambda f: 0.5 + 0.5 * np.cos(2 * np.pi * f),
    }
    if name not in windows:
        raise ValueError(f"unknown window {name!r}; choose one of {sorted(windows)}")
    return windows[name](f)


def ramp_filter(projections, detector_spacing, window="ramp"):
    """Filter projections with the ramp filter along axis 1.

    Parameters
    ----------
    projections : array, shape (n_angles, n_detector, ...)
        Line integrals; bin ``k`` of every row is at ``s_k = k * detector_spacing`` (plus an offset).
    detector_spacing : float
        The bin width ``tau`` in world units.
    window : str
        Apodisation multiplying the filter's frequency response (use ``_window(window, f)``
        with ``f = np.fft.fftfreq(size)``); ``"ramp"`` means none.

    Returns
    -------
    filtered : array, same shape as ``projections``

    Notes
    -----
    A direct convolution with the truncated kernel (``|n| < n_detector``) is
    correct but slow; through the FFT, zero-pad each row to a length ``size``
    of at least ``2 * n_detector`` so the circular convolution equals the
    linear one, build ``h`` for the signed integer offsets
    ``np.rint(np.fft.fftfreq(size) * size)`` (0, 1, ..., -1; without ``rint``
    they are exact only for powers of two), multiply the spectra
    (``tau * real(fft(h)) * window``) and keep the first ``n_detector``
    samples of the inverse transform. Any ``size >= 2 * n_detector`` is right:
    without a window the result does not depend on it, and a window is sampled
    at the frequencies of the ``size`` you choose.
    """
    p = np.asarray(projections, dtype=np.float64)
    tau = float(detector_spacing)
    # BEGIN SOLUTION
    n = p.shape[1]
    size = max(64, int(2 ** np.ceil(np.log2(2 * n))))
    k = np.rint(np.fft.fftfreq(size) * size)  # 0, 1, ..., size/2 - 1, -size/2, ..., -1
    h = np.zeros(size)
    h[0] = 1.0 / (4.0 * tau * tau)
    odd = np.abs(k) % 2 == 1
    h[odd] = -1.0 / (np.pi * k[odd] * tau) ** 2
    response = tau * np.real(np.fft.fft(h)) * _window(window, np.fft.fftfreq(size))
    shape = [1] * p.ndim
    shape[1] = size
    spectrum = np.fft.fft(p, n=size, axis=1) * response.reshape(shape)
    return np.real(np.fft.ifft(spectrum, axis=1))[:, :n]
    # END SOLUTION
