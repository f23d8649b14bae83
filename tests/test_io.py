"""Loaders: every format round-trips a known asymmetric volume written by the format's own library.

The orientation check is the honest one: a sample must come back at the same
*world position* with the same value, so flips and permutations in a file's
affine are exercised, not just the identity.
"""

from __future__ import annotations

import gzip
import io
import os
import warnings

import numpy as np
import pytest

from volkit import Volume, VolkitError
from volkit import io as vio

SHAPE = (5, 6, 7)
SPACING = np.array([0.5, 0.75, 1.25])
ORIGIN = np.array([1.0, -2.0, 3.0])


@pytest.fixture
def ref():
    """An asymmetric volume: every sample distinct, every axis a different length and spacing."""
    data = np.arange(np.prod(SHAPE), dtype=np.float64).reshape(SHAPE) * 1.5 - 20.0
    return Volume(data, SPACING, ORIGIN, name="ref")


def assert_same_world(vol, data, affine):
    """Every sample of ``vol`` equals ``data`` at the index the file's ``affine`` maps its world position to."""
    inv = np.linalg.inv(affine)
    world = vol.grid_points().reshape(-1, 3)
    idx = world @ inv[:3, :3].T + inv[:3, 3]
    ridx = np.round(idx).astype(int)
    np.testing.assert_allclose(idx, ridx, atol=1e-6)  # node positions map onto nodes
    np.testing.assert_array_equal(vol.data.reshape(-1), data[tuple(ridx.T)])


def listing(folder):
    return sorted(os.listdir(folder))


def _affine(spacing=SPACING, origin=ORIGIN):
    a = np.eye(4)
    a[:3, :3], a[:3, 3] = np.diag(spacing), origin
    return a


# ------------------------------------------------------------------ numpy, raw


def test_npz_save_load_round_trip(ref, tmp_path):
    p = vio.save(ref, tmp_path / "v.npz")
    v = vio.load(p)
    np.testing.assert_array_equal(v.data, ref.data)
    np.testing.assert_allclose(v.spacing, SPACING)
    np.testing.assert_allclose(v.origin, ORIGIN)
    assert listing(tmp_path) == ["v.npz"]  # atomic write left no temporary file


def test_npy_and_raw_need_spacing(ref, tmp_path):
    np.save(tmp_path / "v.npy", ref.data)
    with pytest.warns(UserWarning, match="no spacing"):
        v = vio.load(tmp_path / "v.npy")
    np.testing.assert_array_equal(v.data, ref.data)
    np.testing.assert_allclose(v.spacing, 1.0)
    raw = tmp_path / "v.raw"
    counts = 2 * (ref.data + 20)  # integers 0, 3, 6, ...
    counts.astype(">u2").ravel(order="F").tofile(raw)  # big-endian, x varying fastest
    v = vio.load(raw, shape=SHAPE, dtype=">u2", spacing=SPACING)
    np.testing.assert_array_equal(v.data, counts)
    np.testing.assert_allclose(v.spacing, SPACING)
    with pytest.raises(VolkitError, match="shape=.*dtype"):
        vio.load(raw)
    with pytest.raises(VolkitError, match="truncated"):
        vio.load(raw, shape=(5, 6, 8), dtype=">u2")
    with pytest.raises(VolkitError, match="offset="):
        vio.load(raw, shape=(5, 6, 6), dtype=">u2")
    (tmp_path / "cut.npy").write_bytes((tmp_path / "v.npy").read_bytes()[:-40])
    with pytest.raises(VolkitError, match="cut.npy"):
        vio.load(tmp_path / "cut.npy")


# ------------------------------------------------------------------ NIfTI


@pytest.mark.parametrize("layout", ["identity", "flip_x", "permute_flip"])
def test_nifti_orientation(ref, tmp_path, layout):
    import nibabel as nib
    data = ref.data
    affine = _affine()
    if layout == "flip_x":
        affine[:3, 0] *= -1  # index i runs towards -x (radiological convention)
    elif layout == "permute_flip":
        # array axes (0, 1, 2) run along world (y, -z, x)
        affine[:3, :3] = np.array([[0, 0, 1.25], [0.5, 0, 0], [0, -0.75, 0]])
    img = nib.Nifti1Image(data.astype(np.float32), affine)
    img.set_qform(affine, code=1)
    img.set_sform(affine, code=1)
    path = tmp_path / "v.nii.gz"
    nib.save(img, path)
    v, info = vio.load(path, return_info=True)
    assert info.space == "RAS"
    assert_same_world(v, data, affine)
    assert np.all(v.spacing > 0)
    if layout == "identity":
        np.testing.assert_array_equal(v.data, data)
        np.testing.assert_allclose(v.spacing, SPACING)
        np.testing.assert_allclose(v.origin, ORIGIN)
    assert listing(tmp_path) == ["v.nii.gz"]


def test_nifti_4d_truncated_and_nan(ref, tmp_path):
    import nibabel as nib
    four = np.stack([ref.data, -ref.data, 2 * ref.data], axis=-1).astype(np.float32)
    nib.save(nib.Nifti1Image(four, _affine()), tmp_path / "t.nii")
    with pytest.raises(VolkitError, match=r"4D file with 3 frames.*frame=k"):
        vio.load(tmp_path / "t.nii")
    np.testing.assert_array_equal(vio.load(tmp_path / "t.nii", frame=1).data, -ref.data)
    with pytest.raises(VolkitError, match="frames 0 to 2"):
        vio.load(tmp_path / "t.nii", frame=3)
    raw = (tmp_path / "t.nii").read_bytes()
    (tmp_path / "cut.nii").write_bytes(raw[: len(raw) // 2])
    with pytest.raises(VolkitError, match=r"cut\.nii.*truncated"):
        vio.load(tmp_path / "cut.nii", frame=0)
    (tmp_path / "cut.nii.gz").write_bytes(gzip.compress(raw)[:300])
    with pytest.raises(VolkitError, match=r"cut\.nii\.gz"):
        vio.load(tmp_path / "cut.nii.gz", frame=0)
    bad = ref.data.astype(np.float32)
    bad[1, 2, 3], bad[4, 5, 6] = np.nan, np.inf
    nib.save(nib.Nifti1Image(bad, _affine()), tmp_path / "nan.nii")
    with pytest.raises(VolkitError, match=r"2 of 210 samples.*clean_nonfinite"):
        vio.load(tmp_path / "nan.nii")
    with pytest.warns(UserWarning, match=r"replaced 2 non-finite samples \(1 NaN, 1 \+inf"):
        v, info = vio.load(tmp_path / "nan.nii", nonfinite="zero", return_info=True)
    assert v.data[1, 2, 3] == 0 and info.nonfinite == 2
    before = listing(tmp_path)
    with pytest.raises(VolkitError):
        vio.load(tmp_path / "cut.nii")
    assert listing(tmp_path) == before  # nothing written next to the input, even on failure


def test_nifti_missing_spacing_warns(ref, tmp_path):
    import nibabel as nib
    img = nib.Nifti1Image(ref.data.astype(np.float32), None)
    img.header["pixdim"][1:4] = 0
    img.header["qform_code"] = img.header["sform_code"] = 0
    nib.save(img, tmp_path / "nospace.nii")
    with pytest.warns(UserWarning, match="no valid voxel spacing"):
        v = vio.load(tmp_path / "nospace.nii")
    np.testing.assert_allclose(v.spacing, 1.0)


# ------------------------------------------------------------------ DICOM


def _write_dicom_series(folder, data, spacing, origin, iop=(1, 0, 0, 0, 1, 0), slope=1.0, intercept=0.0,
                        series="1.2.826.0.1.3680043.8.498.1", names=None, positions=None):
    from pydicom.dataset import Dataset, FileMetaDataset
    from pydicom.uid import CTImageStorage, ExplicitVRLittleEndian, generate_uid

    folder.mkdir(parents=True, exist_ok=True)
    iop = np.asarray(iop, float)
    normal = np.cross(iop[:3], iop[3:])
    nz = data.shape[2]
    for k in range(nz):
        meta = FileMetaDataset()
        meta.MediaStorageSOPClassUID = CTImageStorage
        meta.MediaStorageSOPInstanceUID = generate_uid()
        meta.TransferSyntaxUID = ExplicitVRLittleEndian
        ds = Dataset()
        ds.file_meta = meta
        ds.SOPClassUID, ds.SOPInstanceUID = CTImageStorage, meta.MediaStorageSOPInstanceUID
        ds.StudyInstanceUID, ds.SeriesInstanceUID, ds.Modality = "1.2.3", series, "CT"
        px = np.round((data[:, :, k].T - intercept) / slope).astype("<i2")  # rows follow y, columns x
        ds.Rows, ds.Columns = px.shape
        ds.PixelSpacing = [float(spacing[1]), float(spacing[0])]  # (between rows, between columns)
        pos = positions[k] if positions is not None else np.asarray(origin) + k * spacing[2] * normal
        ds.ImagePositionPatient = [float(x) for x in pos]
        ds.ImageOrientationPatient = [float(x) for x in iop]
        ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
        ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 1
        ds.RescaleSlope, ds.RescaleIntercept = slope, intercept
        ds.PixelData = px.tobytes()
        name = names[k] if names else f"slice{k:03d}.dcm"
        ds.save_as(folder / name, enforce_file_format=True)
    return folder


def test_dicom_series_orientation_and_rescale(ref, tmp_path):
    hu = np.round(ref.data) * 10.0  # integers times the slope survive the int16 storage exactly
    # file names in a shuffled order: the loader must sort by position along the slice normal
    names = [f"IMG{n:04d}" for n in np.random.default_rng(0).permutation(SHAPE[2])]
    folder = _write_dicom_series(tmp_path / "ct", hu, SPACING, ORIGIN, slope=2.0, intercept=-1024.0, names=names)
    (folder / "README.txt").write_text("not a DICOM file")
    v, info = vio.load(folder, return_info=True)
    assert info.space == "LPS"
    np.testing.assert_allclose(v.data, hu)
    np.testing.assert_allclose(v.spacing, SPACING)
    np.testing.assert_allclose(v.origin, ORIGIN)
    # rows running towards -y (IOP column direction (0, -1, 0)): the loader flips y back
    f2 = _write_dicom_series(tmp_path / "flip", hu, SPACING, ORIGIN, iop=(1, 0, 0, 0, -1, 0))
    w = vio.load(f2)
    affine = np.eye(4)
    affine[:3, 0], affine[:3, 1] = [SPACING[0], 0, 0], [0, -SPACING[1], 0]
    affine[:3, 2] = np.cross([1, 0, 0], [0, -1, 0]) * SPACING[2]
    affine[:3, 3] = ORIGIN
    assert_same_world(w, hu, affine)
    assert listing(folder) == sorted(names + ["README.txt"])


def _write_enhanced_dicom(path, data, spacing, origin, iop=(1, 0, 0, 0, 1, 0), slope=1.0, intercept=0.0, order=None,
                          per_frame_spacing=False):
    """One enhanced CT file (PS3.3 A.38): frames in ``order``, their positions in per-frame functional groups."""
    from pydicom.dataset import Dataset, FileMetaDataset
    from pydicom.sequence import Sequence
    from pydicom.uid import ExplicitVRLittleEndian, generate_uid

    enhanced_ct = "1.2.840.10008.5.1.4.1.1.2.1"
    iop = np.asarray(iop, float)
    normal = np.cross(iop[:3], iop[3:])
    nz = data.shape[2]
    order = list(range(nz)) if order is None else list(order)
    meta = FileMetaDataset()
    meta.MediaStorageSOPClassUID, meta.MediaStorageSOPInstanceUID = enhanced_ct, generate_uid()
    meta.TransferSyntaxUID = ExplicitVRLittleEndian
    ds = Dataset()
    ds.file_meta = meta
    ds.SOPClassUID, ds.SOPInstanceUID = enhanced_ct, meta.MediaStorageSOPInstanceUID
    ds.StudyInstanceUID, ds.SeriesInstanceUID, ds.Modality = "1.2.3", "1.2.3.9", "CT"
    frames = np.stack([np.round((data[:, :, k].T - intercept) / slope).astype("<i2") for k in order])
    ds.NumberOfFrames, (ds.Rows, ds.Columns) = len(order), frames.shape[1:]
    ds.SamplesPerPixel, ds.PhotometricInterpretation = 1, "MONOCHROME2"
    ds.BitsAllocated, ds.BitsStored, ds.HighBit, ds.PixelRepresentation = 16, 16, 15, 1

    def item(**seqs):
        out = Dataset()
        for seq, attrs in seqs.items():
            inner = Dataset()
            for k, v in attrs.items():
                setattr(inner, k, v)
            setattr(out, seq, Sequence([inner]))
        return out

    measures = dict(PixelSpacing=[float(spacing[1]), float(spacing[0])], SliceThickness=float(spacing[2]))
    shared = dict(PlaneOrientationSequence=dict(ImageOrientationPatient=[float(x) for x in iop]),
                  PixelValueTransformationSequence=dict(RescaleSlope=slope, RescaleIntercept=intercept, RescaleType="HU"))
    if not per_frame_spacing:
        shared["PixelMeasuresSequence"] = measures
    ds.SharedFunctionalGroupsSequence = Sequence([item(**shared)])
    per = []
    for k in order:
        groups = dict(PlanePositionSequence=dict(ImagePositionPatient=[float(x) for x in np.asarray(origin) + k * spacing[2] * normal]))
        if per_frame_spacing:
            groups["PixelMeasuresSequence"] = measures
        per.append(item(**groups))
    ds.PerFrameFunctionalGroupsSequence = Sequence(per)
    ds.PixelData = frames.tobytes()
    path.parent.mkdir(parents=True, exist_ok=True)
    ds.save_as(path, enforce_file_format=True)
    return path


def test_enhanced_multiframe_dicom_matches_the_classic_series(ref, tmp_path):
    """The frames of one enhanced file, stored out of order with their positions in per-frame groups, give the
    volume the classic one-file-per-slice series of the same data gives."""
    hu = np.round(ref.data) * 10.0
    order = np.random.default_rng(1).permutation(SHAPE[2])
    path = _write_enhanced_dicom(tmp_path / "enh" / "ct.dcm", hu, SPACING, ORIGIN, slope=2.0, intercept=-1024.0, order=order)
    classic = vio.load(_write_dicom_series(tmp_path / "classic", hu, SPACING, ORIGIN, slope=2.0, intercept=-1024.0))
    for where in (path, path.parent):  # the file, or the folder holding it
        v, info = vio.load(where, return_info=True)
        assert info.space == "LPS" and any("multi-frame" in n for n in info.notes)
        np.testing.assert_array_equal(v.data, classic.data)
        np.testing.assert_allclose(v.spacing, classic.spacing)
        np.testing.assert_allclose(v.origin, classic.origin)
    # rows towards -y, the pixel measures given per frame instead of shared
    flip = _write_enhanced_dicom(tmp_path / "flip.dcm", hu, SPACING, ORIGIN, iop=(1, 0, 0, 0, -1, 0), per_frame_spacing=True)
    affine = np.eye(4)
    affine[:3, 0], affine[:3, 1] = [SPACING[0], 0, 0], [0, -SPACING[1], 0]
    affine[:3, 2] = np.cross([1, 0, 0], [0, -1, 0]) * SPACING[2]
    affine[:3, 3] = ORIGIN
    assert_same_world(vio.load(flip), hu, affine)


def test_enhanced_dicom_with_missing_geometry_or_company_is_refused(ref, tmp_path):
    import pydicom
    hu = np.round(ref.data) * 10.0
    path = _write_enhanced_dicom(tmp_path / "a" / "ct.dcm", hu, SPACING, ORIGIN)
    ds = pydicom.dcmread(path)
    del ds.PerFrameFunctionalGroupsSequence[2].PlanePositionSequence
    ds.save_as(tmp_path / "a" / "ct.dcm")
    with pytest.raises(VolkitError, match="frame 3 has no PlanePositionSequence"):
        vio.load(tmp_path / "a" / "ct.dcm")
    both = _write_dicom_series(tmp_path / "both", hu, SPACING, ORIGIN, series="1.2.3.9")
    _write_enhanced_dicom(both / "enhanced.dcm", hu, SPACING, ORIGIN)
    with pytest.raises(VolkitError, match="multi-frame .* load that file by its path"):
        vio.load(both)


def test_dicom_inconsistent_series(ref, tmp_path):
    hu = np.round(ref.data)
    pos = [ORIGIN + [0, 0, z] for z in (0.0, 1.25, 2.5, 3.75, 6.0, 7.25, 8.5)]  # one gap of 2.25
    gap = _write_dicom_series(tmp_path / "gap", hu, SPACING, ORIGIN, positions=pos)
    with pytest.raises(VolkitError, match=r"inconsistent slice spacing.*1\.25 to 2\.25"):
        vio.load(gap)
    mixed = _write_dicom_series(tmp_path / "mixed", hu, SPACING, ORIGIN)
    _write_dicom_series(tmp_path / "tmp", hu[:, :, :1], SPACING, ORIGIN + [0, 0, 20], iop=(1, 0, 0, 0, 0.8, 0.6),
                        names=["odd.dcm"])
    os.replace(tmp_path / "tmp" / "odd.dcm", mixed / "odd.dcm")
    with pytest.raises(VolkitError, match=r"inconsistent slice orientation.*odd\.dcm"):
        vio.load(mixed)
    ps = _write_dicom_series(tmp_path / "ps", hu, SPACING, ORIGIN)
    _write_dicom_series(tmp_path / "tmp2", hu[:, :, :1], SPACING * [1.2, 1, 1], ORIGIN + [0, 0, 8.75], names=["wide.dcm"])
    os.replace(tmp_path / "tmp2" / "wide.dcm", ps / "wide.dcm")
    with pytest.raises(VolkitError, match=r"inconsistent pixel spacing.*wide\.dcm"):
        vio.load(ps)
    two = _write_dicom_series(tmp_path / "two", hu, SPACING, ORIGIN)
    _write_dicom_series(two, hu, SPACING, ORIGIN, series="1.2.3.4.5", names=[f"b{k}" for k in range(7)])
    with pytest.raises(VolkitError, match="series=UID"):
        vio.load(two)
    np.testing.assert_allclose(vio.load(two, series="1.2.3.4.5").data, hu)
    (two.parent / "cut").mkdir()
    for k, f in enumerate(sorted((tmp_path / "gap").iterdir())[:3]):
        (two.parent / "cut" / f.name).write_bytes(f.read_bytes()[: 200 if k == 1 else None])
    with pytest.raises(VolkitError, match=r"cut.*truncated"):
        vio.load(two.parent / "cut")
    short = _write_dicom_series(tmp_path / "short", hu, SPACING, ORIGIN)
    last = sorted(short.iterdir())[-1]
    last.write_bytes(last.read_bytes()[:-11])  # pixel data cut short
    with pytest.raises(VolkitError, match=r"slice006\.dcm.*pixel data"):
        vio.load(short)


# ------------------------------------------------------------------ NRRD


@pytest.mark.parametrize("flip", [False, True])
def test_nrrd_orientation(ref, tmp_path, flip):
    import nrrd
    dirs = np.diag(SPACING)
    if flip:
        dirs = np.array([[0, 0, -1.25], [0.5, 0, 0], [0, 0.75, 0]])  # rows: world step of each array axis
    header = {"space": "left-posterior-superior", "space directions": dirs, "space origin": ORIGIN}
    nrrd.write(str(tmp_path / "v.nrrd"), ref.data, header, index_order="F")
    v, info = vio.load(tmp_path / "v.nrrd", return_info=True)
    assert info.space == "LPS"
    affine = np.eye(4)
    affine[:3, :3], affine[:3, 3] = dirs.T, ORIGIN
    assert_same_world(v, ref.data, affine)
    four = np.stack([ref.data, ref.data + 1], axis=0)  # a leading list axis (e.g. two echoes)
    nrrd.write(str(tmp_path / "f.nrrd"), four, {"kinds": ["list", "domain", "domain", "domain"],
                                              "space directions": np.vstack([np.full(3, np.nan), np.diag(SPACING)])}, index_order="F")
    with pytest.raises(VolkitError, match="2 frames"):
        vio.load(tmp_path / "f.nrrd")
    np.testing.assert_array_equal(vio.load(tmp_path / "f.nrrd", frame=1).data, ref.data + 1)
    raw = (tmp_path / "v.nrrd").read_bytes()
    (tmp_path / "cut.nrrd").write_bytes(raw[: len(raw) - 100])
    with pytest.raises(VolkitError, match=r"cut\.nrrd"):
        vio.load(tmp_path / "cut.nrrd")


# ------------------------------------------------------------------ VTK


@pytest.mark.parametrize("suffix", [".vti", ".vtk"])
def test_vtk_image_round_trip(ref, tmp_path, suffix):
    import pyvista as pv
    img = pv.ImageData(dimensions=SHAPE, spacing=tuple(SPACING), origin=tuple(ORIGIN))
    img.point_data["density"] = ref.data.ravel(order="F")  # VTK: x varies fastest
    img.save(tmp_path / f"v{suffix}")
    v = vio.load(tmp_path / f"v{suffix}")
    np.testing.assert_array_equal(v.data, ref.data)
    np.testing.assert_allclose(v.spacing, SPACING)
    np.testing.assert_allclose(v.origin, ORIGIN)
    # a rotated (flipped) direction matrix is honoured
    img2 = pv.ImageData(dimensions=SHAPE, spacing=tuple(SPACING), origin=tuple(ORIGIN), direction_matrix=np.diag([1, -1, 1]))
    img2.point_data["density"] = ref.data.ravel(order="F")
    img2.save(tmp_path / "flip.vti")
    affine = _affine()
    affine[:3, 1] *= -1
    assert_same_world(vio.load(tmp_path / "flip.vti"), ref.data, affine)
    np.testing.assert_array_equal(vio.load(vio.save(ref, tmp_path / "s.vti")).data, ref.data)


def test_vtk_bad_files(tmp_path):
    import pyvista as pv
    pv.Sphere().save(tmp_path / "mesh.vtk")
    with pytest.raises(VolkitError, match="PolyData.*from_pyvista"):
        vio.load(tmp_path / "mesh.vtk")
    img = pv.ImageData(dimensions=SHAPE)
    img.point_data["a"] = np.zeros(img.n_points)
    img.save(tmp_path / "v.vti", binary=False)
    raw = (tmp_path / "v.vti").read_bytes()
    (tmp_path / "cut.vti").write_bytes(raw[: len(raw) // 2])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with pytest.raises(VolkitError, match=r"cut\.vti"):
            vio.load(tmp_path / "cut.vti")


# ------------------------------------------------------------------ bad input


def test_unknown_missing_and_too_large(ref, tmp_path):
    (tmp_path / "v.xyz").write_text("hello")
    with pytest.raises(VolkitError, match=r"unknown volume format '\.xyz'.*\.nii\.gz"):
        vio.load(tmp_path / "v.xyz")
    with pytest.raises(VolkitError, match="no such file"):
        vio.load(tmp_path / "missing.nii")
    p = vio.save(ref, tmp_path / "v.npz")
    # 210 samples x (8 + 8) bytes = 3360 bytes
    with pytest.raises(VolkitError, match=r"needs about .* GiB .*210 samples.*max_bytes"):
        vio.load(p, max_bytes=3000)
    assert vio.load(p, max_bytes=3360).shape == SHAPE
    big = tmp_path / "big.raw"
    big.write_bytes(b"")
    with open(big, "wb") as fh:  # a sparse 8 GiB file: never read, refused from the header numbers
        fh.truncate(2**33)
    with pytest.raises(VolkitError, match=r"big\.raw.*needs about 72\.00 GiB"):
        vio.load(big, shape=(2048, 2048, 2048), dtype="u1", max_bytes=2**34)


def test_scene_file_loads_through_io(ref, tmp_path):
    from volkit import load_scene

    vio.save(ref, tmp_path / "v.npz")
    (tmp_path / "s.toml").write_text(
        '[volume]\nfile = "v.npz"\nspacing = [1.0, 2.0, 3.0]\n[transfer]\npreset = "ramp"\n[camera]\nfov = 30\n')
    scene = load_scene(tmp_path / "s.toml")
    np.testing.assert_allclose(scene.volume.spacing, [1, 2, 3])
    np.testing.assert_array_equal(scene.volume.data, ref.data)


def test_nifti_pair_and_missing_extra(ref, tmp_path, monkeypatch):
    import nibabel as nib
    pair = nib.Nifti1Pair(ref.data.astype(np.float32), _affine())
    nib.save(pair, tmp_path / "pair.img")
    v = vio.load(tmp_path / "pair.img")
    np.testing.assert_array_equal(v.data, ref.data)
    np.testing.assert_allclose(v.spacing, SPACING)
    monkeypatch.setitem(__import__("sys").modules, "nibabel", None)  # as if the extra were not installed
    with pytest.raises(VolkitError, match=r"needs the Python package 'nibabel'.*volkit\[io\]"):
        vio.load(tmp_path / "pair.img")


def test_grids_without_pyvista(monkeypatch):
    from volkit import grids

    monkeypatch.setitem(__import__("sys").modules, "pyvista", None)
    with pytest.raises(VolkitError, match=r"volkit\[vtk\]"):
        grids.to_pyvista(Volume(np.zeros((2, 2, 2))))


def test_written_files_get_the_usual_permissions(tmp_path):
    """Atomic writes go through a private temporary file; the result has the mode open() would give it."""
    import os

    from volkit._io_util import atomic_write_text

    path = tmp_path / "note.txt"
    atomic_write_text(path, "hello")
    mask = os.umask(0o022)
    os.umask(mask)
    assert path.read_text() == "hello" and (path.stat().st_mode & 0o777) == (0o666 & ~mask)


def test_unwritable_output_gets_a_clear_error(tmp_path):
    import os

    from volkit._io_util import atomic_write_text

    locked = tmp_path / "locked"
    locked.mkdir()
    os.chmod(locked, 0o500)
    try:
        if os.access(locked, os.W_OK):  # root ignores the mode: use a path below a file instead
            target = tmp_path / "a-file" / "out.txt"
            (tmp_path / "a-file").write_text("x")
        else:
            target = locked / "out.txt"
        with pytest.raises(VolkitError, match="cannot write .*out.txt.*choose another output folder"):
            atomic_write_text(target, "hello")
    finally:
        os.chmod(locked, 0o700)


# ------------------------------------------------------------------ issue 11: boundaries of the loaders


def test_a_loaded_volume_is_c_ordered(ref, tmp_path):
    """The loaders' arrays are Fortran-ordered (x fastest in the files); the Volume stores them in C order."""
    import nibabel as nib
    nib.save(nib.Nifti1Image(ref.data.astype(np.float32), _affine()), tmp_path / "v.nii")
    ref.data.astype("<f4").ravel(order="F").tofile(tmp_path / "v.raw")
    for v in (vio.load(tmp_path / "v.nii"), vio.load(tmp_path / "v.raw", shape=SHAPE, dtype="<f4", spacing=1)):
        assert v.data.flags.c_contiguous
        np.testing.assert_array_equal(v.data, ref.data)


@pytest.mark.parametrize("codes", ["sform", "qform"])
def test_nifti_sform_or_qform_is_kept_when_pixdim_is_invalid(ref, tmp_path, codes):
    # before: pixdim <= 0 threw the whole affine away, spacing (2, 1, 3) and origin -10 became 1 and 0
    import nibabel as nib
    affine = np.diag([2.0, 1.0, 3.0, 1.0])
    affine[:3, 3] = -10.0
    img = nib.Nifti1Image(ref.data.astype(np.float32), affine)
    img.set_sform(affine, code=2)
    img.set_qform(affine, code=1)
    raw = img.to_bytes()  # nibabel rewrites pixdim from the affine on output: edit the stored header bytes after
    hdr = nib.Nifti1Header.from_fileobj(io.BytesIO(raw), check=False)
    if codes == "sform":
        hdr["pixdim"][1:4] = [0.0, -1.0, 0.0]  # the sform's columns carry the spacing, pixdim is unused
    else:
        hdr["sform_code"] = 0
        hdr["pixdim"][1:4] = [2.0, 1.0, 0.0]  # qform: spacing from pixdim; only axis z is unknown
    path = tmp_path / "v.nii"
    path.write_bytes(hdr.binaryblock + raw[len(hdr.binaryblock):])
    nib_affine = nib.load(path).affine  # nibabel's own reading of the file
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        v = vio.load(path)
    if codes == "sform":
        np.testing.assert_allclose(nib_affine, affine)
        assert not caught
        assert_same_world(v, ref.data, affine)
        np.testing.assert_allclose(v.spacing, [2.0, 1.0, 3.0])
        np.testing.assert_allclose(v.origin, [-10.0, -10.0, -10.0])
    else:
        assert any("axis z" in str(w.message) for w in caught)
        np.testing.assert_allclose(v.spacing, [2.0, 1.0, 1.0])  # x and y kept, only z assumed
        np.testing.assert_allclose(v.origin, [-10.0, -10.0, -10.0])


def test_a_zero_spacing_on_one_axis_keeps_the_other_axes_in_nrrd_and_vti(ref, tmp_path):
    # before: one bad axis reset all three to spacing 1 and the direction matrix to the identity
    import nrrd
    import pyvista as pv
    dirs = np.array([[0.0, 0.0, 0.0], [0.0, 0.75, 0.0], [0.0, 0.0, -1.25]])  # axis x unknown, z flipped
    nrrd.write(str(tmp_path / "v.nrrd"), ref.data, {"space directions": dirs, "space origin": ORIGIN}, index_order="F")
    with pytest.warns(UserWarning, match="no valid voxel spacing on array axis x"):
        v = vio.load(tmp_path / "v.nrrd")
    affine = np.eye(4)
    affine[:3, :3], affine[:3, 3] = dirs.T, ORIGIN
    affine[0, 0] = 1.0  # the unknown axis: spacing 1 along the world axis no other array axis uses
    assert_same_world(v, ref.data, affine)
    np.testing.assert_allclose(v.spacing, [1.0, 0.75, 1.25])
    img = pv.ImageData(dimensions=SHAPE, spacing=(0.5, 0.0, 1.25), origin=tuple(ORIGIN))
    img.point_data["density"] = ref.data.ravel(order="F")
    img.save(tmp_path / "v.vti")
    with pytest.warns(UserWarning, match="no valid voxel spacing on array axis y"):
        v = vio.load(tmp_path / "v.vti")
    np.testing.assert_allclose(v.spacing, [0.5, 1.0, 1.25])
    np.testing.assert_allclose(v.origin, ORIGIN)
    np.testing.assert_array_equal(v.data, ref.data)


def test_a_4d_nifti_reads_only_the_requested_frame(ref, tmp_path):
    # before: the frame's size was checked against max_bytes, the whole series read as float64
    import tracemalloc

    import nibabel as nib
    frames = 24
    four = np.stack([ref.data * (k + 1) for k in range(frames)], axis=-1).astype(np.float32)
    nib.save(nib.Nifti1Image(four, _affine()), tmp_path / "t.nii")
    one = 210 * (8 + 4)  # bytes one frame needs: float64 copy plus the file's float32 samples
    v = vio.load(tmp_path / "t.nii", frame=5, max_bytes=2 * one)
    np.testing.assert_array_equal(v.data, 6 * ref.data)
    with pytest.raises(VolkitError, match=r"needs about .*max_bytes"):
        vio.load(tmp_path / "t.nii", frame="channels", max_bytes=2 * one)  # all 24 frames: refused up front
    big = np.zeros((40, 40, 40, frames), dtype=np.float32)
    nib.save(nib.Nifti1Image(big, _affine()), tmp_path / "big.nii")
    vio.load(tmp_path / "big.nii", frame=3)  # warm up
    tracemalloc.start()
    try:
        vio.load(tmp_path / "big.nii", frame=3)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    frame_bytes = 40**3 * 8  # 512 kB as float64; the whole series as float64 is 24 times that
    assert peak < 6 * frame_bytes, (peak, frame_bytes)
    for bad in (1.7, "2", True):
        with pytest.raises(VolkitError, match="frame must be a whole number"):
            vio.load(tmp_path / "t.nii", frame=bad)


def test_complex_samples_are_refused_with_an_abs_hint(tmp_path):
    import nibabel as nib
    data = np.ones((3, 3, 3), dtype=np.complex64) * (1 + 2j)
    nib.save(nib.Nifti1Image(data, np.eye(4)), tmp_path / "c.nii")
    np.save(tmp_path / "c.npy", data)
    data.tofile(tmp_path / "c.raw")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's ComplexWarning would mean the imaginary part was dropped
        for path, kw in ((tmp_path / "c.nii", {}), (tmp_path / "c.npy", {}),
                         (tmp_path / "c.raw", dict(shape=(3, 3, 3), dtype="complex64"))):
            with pytest.raises(VolkitError, match=r"complex.*np\.abs"):
                vio.load(path, **kw)


def test_misleading_loader_messages(ref, tmp_path, monkeypatch):
    import nibabel as nib
    nib.save(nib.Nifti1Image(ref.data.astype(np.float32), _affine()), tmp_path / "v.nii")

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(nib, "load", denied)
    with pytest.raises(VolkitError, match="Permission denied") as info:
        vio.load(tmp_path / "v.nii")
    assert "truncated" not in str(info.value)
    monkeypatch.undo()
    (tmp_path / "out").mkdir()
    with pytest.raises(VolkitError, match=r"is a folder; pass a file name ending in \.npz") as info:
        vio.save(ref, tmp_path / "out")
    assert "dicom" not in str(info.value)


def test_rt_dose_is_named_not_called_invalid(ref, tmp_path):
    import pydicom
    path = _write_enhanced_dicom(tmp_path / "d" / "dose.dcm", np.round(ref.data) * 10.0, SPACING, ORIGIN)
    ds = pydicom.dcmread(path)
    ds.Modality = "RTDOSE"
    ds.SOPClassUID = "1.2.840.10008.5.1.4.1.1.481.2"
    del ds.PerFrameFunctionalGroupsSequence  # an RT Dose grid places its frames by GridFrameOffsetVector instead
    ds.GridFrameOffsetVector = [float(k) for k in range(SHAPE[2])]
    ds.save_as(path)
    with pytest.raises(VolkitError, match="RT Dose is not supported") as info:
        vio.load(path)
    assert "not a valid enhanced" not in str(info.value)


def _rotation(az_deg, tilt_deg):
    a, b = np.radians(az_deg), np.radians(tilt_deg)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return rz @ rx


@pytest.mark.parametrize("angles", [(3.0, 0.0), (30.0, 3.0), (-40.0, 12.0)])
def test_an_oblique_nifti_keeps_its_direction_and_every_voxel_lands_at_nibabels_position(ref, tmp_path, angles):
    # before: the grid was snapped to the axes ("world positions shift slightly": up to 18 mm on a 3-degree head)
    import nibabel as nib
    affine = _affine()
    affine[:3, :3] = _rotation(*angles) @ np.diag(SPACING)
    affine[:3, 0] *= -1  # and a flipped axis, as radiological files store it
    img = nib.Nifti1Image(ref.data.astype(np.float32), affine)
    img.set_sform(affine, code=1)
    nib.save(img, tmp_path / "oblique.nii.gz")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no snapping warning
        v, info = vio.load(tmp_path / "oblique.nii.gz", return_info=True)
    assert v.oblique and info.direction is not None
    file_affine = nib.load(tmp_path / "oblique.nii.gz").affine  # nibabel's (float32-stored) affine
    # every sample of the volume sits where nibabel's affine puts the file voxel holding the same value;
    # float32 storage of the affine rounds positions by ~1e-7 relative, far below the 1e-6 voxel tolerance
    assert_same_world(v, ref.data, file_affine)
    np.testing.assert_allclose(v.spacing, SPACING, rtol=1e-6)
    back = vio.load(vio.save(v, tmp_path / "again.nii"))  # the direction survives a save
    np.testing.assert_allclose(back.grid_points(), v.grid_points(), atol=1e-5)
    npz = vio.load(vio.save(v, tmp_path / "again.npz"))
    np.testing.assert_array_equal(npz.direction, v.direction)
    with pytest.warns(UserWarning, match=r"snapped .* samples move by up to \d"):
        snapped = vio.load(tmp_path / "oblique.nii.gz", oblique="snap")
    assert not snapped.oblique
