"""``volkit lesson N|all``: run lessons as scripts, and the instructor's ray-marching animation.

A lesson is a jupytext percent-format script ``lessons/NN_<topic>.py``
(markdown cells plus code) that runs top to bottom with plain ``python`` and
opens as a notebook (``jupytext --to ipynb``). It reads its parameters from
the environment through :func:`volkit.lesson.setup`; :func:`run_lesson`
sets them:

``VOLKIT_QUICK=1``  quick mode (smaller images, fewer samples: what CI runs)
``VOLKIT_OUT``      ``<out>/<lesson>``, where the figures go
``VOLKIT_SCENE``    the scene preset or TOML file, for lessons that take one
``VOLKIT_SIZE``     an image size the lesson may use instead of its default

Instructor demo mode is the same lessons at full quality (no ``--quick``),
with the scene and size of the instructor's choice, plus
:func:`ray_animation`: a GIF (or MP4 with ffmpeg) of one pixel's ray being
marched sample by sample, for slides.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from .._errors import VolkitError
from .impl import repo_root

__all__ = ["find_lessons", "lesson_path", "run_lesson", "ray_animation"]

_LESSON = re.compile(r"^(\d\d)_[A-Za-z0-9_]+\.py$")


def find_lessons(root=None) -> list[Path]:
    """The lesson files ``lessons/NN_<topic>.py``, in order.

    Parameters
    ----------
    root : str or Path, optional
        The course folder holding ``lessons/`` (default :func:`volkit.course.impl.repo_root`).

    Returns
    -------
    list of Path
        The lessons sorted by name (so by number); empty without a ``lessons/`` folder.
    """
    d = Path(root or repo_root()) / "lessons"
    return sorted(p for p in d.glob("*.py") if _LESSON.match(p.name)) if d.is_dir() else []


def lesson_path(which, root=None) -> Path:
    """A lesson by number (``5``, ``"05"``), by name (``"05_ray_marching"``) or by path.

    Parameters
    ----------
    which : int, str or Path
        The number, the name (stem or file name) or the path of an existing ``.py`` file.
    root : str or Path, optional
        The course folder holding ``lessons/`` (default :func:`volkit.course.impl.repo_root`).

    Returns
    -------
    Path
        The lesson file.

    Raises
    ------
    volkit.VolkitError
        When no lesson matches (the message lists the lessons).
    """
    p = Path(str(which))
    if p.suffix == ".py" and p.exists():
        return p
    lessons = find_lessons(root)
    for q in lessons:
        if str(which) in (q.stem, q.name) or (str(which).isdigit() and int(q.name[:2]) == int(which)):
            return q
    names = ", ".join(q.stem for q in lessons) or "none"
    raise VolkitError(f"no lesson {which!r}; lessons: {names}")


def run_lesson(path, *, quick=False, out="out", scene=None, size=None, timeout=None, show=False) -> dict:
    """Run one lesson as a script in a subprocess; returns its status, time and the figures it wrote.

    Parameters
    ----------
    path : str or Path
        The lesson file; it runs from the course folder (the lesson folder's parent).
    quick : bool
        Quick mode (``VOLKIT_QUICK=1``: small sizes, for CI).
    out : str or Path
        Output folder; figures go to ``<out>/<lesson name>/`` (``VOLKIT_OUT``).
    scene : str, optional
        A preset or TOML scene for the lesson (``VOLKIT_SCENE``).
    size : int, str or (int, int), optional
        The main image size (``VOLKIT_SIZE``, e.g. ``320x240``).
    timeout : float, optional
        Seconds before the lesson is stopped (returncode -1).
    show : bool
        Keep figures open (``VOLKIT_SHOW=1``); otherwise matplotlib runs headless on Agg.

    Returns
    -------
    dict
        ``lesson`` (name), ``returncode``, ``seconds``, ``figures`` (the image and video files it wrote or
        changed, sorted), ``stdout`` and ``stderr``.
    """
    path = Path(path).resolve()
    folder = Path(out).resolve() / path.stem
    folder.mkdir(parents=True, exist_ok=True)
    before = {p: p.stat().st_mtime_ns for p in folder.glob("*")}
    env = dict(os.environ, VOLKIT_QUICK="1" if quick else "0", VOLKIT_OUT=str(folder), VOLKIT_SHOW="1" if show else "0",
               PYTHONPATH=os.pathsep.join([str(Path(__file__).resolve().parents[2]), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep))
    if not show:
        env["MPLBACKEND"] = "Agg"
    if scene:
        env["VOLKIT_SCENE"] = str(scene)
    if size:
        env["VOLKIT_SIZE"] = str(size if isinstance(size, (int, str)) else f"{size[0]}x{size[1]}")
    t0 = time.monotonic()
    try:
        proc = subprocess.run([sys.executable, str(path)], cwd=path.parent.parent, env=env, capture_output=True, text=True,
                              timeout=timeout)
        code, stdout, stderr = proc.returncode, proc.stdout, proc.stderr
    except subprocess.TimeoutExpired as exc:
        code, stdout, stderr = -1, exc.stdout or "", f"timed out after {timeout} s"
        stdout = stdout.decode() if isinstance(stdout, bytes) else stdout
    figures = sorted(p for p in folder.glob("*") if p.is_file() and p.suffix in (".png", ".gif", ".mp4", ".svg", ".pdf")
                     and before.get(p) != p.stat().st_mtime_ns)
    return {"lesson": path.stem, "returncode": code, "seconds": time.monotonic() - t0, "figures": figures,
            "stdout": stdout, "stderr": stderr}


def _find_ffmpeg() -> bool:
    """Point matplotlib at an ffmpeg: the one on the PATH, else imageio-ffmpeg's bundled binary."""
    from matplotlib import animation, rcParams

    if animation.FFMpegWriter.isAvailable():
        return True
    try:
        import imageio_ffmpeg
    except ImportError:
        return False
    try:
        rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError:  # no binary for this platform
        return False
    return animation.FFMpegWriter.isAvailable()


def ray_animation(scene="blobs", pixel=None, size=(96, 96), out="out/ray_march.gif", *, max_frames=48, fps=6,
                  step=None, threshold=None) -> Path:
    """Animate one pixel's ray being marched front to back (slide 36), frame by frame.

    Left: the render with the pixel marked. Right: sigma_t, T, the
    contribution of each sample and the radiance gathered so far, drawn up to
    the current sample (every sample, or evenly spaced ones if there are more
    than ``max_frames``). Writes a GIF (matplotlib's PillowWriter) or, for an
    ``.mp4`` path, an H.264 MP4 (ffmpeg on the PATH, or the binary that the
    ``imageio-ffmpeg`` package of the lessons extra ships).

    Parameters
    ----------
    scene : str, Path or volkit.Scene
        A preset name, a TOML path or a scene (default ``"blobs"``).
    pixel : (x, y), optional
        The pixel whose ray is animated (default the image centre); it must hit the volume.
    size : (int, int)
        Image width and height (default 96 x 96).
    out : str or Path
        The ``.gif`` or ``.mp4`` file to write (atomically).
    max_frames : int
        Most frames (default 48); longer rays show evenly spaced samples.
    fps : int
        Frames per second (default 6).
    step, threshold : float, optional
        Render and trace with this step and early-termination threshold (default: the renderer's).

    Returns
    -------
    Path
        The animation written.
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib import animation

    from .. import load_scene, render, trace_pixel
    from .._io_util import atomic_path
    from ..figures import mark_pixel

    sc = load_scene(scene) if isinstance(scene, (str, Path)) else scene
    w, h = size
    x, y = pixel if pixel is not None else (w // 2, h // 2)
    kw = {}
    if step is not None:
        kw["step"] = step
    if threshold is not None:
        kw["threshold"] = threshold
    image = render(sc, w, h, progress=False, **kw)
    rec = trace_pixel(sc, x, y, w, h, **kw)
    n = len(rec)
    if n == 0:
        raise VolkitError(f"pixel ({x}, {y}) misses the volume: nothing to animate; pick a pixel on the object")
    frames = np.unique(np.linspace(0, n - 1, min(n, int(max_frames))).round().astype(int))
    fig = plt.figure(figsize=(10, 5), constrained_layout=True)
    gs = fig.add_gridspec(4, 2, width_ratios=[1, 1.2])
    ax_img = fig.add_subplot(gs[:, 0])
    ax_img.imshow(image.display, interpolation="nearest")
    mark_pixel(ax_img, x, y)
    ax_img.set_axis_off()
    axes = [fig.add_subplot(gs[i, 1]) for i in range(4)]
    labels = [r"$\sigma_t$", "T after sample", r"$T\,(1-b)\,L_v$", "L so far"]
    t = rec.t
    series = [rec.sigma_t, rec.transmittance, rec.contribution, rec.radiance]
    colours = ("tab:red", "tab:green", "tab:blue")
    for ax, lab, s in zip(axes, labels, series):
        ax.set_xlim(rec.t_enter, rec.t_exit)
        lo, hi = float(np.min(s)), float(np.max(s))
        ax.set_ylim(min(0.0, lo) - 0.05 * (hi - lo + 1e-12), hi + 0.05 * (hi - lo + 1e-12))
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t along the ray")

    def draw(k):
        i = int(frames[k])
        for ax in axes:
            for artist in list(ax.lines):
                artist.remove()
        axes[0].plot(t[: i + 1], rec.sigma_t[: i + 1], ".-", color="k", ms=3, lw=1)
        axes[1].plot(t[: i + 1], rec.transmittance[: i + 1], ".-", color="tab:blue", ms=3, lw=1)
        for c in range(3):
            axes[2].plot(t[: i + 1], rec.contribution[: i + 1, c], ".-", color=colours[c], ms=3, lw=1)
            axes[3].plot(t[: i + 1], rec.radiance[: i + 1, c], "-", color=colours[c], lw=1.5)
        for ax in axes:
            ax.axvline(t[i], color="orange", lw=1.2)
        ax_img.set_title(f"pixel ({x}, {y}): sample {i} of 0..{n - 1}\nT = {rec.transmittance[i]:.3f}, "
                         f"L = ({', '.join(f'{v:.3f}' for v in rec.radiance[i])})")
        return axes

    anim = animation.FuncAnimation(fig, draw, frames=len(frames), blit=False)
    out = Path(out)
    if out.suffix.lower() == ".gif":
        writer = animation.PillowWriter(fps=fps)
    elif out.suffix.lower() == ".mp4":
        if not _find_ffmpeg():
            plt.close(fig)
            raise VolkitError("MP4 export needs ffmpeg: install the lessons extra (pip install 'volkit[lessons]', "
                              "which brings imageio-ffmpeg's binary) or put ffmpeg on the PATH; or write a .gif")
        writer = animation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    else:
        plt.close(fig)
        raise VolkitError(f"animation output {str(out)!r} must end in .gif or .mp4")
    with atomic_path(out) as tmp:
        anim.save(tmp, writer=writer, dpi=80)
    plt.close(fig)
    return out
