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


# ------------------------------------------------------------------ issue 11: every key honoured or refused

FILE_SCENE = """
[volume]
file = "v.npz"
[transfer]
preset = "ramp"
density = 0.5
[camera]
fov = 30
"""


def _volume_file(tmp_path, extent=200.0):
    """A 16^3 blob 200 units across, with its origin away from 0 (like a head in millimetres)."""
    from volkit import Volume
    from volkit.io import save

    x = np.linspace(-1, 1, 16)
    X, Y, Z = np.meshgrid(x, x, x, indexing="ij")
    vol = Volume(np.exp(-3 * (X**2 + Y**2 + Z**2)), spacing=extent / 15, origin=(-40.0, 30.0, 500.0))
    save(vol, tmp_path / "v.npz")
    return vol


def test_a_file_scene_without_an_eye_frames_the_volume(tmp_path):
    # before: the default eye (0, 0, 4) sat inside a 200-unit volume: a flat grey image
    vol = _volume_file(tmp_path)
    scene = load_scene(_write(tmp_path, FILE_SCENE))
    cam = scene.camera
    lower, upper = vol.bounds
    assert np.any(cam.eye < lower) or np.any(cam.eye > upper)  # the eye is outside the box
    np.testing.assert_allclose(cam.target, vol.center)
    # every corner of the box projects inside the view: the angle to the view axis is below fov / 2 (15 degrees)
    corners = np.array([[a, b, c] for a in (lower[0], upper[0]) for b in (lower[1], upper[1]) for c in (lower[2], upper[2])])
    rays = corners - cam.eye
    cos = rays @ cam.forward / np.linalg.norm(rays, axis=1)
    assert np.all(np.degrees(np.arccos(cos)) < 15.0)
    img = volkit.render(scene, 24, 24)
    # the blob in the middle, background at the border
    assert img.transmittance[12, 12] < 0.9 and img.transmittance[0, 0] == 1.0


@pytest.mark.parametrize("text, match", [
    ('[volume.options]\nframes = 2', r"unknown key\(s\) \['frames'\] in \[volume.options\].*'frame'"),
    ('[volume.options]\nframe = 1.7', r"frame must be a whole number"),
    ('[camera.orbit]\ndistance = "far"', r"camera.orbit.distance must be a number, got 'far'"),
    ('[camera.orbit]\ndistanse = 4', r"unknown key\(s\) \['distanse'\] in \[camera.orbit\]"),
    ('[render]\nwidth = 48.5', r"render.width must be a whole number, got 48.5"),
    ('[render]\nheight = 0', r"render.height must be >= 1"),
    ('[render]\nstep = 0', r"render.step must be a positive finite number, got 0"),
    ('[render]\nthreshold = "low"', r"render.threshold must be a number"),
    ('[render]\nthreshold = 1.5', r"render.threshold must be in \[0, 1\)"),
    ('[render]\npost = "bogus"', r"render.post: unknown post"),
    ('[render]\nmarch = "euler"', r"render.march: unknown"),
    ('[render]\nseed = -1', r"render.seed must be >= 0"),
    ('[[lights]]\ntype = "point"\nposition = [0, 0, 3]\nintensity = [1, 1, 1]', r"\[\[lights\]\].*no albedo.*albedo = 0.8"),
])
def test_scene_keys_are_honoured_or_refused_by_name(tmp_path, text, match):
    _volume_file(tmp_path)
    doc = FILE_SCENE + text + "\n"  # FILE_SCENE ends with [camera]: a [camera.orbit] table extends it
    with pytest.raises(VolkitError, match=match):
        load_scene(_write(tmp_path, doc))


def test_render_post_from_the_scene_file_is_applied(tmp_path):
    # before: [render] post was accepted and never used
    from volkit import post

    _volume_file(tmp_path)
    scene = load_scene(_write(tmp_path, FILE_SCENE + '[render]\npost = "reinhard"\n'))
    img = volkit.render(scene, 8, 8)
    np.testing.assert_array_equal(img.display, post.POSTS["reinhard"](img.radiance))
    assert not np.array_equal(img.display, post.default(img.radiance))


def test_eye_far_away_is_not_called_parallel():
    from volkit import Camera

    with pytest.raises(VolkitError, match="too far from the target") as info:
        Camera(eye=(1e308, -1e308, 0.0))
    assert "parallel" not in str(info.value)


def test_cli_prints_unexpected_and_multi_line_errors_and_warnings_on_one_line(tmp_path, capsys, monkeypatch):
    import warnings

    from volkit import cli

    def boom(args):
        raise RuntimeError("first line\nsecond line")

    args = cli.build_parser().parse_args(["scenes"])
    args.func = boom  # a command that fails in a way no check anticipated
    monkeypatch.setattr(cli, "build_parser", lambda: type("P", (), {"parse_args": lambda self, argv: args})())
    assert main(["scenes"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "RuntimeError: first line second line" in err and "Traceback" not in err

    def warns(args):
        warnings.warn("a warning\nover two lines", UserWarning)
        return 0

    args.func = warns
    assert main(["scenes"]) == 0
    err = capsys.readouterr().err
    assert err == "volkit: warning: a warning over two lines\n"


def test_sigterm_during_a_save_leaves_no_part_file(tmp_path):
    # before: the temporary .NAME.part file of an interrupted save stayed behind, hidden
    script = (
        "import sys, time\n"
        "from volkit._io_util import atomic_path\n"
        "with atomic_path(sys.argv[1]) as tmp:\n"
        "    open(tmp, 'w').write('half')\n"
        "    print('ready', flush=True)\n"
        "    time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", script, str(tmp_path / "out.png")], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ready"
        assert any(p.name.endswith(".part.png") for p in tmp_path.iterdir())
        proc.terminate()  # SIGTERM
        assert proc.wait(timeout=30) == 128 + 15
    finally:
        proc.kill() if proc.poll() is None else None
    assert list(tmp_path.iterdir()) == []
