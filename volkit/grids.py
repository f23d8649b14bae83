"""Volume representations beyond the rectilinear grid, and resampling to a :class:`volkit.Volume` (slides 16-17).

* :class:`CurvilinearGrid` -- a structured (i, j, k) grid whose nodes have arbitrary positions
  (a warped box: the topology of a grid, the geometry of a mesh).
* :class:`TetMesh` -- an unstructured tetrahedral mesh with values at its vertices; resampled with
  barycentric interpolation (:func:`barycentric`), linear inside each tetrahedron.
* :class:`PointCloud` -- scattered samples without topology; resampled from the neighbours of every
  grid node, found on the fly with a k-d tree (Gaussian kernel, inverse-distance or nearest).

Each has ``.resample(shape, bounds)`` returning a Cartesian ``Volume``, and
:func:`to_pyvista` / :func:`from_pyvista` convert all four (with ``Volume``
as ``ImageData``) to and from pyvista datasets, so the VTK ecosystem works on
volkit data. pyvista is imported only by those two functions.

References
----------
H. Freudenthal, "Simplizialzerlegungen von beschränkter Flachheit", Annals of Math. 43, 1942
(the six-tetrahedron split of a cube used for curvilinear cells).
D. Shepard, "A two-dimensional interpolation function for irregularly-spaced data", ACM 1968 (inverse distance).
"""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np

from ._errors import VolkitError, check_points
from ._volume import Volume
from .acquire.procedural import grid

__all__ = ["barycentric", "TetMesh", "CurvilinearGrid", "PointCloud", "resample_tetrahedra", "resample_points",
           "warped_grid", "tetrahedralize", "to_pyvista", "from_pyvista", "ResampleReport"]


@dataclasses.dataclass
class ResampleReport:
    """Grid nodes that found data (``covered``) of ``total``, and degenerate cells skipped."""

    covered: int
    total: int
    degenerate_cells: int = 0


def _triple(a, b, c):
    """Scalar triple product a . (b x c) over the last axis: 6x the signed volume of a tetrahedron."""
    return np.einsum("...i,...i->...", a, np.cross(b, c))


def barycentric(vertices, points) -> np.ndarray:
    """Barycentric coordinates of ``points`` in tetrahedra.

    Parameters
    ----------
    vertices : array_like, shape (..., 4, 3)
        The corners ``v0, v1, v2, v3`` of each tetrahedron.
    points : array_like, shape (..., 3)
        One point per tetrahedron (broadcasting over the leading axes).

    Returns
    -------
    ndarray, shape (..., 4)
        Weights ``l0..l3`` with ``sum l_i = 1`` and ``sum l_i v_i = p``. The point is inside
        (or on the boundary) when all are >= 0. From Cramer's rule: ``l1`` is the signed volume
        of ``(v0, p, v2, v3)`` over that of ``(v0, v1, v2, v3)``, and so on. A degenerate (flat)
        tetrahedron gives non-finite weights.

    Examples
    --------
    >>> import numpy as np
    >>> tet = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    >>> barycentric(tet, [0.25, 0.25, 0.25]).tolist()
    [0.25, 0.25, 0.25, 0.25]
    """
    v = np.asarray(vertices, dtype=np.float64)
    p = np.asarray(points, dtype=np.float64)
    if v.shape[-2:] != (4, 3):
        raise VolkitError(f"vertices must have shape (..., 4, 3), got {v.shape}")
    e1, e2, e3 = v[..., 1, :] - v[..., 0, :], v[..., 2, :] - v[..., 0, :], v[..., 3, :] - v[..., 0, :]
    d = p - v[..., 0, :]
    with np.errstate(divide="ignore", invalid="ignore"):
        vol = _triple(e1, e2, e3)
        l1 = _triple(d, e2, e3) / vol
        l2 = _triple(e1, d, e3) / vol
        l3 = _triple(e1, e2, d) / vol
    return np.stack([1.0 - l1 - l2 - l3, l1, l2, l3], axis=-1)


def _target_grid(shape, bounds, default_bounds):
    if bounds is None:
        bounds = default_bounds
    pts, spacing, origin = grid(shape, bounds)
    return pts, spacing, origin


@dataclasses.dataclass
class TetMesh:
    """An unstructured tetrahedral mesh: ``points (n, 3)``, ``cells (m, 4)`` vertex indices, ``values (n,)``."""

    points: np.ndarray
    cells: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        self.points = check_points(self.points, "TetMesh points").reshape(-1, 3)
        self.cells = np.asarray(self.cells, dtype=np.int64)
        self.values = np.asarray(self.values, dtype=np.float64)
        if self.cells.ndim != 2 or self.cells.shape[1] != 4:
            raise VolkitError(f"TetMesh cells must have shape (m, 4), got {self.cells.shape}")
        if self.cells.size and (self.cells.min() < 0 or self.cells.max() >= len(self.points)):
            raise VolkitError(f"TetMesh cells index vertices 0..{len(self.points) - 1}, got {self.cells.min()}..{self.cells.max()}")
        if self.values.shape[:1] != (len(self.points),):
            raise VolkitError(f"TetMesh values need one entry per point ({len(self.points)}), got shape {self.values.shape}")

    @property
    def bounds(self):
        return self.points.min(axis=0), self.points.max(axis=0)

    def resample(self, shape=(32, 32, 32), bounds=None, outside=0.0, barycentric=barycentric, return_report=False):
        """Barycentric resampling to a Volume (see :func:`resample_tetrahedra`).

        Parameters
        ----------
        shape, bounds, outside, barycentric, return_report :
            As in :func:`resample_tetrahedra` (default a 32^3 grid over the mesh's bounding box).

        Returns
        -------
        Volume or (Volume, ResampleReport)
            As :func:`resample_tetrahedra`.
        """
        return resample_tetrahedra(self, shape, bounds, outside, barycentric, return_report)


def resample_tetrahedra(mesh: TetMesh, shape=(32, 32, 32), bounds=None, outside=0.0, barycentric=barycentric,
                        return_report=False, batch=1_000_000):
    """Sample a tetrahedral mesh at the nodes of a Cartesian grid.

    For every tetrahedron, the grid nodes inside its bounding box are tested with
    ``barycentric(vertices, point)``; a node with all weights >= 0 gets
    ``sum_i l_i * value(v_i)``, which is exact for fields linear in x, y, z. A
    node on a face shared by two cells takes either (they agree there). Nodes
    outside every cell get ``outside``.

    Parameters
    ----------
    mesh : TetMesh
    shape : 3 ints
        Nodes of the output grid.
    bounds : ((x0, y0, z0), (x1, y1, z1)), optional
        Corners of the output grid (default the mesh's bounding box).
    outside : float
        Value of nodes no cell covers.
    barycentric : callable
        ``barycentric(vertices (..., 4, 3), points (..., 3)) -> (..., 4)``; pass your own to test it.
    return_report : bool
        Also return a :class:`ResampleReport` (covered nodes, degenerate cells).
    batch : int
        Most (cell, candidate node) pairs tested at once (default 1e6): bounds the memory, not the result.

    Returns
    -------
    Volume or (Volume, ResampleReport)
        The resampled values (spacing and origin from ``bounds``), and with ``return_report`` the nodes
        covered by a cell and the number of degenerate (flat) cells skipped.
    """
    pts, spacing, origin = _target_grid(shape, bounds, mesh.bounds)
    n = np.asarray(pts.shape[:3])
    verts = mesh.points[mesh.cells]  # (m, 4, 3)
    vol6 = _triple(verts[:, 1] - verts[:, 0], verts[:, 2] - verts[:, 0], verts[:, 3] - verts[:, 0])
    scale = np.ptp(mesh.points, axis=0).max() if len(mesh.points) else 1.0
    good = np.abs(vol6) > 1e-12 * scale**3
    cells = np.nonzero(good)[0]
    eps = 1e-9
    lo = np.clip(np.ceil((verts[cells].min(axis=1) - origin) / spacing - eps), 0, n - 1).astype(np.int64)
    hi = np.clip(np.floor((verts[cells].max(axis=1) - origin) / spacing + eps), -1, n - 1).astype(np.int64)
    ext = np.maximum(hi - lo + 1, 0)
    inside_grid = np.all((verts[cells].max(axis=1) >= origin - eps) & (verts[cells].min(axis=1) <= origin + (n - 1) * spacing + eps), axis=1)
    ext[~inside_grid] = 0
    counts = ext.prod(axis=1)
    out = np.full(int(np.prod(n)), np.nan)
    start = 0
    csum = np.cumsum(counts)
    while start < len(cells):
        stop = int(np.searchsorted(csum, (csum[start - 1] if start else 0) + batch, side="right"))
        stop = max(stop, start + 1)
        c_cnt = counts[start:stop]
        tid = np.repeat(np.arange(start, stop), c_cnt)  # one entry per (cell, candidate node) pair
        if tid.size:
            offs = np.arange(tid.size) - np.repeat(np.cumsum(c_cnt) - c_cnt, c_cnt)
            e = ext[tid]
            dk = offs % e[:, 2]
            dj = (offs // e[:, 2]) % e[:, 1]
            di = offs // (e[:, 2] * e[:, 1])
            idx = lo[tid] + np.stack([di, dj, dk], axis=1)
            p = origin + idx * spacing
            lam = np.asarray(barycentric(verts[cells[tid]], p))
            hit = np.all(lam >= -1e-10, axis=1) & np.all(np.isfinite(lam), axis=1)
            flat = (idx[:, 0] * n[1] + idx[:, 1]) * n[2] + idx[:, 2]
            vals = np.einsum("ij,ij->i", lam[hit], mesh.values[mesh.cells[cells[tid[hit]]]])
            out[flat[hit]] = vals
        start = stop
    covered = int(np.count_nonzero(~np.isnan(out)))
    out = np.where(np.isnan(out), float(outside), out).reshape(tuple(n))
    vol = Volume(out, spacing=spacing, origin=origin, name="tetmesh")
    rep = ResampleReport(covered, out.size, int(np.count_nonzero(~good)))
    return (vol, rep) if return_report else vol


# Freudenthal / Kuhn split of the unit cube into 6 tetrahedra along the diagonal (0,0,0)-(1,1,1):
# one per ordering of the axes; the split is the same in every cell, so neighbouring cells conform.
_KUHN = []
for _perm in itertools.permutations(range(3)):
    _c = np.zeros(3, dtype=int)
    _tet = [tuple(_c)]
    for _a in _perm:
        _c[_a] = 1
        _tet.append(tuple(_c))
    if np.linalg.det(np.diff(np.array(_tet), axis=0)) < 0:  # odd permutation: swap two corners so that
        _tet[2], _tet[3] = _tet[3], _tet[2]  # every tetrahedron is positively oriented, as VTK expects
    _KUHN.append(_tet)
_KUHN = np.array(_KUHN)  # (6, 4, 3) corner offsets


@dataclasses.dataclass
class CurvilinearGrid:
    """A structured grid with node positions ``points (ni, nj, nk, 3)`` and ``values (ni, nj, nk)``."""

    points: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        self.points = np.asarray(self.points, dtype=np.float64)
        self.values = np.asarray(self.values, dtype=np.float64)
        if self.points.ndim != 4 or self.points.shape[-1] != 3 or min(self.points.shape[:3]) < 2:
            raise VolkitError(f"CurvilinearGrid points must have shape (ni, nj, nk, 3) with ni, nj, nk >= 2, got {self.points.shape}")
        if self.values.shape[:3] != self.points.shape[:3]:
            raise VolkitError(f"CurvilinearGrid values shape {self.values.shape} differs from the node layout {self.points.shape[:3]}")

    @property
    def bounds(self):
        p = self.points.reshape(-1, 3)
        return p.min(axis=0), p.max(axis=0)

    def to_tetrahedra(self) -> TetMesh:
        """Split every hexahedral cell into 6 tetrahedra (Freudenthal); the same nodes and values.

        Returns
        -------
        TetMesh
            ``6 (ni - 1)(nj - 1)(nk - 1)`` tetrahedra on the grid's nodes; neighbouring cells share faces
            (the split is the same in every cell).
        """
        ni, nj, nk = self.points.shape[:3]
        i, j, k = np.meshgrid(np.arange(ni - 1), np.arange(nj - 1), np.arange(nk - 1), indexing="ij")
        base = np.stack([i.ravel(), j.ravel(), k.ravel()], axis=1)  # (cells, 3)
        corner = base[:, None, None, :] + _KUHN[None]  # (cells, 6, 4, 3)
        flat = (corner[..., 0] * nj + corner[..., 1]) * nk + corner[..., 2]
        return TetMesh(self.points.reshape(-1, 3), flat.reshape(-1, 4), self.values.reshape(-1))

    def resample(self, shape=(32, 32, 32), bounds=None, outside=0.0, return_report=False):
        """Resample via the tetrahedral split: piecewise linear, exact for linear fields.

        VTK interpolates a hexahedral cell trilinearly in its parametric
        coordinates instead; both reproduce linear fields, and differ by
        O(h^2) on curved ones.

        Parameters
        ----------
        shape : 3 ints
            Nodes of the output grid (default 32^3).
        bounds : ((x0, y0, z0), (x1, y1, z1)), optional
            Corners of the output grid (default the grid's bounding box).
        outside : float
            Value of nodes no cell covers (default 0).
        return_report : bool
            Also return a :class:`ResampleReport`.

        Returns
        -------
        Volume or (Volume, ResampleReport)
            As :func:`resample_tetrahedra`.
        """
        return self.to_tetrahedra().resample(shape, bounds, outside, return_report=return_report)


@dataclasses.dataclass
class PointCloud:
    """Scattered samples without topology: ``points (n, 3)`` and ``values (n,)``."""

    points: np.ndarray
    values: np.ndarray

    def __post_init__(self):
        self.points = check_points(self.points, "PointCloud points").reshape(-1, 3)
        self.values = np.asarray(self.values, dtype=np.float64)
        if self.values.shape[:1] != (len(self.points),):
            raise VolkitError(f"PointCloud values need one entry per point ({len(self.points)}), got {self.values.shape}")

    @property
    def bounds(self):
        return self.points.min(axis=0), self.points.max(axis=0)

    def resample(self, shape=(32, 32, 32), bounds=None, method="gaussian", radius=None, sharpness=2.0, k=8,
                 power=2.0, outside=0.0, return_report=False):
        """Neighbourhood resampling to a Volume (see :func:`resample_points`).

        Parameters
        ----------
        shape, bounds, method, radius, sharpness, k, power, outside, return_report :
            As in :func:`resample_points` (default a 32^3 grid, Gaussian kernel).

        Returns
        -------
        Volume or (Volume, ResampleReport)
            As :func:`resample_points`.
        """
        return resample_points(self, shape, bounds, method, radius, sharpness, k, power, outside, return_report)


def resample_points(cloud: PointCloud, shape=(32, 32, 32), bounds=None, method="gaussian", radius=None,
                    sharpness=2.0, k=8, power=2.0, outside=0.0, return_report=False):
    """Resample a point cloud at grid nodes from each node's neighbours (k-d tree queries).

    Methods
    -------
    ``gaussian``
        Every sample within ``radius`` of the node, weighted ``exp(-(sharpness r / radius)^2)``
        and normalised (VTK's ``vtkGaussianKernel`` with a radius footprint).
    ``idw``
        The ``k`` nearest samples weighted ``1 / r^power`` (Shepard), optionally limited to
        ``radius``; a sample exactly on the node takes over.
    ``nearest``
        The nearest sample (within ``radius`` if given).

    Nodes with no sample in reach get ``outside``; the report counts the others.
    ``radius`` defaults to twice the mean spacing of the samples,
    ``2 (volume of the bounding box / n)^(1/3)``.

    Parameters
    ----------
    cloud : PointCloud
        The samples.
    shape : 3 ints
        Nodes of the output grid (default 32^3).
    bounds : ((x0, y0, z0), (x1, y1, z1)), optional
        Corners of the output grid (default the cloud's bounding box).
    method : {"gaussian", "idw", "nearest"}
        The interpolation (see Methods; default ``"gaussian"``).
    radius : float, optional
        Reach in world units (default above); for ``idw`` and ``nearest`` 0 or less means unlimited.
    sharpness : float
        Gaussian kernel sharpness (default 2: the weight at ``radius`` is ``exp(-4)``).
    k : int
        Neighbours of ``idw`` (default 8).
    power : float
        Distance exponent of ``idw`` (default 2).
    outside : float
        Value of nodes with no sample in reach (default 0).
    return_report : bool
        Also return a :class:`ResampleReport` (nodes that found a sample).

    Returns
    -------
    Volume or (Volume, ResampleReport)
        The resampled values (spacing and origin from ``bounds``), and with ``return_report`` the report.
    """
    from scipy.spatial import cKDTree

    pts, spacing, origin = _target_grid(shape, bounds, cloud.bounds)
    q = pts.reshape(-1, 3)
    tree = cKDTree(cloud.points)
    if radius is None:
        ext = np.ptp(cloud.points, axis=0)
        radius = 2.0 * float(np.prod(np.maximum(ext, 1e-12)) / len(cloud.points)) ** (1 / 3)
    radius = float(radius)
    out = np.full(len(q), float(outside))
    if method == "gaussian":
        lists = tree.query_ball_point(q, radius, return_sorted=False)
        lens = np.fromiter((len(x) for x in lists), dtype=np.int64, count=len(lists))
        nb = np.concatenate([np.asarray(x, dtype=np.int64) for x in lists]) if lens.sum() else np.zeros(0, np.int64)
        owner = np.repeat(np.arange(len(q)), lens)
        r2 = np.sum((cloud.points[nb] - q[owner]) ** 2, axis=1)
        w = np.exp(-(sharpness**2) * r2 / radius**2)
        num = np.bincount(owner, w * cloud.values[nb], minlength=len(q))
        den = np.bincount(owner, w, minlength=len(q))
        ok = den > 0
        out[ok] = num[ok] / den[ok]
    elif method in ("idw", "nearest"):
        kk = 1 if method == "nearest" else int(k)
        d, i = tree.query(q, k=kk, distance_upper_bound=radius if radius > 0 else np.inf)
        d, i = d.reshape(len(q), kk), i.reshape(len(q), kk)
        valid = np.isfinite(d)
        ok = valid.any(axis=1)
        if method == "nearest":
            out[ok] = cloud.values[i[ok, 0]]
        else:
            with np.errstate(divide="ignore"):
                w = np.where(valid, 1.0 / np.maximum(d, 1e-300) ** power, 0.0)
            exact = valid & (d <= 1e-12)
            w = np.where(exact.any(axis=1, keepdims=True), exact.astype(float), w)
            vals = cloud.values[np.where(valid, i, 0)]
            out[ok] = (np.sum(w * vals, axis=1)[ok]) / np.sum(w, axis=1)[ok]
    else:
        raise VolkitError(f"unknown point-cloud resampling method {method!r}; choose 'gaussian', 'idw' or 'nearest'")
    vol = Volume(out.reshape(pts.shape[:3]), spacing=spacing, origin=origin, name=f"points({method})")
    rep = ResampleReport(int(ok.sum()), len(q))
    return (vol, rep) if return_report else vol


# ------------------------------------------------------------------ example data


def warped_grid(field, shape=(12, 12, 12), bounds=((-1, -1, -1), (1, 1, 1)), amplitude=0.1) -> CurvilinearGrid:
    """A curvilinear grid: a box whose nodes are displaced by smooth sine waves, sampling ``field(points)``.

    The displacement ``amplitude * (sin(pi x) sin(pi y), sin(pi y) sin(pi z), sin(pi z) sin(pi x))``
    (coordinates and displacement in units of the half-extent) has no normal component on the box
    faces, so the warped grid fills the same box. Keep ``amplitude`` below 1/pi so no cell folds over.

    Parameters
    ----------
    field : callable
        ``field(points (..., 3)) -> values (...)``, evaluated at the warped nodes.
    shape : 3 ints
        Nodes ``(ni, nj, nk)`` (default 12^3).
    bounds : ((x0, y0, z0), (x1, y1, z1))
        The box (default ``[-1, 1]^3``).
    amplitude : float
        Displacement in units of the half-extent (default 0.1).

    Returns
    -------
    CurvilinearGrid
        The warped nodes and ``field`` at them.
    """
    pts, _, _ = grid(shape, bounds)
    lo, hi = (np.asarray(b, float) for b in bounds)
    c, h = 0.5 * (lo + hi), 0.5 * (hi - lo)
    u = (pts - c) / h  # [-1, 1]
    s = np.sin(np.pi * u)
    disp = np.stack([s[..., 0] * s[..., 1], s[..., 1] * s[..., 2], s[..., 2] * s[..., 0]], axis=-1)
    warped = pts + float(amplitude) * h * disp
    return CurvilinearGrid(warped, field(warped))


def tetrahedralize(points, values) -> TetMesh:
    """Delaunay tetrahedralisation of scattered points (scipy.spatial.Delaunay) into a TetMesh.

    Parameters
    ----------
    points : array_like, shape (n, 3)
        At least 4 points, not all in one plane.
    values : array_like, shape (n,)
        The value at each point.

    Returns
    -------
    TetMesh
        The points, the Delaunay tetrahedra (filling their convex hull) and the values.
    """
    from scipy.spatial import Delaunay

    points = check_points(points).reshape(-1, 3)
    if len(points) < 4:
        raise VolkitError("tetrahedralize needs at least 4 points")
    return TetMesh(points, Delaunay(points).simplices, values)


# ------------------------------------------------------------------ pyvista


def _pyvista():
    try:
        import pyvista as pv
    except ImportError:
        raise VolkitError("converting to and from pyvista needs pyvista; install it with pip install 'volkit[vtk]'") from None
    return pv


def to_pyvista(obj, name="values"):
    """A pyvista dataset holding the same data: Volume -> ImageData, CurvilinearGrid -> StructuredGrid,
    TetMesh -> UnstructuredGrid (tetrahedra), PointCloud -> PolyData (vertices). Values go to ``point_data[name]``.

    Parameters
    ----------
    obj : Volume, CurvilinearGrid, TetMesh or PointCloud
        The data to convert (a multi-channel Volume gives one vector per point).
    name : str
        Name of the point-data array, made the active scalars (default ``"values"``).

    Returns
    -------
    pyvista.DataSet
        ImageData, StructuredGrid, UnstructuredGrid or PolyData (points in Fortran order, as VTK stores them).
    """
    pv = _pyvista()
    if isinstance(obj, Volume):
        ds = pv.ImageData(dimensions=obj.shape, spacing=tuple(obj.spacing), origin=tuple(obj.origin))
        n = int(np.prod(obj.shape))
        ds.point_data[name] = obj.data.reshape(n, -1, order="F").squeeze() if obj.channels > 1 else obj.data.ravel(order="F")
    elif isinstance(obj, CurvilinearGrid):
        p = obj.points
        ds = pv.StructuredGrid(p[..., 0], p[..., 1], p[..., 2])
        ds.point_data[name] = obj.values.ravel(order="F")
    elif isinstance(obj, TetMesh):
        v = obj.points[obj.cells]
        neg = _triple(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], v[:, 3] - v[:, 0]) < 0
        cells = obj.cells.copy()
        cells[neg] = cells[neg][:, [0, 1, 3, 2]]  # VTK wants positively oriented tetrahedra
        ds = pv.UnstructuredGrid({pv.CellType.TETRA: cells}, obj.points)
        ds.point_data[name] = obj.values
    elif isinstance(obj, PointCloud):
        ds = pv.PolyData(obj.points)
        ds.point_data[name] = obj.values
    else:
        raise VolkitError(f"to_pyvista converts Volume, CurvilinearGrid, TetMesh or PointCloud, not {type(obj).__name__}")
    ds.point_data.active_scalars_name = name
    return ds


def _array(ds, array):
    name = array or ds.point_data.active_scalars_name or (ds.point_data.keys()[0] if len(ds.point_data) else None)
    if name is None or name not in ds.point_data:
        raise VolkitError(f"the {type(ds).__name__} has no point-data array {name!r}; point arrays: {list(ds.point_data.keys())}"
                          " (cell data: convert with ds.cell_data_to_point_data() first)")
    return np.asarray(ds.point_data[name], dtype=np.float64)


def from_pyvista(ds, array=None):
    """The volkit representation of a pyvista dataset (inverse of :func:`to_pyvista`).

    ``ImageData`` (axis-aligned) -> Volume; ``StructuredGrid`` -> CurvilinearGrid;
    ``UnstructuredGrid`` of tetrahedra -> TetMesh; ``PolyData`` -> PointCloud.
    ``array`` names the point-data array (default the active scalars).

    Parameters
    ----------
    ds : pyvista.DataSet
        ImageData (axis-aligned), StructuredGrid, UnstructuredGrid of tetrahedra only, or PolyData.
    array : str, optional
        The point-data array to read (default the active scalars, else the first point array).

    Returns
    -------
    Volume, CurvilinearGrid, TetMesh or PointCloud
        The same nodes and values as a volkit object.
    """
    pv = _pyvista()
    vals = _array(ds, array)
    if isinstance(ds, pv.ImageData):
        if not np.allclose(np.asarray(ds.direction_matrix), np.eye(3)):
            raise VolkitError("this ImageData has a rotated direction matrix; volkit volumes are axis-aligned "
                              "(resample it with ds.sample onto an axis-aligned ImageData first)")
        dims = tuple(int(d) for d in ds.dimensions)
        data = vals.reshape(dims + vals.shape[1:], order="F")
        return Volume(data, spacing=ds.spacing, origin=ds.origin, name=array or "pyvista")
    if isinstance(ds, pv.StructuredGrid):
        dims = tuple(int(d) for d in ds.dimensions)
        pts = np.asarray(ds.points).reshape(dims + (3,), order="F")
        return CurvilinearGrid(pts, vals.reshape(dims, order="F"))
    if isinstance(ds, pv.UnstructuredGrid):
        types = np.unique(np.asarray(ds.celltypes))
        if types.size != 1 or types[0] != pv.CellType.TETRA:
            names = [pv.CellType(int(t)).name for t in types]
            raise VolkitError(f"this UnstructuredGrid has cell types {names}; TetMesh needs tetrahedra only "
                              "(split other cells with ds.triangulate() first)")
        cells = np.asarray(ds.cells_dict[pv.CellType.TETRA])
        return TetMesh(np.asarray(ds.points), cells, vals)
    if isinstance(ds, pv.PolyData):
        return PointCloud(np.asarray(ds.points), vals)
    raise VolkitError(f"from_pyvista reads ImageData, StructuredGrid, UnstructuredGrid or PolyData, not {type(ds).__name__}")
