"""The volume data model: a rectilinear grid of node-centred samples."""

from __future__ import annotations

import numpy as np

from ._errors import VolkitError, check_finite

__all__ = ["Volume"]


def _as_direction(value) -> np.ndarray | None:
    """A 3x3 rotation (orthonormal columns, determinant +1), or None for the identity."""
    if value is None:
        return None
    try:
        m = np.array(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise VolkitError(f"direction must be a 3x3 matrix of numbers, got {type(value).__name__}") from None
    if m.shape != (3, 3) or not np.all(np.isfinite(m)):
        raise VolkitError(f"direction must be a finite 3x3 matrix (its columns: the world directions of array axes 0, 1, 2), "
                          f"got shape {m.shape}")
    if np.abs(m.T @ m - np.eye(3)).max() > 1e-6 or np.linalg.det(m) < 0:
        raise VolkitError("direction must be a rotation (orthonormal columns, determinant +1); flip or permute the array "
                          "axes for mirrored grids (volkit.io.load does)")
    if np.array_equal(m, np.eye(3)):
        return None
    m.setflags(write=False)
    return m


def _as_triple(value, name: str, *, positive: bool) -> np.ndarray:
    arr = np.asarray(value, dtype=np.float64)
    if arr.ndim == 0:
        arr = np.full(3, float(arr))
    if arr.shape != (3,):
        raise VolkitError(f"{name} must be a number or a sequence of 3 numbers (x, y, z), got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise VolkitError(f"{name} must be finite, got {arr.tolist()}")
    if positive and np.any(arr <= 0):
        raise VolkitError(f"{name} must be positive on every axis, got {arr.tolist()}; pass the distance between neighbouring samples")
    return arr


class Volume:
    """A scalar (or multi-channel) field sampled on a rectilinear grid.

    ``data[i, j, k]`` is the sample at the world point
    ``origin + direction @ ((i, j, k) * spacing)``: axis 0 is x, axis 1 is y,
    axis 2 is z (rotated by ``direction`` for an oblique grid, identity by default).
    Samples are *node-centred*: the world bounds of the volume run from
    ``origin`` to ``origin + (shape - 1) * spacing``. Each axis may have its
    own spacing (lecture slide 17: rectilinear grids "may have different
    spacings").

    Parameters
    ----------
    data : array_like, shape (nx, ny, nz) or (nx, ny, nz, C)
        Sample values. A trailing channel axis holds several quantities per
        node (pre-classified optical properties, for example). Every axis
        needs at least two samples, so each cell has two nodes.
    spacing : float or (3,) sequence, default 1
        Distance between neighbouring samples along x, y and z, in world units.
    origin : (3,) sequence, default (0, 0, 0)
        World position of sample ``data[0, 0, 0]``.
    name : str, optional
        A label used in figures and error messages.
    direction : (3, 3) rotation, optional
        World directions of the array axes (its columns), for oblique grids such as a tilted MRI head
        (VTK image data and ITK images store the same matrix). Default the identity: an axis-aligned grid.
        The CPU renderer intersects rays with the rotated box and reconstructs in index space; stages that
        need an axis-aligned grid (the GPU textures, bricks, splats) refuse an oblique volume by name.

    Notes
    -----
    A volume is immutable: the data array is copied to float64 in C order
    (``data[i, j, k]`` with ``k`` fastest, so the reconstruction filters index
    it as a flat table without copying it) and made read-only, as are
    ``spacing`` and ``origin``, and its attributes cannot be reassigned. The
    stages that pre-process a volume (pre-classification, gradients) cache
    their results per volume object, which is safe only because the grid and
    samples never change. :meth:`replace` makes a changed copy.

    Examples
    --------
    >>> import numpy as np
    >>> from volkit import Volume
    >>> v = Volume(np.zeros((4, 5, 6)), spacing=(1.0, 0.5, 2.0))
    >>> v.shape, v.upper.tolist()
    ((4, 5, 6), [3.0, 2.0, 10.0])
    """

    def __init__(self, data, spacing=(1.0, 1.0, 1.0), origin=(0.0, 0.0, 0.0), name: str = "volume", direction=None):
        try:
            raw = np.asarray(data)
            if np.iscomplexobj(raw):
                raise VolkitError(
                    f"Volume data is complex ({raw.dtype}); a volume holds real samples: pass np.abs(data) for the "
                    "magnitude (an MRI image, for example), or data.real / data.imag for one part"
                )
            # C order: the filters view the samples as a flat table, a reshape that would copy a Fortran array.
            arr = np.array(raw, dtype=np.float64, order="C")
        except (TypeError, ValueError) as exc:
            if isinstance(exc, VolkitError):
                raise
            raise VolkitError(f"Volume data must be a numeric array, got {type(data).__name__}: {exc}") from None
        if arr.ndim not in (3, 4):
            raise VolkitError(
                f"Volume data must have shape (nx, ny, nz) or (nx, ny, nz, channels), got {arr.ndim} axes {arr.shape}"
            )
        if min(arr.shape[:3]) < 2:
            raise VolkitError(
                f"Volume data needs at least 2 samples along every axis, got shape {arr.shape[:3]}; "
                "pad a flat axis (np.repeat(data, 2, axis=...)) to make a slab"
            )
        check_finite(arr, "Volume data")
        arr.setflags(write=False)
        spacing = _as_triple(spacing, "spacing", positive=True)
        origin = _as_triple(origin, "origin", positive=False)
        spacing.setflags(write=False)
        origin.setflags(write=False)
        rotation = _as_direction(direction)
        for key, value in (("data", arr), ("spacing", spacing), ("origin", origin), ("name", str(name)),
                           ("_rotation", rotation)):
            object.__setattr__(self, key, value)

    def __setattr__(self, key, value):
        raise AttributeError(
            f"Volume is immutable (its caches are keyed by the object): cannot set {key!r}; make a changed copy "
            f"with volume.replace({key}=...)"
        )

    def __delattr__(self, key):
        raise AttributeError(f"Volume is immutable: cannot delete {key!r}")

    def __reduce__(self):  # pickle and copy rebuild through __init__, so the copy is read-only too
        return (type(self), (self.data, self.spacing, self.origin, self.name, self._rotation))

    @property
    def direction(self) -> np.ndarray:
        """World directions of the array axes (columns of a rotation); the identity for an axis-aligned grid."""
        if self._rotation is None:
            eye = np.eye(3)
            eye.setflags(write=False)
            return eye
        return self._rotation

    @property
    def oblique(self) -> bool:
        """True when the grid is rotated away from the world axes (a direction other than the identity)."""
        return self._rotation is not None

    def replace(self, **changes) -> "Volume":
        """A copy with some of ``data``, ``spacing``, ``origin``, ``name``, ``direction`` changed (the volume itself never changes).

        Parameters
        ----------
        **changes
            New values of any of ``data``, ``spacing``, ``origin``, ``name``, ``direction``.

        Returns
        -------
        Volume
            A new volume, validated like one built directly.

        Examples
        --------
        >>> import numpy as np
        >>> from volkit import Volume
        >>> v = Volume(np.zeros((2, 2, 2)))
        >>> v.replace(spacing=2.0).upper.tolist()
        [2.0, 2.0, 2.0]
        """
        fields = {"data": self.data, "spacing": self.spacing, "origin": self.origin, "name": self.name,
                  "direction": self._rotation}
        unknown = set(changes) - set(fields)
        if unknown:
            raise VolkitError(f"Volume.replace: unknown field(s) {sorted(unknown)}; valid: {sorted(fields)}")
        fields.update(changes)
        return type(self)(**fields)

    @property
    def shape(self) -> tuple[int, int, int]:
        """Number of samples along x, y, z."""
        return tuple(int(n) for n in self.data.shape[:3])

    @property
    def channels(self) -> int:
        """Number of values per sample (1 for a scalar volume)."""
        return 1 if self.data.ndim == 3 else int(self.data.shape[3])

    def _corners(self) -> np.ndarray:
        n = (np.asarray(self.shape) - 1) * self.spacing
        local = np.array([[a, b, c] for a in (0, n[0]) for b in (0, n[1]) for c in (0, n[2])])
        return self.origin + local @ self.direction.T

    @property
    def upper(self) -> np.ndarray:
        """Upper corner of the world bounding box: ``origin + (shape - 1) * spacing`` for an axis-aligned grid."""
        if self._rotation is None:
            return self.origin + (np.asarray(self.shape) - 1) * self.spacing
        return self._corners().max(axis=0)

    @property
    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """``(lower, upper)`` corners of the world-space bounding box (of the rotated box, for an oblique grid)."""
        if self._rotation is None:
            return self.origin.copy(), self.upper
        corners = self._corners()
        return corners.min(axis=0), corners.max(axis=0)

    @property
    def center(self) -> np.ndarray:
        lower, upper = self.bounds
        return 0.5 * (lower + upper)

    @property
    def extent(self) -> np.ndarray:
        """Size of the bounding box along x, y, z."""
        lower, upper = self.bounds
        return upper - lower

    def world_to_index(self, points) -> np.ndarray:
        """Continuous grid coordinates ``direction.T (p - origin) / spacing`` of world points ``(..., 3)``."""
        points = np.asarray(points, dtype=np.float64)
        if self._rotation is None:
            return (points - self.origin) / self.spacing
        return ((points - self.origin) @ self._rotation) / self.spacing

    def index_to_world(self, index) -> np.ndarray:
        """World points ``origin + direction (index * spacing)`` of continuous grid coordinates ``(..., 3)``."""
        local = np.asarray(index, dtype=np.float64) * self.spacing
        return self.origin + (local if self._rotation is None else local @ self._rotation.T)

    def grid_points(self) -> np.ndarray:
        """World positions of all samples, shape ``(nx, ny, nz, 3)``."""
        axes = [np.arange(n) * self.spacing[a] for a, n in enumerate(self.shape)]
        local = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1)
        return self.origin + (local if self._rotation is None else local @ self._rotation.T)

    def with_data(self, data, name: str | None = None) -> "Volume":
        """A volume on the same grid with other sample values (same spacing and origin)."""
        data = np.asarray(data)
        if data.shape[:3] != self.shape:
            raise VolkitError(f"with_data: data shape {data.shape[:3]} differs from the grid {self.shape}")
        return Volume(data, self.spacing, self.origin, name or self.name, direction=self._rotation)

    @property
    def range(self) -> tuple[float, float]:
        return float(self.data.min()), float(self.data.max())

    def __repr__(self) -> str:
        ch = "" if self.channels == 1 else f", channels={self.channels}"
        if self._rotation is not None:
            ch += f", direction={np.round(self._rotation, 6).tolist()}"
        return (
            f"Volume(name={self.name!r}, shape={self.shape}{ch}, spacing={self.spacing.tolist()}, "
            f"origin={self.origin.tolist()}, range=({self.range[0]:.4g}, {self.range[1]:.4g}))"
        )
