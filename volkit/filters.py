"""Filtering stage: cleaning and resampling raw volume data before rendering (slide 10).

Every filter takes a :class:`volkit.Volume` first and returns a new one, so
filters chain and swap freely. Filters whose effect matters to report (how
many values were clipped, replaced or cropped) return ``(volume, report)``
when called with ``return_report=True``; the :class:`Report` says what changed.
:func:`clean_nonfinite` works on a raw array, because a ``Volume`` cannot hold
NaN or infinity.

Noise reduction: :func:`gaussian`, :func:`median`, :func:`bilateral` (edge-preserving).
Intensity: :func:`window_level` (Hounsfield windows), :func:`normalize`.
Geometry: :func:`resample` (isotropic or a given spacing, any reconstruction filter), :func:`crop`.

References
----------
C. Tomasi, R. Manduchi, "Bilateral filtering for gray and color images", ICCV 1998.
R. C. Gonzalez, R. E. Woods, "Digital Image Processing", 4th ed., 2018 (median and Gaussian filters).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from ._errors import VolkitError, check_positive
from ._oblique import require_axis_aligned as _require_axis_aligned
from ._volume import Volume
from .acquire.ct import WINDOWS
from .reconstruct import get_filter

__all__ = ["Report", "clean_nonfinite", "gaussian", "median", "bilateral", "window_level", "normalize",
           "resample", "crop", "WINDOWS", "window_fraction"]


@dataclasses.dataclass
class Report:
    """What a filter changed: ``changed`` of ``total`` values, with details."""

    filter: str
    changed: int
    total: int
    details: dict = dataclasses.field(default_factory=dict)

    @property
    def fraction(self) -> float:
        return self.changed / self.total if self.total else 0.0

    def __str__(self) -> str:
        extra = ", ".join(f"{k}={v}" for k, v in self.details.items())
        return f"{self.filter}: changed {self.changed} of {self.total} values ({100 * self.fraction:.3g} %)" + (
            f"; {extra}" if extra else "")


def _out(volume, report, return_report):
    return (volume, report) if return_report else volume


def _check_volume(volume, name):
    if not isinstance(volume, Volume):
        raise VolkitError(f"{name} needs a volkit.Volume, got {type(volume).__name__}; wrap arrays with volkit.Volume(data, spacing)")
    return volume


def clean_nonfinite(data, method="zero", value=0.0):
    """Replace NaN and infinite values in a raw array: ``(clean array, Report)``.

    Parameters
    ----------
    data : array_like
        Raw samples, e.g. straight from a file.
    method : {"zero", "value", "mean", "nearest", "clip"}
        ``zero``: 0; ``value``: the given ``value``; ``mean``: the mean of the finite values;
        ``nearest``: the value of the nearest finite sample (Euclidean distance in index space);
        ``clip``: +inf and -inf become the finite maximum and minimum, NaN becomes 0.
    value : float
        The replacement for ``method="value"``.

    Returns
    -------
    (ndarray float64, Report)
        The report counts NaN, +inf and -inf separately.
    """
    arr = np.array(data, dtype=np.float64)
    nan, pinf, ninf = np.isnan(arr), np.isposinf(arr), np.isneginf(arr)
    bad = nan | pinf | ninf
    finite = arr[~bad]
    n_bad = int(bad.sum())
    details = {"nan": int(nan.sum()), "+inf": int(pinf.sum()), "-inf": int(ninf.sum()), "method": method}
    if n_bad and finite.size == 0 and method in ("mean", "nearest", "clip"):
        raise VolkitError(f"clean_nonfinite: every value is non-finite, so method={method!r} has nothing to use; use method='zero'")
    if method == "zero":
        arr[bad] = 0.0
    elif method == "value":
        arr[bad] = float(value)
    elif method == "mean":
        arr[bad] = finite.mean() if n_bad else 0.0
    elif method == "nearest":
        if n_bad:
            from scipy.ndimage import distance_transform_edt

            idx = distance_transform_edt(bad, return_distances=False, return_indices=True)
            arr = arr[tuple(idx)]
    elif method == "clip":
        if n_bad:
            arr[pinf], arr[ninf], arr[nan] = finite.max(), finite.min(), 0.0
    else:
        raise VolkitError(f"clean_nonfinite method must be one of zero, value, mean, nearest, clip; got {method!r}")
    return arr, Report("clean_nonfinite", n_bad, int(arr.size), details)


def gaussian(volume: Volume, sigma=1.0, return_report=False):
    """Gaussian smoothing with standard deviation ``sigma`` in world units (number or per axis).

    The kernel is truncated at 4 sigma and the border repeats the edge sample
    (``mode="nearest"``), so a constant volume is unchanged. Reduces white
    noise variance by about ``(2 sqrt(pi) sigma / h)**-3`` but blurs edges.

    Parameters
    ----------
    volume : Volume
    sigma : float or 3 floats, world units
    return_report : bool
        Also return the :class:`Report` of what changed.

    Returns
    -------
    Volume, or ``(Volume, Report)`` with ``return_report=True``
    """
    from scipy.ndimage import gaussian_filter

    _check_volume(volume, "gaussian")
    sig = np.broadcast_to(np.asarray(sigma, dtype=np.float64), (3,))
    if np.any(sig < 0) or not np.all(np.isfinite(sig)):
        raise VolkitError(f"gaussian sigma must be >= 0 world units, got {np.asarray(sigma).tolist()}")
    vox = tuple(sig / volume.spacing) + ((0.0,) if volume.channels > 1 else ())
    out = gaussian_filter(volume.data, sigma=vox, mode="nearest", truncate=4.0)
    res = volume.with_data(out, name=f"gaussian({volume.name})")
    return _out(res, Report("gaussian", int(np.count_nonzero(out != volume.data)), out.size, {"sigma_voxels": vox[:3]}), return_report)


def median(volume: Volume, size=3, return_report=False):
    """Median of the ``size``^3 neighbourhood (voxels): removes impulse noise, keeps step edges.

    Parameters
    ----------
    volume : Volume
    size : int, voxels per edge of the neighbourhood
    return_report : bool
        Also return the :class:`Report` of what changed.

    Returns
    -------
    Volume, or ``(Volume, Report)`` with ``return_report=True``
    """
    from scipy.ndimage import median_filter

    _check_volume(volume, "median")
    size = int(size)
    if size < 1:
        raise VolkitError(f"median size must be a positive number of voxels, got {size}")
    if volume.channels > 1:
        raise VolkitError("median needs a scalar volume")
    out = median_filter(volume.data, size=size, mode="nearest")
    res = volume.with_data(out, name=f"median({volume.name})")
    return _out(res, Report("median", int(np.count_nonzero(out != volume.data)), out.size, {"size": size}), return_report)


def bilateral(volume: Volume, sigma_spatial=1.0, sigma_range=0.1):
    """Edge-preserving bilateral filter (Tomasi & Manduchi 1998).

    Each sample becomes a weighted mean of its neighbours ``q`` within
    ``2 sigma_spatial``, with weights

        w(p, q) = exp(-|p - q|^2 / (2 sigma_spatial^2)) * exp(-(f(p) - f(q))^2 / (2 sigma_range^2)),

    so neighbours across an edge (a value difference much larger than
    ``sigma_range``) hardly contribute. Distances are in world units; values
    beyond the border repeat the edge sample.

    Parameters
    ----------
    volume : Volume
        Scalar volume.
    sigma_spatial : float
        Spatial standard deviation, world units.
    sigma_range : float
        Value standard deviation, in the units of the data (about the noise level to remove,
        well below the contrast of the edges to keep).

    Returns
    -------
    Volume
    """
    _check_volume(volume, "bilateral")
    if volume.channels > 1:
        raise VolkitError("bilateral needs a scalar volume")
    ss = check_positive(sigma_spatial, "sigma_spatial", "world units")
    sr = check_positive(sigma_range, "sigma_range", "data units, about the noise level")
    f = volume.data
    r = np.ceil(2.0 * ss / volume.spacing).astype(int)
    pad = np.pad(f, [(ri, ri) for ri in r], mode="edge")
    num = np.zeros_like(f)
    den = np.zeros_like(f)
    nx, ny, nz = f.shape
    for dx in range(-r[0], r[0] + 1):
        for dy in range(-r[1], r[1] + 1):
            for dz in range(-r[2], r[2] + 1):
                d2 = (dx * volume.spacing[0]) ** 2 + (dy * volume.spacing[1]) ** 2 + (dz * volume.spacing[2]) ** 2
                if d2 > (2.0 * ss) ** 2:
                    continue
                q = pad[r[0] + dx:r[0] + dx + nx, r[1] + dy:r[1] + dy + ny, r[2] + dz:r[2] + dz + nz]
                w = np.exp(-d2 / (2 * ss * ss)) * np.exp(-((q - f) ** 2) / (2 * sr * sr))
                num += w * q
                den += w
    return volume.with_data(num / den, name=f"bilateral({volume.name})")


def window_fraction(values, window: float, level: float):
    """The radiology window's formula, unclipped: ``(values - (level - window/2)) / window``.

    0 at the window's low end ``level - window/2``, 1 at its high end, below 0 and above 1 outside: the one
    formula of :func:`window_level` (volumes, which also counts the clipped samples) and
    :func:`volkit.slices.window_level` (arrays), which clip it to [0, 1] after checking their arguments.

    Parameters
    ----------
    values : ndarray
        Data values.
    window : float
        The window's width, > 0 (not checked here).
    level : float
        Its centre.

    Returns
    -------
    ndarray
        The position of each value in the window, in units of its width.
    """
    return (values - (level - window / 2)) / window


def window_level(volume: Volume, window=None, level=None, preset=None, return_report=False):
    """Map ``[level - window/2, level + window/2]`` linearly to ``[0, 1]``, clipping outside.

    Parameters
    ----------
    window, level : float
        Width and centre of the window in data units (Hounsfield units for CT).
    preset : str, optional
        A radiology window from :data:`WINDOWS` (``brain`` W80/L40, ``bone`` W1800/L400,
        ``lung`` W1500/L-600, ``soft_tissue`` W400/L40, ...); overrides window and level.

    Returns
    -------
    Volume (and Report: how many samples were clipped below and above)
    """
    _check_volume(volume, "window_level")
    if preset is not None:
        try:
            window, level = WINDOWS[preset]
        except KeyError:
            raise VolkitError(f"unknown window preset {preset!r}; valid presets: {', '.join(sorted(WINDOWS))}") from None
    if window is None or level is None:
        raise VolkitError("window_level needs window and level (data units, HU for CT) or preset=...")
    window = check_positive(window, "window", "the width of the displayed value range")
    x = window_fraction(volume.data, window, float(level))
    below, above = int(np.count_nonzero(x < 0)), int(np.count_nonzero(x > 1))
    res = volume.with_data(np.clip(x, 0.0, 1.0), name=f"window({volume.name}, W{window:g} L{float(level):g})")
    rep = Report("window_level", below + above, x.size, {"below": below, "above": above, "window": window, "level": float(level)})
    return _out(res, rep, return_report)


def normalize(volume: Volume, method="minmax", percentiles=(1.0, 99.0), return_report=False):
    """Rescale values: ``minmax`` to [0, 1], ``percentile`` (robust: the given percentiles to 0 and 1,
    clipping outside) or ``zscore`` (zero mean, unit standard deviation).

    Parameters
    ----------
    volume : Volume
    method : "minmax", "percentile" or "zscore"
    percentiles : (low, high), for "percentile"
    return_report : bool
        Also return the :class:`Report` of what changed.

    Returns
    -------
    Volume, or ``(Volume, Report)`` with ``return_report=True``
    """
    _check_volume(volume, "normalize")
    d = volume.data
    clipped = 0
    if method == "minmax":
        lo, hi = d.min(), d.max()
        out = (d - lo) / (hi - lo) if hi > lo else np.zeros_like(d)
    elif method == "percentile":
        p0, p1 = percentiles
        if not 0 <= p0 < p1 <= 100:
            raise VolkitError(f"percentiles must satisfy 0 <= low < high <= 100, got {percentiles}")
        lo, hi = np.percentile(d, [p0, p1])
        x = (d - lo) / (hi - lo) if hi > lo else np.zeros_like(d)
        clipped = int(np.count_nonzero((x < 0) | (x > 1)))
        out = np.clip(x, 0.0, 1.0)
    elif method == "zscore":
        mu, sd = d.mean(), d.std()
        out = (d - mu) / sd if sd > 0 else np.zeros_like(d)
    else:
        raise VolkitError(f"normalize method must be 'minmax', 'percentile' or 'zscore', got {method!r}")
    res = volume.with_data(out, name=f"normalize({volume.name})")
    return _out(res, Report("normalize", clipped, d.size, {"method": method}), return_report)


def resample(volume: Volume, spacing="isotropic", shape=None, reconstruct="trilinear", return_report=False):
    """Resample onto a new grid over the same bounds with a chosen reconstruction filter.

    Parameters
    ----------
    spacing : "isotropic", float or (3,) floats
        Target spacing in world units; ``"isotropic"`` uses the smallest current
        spacing on every axis. The new grid starts at the old origin and keeps
        every node inside the old bounds, so its extent may shrink by less than one spacing.
    shape : 3 ints, optional
        Instead of ``spacing``: this many nodes spanning exactly the old bounds.
    reconstruct : str or callable
        A reconstruction stage ``f(volume, points)`` (``nearest``, ``trilinear``, ``catmull_rom`` or your own).

    Returns
    -------
    Volume, or ``(Volume, Report)`` with ``return_report=True``
    """
    _check_volume(volume, "resample")
    _require_axis_aligned(volume, "resample")  # its grid is built along the world axes
    filt = get_filter(reconstruct)
    ext = volume.extent
    if shape is not None:
        shape = np.asarray([int(s) for s in shape])
        if shape.shape != (3,) or np.any(shape < 2):
            raise VolkitError(f"resample shape must be 3 integers >= 2, got {shape.tolist()}")
        new_spacing = ext / (shape - 1)
    else:
        if isinstance(spacing, str):
            if spacing != "isotropic":
                raise VolkitError(f"resample spacing must be 'isotropic' or numbers, got {spacing!r}")
            new_spacing = np.full(3, volume.spacing.min())
        else:
            new_spacing = np.broadcast_to(np.asarray(spacing, dtype=np.float64), (3,)).copy()
            if np.any(new_spacing <= 0) or not np.all(np.isfinite(new_spacing)):
                raise VolkitError(f"resample spacing must be positive, got {new_spacing.tolist()}")
        shape = np.floor(ext / new_spacing + 1e-9).astype(int) + 1
        if np.any(shape < 2):
            raise VolkitError(f"spacing {new_spacing.tolist()} is coarser than the volume extent {ext.tolist()}")
    n = int(np.prod(shape)) * volume.channels
    if n > 2**29:
        raise VolkitError(f"resample would create {n} samples ({n * 8 / 2**30:.1f} GiB); choose a coarser spacing")
    axes = [volume.origin[a] + np.arange(shape[a]) * new_spacing[a] for a in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
    res = Volume(filt(volume, pts), spacing=new_spacing, origin=volume.origin, name=f"resample({volume.name})")
    rep = Report("resample", n, n, {"old_shape": volume.shape, "new_shape": res.shape, "new_spacing": new_spacing.tolist()})
    return _out(res, rep, return_report)


def _box_side(value, default, name):
    """A box corner where ``None`` (whole or per axis) means the volume's own bound."""
    if value is None:
        return default.copy()
    vals = list(value) if np.ndim(value) else [value] * 3
    if len(vals) != 3:
        raise VolkitError(f"crop {name} must be 3 numbers (x, y, z), None allowed per axis; got {value!r}")
    return np.array([d if v is None else float(v) for v, d in zip(vals, default)])


def crop(volume: Volume, lower=None, upper=None, return_report=False):
    """Keep the nodes inside the world box ``[lower, upper]`` (``None``, whole or per axis: no limit).

    The result is a sub-grid: same spacing, origin moved to the first kept node.

    Parameters
    ----------
    volume : Volume
    lower, upper : None, a number or 3 numbers (world units)
    return_report : bool
        Also return the :class:`Report` of what changed.

    Returns
    -------
    Volume, or ``(Volume, Report)`` with ``return_report=True``
    """
    _check_volume(volume, "crop")
    _require_axis_aligned(volume, "crop")  # its grid is built along the world axes
    lo, hi = _box_side(lower, volume.origin, "lower"), _box_side(upper, volume.upper, "upper")
    tol = 1e-9 * volume.spacing
    sl = []
    for a in range(3):
        coords = volume.origin[a] + np.arange(volume.shape[a]) * volume.spacing[a]
        keep = np.nonzero((coords >= lo[a] - tol[a]) & (coords <= hi[a] + tol[a]))[0]
        if keep.size < 2:
            raise VolkitError(
                f"crop box [{lo[a]:g}, {hi[a]:g}] on axis {'xyz'[a]} keeps {keep.size} node(s) of a volume spanning "
                f"[{volume.origin[a]:g}, {volume.upper[a]:g}]; it needs at least 2")
        sl.append(slice(int(keep[0]), int(keep[-1]) + 1))
    data = volume.data[tuple(sl)]
    origin = volume.origin + np.array([s.start for s in sl]) * volume.spacing
    res = Volume(data, spacing=volume.spacing, origin=origin, name=f"crop({volume.name})")
    n_old = int(np.prod(volume.shape))
    rep = Report("crop", n_old - int(np.prod(res.shape)), n_old, {"index_slices": [(s.start, s.stop) for s in sl]})
    return _out(res, rep, return_report)
