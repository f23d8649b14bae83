"""The CPU renderer's budget: absurd renders refused before they start, an override, a progress bar fit for logs."""

import io
import itertools

import numpy as np
import pytest

from volkit import Camera, Scene, TransferFunction, VolkitError, render
from volkit import _budget
from volkit.acquire import gaussian_blobs


@pytest.fixture(scope="module")
def scene():
    vol = gaussian_blobs(shape=(12, 12, 12))  # the box [-1, 1]^3
    return Scene(vol, TransferFunction.preset("fire", density=2.0), Camera(eye=(0, 0, 4), up=(0, 1, 0)))


def test_a_tiny_step_is_refused_instead_of_overflowing_to_an_empty_image(scene):
    # before: ceil(2 / 1e-20) overflowed the int64 interval count, no sample was taken and every pixel had T = 1
    with pytest.raises(VolkitError, match=r"more than 2\^53 samples on one ray.*half the voxel spacing"):
        render(scene, 8, 8, step=1e-20)


def test_a_huge_spacing_is_refused_not_rendered_empty(scene):
    big = scene.volume.replace(spacing=1e30)  # load() accepts it; with the scene's step of 0.02 the count overflows
    s = Scene(big, scene.transfer, Camera.orbit(target=big.center, distance=1e32))
    with pytest.raises(VolkitError, match=r"2\^53 samples"):
        render(s, 8, 8, step=0.02)


def test_hours_of_samples_are_refused_with_the_fix_and_the_override_named(scene):
    with pytest.raises(VolkitError, match=r"about (\S+) samples \(256x256 pixels, step 1e-05.*larger step "
                                          r"\(e\.g\. (\S+)\).*max_samples=.*VOLKIT_MAX_SAMPLES") as info:
        render(scene, 256, 256, step=1e-5)
    total = float(str(info.value).split("about ")[1].split(" ")[0])
    # no chord through [-1, 1]^3 exceeds its diagonal 2 sqrt(3): at most 65536 (3.47e5 + 2) samples = 2.3e10
    assert _budget.DEFAULT_MAX_SAMPLES < total <= 256 * 256 * (2 * np.sqrt(3) / 1e-5 + 2)
    # the suggested step fits the budget (estimate only: the render is not run here)
    fix = float(str(info.value).split("(e.g. ")[1].split(")")[0])
    o, d = scene.camera.rays(256, 256)
    per_ray = _budget.ray_samples(o.reshape(-1, 3), d.reshape(-1, 3), *scene.volume.bounds, fix)
    assert _budget.check_samples(per_ray, fix, 256, 256) <= _budget.DEFAULT_MAX_SAMPLES


def test_the_budget_can_be_raised_explicitly(scene, monkeypatch):
    with pytest.raises(VolkitError, match="budget of 100"):
        render(scene, 8, 8, max_samples=100)
    img = render(scene, 8, 8, max_samples=1e6)
    assert img.info["samples"] > 100
    monkeypatch.setenv("VOLKIT_MAX_SAMPLES", "100")
    with pytest.raises(VolkitError, match="budget of 100"):
        render(scene, 8, 8)
    assert render(scene, 8, 8, max_samples=float("inf")).info["samples"] == img.info["samples"]
    monkeypatch.setenv("VOLKIT_MAX_SAMPLES", "lots")
    with pytest.raises(VolkitError, match="VOLKIT_MAX_SAMPLES must be a number"):
        render(scene, 8, 8)
    with pytest.raises(VolkitError, match="max_samples must be a positive"):
        render(scene, 8, 8, max_samples=-1)


@pytest.mark.parametrize("step", [0.3, 0.05, 0.013])
def test_the_estimate_bounds_the_samples_taken(scene, step):
    # Without early termination a ray takes n = ceil(chord / step + u - 1e-9) samples (volkit.march); the estimate
    # ceil(chord / step) + 1 per hit ray is never below it and at most 2 above it.
    img = render(scene, 12, 10, step=step, threshold=0.0)
    o, d = scene.camera.rays(12, 10)
    est = _budget.ray_samples(o.reshape(-1, 3), d.reshape(-1, 3), *scene.volume.bounds, step)
    taken = img.samples.reshape(-1)
    assert np.all(taken <= est) and np.all(est <= taken + 2)
    assert np.count_nonzero(taken) > 0


def test_an_image_too_large_for_memory_is_refused_before_allocating(scene, monkeypatch):
    # before: a 20000x20000 render allocated about 9 GB over a minute, then MemoryError
    monkeypatch.setattr(_budget, "available_memory", lambda: 2**30)
    with pytest.raises(VolkitError, match=r"a 20000x20000 image needs about \d+\.\d GiB.*smaller image"):
        render(scene, 20000, 20000)


class _Clock:
    """perf_counter advancing 0.4 s per call: a render 'takes' seconds without waiting."""

    def __init__(self):
        self.ticks = itertools.count()

    def perf_counter(self):
        return 0.4 * next(self.ticks)


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_the_progress_bar_writes_plain_lines_to_a_log_and_redraws_on_a_terminal(monkeypatch):
    monkeypatch.setattr(_budget, "time", _Clock())
    for stream in (io.StringIO(), _Terminal()):
        bar = _budget.Progress(1000, True, stream=stream)
        for done in range(0, 1001, 50):
            bar.update(done)
        bar.close()
        text = stream.getvalue()
        assert "left" in text and "100%" in text.replace(" ", "").replace("100.0%", "100%")
        if isinstance(stream, _Terminal):
            assert text.count("\r") > 5 and text.endswith("\n")
        else:
            lines = text.splitlines()
            assert "\r" not in text and 5 <= len(lines) <= 11  # at most one line per tenth
            assert all(line.startswith("rendering") for line in lines)


def test_a_render_logs_progress_without_carriage_returns(scene, monkeypatch, capsys):
    monkeypatch.setattr(_budget, "time", _Clock())
    render(scene, 16, 16, chunk=16, progress=True)  # 16 chunks; stderr captured: not a terminal
    err = capsys.readouterr().err
    assert "\r" not in err and "rendering" in err and "left" in err
