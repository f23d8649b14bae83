"""Loaders: volume files to :class:`volkit.Volume`, with correct spacing and orientation.

``load(path)`` reads NIfTI (``.nii``, ``.nii.gz``, ``.hdr``/``.img`` pairs), a DICOM series (a folder of
slices, or one enhanced multi-frame file whose frames are placed by their
per-frame functional groups), NRRD (``.nrrd``, ``.nhdr``), VTK image data (``.vti``, legacy
``.vtk``), raw binary (``.raw``, ``.bin``, ``.img`` with explicit ``shape``,
``dtype`` and ``spacing``) and numpy (``.npy``, ``.npz``), using each field's
own library (nibabel, pydicom, pynrrd, pyvista: the ``volkit[io]`` and
``volkit[vtk]`` extras, imported only when a file of their kind is read).

Orientation
-----------
A ``Volume``'s ``data[i, j, k]`` sits at ``origin + direction @ ((i, j, k) *
spacing)`` in world coordinates. Files store an index-to-world affine instead
(possibly with flipped or permuted axes). The loader reorders and flips the
array axes so that axis 0 runs along +x, axis 1 along +y and axis 2 along +z
of the file's world space, which is kept as it is: RAS (right, anterior,
superior) for NIfTI, LPS for DICOM, the ``space`` field for NRRD, plain
x, y, z for the others. :class:`LoadInfo` (``return_info=True``) records the
space, the original affine and what was flipped. An oblique affine (rotated
away from the axes) keeps the rotation left after that as the volume's
``direction`` (``oblique="snap"`` drops it, with a warning giving the shift
in world units).

Bad input gets a :class:`volkit.VolkitError` naming the file and the fix:
unknown format, missing, truncated or corrupt file, a 4D file without
``frame=``, an inconsistent DICOM series, non-finite values (``nonfinite=``),
a volume too large for memory, complex samples (use np.abs), RT Dose files. A 4D file is read one frame at a
time (frame=k reads only that frame). Missing spacing falls back to 1, per axis, with a
warning. Loading never writes anything next to the input.
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from pathlib import Path

import numpy as np

from ._budget import available_memory
from ._errors import VolkitError
from ._io_util import atomic_path
from ._volume import Volume

__all__ = ["load", "save", "LoadInfo", "FORMATS", "available_memory"]

FORMATS = {
    ".nii": "nifti",
    ".nii.gz": "nifti",
    ".nrrd": "nrrd",
    ".nhdr": "nrrd",
    ".vti": "vti",
    ".vtk": "vtk",
    ".raw": "raw",
    ".bin": "raw",
    ".img": "raw",
    ".npy": "npy",
    ".npz": "npz",
    ".dcm": "dicom",
}
_EXTRA = {"nifti": ("nibabel", "io"), "dicom": ("pydicom", "io"), "nrrd": ("nrrd", "io"), "vti": ("pyvista", "vtk"),
          "vtk": ("pyvista", "vtk")}


@dataclasses.dataclass
class LoadInfo:
    """How a file was read: format, world space, the file's index-to-world affine, axis changes, notes."""

    path: str
    format: str
    space: str = "xyz"
    affine: np.ndarray | None = None
    flipped: tuple = ()
    permutation: tuple = (0, 1, 2)
    frames: int = 1
    nonfinite: int = 0
    direction: np.ndarray | None = None  # the volume's rotation, for an oblique grid
    notes: list = dataclasses.field(default_factory=list)


def _require(module, fmt, path):
    import importlib

    try:
        return importlib.import_module(module)
    except ImportError:
        extra = _EXTRA[fmt][1]
        raise VolkitError(
            f"{path}: reading {fmt} files needs the Python package {module!r}; install it with "
            f"pip install 'volkit[{extra}]'") from None


def _check_memory(path, shape, itemsize, max_bytes):
    n = int(np.prod([int(s) for s in shape], dtype=np.float64))
    need = n * (8 + int(itemsize))  # the file's samples plus the float64 copy a Volume holds
    limit = max_bytes if max_bytes is not None else int(0.8 * available_memory())
    if need > limit:
        raise VolkitError(
            f"{path}: a volume of shape {tuple(int(s) for s in shape)} needs about {need / 2**30:.2f} GiB "
            f"({n} samples as float64 plus the file's {itemsize}-byte samples), more than the "
            f"{limit / 2**30:.2f} GiB allowed; crop or downsample it first (e.g. read a sub-block with the format's "
            "own library) or pass max_bytes=... if you know it fits")


def _format_of(path: Path, fmt):
    if fmt is not None:
        if fmt not in set(FORMATS.values()):
            raise VolkitError(f"unknown format {fmt!r} for {path}; valid formats: {', '.join(sorted(set(FORMATS.values())))}")
        return fmt
    if path.is_dir():
        return "dicom"
    name = path.name.lower()
    if name.endswith(".hdr") or (name.endswith(".img") and path.with_suffix(".hdr").exists()):
        return "nifti"  # an Analyze / NIfTI header-image pair
    for ext in sorted(FORMATS, key=len, reverse=True):
        if name.endswith(ext):
            return FORMATS[ext]
    raise VolkitError(
        f"{path}: unknown volume format {path.suffix or '(no extension)'!r}; volkit.load reads "
        f"{', '.join(sorted(FORMATS))} files and DICOM folders; pass format=... if the extension is unusual")


def _canonical(data, affine, path, info, spacing_known=True):
    """Flip and permute array axes so they run along +x, +y, +z; returns (data, spacing, origin)."""
    affine = np.asarray(affine, dtype=np.float64)
    info.affine = affine.copy()
    m = affine[:3, :3].copy()
    t = affine[:3, 3].copy()
    with np.errstate(over="ignore", invalid="ignore"):
        spacing = np.linalg.norm(m, axis=0)
    bad = ~np.all(np.isfinite(m), axis=0) | ~(spacing > 0)  # per array axis: no usable step vector
    if bad.any():
        if spacing_known:
            axes = ", ".join("xyz"[a] for a in np.flatnonzero(bad))
            warnings.warn(f"{path}: the file has no valid voxel spacing on array axis {axes} ({spacing.tolist()}); "
                          "using 1 there (the other axes keep theirs). Pass spacing=(sx, sy, sz) to load() to set it.",
                          stacklevel=3)
            info.notes.append(f"missing spacing on axis {axes}: 1 assumed")
        m, spacing = m.copy(), spacing.copy()
        good = np.flatnonzero(~bad)
        used = set(np.argmax(np.abs(m[:, good]), axis=0).tolist()) if good.size else set()
        free = [w for w in range(3) if w not in used]  # world axes no valid array axis runs along
        for a, w in zip(np.flatnonzero(bad), free):
            m[:, a] = np.eye(3)[w]
            spacing[a] = 1.0
    dirs = m / spacing
    perm = np.argmax(np.abs(dirs), axis=0)  # the world axis each array axis runs along
    if sorted(perm.tolist()) != [0, 1, 2]:
        raise VolkitError(f"{path}: the orientation matrix {dirs.round(3).tolist()} maps two array axes onto one world axis; "
                          "the file's affine is degenerate")
    cosines = np.abs(dirs[perm, np.arange(3)])
    oblique = bool(np.any(cosines < 1 - 1e-6))
    flipped = []
    for a in range(3):
        if dirs[perm[a], a] < 0:
            t = t + m[:, a] * (data.shape[a] - 1)
            data = np.flip(data, axis=a)
            flipped.append(a)
    order = np.argsort(perm)  # array axis that runs along world x, y, z
    data = np.transpose(data, tuple(order) + tuple(range(3, data.ndim)))
    info.flipped, info.permutation = tuple(flipped), tuple(int(o) for o in order)
    if oblique:
        _oblique_direction(dirs, perm, order, spacing[order], data.shape[:3], path, info)
    return data, spacing[order], t  # t: world position of the (new) first node


def _oblique_direction(dirs, perm, order, spacing, shape, path, info):
    """The rotation left after flipping and permuting onto the nearest axes: kept (info.direction) or snapped."""
    signs = np.where(dirs[perm, np.arange(3)] < 0, -1.0, 1.0)
    r = (dirs * signs)[:, order]  # columns: world directions of the new array axes, each near +x, +y, +z
    u, _, vt = np.linalg.svd(r)
    rotation = u @ vt  # the nearest rotation (float32 affines are orthonormal to ~1e-7)
    angle = float(np.degrees(np.arccos(np.clip((np.trace(rotation) - 1.0) / 2.0, -1.0, 1.0))))
    if getattr(info, "_oblique", "keep") == "keep" and np.abs(r - rotation).max() < 1e-4 and np.linalg.det(rotation) > 0:
        info.direction = rotation
        info.notes.append(f"oblique by {angle:.2f} degrees: kept as the volume's direction")
        return
    n = (np.asarray(shape) - 1) * spacing
    corners = np.array([[a, b, c] for a in (0, n[0]) for b in (0, n[1]) for c in (0, n[2])])
    shift = float(np.linalg.norm(corners @ r.T - corners, axis=1).max())
    why = "as asked (oblique='snap')" if getattr(info, "_oblique", "keep") == "snap" else "(its axes are sheared, not a rotation)"
    warnings.warn(f"{path}: the grid is oblique ({angle:.2f} degrees off the world axes) and is snapped to the nearest "
                  f"axes {why}: samples move by up to {shift:.4g} world units", stacklevel=4)
    info.notes.append(f"oblique by {angle:.2f} degrees, snapped to axes (shift up to {shift:.4g})")


def _whole(value) -> bool:
    """True for a whole number >= 0 (an int, or a float without a fraction); False for bools, text, NaN."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer, float, np.floating)):
        return False
    return bool(np.isfinite(value)) and value == int(value) and value >= 0


def _frame_index(frame, n, path, shape):
    """The frame ``frame`` of ``n`` as an int (None for a single-frame file), or a clear refusal."""
    if frame is None:
        if n == 1:
            return 0
        raise VolkitError(f"{path}: this is a 4D file with {n} frames (shape {tuple(shape)}); pass frame=k with "
                          f"0 <= k < {n} to load one, or frame='channels' to keep them all as channels")
    if not _whole(frame):
        raise VolkitError(f"{path}: frame must be a whole number 0 <= k < {n} or 'channels', got {frame!r}")
    k = int(frame)
    if not 0 <= k < n:
        raise VolkitError(f"{path}: frame={frame} is out of range; the file has frames 0 to {n - 1}")
    return k


def _pick_frame(data, frame, path, info, axis=3):
    if data.ndim == 3:
        return data
    if data.ndim != 4:
        raise VolkitError(f"{path}: expected a 3D volume, got {data.ndim} axes {data.shape}")
    n = data.shape[axis]
    info.frames = n
    if frame == "channels":
        return np.moveaxis(data, axis, 3)
    return np.take(data, _frame_index(frame, n, path, data.shape), axis=axis)


# ----------------------------------------------------------------- readers


def _refuse_complex(path, dtype):
    if np.dtype(dtype).kind == "c":
        raise VolkitError(f"{path}: the samples are complex ({np.dtype(dtype)}); a volume holds real values: load the "
                          "array with its own library and pass np.abs(data) (the magnitude, e.g. of an MRI image) "
                          "or data.real to volkit.Volume")


def _read_nifti(path, opts, info):
    nib = _require("nibabel", "nifti", path)
    import logging

    log = logging.getLogger("nibabel.global")  # nibabel logs header fixes ("setting 0 dims to 1") as extra lines
    level = log.level
    log.setLevel(logging.ERROR)
    try:
        img = nib.load(str(path))
    except OSError as exc:
        raise VolkitError(f"{path}: cannot read the file ({exc.strerror or exc}); check that it exists and is readable") from None
    except Exception as exc:  # nibabel raises many types for corrupt headers
        msg = " ".join(str(exc).split())  # nibabel's messages span lines
        raise VolkitError(f"{path}: not a readable NIfTI file ({type(exc).__name__}: {msg}); is it truncated or another format?") from None
    finally:
        log.setLevel(level)
    info.space = "RAS"
    _refuse_complex(path, img.get_data_dtype())
    shape = tuple(img.shape)
    if len(shape) < 3:
        shape = shape + (1,) * (3 - len(shape))
    if len(shape) > 4 and int(np.prod(shape[4:])) > 1:
        raise VolkitError(f"{path}: a {len(shape)}D NIfTI file {shape}; volkit loads 3D volumes and 4D series (frame=k)")
    frames = shape[3] if len(shape) > 3 else 1
    itemsize = img.get_data_dtype().itemsize
    if str(path).lower().endswith(".nii"):  # a single uncompressed file: its size is known up front, all frames
        need = int(hdr_offset(img)) + int(np.prod(shape, dtype=np.float64)) * itemsize
        size = path.stat().st_size
        if size < need:
            raise VolkitError(f"{path}: the file has {size} bytes but its header describes {need}; it is truncated")
    frame = opts["frame"]
    one = frames > 1 and frame != "channels"
    if one:
        k = _frame_index(frame, frames, path, shape)
    _check_memory(path, shape[:3] if one or frames == 1 else shape[:4], itemsize, opts["max_bytes"])
    try:
        # only the requested frame is read (nibabel's array proxy reads that slab of the file)
        data = np.asarray(img.dataobj[..., k] if one else img.dataobj, dtype=np.float64)
    except Exception as exc:
        raise VolkitError(f"{path}: the NIfTI data could not be read ({type(exc).__name__}: {exc}); the file is probably truncated") from None
    data = data.reshape(tuple(shape[:3]) + (() if one or frames == 1 else (frames,)))
    info.frames = frames
    if frames > 1 and not one:
        data = _pick_frame(data, frame, path, info)
    hdr = img.header
    try:  # nibabel silently turns zero voxel sizes into 1 on load; read the header as stored
        from nibabel.openers import ImageOpener

        header_file = getattr(img.file_map.get("header"), "filename", None) or str(path)  # .hdr of a pair
        with ImageOpener(str(header_file)) as fh:
            stored = type(hdr).from_fileobj(fh, check=False)
    except Exception:
        stored = hdr
    zooms = np.asarray(stored["pixdim"][1:4], dtype=np.float64)
    known = zooms.size == 3 and np.all(zooms > 0)
    if int(stored["sform_code"]) > 0:  # the sform's columns carry the spacing: pixdim does not enter it
        affine = np.asarray(stored.get_sform(), dtype=np.float64)
    elif int(stored["qform_code"]) > 0:  # rotation and offset from the quaternion, spacing from pixdim (per axis)
        affine = np.asarray(hdr.get_qform(), dtype=np.float64)  # nibabel's: |pixdim|, a zero as 1
        if np.any(zooms == 0):
            axes = ", ".join("xyz"[a] for a in np.flatnonzero(zooms == 0))
            warnings.warn(f"{path}: the file has no valid voxel spacing on array axis {axes} (pixdim {zooms.tolist()}); "
                          "using 1 there (the other axes keep theirs). Pass spacing=(sx, sy, sz) to load() to set it.",
                          stacklevel=3)
            info.notes.append(f"missing spacing on axis {axes}: 1 assumed")
    else:
        info.notes.append("no qform/sform: orientation from pixdim only")
        affine = np.asarray(img.affine, dtype=np.float64) if known else np.diag(np.append(np.abs(zooms), 1.0))
        if not known:
            affine[:3, :3] = np.diag(np.where(zooms != 0, np.abs(zooms), 0.0))
    return _canonical(data, affine, path, info)


def hdr_offset(img):
    """Byte offset of a NIfTI image's data (``vox_offset``; 352 for single files when unset).

    Parameters
    ----------
    img : nibabel.Nifti1Image
        An image read by nibabel (its header's ``vox_offset``).

    Returns
    -------
    float
        Bytes before the voxel data in a single ``.nii`` file, at least 352 (the header and its extension flag).
    """
    off = float(img.header.get("vox_offset", 0) or 0)
    return max(off, 352.0)


def _read_nrrd(path, opts, info):
    nrrd = _require("nrrd", "nrrd", path)
    try:
        header = nrrd.read_header(str(path))
    except Exception as exc:
        raise VolkitError(f"{path}: not a readable NRRD header ({type(exc).__name__}: {exc})") from None
    sizes = [int(s) for s in header.get("sizes", [])]
    if not sizes:
        raise VolkitError(f"{path}: the NRRD header has no 'sizes' field")
    _check_memory(path, sizes, 8, opts["max_bytes"])  # 8: an upper bound of the file's sample size
    try:
        data, header = nrrd.read(str(path), index_order="F")
    except Exception as exc:
        raise VolkitError(f"{path}: the NRRD data could not be read ({type(exc).__name__}: {exc}); the file is probably truncated or corrupt") from None
    data = np.asarray(data, dtype=np.float64)
    space = str(header.get("space", "")).lower()
    info.space = {"left-posterior-superior": "LPS", "right-anterior-superior": "RAS", "lps": "LPS", "ras": "RAS"}.get(space, space or "xyz")
    dirs = header.get("space directions")
    spatial = list(range(data.ndim))
    if dirs is not None:
        dirs = np.asarray(dirs, dtype=np.float64)
        spatial = [a for a in range(data.ndim) if np.all(np.isfinite(dirs[a]))]
        if len(spatial) != 3:
            raise VolkitError(f"{path}: NRRD with {len(spatial)} spatial axes; volkit loads 3D volumes")
        m = dirs[spatial].T
    elif "spacings" in header:
        sp = np.asarray(header["spacings"], dtype=np.float64)
        spatial = [a for a in range(data.ndim) if np.isfinite(sp[a])][:3]
        m = np.diag(sp[spatial])
    else:
        spatial = list(range(min(3, data.ndim)))
        m = np.full((3, 3), np.nan)
    other = [a for a in range(data.ndim) if a not in spatial]
    if len(other) > 1:
        raise VolkitError(f"{path}: NRRD with {data.ndim} axes {data.shape}; volkit loads 3D volumes and 4D series")
    data = np.transpose(data, spatial + other)
    data = _pick_frame(data, opts["frame"], path, info)
    origin = np.asarray(header.get("space origin", np.zeros(3)), dtype=np.float64)
    if not np.all(np.isfinite(origin)):
        origin = np.zeros(3)
    affine = np.eye(4)
    affine[:3, :3], affine[:3, 3] = m, origin
    return _canonical(data, affine, path, info)


def _read_vtk(path, opts, info):
    pv = _require("pyvista", "vti", path)
    import contextlib

    quiet = pv.vtk_verbosity("off") if hasattr(pv, "vtk_verbosity") else contextlib.nullcontext()  # pyvista >= 0.44
    try:
        with quiet:
            ds = pv.read(str(path))
    except Exception as exc:
        raise VolkitError(f"{path}: not a readable VTK file ({type(exc).__name__}: {exc})") from None
    if not isinstance(ds, pv.ImageData):
        raise VolkitError(f"{path}: holds a {type(ds).__name__}, not image data; read it with pyvista.read and convert "
                          "it with volkit.grids.from_pyvista, then resample it to a Volume")
    if ds.n_points == 0 or (len(ds.point_data) == 0 and len(ds.cell_data) == 0):
        raise VolkitError(f"{path}: the VTK file has no points or no data arrays; it is truncated, corrupt or empty")
    name = opts.get("array")
    if name is None:
        name = ds.point_data.active_scalars_name or (ds.point_data.keys()[0] if len(ds.point_data) else None)
    if name is None or name not in ds.point_data:
        raise VolkitError(f"{path}: no point-data array {name!r}; point arrays: {list(ds.point_data.keys())}, "
                          f"cell arrays: {list(ds.cell_data.keys())} (pass array=NAME; cell data: convert with "
                          "ds.cell_data_to_point_data() first)")
    dims = tuple(int(d) for d in ds.dimensions)
    _check_memory(path, dims, 8, opts["max_bytes"])
    arr = np.asarray(ds.point_data[name], dtype=np.float64)
    data = arr.reshape(dims + arr.shape[1:], order="F") if arr.ndim == 1 else arr.reshape(dims + (arr.shape[1],), order="F")
    if arr.ndim > 1:
        data = _pick_frame(data, opts["frame"] if opts["frame"] is not None else "channels", path, info)
    affine = np.eye(4)
    direction = np.asarray(getattr(ds, "direction_matrix", np.eye(3)))  # VTK >= 9.1 stores one
    affine[:3, :3] = direction @ np.diag(ds.spacing)
    affine[:3, 3] = ds.origin
    return _canonical(data, affine, path, info)


def _read_raw(path, opts, info):
    shape, dtype = opts.get("shape"), opts.get("dtype")
    if shape is None or dtype is None:
        raise VolkitError(f"{path}: a raw file has no header; pass shape=(nx, ny, nz), dtype (e.g. 'uint8', '<u2', "
                          "'>f4') and spacing=(sx, sy, sz) to load()")
    shape = tuple(int(s) for s in shape)
    try:
        dtype = np.dtype(dtype)
    except TypeError:
        raise VolkitError(f"{path}: dtype {dtype!r} is not a numpy dtype (e.g. 'uint8', '<i2', '>f4')") from None
    _refuse_complex(path, dtype)
    offset = int(opts.get("offset") or 0)
    need = offset + int(np.prod(shape)) * dtype.itemsize
    size = path.stat().st_size
    if size < need:
        raise VolkitError(f"{path}: the file has {size} bytes but shape {shape} of {dtype} after an offset of {offset} "
                          f"needs {need}; the file is truncated or shape/dtype are wrong")
    if size > need:
        raise VolkitError(f"{path}: the file has {size - need} bytes more than shape {shape} of {dtype} needs; "
                          f"if it has a header pass offset={size - need + offset}, otherwise check shape and dtype")
    _check_memory(path, shape, dtype.itemsize, opts["max_bytes"])
    order = opts.get("order") or "F"
    if order not in ("C", "F"):
        raise VolkitError(f"order must be 'F' (x varies fastest, usual for .raw volumes) or 'C' (z fastest), got {order!r}")
    data = np.fromfile(path, dtype=dtype, offset=offset).reshape(shape, order=order).astype(np.float64)
    data = _pick_frame(data, opts["frame"], path, info)
    return data, None, np.zeros(3)


def _read_npy(path, opts, info):
    try:
        arr = np.load(path, mmap_mode="r", allow_pickle=False)
    except Exception as exc:
        raise VolkitError(f"{path}: not a readable .npy file ({type(exc).__name__}: {exc}); is it truncated?") from None
    _refuse_complex(path, arr.dtype)
    _check_memory(path, arr.shape, arr.dtype.itemsize, opts["max_bytes"])
    data = _pick_frame(np.array(arr, dtype=np.float64), opts["frame"], path, info)
    return data, None, np.zeros(3)


def _read_npz(path, opts, info):
    import zipfile

    try:
        with np.load(path, allow_pickle=False) as z:
            keys = list(z.keys())
            key = opts.get("key")
            if key is None:
                key = "data" if "data" in keys else (keys[0] if len(keys) == 1 else None)
            if key is None or key not in keys:
                raise VolkitError(f"{path}: pick the array with key=...; the archive holds {keys}")
            arr = z[key]
            spacing = np.asarray(z["spacing"], dtype=np.float64) if "spacing" in keys and key == "data" else None
            origin = np.asarray(z["origin"], dtype=np.float64) if "origin" in keys and key == "data" else np.zeros(3)
            if "direction" in keys and key == "data":
                direction = np.asarray(z["direction"], dtype=np.float64)
                info.direction = None if np.array_equal(direction, np.eye(3)) else direction
    except VolkitError:
        raise
    except (zipfile.BadZipFile, ValueError, OSError, EOFError) as exc:
        raise VolkitError(f"{path}: not a readable .npz archive ({type(exc).__name__}: {exc}); is it truncated?") from None
    _refuse_complex(path, arr.dtype)
    _check_memory(path, arr.shape, arr.dtype.itemsize, opts["max_bytes"])
    data = _pick_frame(np.asarray(arr, dtype=np.float64), opts["frame"], path, info)
    return data, spacing, origin


def _read_dicom(path, opts, info):
    pydicom = _require("pydicom", "dicom", path)
    from pydicom.errors import InvalidDicomError

    folder = path if path.is_dir() else path.parent
    candidates = [path] if path.is_file() else sorted(
        p for p in folder.iterdir() if p.is_file() and not p.name.startswith(".") and p.name.upper() != "DICOMDIR")
    headers = []
    skipped = []
    for f in candidates:
        try:
            ds = pydicom.dcmread(str(f), stop_before_pixels=True)
        except InvalidDicomError as exc:
            with open(f, "rb") as fh:
                magic = fh.read(132)[128:132]
            if magic == b"DICM":  # it claims to be DICOM: corrupt, not foreign
                raise VolkitError(f"{f}: a corrupt or truncated DICOM file ({exc}); remove it from {folder} or replace it") from None
            skipped.append(f.name)
            continue
        except Exception as exc:
            raise VolkitError(f"{f}: a corrupt DICOM file ({type(exc).__name__}: {exc}); remove it from {folder} or replace it") from None
        if "Rows" in ds:
            headers.append((f, ds))
        elif len(ds) == 0:  # file meta but no data set: cut off after the header
            raise VolkitError(f"{f}: a truncated DICOM file (it ends after the file meta header); remove it from {folder} or replace it")
        else:
            skipped.append(f.name)  # a DICOM object that is not an image (report, DICOMDIR, ...)
    if path.is_file() and headers and int(getattr(headers[0][1], "NumberOfFrames", 1) or 1) == 1:
        return _read_dicom(folder, opts, info)  # one slice of a classic series: read the whole folder
    if skipped:
        info.notes.append(f"skipped {len(skipped)} non-DICOM file(s)")
    if not headers:
        raise VolkitError(f"{folder}: no DICOM image files found" + (f" ({len(skipped)} other files)" if skipped else ""))
    series = {str(getattr(ds, "SeriesInstanceUID", "")) for _, ds in headers}
    want = opts.get("series")
    if want is not None:
        headers = [(f, ds) for f, ds in headers if str(getattr(ds, "SeriesInstanceUID", "")) == str(want)]
        if not headers:
            raise VolkitError(f"{folder}: no slices of series {want!r}; series present: {sorted(series)}")
    elif len(series) > 1:
        raise VolkitError(f"{folder}: the folder mixes {len(series)} DICOM series {sorted(series)}; pass series=UID to pick one")
    multi = [(f, ds) for f, ds in headers if int(getattr(ds, "NumberOfFrames", 1) or 1) > 1]
    if multi:
        if len(headers) > 1:
            raise VolkitError(f"{folder}: {multi[0][0].name} is a multi-frame (enhanced) DICOM file, but the folder holds "
                              f"{len(headers)} image files; load that file by its path")
        return _read_multiframe(pydicom, *multi[0], folder, opts, info)
    if len(headers) < 2:
        raise VolkitError(f"{folder}: only one DICOM slice; a volume needs at least 2 slices along z")

    def pixels(f):
        def read():
            try:
                ds = pydicom.dcmread(str(f))
                px = ds.pixel_array.astype(np.float64)
            except Exception as exc:
                raise VolkitError(f"{f}: the DICOM pixel data could not be read ({type(exc).__name__}: {exc}); "
                                  "the file is truncated or uses a compression pydicom cannot decode") from None
            return px * float(getattr(ds, "RescaleSlope", 1.0)) + float(getattr(ds, "RescaleIntercept", 0.0))
        return read

    slices = [dict(name=f.name, iop=_dicom_tag(ds, "ImageOrientationPatient", f), pos=_dicom_tag(ds, "ImagePositionPatient", f),
                   ps=_dicom_tag(ds, "PixelSpacing", f) if "PixelSpacing" in ds else None, shape=(int(ds.Rows), int(ds.Columns)),
                   read=pixels(f)) for f, ds in headers]
    return _assemble_slices(slices, folder, opts, info, "slices")


def _dicom_tag(ds, name, where):
    if name not in ds:
        raise VolkitError(f"{where}: missing DICOM attribute {name}; cannot place the slice in space")
    return np.asarray([float(v) for v in ds[name].value], dtype=np.float64)


_RT_DOSE = "1.2.840.10008.5.1.4.1.1.481.2"  # RT Dose Storage SOP class


def _read_multiframe(pydicom, f, header, folder, opts, info):
    """An enhanced (multi-frame) DICOM image: the frames' geometry from the functional group sequences."""
    n = int(header.NumberOfFrames)
    if str(getattr(header, "Modality", "")).upper() == "RTDOSE" or str(getattr(header, "SOPClassUID", "")) == _RT_DOSE:
        raise VolkitError(f"{f}: an RT Dose file (a multi-frame dose grid); RT Dose is not supported by volkit.load: "
                          "read it with pydicom (pixel_array * DoseGridScaling, GridFrameOffsetVector for the slice "
                          "positions) and build a volkit.Volume")
    shared = header.SharedFunctionalGroupsSequence[0] if "SharedFunctionalGroupsSequence" in header else None
    per = list(header.PerFrameFunctionalGroupsSequence) if "PerFrameFunctionalGroupsSequence" in header else []
    if len(per) != n:
        raise VolkitError(f"{f}: {n} frames but {len(per)} per-frame functional groups; the file is not a valid "
                          "enhanced DICOM image")

    def group(k, seq, attr, required=True):
        """attr of functional group seq for frame k: the per-frame item, else the shared one (PS3.3 C.7.6.16)."""
        for item in (per[k], shared):
            if item is not None and seq in item and attr in item[seq][0]:
                return np.asarray([float(v) for v in np.atleast_1d(item[seq][0][attr].value)], dtype=np.float64)
        if required:
            raise VolkitError(f"{f}: frame {k + 1} has no {seq} > {attr}; cannot place it in space")
        return None

    state = {}

    def frame(k):
        def read():
            if "px" not in state:
                try:
                    state["px"] = pydicom.dcmread(str(f)).pixel_array.astype(np.float64).reshape(n, int(header.Rows), int(header.Columns))
                except Exception as exc:
                    raise VolkitError(f"{f}: the DICOM pixel data could not be read ({type(exc).__name__}: {exc}); "
                                      "the file is truncated or uses a compression pydicom cannot decode") from None
            slope = group(k, "PixelValueTransformationSequence", "RescaleSlope", False)
            intercept = group(k, "PixelValueTransformationSequence", "RescaleIntercept", False)
            slope = float(slope[0]) if slope is not None else float(getattr(header, "RescaleSlope", 1.0))
            intercept = float(intercept[0]) if intercept is not None else float(getattr(header, "RescaleIntercept", 0.0))
            return state["px"][k] * slope + intercept
        return read

    frames = [dict(name=f"{f.name} frame {k + 1}", iop=group(k, "PlaneOrientationSequence", "ImageOrientationPatient"),
                   pos=group(k, "PlanePositionSequence", "ImagePositionPatient"),
                   ps=group(k, "PixelMeasuresSequence", "PixelSpacing", False), shape=(int(header.Rows), int(header.Columns)),
                   read=frame(k)) for k in range(n)]
    info.notes.append(f"enhanced multi-frame DICOM: {n} frames")
    return _assemble_slices(frames, folder, opts, info, "frames")


def _assemble_slices(slices, folder, opts, info, what):
    """Sort slices (dicts: name, iop, pos, ps, shape, read) along their normal, check them, stack the volume."""
    info.space = "LPS"
    if len(slices) < 2:
        raise VolkitError(f"{folder}: only one DICOM {what[:-1]}; a volume needs at least 2 along z")
    s0 = slices[0]
    iop0, (rows, cols) = s0["iop"], s0["shape"]
    if s0["ps"] is not None:
        ps0 = s0["ps"]
    else:
        warnings.warn(f"{folder}: DICOM {what} have no PixelSpacing; using 1 mm. Pass spacing=(sx, sy, sz) to load() to set it.",
                      stacklevel=4)
        info.notes.append("missing PixelSpacing: 1 mm assumed")
        ps0 = np.ones(2)
    for sl in slices[1:]:
        if np.abs(sl["iop"] - iop0).max() > 1e-4:
            raise VolkitError(f"{folder}: inconsistent slice orientation: {s0['name']} has {iop0.round(4).tolist()}, "
                              f"{sl['name']} has {sl['iop'].round(4).tolist()}; the folder must hold one series with one orientation")
        if sl["shape"] != (rows, cols):
            raise VolkitError(f"{folder}: {what} differ in size: {s0['name']} is {rows}x{cols}, {sl['name']} is "
                              f"{sl['shape'][0]}x{sl['shape'][1]}")
        ps = sl["ps"] if sl["ps"] is not None else ps0
        if np.abs(ps - ps0).max() > 1e-4 * ps0.max():
            raise VolkitError(f"{folder}: inconsistent pixel spacing: {s0['name']} has {ps0.tolist()}, {sl['name']} has {ps.tolist()}")
    _check_memory(folder, (cols, rows, len(slices)), 2, opts["max_bytes"])
    row_dir, col_dir = iop0[:3], iop0[3:]  # direction of increasing column index, of increasing row index
    normal = np.cross(row_dir, col_dir)
    pos = np.array([sl["pos"] for sl in slices])
    d = pos @ normal
    order = np.argsort(d, kind="stable")
    d, pos = d[order], pos[order]
    slices = [slices[i] for i in order]
    gaps = np.diff(d)
    if np.any(gaps < 1e-6 * max(1.0, abs(gaps).max())):
        i = int(np.argmin(gaps))
        raise VolkitError(f"{folder}: {what} {slices[i]['name']} and {slices[i + 1]['name']} are at the same position "
                          f"{d[i]:.4g} mm; duplicate {what} or two series in one folder")
    if gaps.max() - gaps.min() > 1e-3 * gaps.mean() + 1e-4:
        raise VolkitError(f"{folder}: inconsistent slice spacing: gaps from {gaps.min():.4g} to {gaps.max():.4g} mm "
                          f"(largest after {slices[int(np.argmax(gaps))]['name']}); a slice is missing or the folder mixes "
                          "acquisitions; volkit needs uniformly spaced slices")
    data = np.stack([sl["read"]().T for sl in slices], axis=2)  # [row, col] -> [col, row]: axis 0 follows the columns
    affine = np.eye(4)
    affine[:3, 0] = row_dir * ps0[1]  # PixelSpacing = (between rows, between columns)
    affine[:3, 1] = col_dir * ps0[0]
    affine[:3, 2] = (pos[-1] - pos[0]) / (len(pos) - 1)
    affine[:3, 3] = pos[0]
    return _canonical(data, affine, folder, info)


_READERS = {"nifti": _read_nifti, "nrrd": _read_nrrd, "vti": _read_vtk, "vtk": _read_vtk, "raw": _read_raw,
            "npy": _read_npy, "npz": _read_npz, "dicom": _read_dicom}


def load(path, format=None, *, spacing=None, origin=None, frame=None, nonfinite="error", shape=None, dtype=None,
         order="F", offset=0, key=None, array=None, series=None, max_bytes=None, name=None, oblique="keep",
         return_info=False):
    """Read a volume file into a :class:`volkit.Volume`.

    Parameters
    ----------
    path : str or Path
        A file, or a folder holding one DICOM series.
    format : str, optional
        Override the format guessed from the extension: one of ``nifti``, ``dicom``, ``nrrd``,
        ``vti``, ``vtk``, ``raw``, ``npy``, ``npz``.
    spacing, origin : (3,) floats, optional
        Replace the file's spacing / origin (required for raw files, whose spacing is otherwise 1 with a warning).
    frame : int or "channels", optional
        For 4D files: the frame to load, or ``"channels"`` to keep all frames as channels.
    nonfinite : {"error", "zero", "nearest", "mean", "clip"}
        What to do with NaN or infinite samples: raise (default) or replace them with
        :func:`volkit.filters.clean_nonfinite` and warn with the count.
    shape, dtype, order, offset :
        Raw files only: array shape (nx, ny, nz), numpy dtype (byte order included, e.g. '>u2'),
        ``"F"`` if x varies fastest (default) or ``"C"``, and header bytes to skip.
    key : str, optional
        ``.npz`` only: the array to read (default ``data`` or the only array).
    array : str, optional
        VTK only: the point-data array to read (default the active scalars).
    series : str, optional
        DICOM only: the SeriesInstanceUID to read when a folder holds several.
    max_bytes : int, optional
        Refuse volumes needing more memory than this (default 80 % of the available memory).
    name : str, optional
        The volume's name (default the file name).
    oblique : {"keep", "snap"}
        A grid rotated away from the world axes keeps its rotation as the volume's ``direction`` (default;
        samples land exactly where the file's affine puts them), or is snapped onto the nearest axes with a
        warning stating how far samples move, in world units.
    return_info : bool
        Also return a :class:`LoadInfo`.

    Returns
    -------
    Volume, or (Volume, LoadInfo)
    """
    path = Path(path)
    if not path.exists():
        raise VolkitError(f"{path}: no such file or folder")
    try:  # unreadable is not corrupt: say so before a reader guesses "truncated"
        if path.is_dir():
            os.listdir(path)
        else:
            open(path, "rb").close()
    except PermissionError:
        raise VolkitError(f"{path}: permission denied (cannot read it); check the file's permissions") from None
    fmt = _format_of(path, format)
    if fmt == "dicom" and not path.is_dir():
        path = path.parent
    info = LoadInfo(path=str(path), format=fmt)
    if oblique not in ("keep", "snap"):
        raise VolkitError(f"oblique must be 'keep' (the volume's direction) or 'snap' (onto the axes), got {oblique!r}")
    info._oblique = oblique
    if frame is not None and not (isinstance(frame, str) and frame == "channels") and not _whole(frame):
        raise VolkitError(f"{path}: frame must be a whole number k >= 0 or 'channels', got {frame!r}")
    opts = dict(frame=frame, shape=shape, dtype=dtype, order=order, offset=offset, key=key, array=array,
                series=series, max_bytes=max_bytes)
    data, file_spacing, file_origin = _READERS[fmt](path, opts, info)
    if data.ndim < 3 or min(data.shape[:3]) < 2:
        raise VolkitError(f"{path}: shape {data.shape} is not a 3D volume with at least 2 samples per axis")
    bad = ~np.isfinite(data)
    if bad.any():
        count = int(bad.sum())
        info.nonfinite = count
        if nonfinite == "error":
            raise VolkitError(
                f"{path}: {count} of {data.size} samples are NaN or infinite; load(path, nonfinite='zero') (or 'nearest', "
                "'mean', 'clip') replaces them and reports how many, or clean the array with volkit.filters.clean_nonfinite")
        from .filters import clean_nonfinite

        data, rep = clean_nonfinite(data, method=nonfinite)
        warnings.warn(f"{path}: replaced {count} non-finite samples ({rep.details['nan']} NaN, {rep.details['+inf']} +inf, "
                      f"{rep.details['-inf']} -inf) by method {nonfinite!r}", stacklevel=2)
        info.notes.append(str(rep))
    if spacing is None:
        if file_spacing is None:
            warnings.warn(f"{path}: the {fmt} file stores no spacing; using 1 on every axis. Pass spacing=(sx, sy, sz) "
                          "to load() to set it.", stacklevel=2)
            info.notes.append("missing spacing: 1 assumed")
            file_spacing = np.ones(3)
        spacing = file_spacing
    vol = Volume(data, spacing=spacing, origin=file_origin if origin is None else origin,
                 name=name or path.name, direction=info.direction)
    return (vol, info) if return_info else vol


def save(volume: Volume, path, format=None) -> Path:
    """Write a volume atomically as ``.npz`` (data, spacing, origin, name, direction), NIfTI, NRRD or ``.vti``.

    NIfTI gets the affine ``direction @ diag(spacing)`` + ``origin`` (world = RAS); NRRD the
    matching ``space directions`` and ``space origin``; VTI the direction matrix.

    Parameters
    ----------
    volume : Volume
        The volume to write (NIfTI stores float32; ``.npy`` stores the data array only).
    path : str or Path
        The file to write (not a folder); its extension picks the format unless ``format`` is given.
    format : {"npz", "npy", "nifti", "nrrd", "vti"}, optional
        The format, overriding the extension.

    Returns
    -------
    Path
        The path written; nothing is left behind when writing fails (written to a temporary file, then renamed).
    """
    path = Path(path)
    if path.is_dir():
        raise VolkitError(f"save: {path} is a folder; pass a file name ending in .npz, .npy, .nii, .nii.gz, .nrrd or .vti")
    fmt = _format_of(path, format)
    if fmt not in ("npz", "npy", "nifti", "nrrd", "vti"):
        raise VolkitError(f"save writes .npz, .npy, .nii/.nii.gz, .nrrd or .vti files, not {fmt} ({path}); "
                          "choose one of those extensions")
    with atomic_path(path) as tmp:
        if fmt == "npz":
            with open(tmp, "wb") as fh:
                np.savez(fh, data=volume.data, spacing=volume.spacing, origin=volume.origin, name=np.array(volume.name),
                         direction=volume.direction)
        elif fmt == "npy":
            with open(tmp, "wb") as fh:
                np.save(fh, volume.data)
        elif fmt == "nifti":
            nib = _require("nibabel", "nifti", path)
            affine = np.eye(4)
            affine[:3, :3], affine[:3, 3] = volume.direction @ np.diag(volume.spacing), volume.origin
            img = nib.Nifti1Image(np.asarray(volume.data, dtype=np.float32), affine)
            img.set_qform(affine, code=1)
            img.set_sform(affine, code=1)
            raw = img.to_bytes()
            if path.name.lower().endswith(".gz"):
                import gzip

                raw = gzip.compress(raw, mtime=0)
            Path(tmp).write_bytes(raw)
        elif fmt == "nrrd":
            nrrd = _require("nrrd", "nrrd", path)
            header = {"space": "right-anterior-superior", "space directions": (volume.direction @ np.diag(volume.spacing)).T,
                      "space origin": volume.origin}
            nrrd.write(tmp, np.ascontiguousarray(volume.data), header, index_order="F")
        elif fmt == "vti":
            from .grids import to_pyvista

            ds = to_pyvista(volume)
            if volume.oblique:
                ds.direction_matrix = volume.direction
            ds.save(tmp)
        else:
            raise VolkitError(f"save writes npz, npy, nifti, nrrd or vti, not {fmt!r} ({path})")
    return path
