"""Positron emission tomography: activity, attenuation, coincidence counts, MLEM (slides 9, 14).

A PET scanner counts pairs of 511 keV photons from positron annihilations.
Both photons of a pair travel along one line of response (LOR), so, like CT
(:mod:`volkit.acquire.ct`), a 2D PET scan measures line integrals, slice by
slice along z; but of the *emitting* tracer activity ``lambda``, and the counts
are few, so the noise is Poisson and the reconstruction statistical:

1. :func:`activity_phantom` -- tracer uptake in the Shepp-Logan head: grey
   matter takes up more than white matter, the tumours most (relative units).
2. :func:`system_matrix` -- the LOR x pixel matrix ``A`` of the scanner
   geometry: ``(A lambda)_i`` is the line integral of LOR ``i`` (the same
   bilinear samples as :func:`volkit.acquire.ct.radon`), as a sparse matrix,
   so that its transpose is the exact adjoint (back-projection).
3. :func:`pet_scan` -- the expected counts ``ybar = a (A lambda) * scale + r``
   with the attenuation factors ``a_i = exp(-(A mu)_i)`` (both photons
   together cross the whole LOR, so the factor does not depend on where on
   the line the annihilation happened: PET/CT corrects it from the CT's mu
   map), a uniform background ``r`` (randoms and scatter), and Poisson counts.
4. :func:`mlem` -- maximum-likelihood expectation maximisation (Shepp and
   Vardi 1982): ``lambda <- lambda / s * A^T (a * y / ybar)`` with the
   sensitivity ``s = A^T a``. Each iteration keeps ``lambda >= 0``, raises the
   Poisson log-likelihood, and (without background) keeps the total
   expected counts equal to the measured ones. Early iterations recover the
   coarse shapes; late ones fit the noise.

References
----------
L. A. Shepp, Y. Vardi, "Maximum likelihood reconstruction for emission tomography", IEEE TMI 1(2), 1982.
K. Lange, R. Carson, "EM reconstruction algorithms for emission and transmission tomography", JCAT 8(2), 1984.
D. L. Bailey et al., "Positron Emission Tomography: Basic Sciences", Springer 2005 (ch. 5, attenuation).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from .._errors import VolkitError, check_positive, check_seed
from .._volume import Volume
from .ct import HEAD_BOUNDS, MU_WATER, _angles, _ellipsoid_masks, shepp_logan
from .procedural import grid

__all__ = ["UPTAKE", "activity_phantom", "system_matrix", "PETScan", "pet_scan", "mu_511_from_ct", "mlem_update", "mlem",
           "log_likelihood"]

#: Relative tracer uptake (FDG-like) of the Shepp-Logan ellipsoids, in the order of volkit.acquire.ct's table:
#: skull 0 on top of a faint scalp, brain (white matter) 1, ventricles (CSF) 0.1, grey-matter-like large
#: "tumour" region 2.5, the small tumours 6 (hot lesions).
UPTAKE = [0.2, 1.0, 0.1, 0.1, 2.5, 6.0, 6.0, 6.0, 6.0, 6.0]


def activity_phantom(shape=(64, 64, 8), bounds=HEAD_BOUNDS, scale=10.0) -> Volume:
    """Tracer activity in the Shepp-Logan head (relative units; world units in cm).

    Each ellipsoid paints its :data:`UPTAKE` over the ones before it (not
    additively as the attenuation does): the brain replaces the scalp's 0.2,
    the ventricles and lesions replace the brain's value.

    Parameters
    ----------
    shape : tuple of int
        Grid nodes ``(nx, ny, nz)`` (default (64, 64, 8): few slices, PET is reconstructed slice by slice).
    bounds : pair of 3-tuples
        ``(lower, upper)`` corners in cm (default the CT head's 20 cm cube).
    scale : float
        Phantom half-width in cm (default 10), as in :func:`volkit.acquire.ct.shepp_logan`.

    Returns
    -------
    Volume
        Relative activity (0 outside the head, :data:`UPTAKE` inside), spacing in cm.
    """
    check_positive(scale, "activity_phantom scale", "the phantom half-width in cm")
    pts, spacing, origin = grid(shape, bounds)
    act = np.zeros(pts.shape[:-1])
    for (inside, _), uptake in zip(_ellipsoid_masks(pts, scale), UPTAKE):
        act[inside] = uptake
    return Volume(act, spacing=spacing, origin=origin, name="pet activity")


def system_matrix(volume: Volume, angles=96, detector_spacing=None, n_detector=None, step=None):
    """The sparse LOR x pixel matrix of one z slice of ``volume``'s grid (parallel-beam 2D PET).

    Row ``i = a * n_detector + b`` is the LOR at angle ``angles[a]`` and detector
    position ``b`` (:func:`volkit.acquire.ct.radon`'s geometry and defaults);
    column ``j = ix * ny + iy`` is pixel ``(ix, iy)`` of ``data[:, :, z]``. Entry
    ``A_ij`` is the summed bilinear weight of pixel j over the ray's samples,
    times the sample distance, so ``A @ slice.ravel()`` equals ``radon``'s line
    integrals and ``A.T`` is their exact adjoint.

    Parameters
    ----------
    volume : Volume
        Scalar volume whose x-y grid defines the pixels (its values are not used).
    angles : int or sequence of float
        Number of angles spread uniformly over ``[0, pi)`` (default 96), or the angles in radians.
    detector_spacing : float, optional
        Bin width in world units (default: the smaller of the x and y spacing).
    n_detector : int, optional
        Number of detector bins (default: enough to cover the slice diagonal, odd).
    step : float, optional
        Sample distance along each LOR in world units (default: half the detector spacing).

    Returns
    -------
    A : scipy.sparse.csr_matrix, shape (n_angles * n_detector, nx * ny)
    geometry : dict with ``angles``, ``detector_spacing``, ``n_detector``
    """
    from scipy import sparse

    if not isinstance(volume, Volume) or volume.channels != 1:
        raise VolkitError("system_matrix needs a scalar volkit.Volume (its grid defines the pixels)")
    theta = _angles(angles)
    nx, ny = volume.shape[:2]
    sx, sy = volume.spacing[:2]
    ds = float(min(sx, sy)) if detector_spacing is None else check_positive(detector_spacing, "detector_spacing")
    half_diag = 0.5 * float(np.hypot(*volume.extent[:2]))
    nd = 2 * int(np.ceil(half_diag / ds)) + 1 if n_detector is None else int(n_detector)
    if nd < 1:
        raise VolkitError(f"n_detector must be >= 1, got {n_detector}")
    dt = 0.5 * ds if step is None else check_positive(step, "step")
    nt = 2 * int(np.ceil(half_diag / dt)) + 1
    t = (np.arange(nt) - (nt - 1) / 2.0) * dt
    s = (np.arange(nd) - (nd - 1) / 2.0) * ds
    cx, cy = volume.center[:2]
    rows, cols, vals = [], [], []
    lor = np.arange(nd)[:, None] * np.ones((1, nt), dtype=np.int64)
    for a, th in enumerate(theta):
        c, sn = np.cos(th), np.sin(th)
        gx = (cx + s[:, None] * c - t[None, :] * sn - volume.origin[0]) / sx
        gy = (cy + s[:, None] * sn + t[None, :] * c - volume.origin[1]) / sy
        i0, j0 = np.floor(gx).astype(np.int64), np.floor(gy).astype(np.int64)
        fx, fy = gx - i0, gy - j0
        for di, dj, w in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)), (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
            i, j = i0 + di, j0 + dj
            ok = (i >= 0) & (i < nx) & (j >= 0) & (j < ny) & (w > 0)  # nodes outside the grid hold 0
            rows.append(a * nd + lor[ok])
            cols.append(i[ok] * ny + j[ok])
            vals.append(w[ok] * dt)
    A = sparse.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(theta.size * nd, nx * ny))
    A.sum_duplicates()
    return A, dict(angles=theta, detector_spacing=ds, n_detector=nd)


@dataclasses.dataclass
class PETScan:
    """A simulated 2D PET acquisition of every z slice.

    Attributes
    ----------
    counts : (n_angles, n_detector, nz) measured coincidences (Poisson; expected values if noise-free)
    attenuation : same shape, the factors ``a = exp(-(A mu))`` (1 without a mu map)
    background : expected randoms + scatter per LOR (uniform)
    scale : expected counts per unit of activity line integral
    A : the system matrix of one slice (:func:`system_matrix`), geometry : its angles and detector
    grid_shape, grid_spacing, grid_origin : the scanned grid
    """

    counts: np.ndarray
    attenuation: np.ndarray
    background: float
    scale: float
    A: object
    geometry: dict
    grid_shape: tuple
    grid_spacing: np.ndarray
    grid_origin: np.ndarray

    def expected(self, activity: np.ndarray) -> np.ndarray:
        """``ybar = a * scale * (A lambda) + r`` for an activity array of the grid's shape.

        Parameters
        ----------
        activity : array_like, shape ``grid_shape``
            Activity ``lambda`` in the units of the scanned phantom (relative).

        Returns
        -------
        ndarray of float64, shape (n_angles, n_detector, nz)
            The expected counts per LOR and slice (the shape of ``counts``).
        """
        lam = np.asarray(activity, dtype=np.float64).reshape(-1, self.grid_shape[2])
        proj = (self.A @ lam).reshape(self.counts.shape)
        return self.attenuation * self.scale * proj + self.background


def pet_scan(activity: Volume, mu: Volume | None = None, counts=1e6, background_fraction=0.0, angles=96,
             seed=0, noise=True) -> PETScan:
    """Simulate the coincidence counts of a 2D PET scan of every z slice.

    Parameters
    ----------
    activity : Volume
        Tracer activity (>= 0, relative units).
    mu : Volume, optional
        Attenuation at 511 keV in 1/(world unit) on the same grid (None: no attenuation). A CT mu map
        can be used after scaling to 511 keV (:func:`mu_511_from_ct`; water: about 0.096/cm).
    counts : float
        Expected true (unscattered) coincidences of the whole scan; sets ``scale``.
    background_fraction : float
        Randoms + scatter as a fraction of the trues, spread uniformly over the LORs.
    angles : int or sequence, as for :func:`volkit.acquire.ct.radon`
    seed : int
        Seed of the Poisson counts.
    noise : bool
        False: the counts are the expected values (for consistency tests).

    Returns
    -------
    PETScan
        The counts, the attenuation factors, the background and ``scale`` (so that the expected trues sum to
        ``counts``), the system matrix and the scanned grid.
    """
    if not isinstance(activity, Volume) or activity.channels != 1:
        raise VolkitError("pet_scan needs the activity as a scalar volkit.Volume")
    if np.any(activity.data < 0) or not np.all(np.isfinite(activity.data)):
        raise VolkitError("activity must be finite and >= 0 everywhere (it is a tracer concentration)")
    counts = check_positive(counts, "counts", "the expected number of true coincidences, e.g. 1e6")
    if not (0.0 <= float(background_fraction) < 10.0):
        raise VolkitError(f"background_fraction must be in [0, 10), got {background_fraction!r}")
    A, geo = system_matrix(activity, angles)
    nz = activity.shape[2]
    shape = (geo["angles"].size, geo["n_detector"], nz)
    proj = (A @ activity.data.reshape(-1, nz)).reshape(shape)
    if mu is not None:
        if not isinstance(mu, Volume) or mu.shape != activity.shape:
            raise VolkitError(f"mu must be a Volume on the activity's grid {activity.shape}, got "
                              f"{getattr(mu, 'shape', type(mu).__name__)}")
        if np.any(mu.data < 0):
            raise VolkitError("mu must be >= 0 (attenuation coefficients)")
        att = np.exp(-(A @ mu.data.reshape(-1, nz)).reshape(shape))
    else:
        att = np.ones(shape)
    trues = att * proj
    total = float(trues.sum())
    if total <= 0:
        raise VolkitError("the activity projects to no counts (all zero, or outside the scanner's field of view)")
    scale = counts / total
    background = float(background_fraction) * counts / trues.size
    ybar = scale * trues + background
    y = np.random.default_rng(check_seed(seed)).poisson(ybar).astype(np.float64) if noise else ybar
    return PETScan(y, att, background, scale, A, geo, activity.shape, activity.spacing.copy(), activity.origin.copy())


def mu_511_from_ct(mu_ct: Volume, mu_water_ct=MU_WATER, mu_water_511=0.096) -> Volume:
    """A CT attenuation map scaled to 511 keV (single-factor scaling, water-equivalent tissue; bone is
    underestimated a little, which clinical bilinear schemes correct).

    Parameters
    ----------
    mu_ct : Volume
        Attenuation at the CT energy in 1/cm (negative values, from noise, are clipped to 0).
    mu_water_ct : float
        Attenuation of water at the CT energy in 1/cm (default :data:`volkit.acquire.ct.MU_WATER`, 0.19).
    mu_water_511 : float
        Attenuation of water at 511 keV in 1/cm (default 0.096).

    Returns
    -------
    Volume
        ``max(mu_ct, 0) * mu_water_511 / mu_water_ct`` in 1/cm on the same grid.
    """
    return Volume(np.maximum(mu_ct.data, 0.0) * (mu_water_511 / mu_water_ct), mu_ct.spacing, mu_ct.origin, name="mu 511 keV")



def log_likelihood(scan: PETScan, activity: np.ndarray) -> float:
    """Poisson log-likelihood ``sum y log ybar - ybar`` (the constant ``-log y!`` left out).

    Parameters
    ----------
    scan : PETScan
        The measured counts and the model (:meth:`PETScan.expected`).
    activity : array_like, shape ``scan.grid_shape``
        The activity estimate to evaluate.

    Returns
    -------
    float
        The log-likelihood up to a constant; MLEM raises it every iteration.
    """
    ybar = scan.expected(activity)
    y = scan.counts
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = np.where(y > 0, y * np.log(ybar), 0.0) - ybar
    return float(terms.sum())


def mlem_update(estimate, A, counts, factors, background=0.0, sensitivity=None):
    """One MLEM iteration for the model ``ybar = factors * (A @ estimate) + background`` (the stage :func:`mlem` repeats).

    Parameters
    ----------
    estimate : (n_pixels,) or (n_pixels, n_slices) activity, >= 0
    A : (n_lors, n_pixels) system matrix (numpy or scipy.sparse; anything with ``@`` and ``.T``)
    counts : (n_lors,) or (n_lors, n_slices) measured counts y
    factors : like counts: the per-LOR factors (attenuation times the counts scale)
    background : expected randoms + scatter per LOR (scalar or like counts)
    sensitivity : ``A.T @ factors``, if already computed

    Returns
    -------
    ``estimate / s * A.T @ (factors * y / ybar)`` with ``s = A.T @ factors``; 0 where ``s = 0`` (pixels no
    LOR sees), and LORs with ``ybar = 0`` contribute nothing (no division by zero, never NaN).
    """
    sens = A.T @ factors if sensitivity is None else sensitivity
    ybar = factors * (A @ estimate) + background
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(ybar > 0, counts / ybar, 0.0)
    seen = sens > 0
    return np.where(seen, estimate * (A.T @ (factors * ratio)) / np.where(seen, sens, 1.0), 0.0)


def mlem(scan: PETScan, iterations=20, start=None, callback=None, update=None) -> Volume:
    """Reconstruct the activity by MLEM, every z slice at once (see the module notes).

    Parameters
    ----------
    scan : PETScan
    iterations : int
    start : array of the grid's shape, optional
        Initial estimate (> 0 where activity may be; default: uniform, with the measured total counts).
    callback : callable, optional
        ``callback(k, estimate)`` after iteration ``k`` (1-based), e.g. to record the likelihood.
    update : callable, optional
        The iteration, :func:`mlem_update` by default (a student's drops in here).

    Returns
    -------
    Volume : the estimate in the activity's units (the ``scale`` of the scan divided out).

    Examples
    --------
    >>> from volkit.acquire import pet
    >>> act = pet.activity_phantom((24, 24, 2), bounds=((-10, -10, -0.5), (10, 10, 0.5)))
    >>> scan = pet.pet_scan(act, counts=1e5, angles=24, seed=0)
    >>> rec = pet.mlem(scan, 10)
    >>> rec.shape, bool(rec.data.min() >= 0)
    ((24, 24, 2), True)
    """
    iterations = int(iterations)
    if iterations < 0:
        raise VolkitError(f"iterations must be >= 0, got {iterations}")
    nz = scan.grid_shape[2]
    A = scan.A
    update = mlem_update if update is None else update
    a = (scan.attenuation * scan.scale).reshape(-1, nz)
    y = scan.counts.reshape(-1, nz)
    sens = A.T @ a  # s = A^T a, per slice, computed once
    seen = sens > 0
    if start is None:
        lam = np.where(seen, 1.0, 0.0)
        lam *= (y.sum(axis=0) - scan.background * y.shape[0]).clip(min=1e-12) / np.maximum((sens * lam).sum(axis=0), 1e-300)
    else:
        lam = np.asarray(start, dtype=np.float64).reshape(-1, nz).copy()
        if lam.shape[0] != A.shape[1] or np.any(lam < 0):
            raise VolkitError(f"start must be a non-negative array of the grid's shape {scan.grid_shape}")
        lam = np.where(seen, lam, 0.0)
    for k in range(1, iterations + 1):
        lam = np.asarray(update(lam, A, y, a, scan.background, sens), dtype=np.float64).reshape(lam.shape)
        if callback is not None:
            callback(k, lam.reshape(scan.grid_shape))
    return Volume(lam.reshape(scan.grid_shape), scan.grid_spacing, scan.grid_origin, name=f"MLEM {iterations} iterations")


def pet_mlem(shape=(48, 48, 16), bounds=HEAD_BOUNDS, counts=1e6, iterations=20, attenuation=True, angles=96,
             seed=0) -> Volume:
    """The whole chain in one call (a scene generator): the head's activity scanned with the CT-derived
    attenuation, Poisson counts, and an MLEM reconstruction with ``iterations`` iterations.

    Parameters
    ----------
    shape, bounds :
        Grid of the phantom and of the reconstruction (cm), as in :func:`activity_phantom`.
    counts : float
        Expected true coincidences of the whole scan (default 1e6); fewer give noisier images.
    iterations : int
        MLEM iterations (default 20).
    attenuation : bool
        Attenuate with the head's CT map scaled to 511 keV (default True) or not at all.
    angles : int or sequence of float
        Projection angles, as in :func:`pet_scan` (default 96).
    seed : int
        Seed of the Poisson counts.

    Returns
    -------
    Volume
        The reconstructed activity (relative units), named ``pet_mlem``.
    """
    act = activity_phantom(shape, bounds)
    mu = None
    if attenuation:
        mu = mu_511_from_ct(shepp_logan(shape, bounds))
    rec = mlem(pet_scan(act, mu, counts=counts, angles=angles, seed=seed), iterations)
    rec = rec.replace(name="pet_mlem")
    return rec


__all__.append("pet_mlem")
