"""The explorer's interaction costs (issue 14 item 6): a sample step, a slider drag, a control's full re-render.

Drives the explorer (``volkit.gpu.explore``) with synthetic matplotlib events on the Agg canvas, as a window
would deliver them, and reports the CPU time (``time.process_time``: llvmpipe renders in threads of this
process, so it counts the GPU render too) and the wall time of each interaction, medians of the repeats:

* ``sample step``: one right-arrow key press (the highlight moves, blitted);
* ``slider motion``: one mouse motion while the step slider is dragged (a preview render, blitted);
* ``slider release``: the mouse release that ends the drag (the full-size render and the full drawing);
* ``control change``: a radio button (the reconstruction filter): a full-size render and drawing;
* ``orbit motion`` and ``tf point motion``: one mouse motion while the image or a transfer-function point is
  dragged (previews, as the slider's), where the explorer has them.

Run it on two trees to compare them side by side (``PYTHONPATH=TREE python benchmarks/bench_explore.py``):
it uses only events, so it measures any version of the explorer the same way.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path



def _timed(fn):
    c, w = time.process_time(), time.perf_counter()
    fn()
    return time.process_time() - c, time.perf_counter() - w


def _mouse(ex, name, ax, fx, fy, button=1, data=True):
    """A mouse event at data coordinates of ``ax`` (axes fractions with ``data=False``; a slider's data are its
    values)."""
    from matplotlib.backend_bases import MouseEvent

    x, y = (ax.transData if data else ax.transAxes).transform((fx, fy))
    event = MouseEvent(name, ex.fig.canvas, x, y, button=button)
    ex.fig.canvas.callbacks.process(name, event)


def run(scene="blobs", size=384, repeats=5):
    """Measure each interaction ``repeats`` times; return the medians (CPU and wall seconds) as a dict.

    Parameters
    ----------
    scene : str
        A scene preset.
    size : int
        The explorer's image side.
    repeats : int

    Returns
    -------
    dict
        ``{interaction: {"cpu_ms": median, "wall_ms": median}}``.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backend_bases import KeyEvent

    import volkit
    from volkit.gpu.explore import Explorer

    ex = Explorer(volkit.load_scene(scene), size, size, seed=3)
    ex.select_pixel(size // 2, size // 2)
    ex.fig.canvas.draw()
    canvas = ex.fig.canvas
    times = {k: [] for k in ("sample step", "slider motion", "slider release", "control change", "orbit motion",
                             "tf point motion")}
    key = lambda: canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", canvas, "right"))
    for r in range(repeats + 1):  # the first round warms shaders and caches: dropped
        got = {"sample step": [_timed(key) for _ in range(4)][1:]}  # the first step after a drawing captures
        slider = ex.w_step.ax
        _mouse(ex, "button_press_event", slider, 0.30, 0.5, data=False)
        got["slider motion"] = [_timed(lambda f=f: _mouse(ex, "motion_notify_event", slider, f, 0.5, data=False))
                                for f in (0.32, 0.34, 0.36, 0.38)]
        got["slider release"] = [_timed(lambda: _mouse(ex, "button_release_event", slider, 0.38, 0.5, data=False))]
        labels = [t.get_text() for t in ex.w_filter.labels]
        target = labels.index("catmull_rom" if ex.reconstruct == "trilinear" else "trilinear")
        got["control change"] = [_timed(lambda: ex.w_filter.set_active(target))]
        if hasattr(ex, "orbit"):
            img = ex.ax_img
            _mouse(ex, "button_press_event", img, 0.5, 0.5, data=False)
            got["orbit motion"] = [_timed(lambda f=f: _mouse(ex, "motion_notify_event", img, f, 0.5, data=False))
                                   for f in (0.55, 0.6, 0.65, 0.7)]
            _mouse(ex, "button_release_event", img, 0.7, 0.5, data=False)
            ed = ex.tf_editor
            i = len(ed.values) - 1
            _mouse(ex, "button_press_event", ed.ax, ed.values[i], ed.sigma_t[i])
            top = ed.sigma_t[i]
            got["tf point motion"] = [_timed(lambda f=f: _mouse(ex, "motion_notify_event", ed.ax, ed.values[i], f * top))
                                      for f in (0.9, 0.8, 0.7, 0.6)]
            _mouse(ex, "button_release_event", ed.ax, ed.values[i], 0.6 * top)
        if r:
            for k, v in got.items():
                times[k].extend(v)
    ex.close()
    return {k: {"cpu_ms": 1e3 * statistics.median(c for c, _ in v), "wall_ms": 1e3 * statistics.median(w for _, w in v),
                "n": len(v)} for k, v in times.items() if v}


def main(argv=None):
    """Print the table (and write JSON with ``--json``).

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
    """
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--scene", default="blobs")
    p.add_argument("--size", type=int, default=384)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", default=None, help="write the medians to this file")
    args = p.parse_args(argv)
    res = run(args.scene, args.size, args.repeats)
    print(f"explorer {args.scene} {args.size}x{args.size}: median of the repeats")
    print(f"{'interaction':18}{'CPU ms':>10}{'wall ms':>10}{'n':>5}")
    for k, v in res.items():
        print(f"{k:18}{v['cpu_ms']:>10.1f}{v['wall_ms']:>10.1f}{v['n']:>5}")
    if args.json:
        Path(args.json).write_text(json.dumps(res, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
