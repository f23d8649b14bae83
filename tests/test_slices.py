"""Slice views (volkit.slices): exact array slices, the window/level closed form, the ray drawn on the planes."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import volkit
from volkit import Camera, Scene, TransferFunction, Volume, VolkitError
from volkit import slices
from volkit.acquire import ct

SPACING, ORIGIN = np.array([0.5, 1.0, 2.0]), np.array([-1.0, 3.0, 0.5])


@pytest.fixture(scope="module")
def vol():
    data = np.random.default_rng(12).normal(size=(5, 6, 7))
    return Volume(data, spacing=SPACING, origin=ORIGIN, name="noise")


def _expected(data, view, k, convention):
    """The display order the module documents, written out per view (LPS world, radiological by default)."""
    if view == "axial":  # z = const: rows y top to bottom (anterior up), columns x
        img = data[:, :, k].T
    elif view == "coronal":  # y = const: rows z from the top (superior up), columns x
        img = data[:, k, ::-1].T
    else:  # sagittal, x = const: rows z from the top, columns y (anterior on the left)
        img = data[k, :, ::-1].T
    if convention == "neurological" and view != "sagittal":
        img = img[:, ::-1]  # the patient's right on the screen's right
    return img


@pytest.mark.parametrize("convention", ["radiological", "neurological"])
def test_voxel_positions_are_the_array_slices_exactly(vol, convention):
    n = dict(axial=7, coronal=6, sagittal=5)
    for view, count in n.items():
        for k in range(count):
            image, extent = slices.slice_plane(vol, view, k, convention=convention)
            assert np.array_equal(image, _expected(vol.data, view, k, convention)), (view, k)
    # Extents are the pixel edges, half a spacing beyond the nodes: x from -1.25 to -1 + 4 * 0.5 + 0.25 = 1.25,
    # y from 2.5 to 8.5 (axial: y grows down the screen, so bottom = 8.5), z from -0.5 to 13.5.
    x = (-1.25, 1.25) if convention == "radiological" else (1.25, -1.25)
    assert slices.slice_plane(vol, "axial", 0, convention=convention).extent == x + (8.5, 2.5)
    assert slices.slice_plane(vol, "coronal", 0, convention=convention).extent == x + (-0.5, 13.5)
    assert slices.slice_plane(vol, "sagittal", 0, convention=convention).extent == (2.5, 8.5, -0.5, 13.5)


def test_positions_between_nodes_are_reconstructed(vol):
    # Trilinear on the plane's in-plane nodes is the linear interpolation of the two neighbouring slices:
    # z = 0.5 + 2 * (3 + 0.3) lies 0.3 of the way from node 3 to node 4. The two sides compute the same sum in
    # a different order: agreement to a few ulps of the O(3) values (1e-12).
    z = ORIGIN[2] + SPACING[2] * 3.3
    image, _ = slices.slice_plane(vol, "axial", z)
    lerp = 0.7 * vol.data[:, :, 3].T + 0.3 * vol.data[:, :, 4].T
    assert np.abs(image - lerp).max() < 1e-12
    # Nearest: the node 3 slice itself; on a node, the float position gives the node's slice (to rounding).
    assert np.array_equal(slices.slice_plane(vol, "axial", z, reconstruct="nearest").image, vol.data[:, :, 3].T)
    on_node = slices.slice_plane(vol, "sagittal", ORIGIN[0] + 2 * SPACING[0]).image
    assert np.abs(on_node - _expected(vol.data, "sagittal", 2, "radiological")).max() < 1e-12
    # Any filter with the stage signature: a constant field stays constant.
    img, _ = slices.slice_plane(vol, "coronal", 5.1, reconstruct=lambda v, p: np.full(p.shape[:-1], 2.0))
    assert img.shape == (7, 5) and np.all(img == 2.0)


def test_bad_slices_are_refused(vol):
    for args, match in [(("axial", 7), "outside the grid"), (("axial", -1), "outside the grid"),
                        (("axial", 14.0), "outside the volume"), (("transverse", 0), "axis must be one of"),
                        (("axial", "middle"), "int .node index. or a float")]:
        with pytest.raises(VolkitError, match=match):
            slices.slice_plane(vol, *args)
    with pytest.raises(VolkitError, match="convention"):
        slices.slice_plane(vol, "axial", 0, convention="left")
    with pytest.raises(VolkitError, match="channels"):
        slices.slice_plane(Volume(np.zeros((2, 2, 2, 3))), "axial", 0)
    with pytest.raises(VolkitError, match="oblique"):
        c, s = np.cos(0.3), np.sin(0.3)
        slices.slice_plane(Volume(np.zeros((2, 2, 2)), direction=[[c, -s, 0], [s, c, 0], [0, 0, 1]]), "axial", 0)


def test_window_level_closed_form():
    # Values at level + u * window: display u + 1/2 inside the window, clipped to 0 and 1 at and beyond its ends.
    window, level = 400.0, 40.0
    u = np.array([-3.0, -0.5, -0.25, 0.0, 0.125, 0.5, 2.0])
    out = slices.window_level(level + u * window, window, level)
    assert np.array_equal(out, [0.0, 0.0, 0.25, 0.5, 0.625, 1.0, 1.0])  # dyadic values: exact in binary
    assert slices.preset_window("soft_tissue") == (400.0, 40.0) and slices.preset_window("lung") == (1500.0, -600.0)
    # In 1/cm the presets follow mu = mu_w (1 + HU / 1000), an affine map: the same display either way.
    hu = np.linspace(-1100, 1500, 27)
    for name in ("soft_tissue", "bone", "lung", "brain"):
        a = slices.window_level(hu, *slices.preset_window(name))
        b = slices.window_level(ct.hu_to_mu(hu), *slices.preset_window(name, units="mu"))
        assert np.abs(a - b).max() < 1e-12, name  # one rounding of O(1) values per step
    for bad in (0.0, -1.0, np.inf):
        with pytest.raises(VolkitError, match="window must be"):
            slices.window_level([1.0], bad, 0.0)
    with pytest.raises(VolkitError, match="NaN"):
        slices.window_level([np.nan], 1.0, 0.0)
    with pytest.raises(VolkitError, match="valid presets"):
        slices.preset_window("spine")


def test_the_array_and_the_volume_window_are_one_formula():
    """slices.window_level (arrays) and filters.window_level (volumes, counting what it clips) clip the one
    formula, filters.window_fraction: on the same data, windows that are not dyadic, the ends included, the
    displays agree bit for bit and the counts are the values beyond the ends (the map is increasing; the low end
    ``level - window/2`` is the formula's own subtrahend, so it maps to 0 exactly, the high end to 1 only to
    rounding)."""
    from volkit import filters

    rng = np.random.default_rng(11)
    for window, level in ((0.37, 0.11), (1500.0, -600.0), (3e-4, 7.0)):
        data = level + window * rng.uniform(-1.0, 2.0, (5, 4, 3))
        data.flat[:2] = level - window / 2, level + window / 2
        vol, rep = filters.window_level(Volume(data), window, level, return_report=True)
        assert np.array_equal(vol.data, slices.window_level(data, window, level))
        x = filters.window_fraction(data, window, level)
        assert np.array_equal(vol.data, np.clip(x, 0, 1)) and x.flat[0] == 0
        assert (rep.details["below"], rep.details["above"]) == (np.sum(x < 0), np.sum(x > 1))


def test_a_ray_along_an_axis_is_a_point_on_the_perpendicular_slice_and_a_line_on_the_others():
    o, d = (1.5, 2.0, -10.0), (0.0, 0.0, 1.0)  # along z, entering at t = 10 (z = 0), leaving at t = 14 (z = 4)
    axial = slices.ray_on_slice(o, d, 10.0, 14.0, "axial", 2.0)
    assert np.array_equal(axial.segment, [[1.5, 2.0], [1.5, 2.0]])  # (x, y) of both ends: one point
    assert np.array_equal(axial.crossing, [1.5, 2.0]) and axial.t_cross == 12.0
    coronal = slices.ray_on_slice(o, d, 10.0, 14.0, "coronal", 2.0)  # the ray lies in the plane y = 2
    assert np.array_equal(coronal.segment, [[1.5, 0.0], [1.5, 4.0]]) and coronal.crossing is None
    sagittal = slices.ray_on_slice(o, d, 10.0, 14.0, "sagittal", 0.0)  # parallel to x = 0, beside it
    assert np.array_equal(sagittal.segment, [[2.0, 0.0], [2.0, 4.0]]) and sagittal.crossing is None
    # An oblique ray o + t (1, 2, 2) / 3 over t in [0, 3], from (0, 0, 0) to (1, 2, 2): it crosses z = 1 at
    # t = 1 / (2/3) = 1.5, at (0.5, 1, 1); the plane z = 3 lies beyond its exit (t = 4.5 > 3).
    d3 = np.array([1.0, 2.0, 2.0]) / 3
    hit = slices.ray_on_slice((0, 0, 0), d3, 0.0, 3.0, "axial", 1.0)
    assert np.allclose(hit.segment, [[0, 0], [1, 2]], atol=1e-15) and np.isclose(hit.t_cross, 1.5, atol=1e-15)
    assert np.allclose(hit.crossing, [0.5, 1.0], atol=1e-15)
    assert slices.ray_on_slice((0, 0, 0), d3, 0.0, 3.0, "axial", 3.0).crossing is None
    missed = slices.ray_on_slice((0, 0, 0), d3, 2.0, 2.0, "coronal", 1.0)  # t_exit <= t_enter: a miss
    assert missed.segment is None and missed.crossing is None and missed.samples is None
    with pytest.raises(VolkitError, match="non-zero"):
        slices.ray_on_slice((0, 0, 0), (0, 0, 0), 0.0, 1.0, "axial", 0.0)
    with pytest.raises(VolkitError, match="RayRecord"):
        slices.ray_on_slice((0, 0, 0), d3, 0.0, 1.0, "axial", 0.0, record={"position": []})


@pytest.fixture(scope="module")
def traced():
    """An oblique ray marched through a small blob: its record, with the sample positions of volkit.trace."""
    vol = Volume(np.random.default_rng(3).uniform(0.2, 1.0, size=(8, 9, 10)), spacing=(1.0, 0.75, 0.5),
                 origin=(-3.5, -3.0, -2.25), name="blob")
    tf = TransferFunction.from_points([0.0, 1.0], [0.0, 0.4], [[1, 1, 1], [1, 1, 1]])
    scene = Scene(vol, tf, Camera(eye=(9.0, -7.0, 5.0), target=(0.0, 0.0, 0.0)))
    record = volkit.trace(scene, (9.0, -7.0, 5.0), (-9.0, 6.2, -5.3), threshold=0)
    assert len(record) > 10
    return vol, record


def test_a_traced_rays_samples_land_on_its_segment(traced):
    vol, rec = traced
    for view in slices.VIEWS:
        a = slices.VIEWS[view].normal
        plane = float(vol.center[a])
        r = slices.ray_on_slice(rec.origin, rec.direction, rec.t_enter, rec.t_exit, view, plane, record=rec)
        p0, p1 = r.segment
        # Each sample sits at origin + t direction with t_enter <= t <= t_exit, so its projection lies on the
        # segment: at parameter s = (t - t_enter) / (t_exit - t_enter) in [0, 1] and at distance 0 from the
        # line (rounding of coordinates of size ~10: 1e-12).
        s = (rec.t - rec.t_enter) / (rec.t_exit - rec.t_enter)
        assert np.all((s >= 0) & (s <= 1))
        assert np.abs(r.samples - (p0 + s[:, None] * (p1 - p0))).max() < 1e-12
        assert np.abs(r.offsets - (rec.position[:, a] - plane)).max() == 0.0
        # The crossing lies between the two samples whose offsets change sign.
        i = int(np.flatnonzero(np.diff(np.sign(r.offsets)) != 0)[0])
        assert rec.t[i] <= r.t_cross <= rec.t[i + 1]


def test_plot_slices_shows_the_windowed_slices_the_ray_and_a_colourbar_in_data_units(traced):
    import matplotlib.pyplot as plt

    from volkit.figures import figure_problems

    vol, rec = traced
    fig = slices.plot_slices(vol, ray=rec, window=0.5, level=0.6, units="1/cm")
    try:
        image_axes = [ax for ax in fig.axes if ax.get_images()]
        assert len(image_axes) == 3 and len(fig.axes) == 4  # three views and the colourbar
        middle = rec.origin + 0.5 * (rec.t_enter + rec.t_exit) * rec.direction
        for ax, view in zip(image_axes, slices.VIEWS):
            k = slices.slice_index(vol, view, middle[slices.VIEWS[view].normal])
            image, extent = slices.slice_plane(vol, view, k)
            shown = ax.get_images()[0]
            assert np.array_equal(shown.get_array(), slices.window_level(image, 0.5, 0.6))
            assert tuple(shown.get_extent()) == extent
            drawn = [line.get_xydata() for line in ax.lines if line.get_color() == "tab:orange"]
            segment = slices.ray_on_slice(rec.origin, rec.direction, rec.t_enter, rec.t_exit, view,
                                          float(vol.origin[slices.VIEWS[view].normal]
                                                + k * vol.spacing[slices.VIEWS[view].normal])).segment
            assert any(np.array_equal(xy, segment) for xy in drawn), view
        assert fig.axes[-1].get_ylim() == pytest.approx((0.35, 0.85))  # level -+ window / 2, data units
        assert "1/cm" in fig.axes[-1].get_ylabel()
        assert figure_problems(fig) == []
    finally:
        plt.close(fig)
    # Into given axes (an application's panel), one view, no colourbar: redrawn twice, nothing piles up but the lines.
    fig, ax = plt.subplots()
    try:
        for _ in range(2):
            ax.clear()
            assert slices.plot_slices(vol, ray=rec, axes=ax, views=["sagittal"], colorbar=False) is fig
        assert len(fig.axes) == 1 and len(ax.get_images()) == 1 and ax.get_title().startswith("sagittal")
    finally:
        plt.close(fig)
    with pytest.raises(VolkitError, match="both window and level"):
        slices.plot_slices(vol, window=1.0)
    with pytest.raises(VolkitError, match="one axes per view"):
        slices.plot_slices(vol, axes=[None, None])
    with pytest.raises(VolkitError, match="RayRecord"):
        slices.plot_slices(vol, ray="centre")


def test_the_slices_command_checks_its_output_first_and_writes_the_figure(traced, tmp_path, monkeypatch, capsys):
    from volkit import cli

    vol, _ = traced
    small = Scene(vol, TransferFunction.from_points([0.0, 1.0], [0.0, 0.4], [[1, 1, 1], [1, 1, 1]]),
                  Camera(eye=(9.0, -7.0, 5.0), target=(0.0, 0.0, 0.0)))

    def no_scene(name):
        raise AssertionError("built the scene before the arguments were checked")

    monkeypatch.setattr(cli, "load_scene", no_scene)
    for argv, message in [(["--out", str(tmp_path / "s.txt")], "unknown format .txt; use .png, .pdf or .svg"),
                          (["--index", "3", "--out", str(tmp_path / "s.png")], "name its view with --axis"),
                          (["--window", "2", "--out", str(tmp_path / "s.png")], "both --window and --level"),
                          (["--window", "0", "--level", "1", "--out", str(tmp_path / "s.png")], "window must be")]:
        assert cli.main(["slices", "small"] + argv) == 2
        err = capsys.readouterr().err
        assert message in err and err.count("\n") == 1, err
    assert not list(tmp_path.iterdir())  # nothing written
    monkeypatch.setattr(cli, "load_scene", lambda name: small)
    out = tmp_path / "views.png"
    assert cli.main(["slices", "small", "--size", "8x8", "--axis", "coronal", "--index", "4", "--preset", "lung",
                     "--out", str(out)]) == 0
    said = capsys.readouterr().out
    assert said.startswith(f"wrote {out}") and "coronal, y = 0 (node 4)" in said and "ray of pixel (4, 4)" in said
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
