"""The explorer's interaction costs (issue 14 item 6): a sample step, the drags, and the full update after a control.

Drives the explorer (``volkit.gpu.explore``) with synthetic matplotlib events on the Agg canvas, as a window
would deliver them, and reports the CPU time (``time.process_time``: llvmpipe renders in threads of this
process, so it counts the GPU render too), the part of it spent in the GPU render (``render`` CPU ms) and the
wall time of each interaction, medians of the repeats:

* ``sample step``: one right-arrow key press (the highlight moves, blitted);
* ``slider motion``, ``orbit motion``, ``tf point motion``: one mouse motion while the step slider, the image or a
  transfer-function point is dragged (a reduced-size preview);
* the full updates after a control change (a full-size render, the ray re-traced, the window brought up to date):
  ``slider release`` (the release that ends a drag of the step slider), ``tf point release`` (the release of a
  dragged transfer-function point), ``radio button`` (the classification, post <-> pre: renders of equal cost),
  ``check box`` (hardware filtering), ``preset button`` (the transfer-function preset: the editor reloads too) and
  ``pixel click`` (a new ray traced and plotted, no render).

``--before REF`` runs the same measurements on the explorer of git revision ``REF`` too (its files exported into a
temporary folder and put first on the path of a child process), alternating the two trees round by round, and
prints them side by side: this file drives the explorer through events and public attributes only, so it measures
any version the same way.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
STEPS = ("sample step", "slider motion", "orbit motion", "tf point motion")
UPDATES = ("slider release", "tf point release", "radio button", "check box", "preset button", "pixel click")


class _Clock:
    """CPU and wall time of a call, and the CPU time spent in the explorer's GPU renders meanwhile."""

    def __init__(self, module):
        self.render_cpu = 0.0
        render = module.render

        def timed_render(*args, **kwargs):
            c = time.process_time()
            try:
                return render(*args, **kwargs)
            finally:
                self.render_cpu += time.process_time() - c

        module.render = timed_render

    def __call__(self, fn):
        self.render_cpu = 0.0
        c, w = time.process_time(), time.perf_counter()
        fn()
        return time.process_time() - c, self.render_cpu, time.perf_counter() - w


def _mouse(ex, name, ax, fx, fy, button=1, data=True):
    """A mouse event at data coordinates of ``ax`` (axes fractions with ``data=False``; a slider's data are its
    values)."""
    from matplotlib.backend_bases import MouseEvent

    x, y = (ax.transData if data else ax.transAxes).transform((fx, fy))
    event = MouseEvent(name, ex.fig.canvas, x, y, button=button)
    ex.fig.canvas.callbacks.process(name, event)


def _click_label(ex, radio, label):
    """A click on a radio or check button's label, through the canvas."""
    from matplotlib.backend_bases import MouseEvent

    text = radio.labels[[t.get_text() for t in radio.labels].index(label)]
    canvas = ex.fig.canvas
    x, y = text.get_window_extent(canvas.get_renderer()).get_points().mean(axis=0)
    for name in ("button_press_event", "button_release_event"):
        canvas.callbacks.process(name, MouseEvent(name, canvas, x, y, button=1))


def run(scene="blobs", size=384, repeats=5):
    """Measure each interaction ``repeats`` times; return the medians as a dict.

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
        ``{interaction: {"cpu_ms", "render_ms", "wall_ms", "n"}}``: medians of the CPU time, of its part in the GPU
        render, and of the wall time.
    """
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.backend_bases import KeyEvent

    import volkit
    import volkit.gpu.explore as module

    clock = _Clock(module)
    ex = module.Explorer(volkit.load_scene(scene), size, size, seed=3)
    ex.select_pixel(size // 2, size // 2)
    ex.fig.canvas.draw()
    canvas = ex.fig.canvas
    times = {k: [] for k in STEPS + UPDATES}
    key = lambda: canvas.callbacks.process("key_press_event", KeyEvent("key_press_event", canvas, "right"))
    presets = [t.get_text() for t in ex.w_preset.labels]
    for r in range(repeats + 1):  # the first round warms shaders and caches: dropped
        got = {"sample step": [clock(key) for _ in range(4)][1:]}  # the first step after a control captures (old trees)
        slider = ex.w_step.ax
        _mouse(ex, "button_press_event", slider, 0.30, 0.5, data=False)
        got["slider motion"] = [clock(lambda f=f: _mouse(ex, "motion_notify_event", slider, f, 0.5, data=False))
                                for f in (0.32, 0.34, 0.36, 0.38)]
        got["slider release"] = [clock(lambda: _mouse(ex, "button_release_event", slider, 0.38, 0.5, data=False))]
        got["radio button"] = [clock(lambda: _click_label(ex, ex.w_classify, "pre" if ex.classify == "post" else "post"))]
        got["check box"] = [clock(lambda: _click_label(ex, ex.w_hw, "hardware filter"))]
        img = ex.ax_img
        _mouse(ex, "button_press_event", img, 0.5, 0.5, data=False)
        got["orbit motion"] = [clock(lambda f=f: _mouse(ex, "motion_notify_event", img, f, 0.5, data=False))
                               for f in (0.55, 0.6, 0.65, 0.7)]
        _mouse(ex, "button_release_event", img, 0.7, 0.5, data=False)
        ed = ex.tf_editor
        i = int(max(range(len(ed.values)), key=lambda k: ed.sigma_t[k]))  # the highest point: the drag moves it
        _mouse(ex, "button_press_event", ed.ax, ed.values[i], ed.sigma_t[i])
        top = ed.sigma_t[i]
        got["tf point motion"] = [clock(lambda f=f: _mouse(ex, "motion_notify_event", ed.ax, ed.values[i], f * top))
                                  for f in (0.9, 0.8, 0.7, 0.6)]
        got["tf point release"] = [clock(lambda: _mouse(ex, "button_release_event", ed.ax, ed.values[i], 0.6 * top))]
        got["preset button"] = [clock(lambda: _click_label(ex, ex.w_preset, "scene" if ex.preset != "scene"
                                                           else presets[1 + r % (len(presets) - 1)]))]
        xy = (size // 2 + (r % 2) * (size // 8), size // 2)
        got["pixel click"] = [clock(lambda: _mouse(ex, "button_press_event", img, *xy) or
                                    _mouse(ex, "button_release_event", img, *xy))]
        if r:
            for k, v in got.items():
                times[k].extend(v)
    ex.close()
    med = lambda v, i: 1e3 * statistics.median(x[i] for x in v)
    return {k: {"cpu_ms": med(v, 0), "render_ms": med(v, 1), "wall_ms": med(v, 2), "n": len(v)}
            for k, v in times.items() if v}


def _child(tree, args, out, script):
    env = dict(os.environ, PYTHONPATH=str(tree))
    cmd = [sys.executable, str(script), "--scene", args.scene, "--size", str(args.size),
           "--repeats", str(args.repeats), "--json", str(out), "--quiet"]
    subprocess.run(cmd, env=env, check=True, cwd=tree)
    return json.loads(Path(out).read_text())


def _export(ref, folder):
    """The tracked files of git revision ``ref`` of this repository, written under ``folder``."""
    folder.mkdir(parents=True)
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], check=True, capture_output=True).stdout
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive, check=True)
    return folder


def _table(columns):
    """Print the medians of each tree (its name -> list of run() results, one per round) side by side."""
    names = list(columns)
    merged = {}
    for name, rounds in columns.items():
        for k in STEPS + UPDATES:
            vals = [r[k] for r in rounds if k in r]
            if vals:
                merged.setdefault(k, {})[name] = {f: statistics.median(v[f] for v in vals)
                                                  for f in ("cpu_ms", "render_ms", "wall_ms")}
    head = f"{'interaction':18}" + "".join(f"{n + ' CPU':>14}{'render':>8}{'wall':>9}" for n in names)
    if len(names) == 2:
        head += f"{'CPU ratio':>11}"
    print(head)
    for k in STEPS + UPDATES:
        if k not in merged:
            continue
        row = f"{k:18}"
        for n in names:
            v = merged[k].get(n)
            row += (f"{v['cpu_ms']:>14.1f}{v['render_ms']:>8.1f}{v['wall_ms']:>9.1f}" if v else " " * 31)
        if len(names) == 2 and all(n in merged[k] for n in names):
            row += f"{merged[k][names[0]]['cpu_ms'] / merged[k][names[1]]['cpu_ms']:>10.2f}x"
        print(row)
        if k == STEPS[-1]:
            print("-- full update after a control change --")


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
    p.add_argument("--before", default=None, metavar="REF",
                   help="also measure the explorer of this git revision, side by side (e.g. main, HEAD~3)")
    p.add_argument("--after", default=None, metavar="REF",
                   help="with --before: measure this git revision instead of the working tree (both exported, so "
                        "edits during the run change neither)")
    p.add_argument("--rounds", type=int, default=2, help="with --before: rounds, alternating the two trees")
    p.add_argument("--json", default=None, help="write the medians to this file")
    p.add_argument("--quiet", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.before is None:
        res = run(args.scene, args.size, args.repeats)
        if not args.quiet:
            print(f"explorer {args.scene} {args.size}x{args.size}: median of {args.repeats} repeats, ms "
                  "(CPU: all threads; render: the GPU render's part of it)")
            _table({"now": [res]})
        columns = res
    else:
        after = args.after or "this tree"
        columns = {args.before: [], after: []}
        with tempfile.TemporaryDirectory() as tmp:
            old = _export(args.before, Path(tmp) / "before")
            new = _export(args.after, Path(tmp) / "after") if args.after else ROOT
            script = Path(tmp) / "bench_explore.py"  # this file as it is now, for both trees
            script.write_text(Path(__file__).read_text())
            for r in range(args.rounds):
                for name, tree in ((args.before, old), (after, new)):
                    columns[name].append(_child(tree, args, Path(tmp) / f"{r}.json", script))
        print(f"explorer {args.scene} {args.size}x{args.size}: medians of {args.rounds} alternating rounds of "
              f"{args.repeats} repeats, ms (CPU: all threads; render: the GPU render's part of it); "
              f"ratio = {args.before} / {after}")
        _table(columns)
    if args.json:
        Path(args.json).write_text(json.dumps(columns, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
