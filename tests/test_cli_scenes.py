"""Scene files, presets and the command line."""

import json
import subprocess
import sys

import numpy as np
import pytest

import volkit
from volkit import VolkitError, load_scene
from volkit.cli import main


def test_all_presets_load_and_render_small():
    for name in volkit.scene_names():
        scene = load_scene(name)
        img = volkit.render(scene, 6, 5)
        assert img.radiance.shape == (5, 6, 3) and np.all(np.isfinite(img.radiance))


def _write(tmp_path, text):
    p = tmp_path / "scene.toml"
    p.write_text(text)
    return p


GOOD = """
name = "t"
[volume]
generator = "gaussian_blobs"
shape = [8, 8, 8]
[transfer]
preset = "ramp"
[camera]
eye = [0, 0, 4]
"""


def test_scene_file_round_trip(tmp_path):
    s = load_scene(_write(tmp_path, GOOD))
    assert s.volume.shape == (8, 8, 8) and s.transfer.name == "ramp"


@pytest.mark.parametrize(
    "replace, match",
    [
        (('shape = [8, 8, 8]', 'shape = [8, 8]'), "volume.shape must be a list of 3 numbers"),
        (('preset = "ramp"', 'preset = "rampp"'), "valid presets"),
        (('generator = "gaussian_blobs"', 'generator = "blob"'), "valid generators"),
        (('eye = [0, 0, 4]', 'eye = "far"'), "camera.eye must be a list of 3 numbers"),
        (('name = "t"', 'name = "t"\ncolour = 1'), "unknown key"),
        (('[camera]\neye = [0, 0, 4]', ''), "missing table \\[camera\\]"),
        (('shape = [8, 8, 8]', 'shape = [8, 8, 8]\n[volume.params]\nsigma = 1'), "no parameter"),
        (('preset = "ramp"', 'values = [1, 0]\nsigma_t = [0, 1]\nemission = [[0,0,0],[1,1,1]]'), "strictly increasing"),
        (('name = "t"', 'name = '), "not valid TOML"),
    ],
)
def test_malformed_scene_names_the_key(tmp_path, replace, match):
    with pytest.raises(VolkitError, match=match):
        load_scene(_write(tmp_path, GOOD.replace(*replace)))


def test_unknown_scene_lists_presets():
    with pytest.raises(VolkitError, match="blobs"):
        load_scene("no_such_scene")


def test_cli_render_png_and_npy(tmp_path, capsys):
    png, npy = tmp_path / "a.png", tmp_path / "a.npy"
    assert main(["render", "blobs", "--size", "16x12", "--out", str(png), "--quiet"]) == 0
    assert main(["render", "blobs", "--size", "16x12", "--out", str(npy), "--quiet", "--step", "0.05"]) == 0
    import matplotlib.image as mpimg

    assert mpimg.imread(png).shape[:2] == (12, 16)
    ref = volkit.render(load_scene("blobs"), 16, 12, step=0.05)
    np.testing.assert_array_equal(np.load(npy), ref.radiance)
    assert "wrote" in capsys.readouterr().out


def test_cli_trace_writes_figure_csv_json_with_matching_pixel(tmp_path):
    out = tmp_path / "ray.png"
    assert main(["trace", "blobs", "--size", "20x20", "--pixel", "10,9", "--out", str(out), "--quiet"]) == 0
    data = json.loads(out.with_suffix(".json").read_text())
    np.testing.assert_allclose(data["L"], data["pixel_radiance"], atol=1e-12)
    assert out.exists() and out.with_suffix(".csv").read_text().count("\n") == data["samples"] + 1


def test_cli_errors_are_one_line_and_write_nothing(tmp_path):
    bad = tmp_path / "x.bmp"
    r = subprocess.run([sys.executable, "-m", "volkit.cli", "render", "blobs", "--size", "8x8", "--out", str(bad)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "unknown format" in r.stderr and "Traceback" not in r.stderr
    assert list(tmp_path.iterdir()) == []  # no half-written or temporary file left behind
    r = subprocess.run([sys.executable, "-m", "volkit.cli", "render", "nope", "--out", str(tmp_path / "y.png")],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "presets" in r.stderr and "Traceback" not in r.stderr


def test_atomic_write_leaves_old_file_on_failure(tmp_path):
    from volkit._io_util import atomic_path

    target = tmp_path / "f.txt"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            open(tmp, "w").write("half")
            raise RuntimeError("disk full")
    assert target.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_help_for_every_command():
    for cmd in ("render", "trace", "demo"):
        r = subprocess.run([sys.executable, "-m", "volkit.cli", cmd, "--help"], capture_output=True, text=True)
        assert r.returncode == 0 and "usage" in r.stdout


def test_post_stages():
    from volkit import post

    x = np.linspace(0, 1, 101)
    enc = post.srgb(x)
    # decode with the standard inverse curve (IEC 61966-2-1) and recover x
    dec = np.where(enc <= 0.04045, enc / 12.92, ((enc + 0.055) / 1.055) ** 2.4)
    np.testing.assert_allclose(dec, x, atol=1e-12)
    assert post.reinhard(np.array([1.0]))[0] == 0.5
    assert post.reinhard(np.array([4.0]), white=4.0)[0] == pytest.approx(1.0)
    np.testing.assert_allclose(post.exposure(1, stops=True)(np.array([0.25])), [0.5])
    assert post.to_uint8(np.array([0.0, 0.5, 1.0, np.nan])).tolist() == [0, 128, 255, 0]
