"""Exercise 18: density compensation for radial MRI

Radial MRI samples k-space along spokes through its centre, so the samples
crowd near the centre. Before the inverse transform each sample must be
weighted by the area of k-space it stands for. Write that weighting, with
the signature of :func:`volkit.acquire.mri.density_compensation`, and pass
it to the reconstruction::

    from volkit.acquire import mri
    image = mri.gridding(mri.radial_kspace(volume, 100), density=density_compensation)

"""

import numpy as np

LESSON = "lessons/01_acquisition.py"


def density_compensation(nu):
    """The k-space area each radial sample stands for.

    Parameters
    ----------
    nu : (n_spokes, n_readout, 2) array, the samples' frequencies in cycles per sample
        (:func:`volkit.acquire.mri.radial_trajectory`: spokes spread over a half turn, sample j
        at radius ``(j - n_readout // 2) / n_readout`` along its spoke)

    Returns
    -------
    (n_spokes, n_readout) array of weights

    Notes
    -----
    The samples sit ``d = 1 / n_readout`` apart along each spoke, and the spokes ``pi / S`` apart
    in angle (``S = n_spokes``; each spoke crosses the centre, so S spokes cover a full turn). A
    sample at radius ``r > 0`` covers ``r (pi / S) d`` (an arc times a radial step; this is the
    ramp ``|k|`` of filtered back-projection). All S spokes share the centre sample: each gets a
    1/S share of the disc of radius ``d / 2``, ``pi d^2 / (4 S)``. A sample counts as the centre
    when ``r <= d / 2``.
    """
    nu = np.asarray(nu, dtype=np.float64)
    n_spokes, n_readout = nu.shape[:2]
    # BEGIN SOLUTION
    d = 1.0 / n_readout
    r = np.hypot(nu[..., 0], nu[..., 1])
    return np.where(r > 0.5 * d, r * (np.pi / n_spokes) * d, np.pi * d**2 / (4 * n_spokes))
    # END SOLUTION
