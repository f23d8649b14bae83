"""Label (segmentation) volumes: one colour and extinction per label, with smooth boundaries.

A label volume holds an integer per node, ``0 .. K - 1`` (background, skull, brain, tumour, ...), and
:meth:`volkit.TransferFunction.labels` gives each label its colour and extinction. Two ways to render it:

``classify="post", reconstruct="nearest"``
    Every point takes the label of its nearest node: exact labels, but the boundaries are the faces of the
    voxel boxes, a staircase whatever the resolution (the seen face normal is a coordinate axis, on average
    2/3 radian, 38 degrees, away from a smooth surface's normal; interpolating the label *numbers* instead
    would pass through the labels in between: from 1 to 3 through 2).
``classify="labels"`` (:class:`Labels`)
    Each label's **indicator** (1 on its nodes, 0 elsewhere) is reconstructed with the render's filter,
    optionally after a Gaussian blur of ``sigma`` voxels, and a point takes the label with the largest
    weight. With trilinear reconstruction the boundary between two labels is the 0.5 level set of a
    trilinear interpolant, continuous and smooth inside each cell; every node keeps its own label
    (``sigma=0``). A blur (``Labels(sigma=0.7)``) smooths the boundary further at the cost of structures
    thinner than about two ``sigma`` (a lone voxel disappears).

The blended alternative, a weighted mix of the labels' colours and extinctions by the same weights, is
pre-classification with trilinear reconstruction (``classify="pre"``): it interpolates ``sigma_t`` and
``sigma_t Lv`` of the classified voxels, which for a label volume is exactly that mix.

Example::

    tf = volkit.TransferFunction.labels([[0, 0, 0], [1, 0.2, 0], [0, 0.4, 1]], [0.0, 2.0, 5.0])
    image = volkit.render(volkit.Scene(label_volume, tf, camera), 64, 64, classify="labels")

References
----------
S. P. Raya, J. K. Udupa, "Shape-based interpolation of multidimensional objects", IEEE Trans. Med. Imaging
9(1), 1990 (interpolate each object's membership, not the label numbers).
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ._errors import VolkitError
from ._volume import Volume

__all__ = ["Labels", "labels", "label_count", "indicator_volume", "MAX_LABELS"]

#: The most labels a volume may hold (the indicator volume holds one channel per label).
MAX_LABELS = 256

_INDICATORS: "weakref.WeakKeyDictionary[Volume, dict]" = weakref.WeakKeyDictionary()


def label_count(volume: Volume) -> int:
    """The number of labels ``K`` of a label volume (its largest label plus one), checking it is one.

    Parameters
    ----------
    volume : Volume
        A scalar volume of integers ``0 .. K - 1``.

    Returns
    -------
    int
        ``K``, between 1 and :data:`MAX_LABELS`.
    """
    if volume.channels != 1:
        raise VolkitError(f"classify='labels' needs a scalar label volume, got {volume.channels} channels")
    d = volume.data
    bad = (d != np.round(d)) | (d < 0) | (d > MAX_LABELS - 1)
    if bad.any():
        at = tuple(int(i) for i in np.argwhere(bad)[0])
        raise VolkitError(f"classify='labels' needs a label volume of integers 0 .. {MAX_LABELS - 1}; node {at} holds "
                          f"{d[at]:g}: round a segmentation to integers (np.rint), or render the data with classify='post'")
    return int(d.max()) + 1


def indicator_volume(volume: Volume, sigma: float = 0.0) -> Volume:
    """Each label's indicator, one channel per label (``K`` channels), blurred by a Gaussian of ``sigma`` voxels.

    Channel ``k`` is 1 on the nodes labelled ``k`` and 0 elsewhere (before the blur), so the channels sum to 1
    at every node, and, as the blur and any reconstruction filter whose weights sum to 1 are linear, at every
    point. Cached per volume and ``sigma``.

    Parameters
    ----------
    volume : Volume
        A label volume (:func:`label_count`).
    sigma : float
        Standard deviation of the Gaussian blur in voxels along each axis (0: none); the border repeats the
        edge nodes (``scipy.ndimage.gaussian_filter``, ``mode="nearest"``).

    Returns
    -------
    Volume
        ``K`` channels on the volume's grid.
    """
    per_volume = _INDICATORS.setdefault(volume, {})
    hit = per_volume.get(float(sigma))
    if hit is None:
        k = label_count(volume)
        onehot = (volume.data[..., None] == np.arange(k)).astype(np.float64)
        if sigma > 0:
            from scipy.ndimage import gaussian_filter

            onehot = gaussian_filter(onehot, sigma=(sigma, sigma, sigma, 0.0), mode="nearest")
        hit = per_volume[float(sigma)] = volume.with_data(onehot, name=f"indicators({volume.name})")
    return hit


@dataclass(frozen=True)
class Labels:
    """Label classification, ``classify="labels"``: the label with the largest reconstructed indicator.

    Called with the classification signature ``(volume, transfer, points, reconstruct) -> (value, sigma_t,
    emission)``: ``value`` is the chosen label (as a float), ``sigma_t`` and ``emission`` the transfer function
    at that label (:meth:`volkit.TransferFunction.labels` reads each integer exactly). Points outside the
    volume take label 0. Ties (a measure-zero set) go to the lower label. With ``reconstruct="nearest"`` it
    is exactly nearest-label classification.

    GPU twin: ``glsl/classify_labels.glsl`` (``sigma=0``, up to four labels in one RGBA texture).

    Parameters
    ----------
    sigma : float
        Gaussian blur of the indicators in voxels before reconstruction (:func:`indicator_volume`); 0 keeps
        every node's label.
    """

    sigma: float = 0.0
    kind: ClassVar[str] = "labels"

    def __post_init__(self):
        s = self.sigma
        if isinstance(s, bool) or not isinstance(s, (int, float, np.floating, np.integer)) or not np.isfinite(s) or s < 0:
            raise VolkitError(f"Labels: sigma must be a finite number of voxels >= 0 (0: no blur), got {s!r}")

    @property
    def __name__(self) -> str:  # what Image.info["classify"] shows
        return "labels" if self.sigma == 0 else f"labels(sigma={self.sigma:g})"

    def __call__(self, volume, transfer, points, reconstruct):
        indicators = indicator_volume(volume, self.sigma)  # checks the labels once per volume (cached)
        weights = np.asarray(reconstruct(indicators, points))
        k = indicators.channels
        label = np.argmax(weights, axis=-1)
        sigma_t, emission = transfer(np.arange(k, dtype=np.float64))
        sigma_t, emission = np.asarray(sigma_t, dtype=np.float64), np.asarray(emission, dtype=np.float64)
        return label.astype(np.float64), sigma_t[label], emission[label]


#: The registry's ``classify="labels"``: the trilinear indicators' largest, no blur.
labels = Labels()
