"""Exercise 02: transfer-function lookup with pre- and post-classification

Write the two classification stages of slide 25. Both have the signature of
:func:`volkit.classify.post`::

    classify(volume, transfer, points, reconstruct) -> (value, sigma_t, emission)

``transfer(values) -> (sigma_t, emission)`` is the transfer function (a
:class:`volkit.TransferFunction`; ``emission`` has a trailing RGB axis) and
``reconstruct(volume, points)`` the reconstruction filter (e.g. your
trilinear interpolation). They drop into the renderer::

    volkit.render(scene, 64, 64, classify=post)
"""

import numpy as np

LESSON = "lessons/04_classification.py"


def post(volume, transfer, points, reconstruct):
    """Post-classification: first interpolate the data value at the points, then classify it.

    Returns
    -------
    value : (...) the reconstructed data value
    sigma_t : (...) extinction at the points
    emission : (..., 3) volume radiance Lv at the points
    """
    # BEGIN SOLUTION
    value = reconstruct(volume, points)
    sigma_t, emission = transfer(value)
    return value, sigma_t, emission
    # END SOLUTION


def pre(volume, transfer, points, reconstruct):
    """Pre-classification: first classify every voxel, then interpolate the optical properties.

    Apply ``transfer`` to ``volume.data``, put sigma_t and the three channels of
    sigma_t * emission (opacity-weighted colour) into one 4-channel volume on the
    same grid (``volume.with_data(array of shape (nx, ny, nz, 4))``) and
    reconstruct that at the points. The emission is the reconstructed
    sigma_t * emission divided by the reconstructed sigma_t, and 0 where that
    sigma_t is 0 (nothing absorbs, nothing emits): a transparent voxel then adds
    no colour (lesson 04, colour bleeding). ``value`` is still the reconstructed
    data value. (With the linear filters here no clipping is needed.)
    """
    # BEGIN SOLUTION
    sigma_voxels, emission_voxels = transfer(volume.data)
    weighted = sigma_voxels[..., None] * emission_voxels
    optical = volume.with_data(np.concatenate([sigma_voxels[..., None], weighted], axis=-1))
    props = reconstruct(optical, points)
    sigma_t = props[..., 0]
    # where nothing in reach absorbs, the weighted colour is 0 as well: divide by 1 there
    emission = props[..., 1:4] / np.where(sigma_t > 0, sigma_t, 1.0)[..., None]
    value = reconstruct(volume, points)
    return value, sigma_t, emission
    # END SOLUTION
