"""Every lesson runs top to bottom as a script in quick mode and writes figures; each opens as a notebook."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from volkit.course.lessons import find_lessons, lesson_path, ray_animation, run_lesson

ROOT = Path(__file__).resolve().parents[1]
LESSONS = find_lessons(ROOT)


# This lesson runs as a notebook (jupytext -> nbclient, a real Jupyter kernel) instead of as a script: the same
# quick-mode run also proves a lesson opened as a notebook shows its figures inline (volkit.lesson leaves the
# kernel's inline backend alone).
NOTEBOOK_LESSON = "00_overview"


def run_as_notebook(path, out):
    """Convert ``path`` with jupytext and execute it in a Jupyter kernel in quick mode; like run_lesson's result."""
    import jupytext
    import nbformat
    from nbclient import NotebookClient
    from nbclient.exceptions import CellExecutionError

    folder = out / path.stem
    folder.mkdir(parents=True, exist_ok=True)
    nb = jupytext.read(path)
    client = NotebookClient(nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(ROOT)}})
    try:
        client.execute(env=dict(os.environ, VOLKIT_QUICK="1", VOLKIT_OUT=str(folder)))
        code, err = 0, ""
    except CellExecutionError as exc:
        code, err = 1, str(exc)
    nbformat.write(nb, str(out / f"{path.stem}.ipynb"))
    images = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if "image/png" in o.get("data", {})]
    return {"returncode": code, "stderr": err, "images": images,
            "figures": sorted(p for p in folder.glob("*.png"))}


@pytest.mark.slow
@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_lesson_runs_in_quick_mode(path, tmp_path, monkeypatch):
    """Each lesson runs and writes figures, and the figures pass the automatic checks of
    volkit.figures.figure_problems (no constant or NaN image panel, no overlapping or cut-off labels,
    balanced brackets in titles), which volkit.lesson writes beside each figure under VOLKIT_CHECK_FIGURES=1."""
    monkeypatch.setenv("VOLKIT_CHECK_FIGURES", "1")
    monkeypatch.delenv("VOLKIT_SHOW", raising=False)
    if path.stem == NOTEBOOK_LESSON:
        monkeypatch.delenv("MPLBACKEND", raising=False)  # the kernel's own default: inline
        res = run_as_notebook(path, tmp_path)
    else:
        res = run_lesson(path, quick=True, out=tmp_path, timeout=300)
    assert res["returncode"] == 0, f"{path.name} failed:\n{res['stderr'][-4000:]}"
    assert res["figures"], f"{path.name} wrote no figure into {tmp_path / path.stem}"
    for fig in res["figures"]:
        assert fig.stat().st_size > 0
    if path.stem == NOTEBOOK_LESSON:
        # One inline PNG per saved figure: lesson.save keeps them open and the inline backend shows them.
        assert len(res["images"]) == len(res["figures"]), (len(res["images"]), [p.name for p in res["figures"]])
    reports = sorted((tmp_path / path.stem).glob("*.problems.json"))
    assert {r.name.removesuffix(".problems.json") for r in reports} == {f.stem for f in res["figures"] if f.suffix == ".png"}
    problems = [f"{r.name.removesuffix('.problems.json')}: {p}" for r in reports for p in json.loads(r.read_text())["problems"]]
    assert not problems, f"{path.name}: {len(problems)} figure problem(s):\n" + "\n".join(problems[:40])


@pytest.mark.parametrize("path", LESSONS, ids=lambda p: p.stem)
def test_lesson_is_a_percent_format_notebook(path, tmp_path):
    text = path.read_text()
    assert "format_name: percent" in text and "# %% [markdown]" in text, f"{path.name} is not a jupytext percent-format file"
    out = tmp_path / f"{path.stem}.ipynb"
    if path == LESSONS[0]:  # the command an instructor types, once (starting jupytext costs about 5 s of CPU)
        subprocess.run([sys.executable, "-m", "jupytext", "--to", "ipynb", "-o", str(out), str(path)], check=True,
                       capture_output=True, timeout=120)
    else:  # the same conversion in this process: jupytext.read infers the percent format from the header
        import jupytext

        jupytext.write(jupytext.read(path), str(out), fmt="ipynb")
    nb = json.loads(out.read_text())
    kinds = {c["cell_type"] for c in nb["cells"]}
    assert {"markdown", "code"} <= kinds


def test_lesson_lookup(tmp_path):
    if LESSONS:
        first = LESSONS[0]
        assert lesson_path(int(first.name[:2]), ROOT) == first and lesson_path(first.stem, ROOT) == first
    import volkit

    with pytest.raises(volkit.VolkitError, match="no lesson"):
        lesson_path("99", ROOT)


def test_ray_animation_gif(tmp_path):
    path = ray_animation("blobs", size=(24, 24), out=tmp_path / "ray.gif", max_frames=5)
    from PIL import Image

    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 5


def test_ray_animation_mp4(tmp_path):
    """The lessons extra brings an ffmpeg (imageio-ffmpeg), so MP4 export works on a fresh machine."""
    import imageio_ffmpeg

    path = ray_animation("blobs", size=(24, 24), out=tmp_path / "ray.mp4", max_frames=6, fps=3)
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(path))
    assert frames == 6 and abs(seconds - 2.0) < 0.01, (frames, seconds)
    assert not list(tmp_path.glob(".ray.mp4.*"))  # no partial file left behind


def test_parameters_reach_the_lesson(tmp_path):
    """Instructor mode: scene, size and quick/full travel to the lesson through volkit.lesson.setup."""
    script = tmp_path / "lessons" / "42_probe.py"
    script.parent.mkdir()
    script.write_text(
        "import os\nimport matplotlib.pyplot as plt\nfrom volkit.lesson import setup\n"
        "lesson = setup('42_probe')\nfig = plt.figure()\n"
        "fig.suptitle(f'{lesson.scene} {lesson.quick} {os.environ.get(\"VOLKIT_SIZE\")}')\n"
        "print('PARAMS', lesson.scene, lesson.quick, os.environ.get('VOLKIT_SIZE'))\nlesson.save(fig, 'probe')\n")
    res = run_lesson(script, quick=False, out=tmp_path / "out", scene="fog", size=(320, 240), timeout=120)
    assert res["returncode"] == 0, res["stderr"]
    assert "PARAMS fog False 320x240" in res["stdout"]
    assert [p.name for p in res["figures"]] == ["probe.png"] and res["figures"][0].parent == tmp_path / "out" / "42_probe"
