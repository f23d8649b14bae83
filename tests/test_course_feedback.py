"""The feedback helpers: they pass what is right, and their failure messages locate what is wrong."""

import re

import numpy as np
import pytest

import volkit
from volkit.course import feedback as fb


def test_assert_close_names_the_first_and_worst_entries():
    pts = np.arange(30.0).reshape(10, 3)
    expected = pts.sum(axis=1)
    actual = expected.copy()
    actual[2] += 0.5
    actual[7] += 3.0
    fb.assert_close(expected + 1e-13, expected, atol=1e-12)
    with pytest.raises(AssertionError) as info:
        fb.assert_close(actual, expected, atol=1e-9, inputs=pts, input_names=["point"], name="f(points)")
    msg = str(info.value)
    assert "2 of 10 entries" in msg
    rows = [ln.split() for ln in msg.splitlines()[3:]]
    assert rows[0][0] == "2" and rows[1][0] == "7"  # first failing entry, then the worst
    assert "(6, 7, 8)" in msg  # the input of entry 2
    with pytest.raises(AssertionError, match="shape"):
        fb.assert_close(np.zeros(3), np.zeros(4))
    with pytest.raises(AssertionError, match="1 of 3"):
        fb.assert_close([0.0, np.nan, 0.0], np.zeros(3), atol=1.0)


def test_first_divergence_of_a_ray_march():
    scene = volkit.load_scene("blobs")
    o, d = scene.camera.ray(12, 12, 24, 24)
    good = volkit.trace(scene, o, d, step=0.05, threshold=0.0)
    wrong = volkit.trace(scene, o, d, step=0.05, threshold=0.0, march="left_riemann")  # samples at interval starts
    assert fb.first_divergence(good, good) is None
    i = fb.first_divergence(good, wrong)
    assert i == 0  # the very first sample is at the wrong place
    with pytest.raises(AssertionError) as info:
        fb.assert_march_matches(good, wrong, name="march")
    msg = str(info.value)
    assert "sample 0" in msg and "t exp" in msg and "contrib act" in msg and "0 <" in msg
    # A record that stops early diverges where it stops.
    short = {k: getattr(good, k)[:10] for k in ("t", "dt", "transmittance", "contribution", "radiance")}
    assert fb.first_divergence(good, short) == 10


def test_difference_picture_is_written(tmp_path, monkeypatch):
    monkeypatch.setenv("VOLKIT_FEEDBACK_DIR", str(tmp_path))
    e = np.zeros((8, 8, 3))
    a = e.copy()
    a[2, 5] = 0.25
    fb.assert_images_close(e, e, atol=0)
    with pytest.raises(AssertionError) as info:
        fb.assert_images_close(a, e, atol=1e-3, name="my render")
    msg = str(info.value)
    assert "pixel x=5, y=2" in msg
    path = fb.FIGURE_LINE.search(msg).group(1)
    assert path.startswith(str(tmp_path)) and open(path, "rb").read(8) == b"\x89PNG\r\n\x1a\n"


def test_t_test_accepts_a_right_mean_and_rejects_a_biased_one(tmp_path, monkeypatch):
    monkeypatch.setenv("VOLKIT_FEEDBACK_DIR", str(tmp_path))
    rng = np.random.default_rng(0)
    x = rng.exponential(2.0, size=4000)  # mean 2, standard error 2 / sqrt(4000) = 0.032
    assert fb.t_test(x, 2.0) > 1e-3
    # A bias of 0.2 is 6 standard errors: p ~ 1e-9, far below alpha = 1e-3.
    with pytest.raises(AssertionError) as info:
        fb.t_test(x + 0.2, 2.0, name="biased estimator")
    msg = str(info.value)
    assert re.search(r"p = [0-9.e-]+ < alpha", msg) and fb.FIGURE_LINE.search(msg)


def test_chi_square_accepts_the_right_density_and_rejects_another(tmp_path, monkeypatch):
    monkeypatch.setenv("VOLKIT_FEEDBACK_DIR", str(tmp_path))
    rng = np.random.default_rng(1)
    edges = np.linspace(0, 1, 21)
    probs = np.diff(edges ** 2)  # density 2x on [0, 1]
    good = np.histogram(np.sqrt(rng.uniform(size=20000)), edges)[0]  # inverse-CDF sampling of 2x
    assert fb.chi_square(good, probs) > 1e-3
    uniform = np.histogram(rng.uniform(size=20000), edges)[0]  # the wrong density
    with pytest.raises(AssertionError, match="chi-square test rejects"):
        fb.chi_square(uniform, probs, name="uniform instead of 2x")
    with pytest.raises(AssertionError, match="probability 0"):
        fb.chi_square([5, 5], [1.0, 0.0])


def test_float32_results_are_named():
    """Errors of float32 rounding's size say "float64 expected"; slips of the formula and float64 rounding do not."""
    rng = np.random.default_rng(12)
    expected = rng.uniform(0.5, 3.0, size=200)
    as32 = expected.astype(np.float32)
    with pytest.raises(AssertionError, match="float32: float64 expected"):
        fb.assert_close(as32, expected, atol=1e-12)
    # float32 rounding carried back into float64 (a float32 intermediate): errors ~ 6e-8 of the values
    with pytest.raises(AssertionError, match="match float32 rounding: float64 expected"):
        fb.assert_close(as32.astype(np.float64), expected, atol=1e-12)
    wrong = expected.copy()
    wrong[3] *= 1.01  # a real mistake: 1 % of the value
    with pytest.raises(AssertionError) as info:
        fb.assert_close(wrong, expected, atol=1e-12)
    assert "float64 expected" not in str(info.value)
    with pytest.raises(AssertionError) as info:  # 100 float64 ulps: far below float32's 2^-23
        fb.assert_close(expected * (1 + 100 * np.finfo(float).eps), expected, atol=0.0)
    assert "float64 expected" not in str(info.value)
    image = rng.uniform(size=(8, 8, 3))
    with pytest.raises(AssertionError, match="float64 expected"):
        fb.assert_images_close(image.astype(np.float32).astype(np.float64), image, atol=1e-12, name="float32 image")


def test_a_float32_trilinear_is_told_float64_expected(tmp_path):
    import subprocess
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    text = (root / "solutions" / "ex01_trilinear.py").read_text()
    old = "    data = volume.data\n"
    assert old in text
    (tmp_path / "ex01_trilinear.py").write_text(text.replace(old, "    data = volume.data.astype(np.float32)\n"
                                                                   "    points = points.astype(np.float32)\n", 1))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                           f"--impl={tmp_path}", str(root / "tests" / "exercises" / "test_ex01_trilinear.py"),
                           "-k", "affine"], cwd=root, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 1 and "float64 expected" in proc.stdout, proc.stdout[-3000:]


def test_a_march_that_takes_no_sample_is_reported_not_crashed():
    """A student march that stops at once (0 samples) against a reference with samples, and two empty records."""
    from volkit.course.feedback import assert_march_matches, first_divergence

    def rec(n):
        return {"t": np.arange(n, dtype=float), "dt": np.ones(n), "transmittance": np.ones(n),
                "contribution": np.zeros((n, 3)), "radiance": np.zeros((n, 3))}

    assert first_divergence(rec(3), rec(0)) == 0  # the lengths differ from the first sample on
    assert first_divergence(rec(0), rec(0)) is None
    with pytest.raises(AssertionError, match="0 samples, expected 3"):
        assert_march_matches(rec(3), rec(0))
