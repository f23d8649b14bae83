"""The planner checked (issue 13): hit rate of the tolerance and speed against the default render.

For every preset and ``--count`` seeded generated scenes (:mod:`volkit.plan_scenes`: random blobs, fog, sharp
transfer functions, thin shells, lit smoke) it plans a render for ``--tolerance`` (RMSE, linear units), renders
the plan and the default render (``volkit.render`` with no settings), and measures both against a converged
reference: the front-to-back marcher without termination, steps halved from h0/8 (h0/4 lit) until Richardson's
error estimate of the extrapolation is under tolerance / 20 (h0/256 at most; cases whose reference does not get
there are reported, not counted). Times are the best (min) of at least ``--repeat`` renders after one warm-up
render each, the plan and the default alternating in one run so they share the machine's load, repeated until
each took ``--min-seconds`` in all (renders of a few milliseconds: up to 200 rounds), the usual estimate of a
short deterministic run's cost (the machine's noise only adds time); the medians are in the JSON too. A
control, the default render timed a second time in the same rounds, gives each scene's noise floor: the
ratio of two identical renders (on a loaded 2-core machine, renders of a few milliseconds on llvmpipe differ
by up to ~2x); a plan counts as slower "beyond the noise" only where its ratio also exceeds the control's.

Prints one row per scene, then the hit rate (planned error <= tolerance), the speed-ups over the default
render, and the cases where the plan is slower than the default although the default's error is equal or
better (the planner's goal is none). Writes ``plan_hits.png`` (time against error, plan and default joined
per scene) and ``plan_bench.json`` into ``--out``.

Lit scenes are planned with ``scattering="single"`` (the model these references converge to; a plan with
multiple scattering is checked against converged path traces in ``tests/test_plan.py``).

Run: ``python benchmarks/bench_plan.py --out out/bench`` (``make bench-plan``); ``--backend gpu`` on a GPU.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np

import volkit
from volkit._io_util import atomic_path, atomic_write_text
from volkit._plan import converged, image_error

try:
    from volkit._plan import MEASURE_SECONDS
except ImportError:  # an older planner (benchmarked side by side with this one) does not time its candidates
    MEASURE_SECONDS = 0.0
from volkit.plan_scenes import generated_scenes


MAX_ROUNDS = 200


def timed(fns, repeat, min_seconds=1.0):
    """Each function's result and the best (min) and median of its wall-clock and process CPU times: one untimed
    warm-up call each (a first GPU render at a new size allocates its targets), then rounds of calls in turn
    (a, b, a, b, ...) so that they share the machine's load, at least ``repeat`` rounds and more (up to
    ``MAX_ROUNDS``) until every function took ``min_seconds`` of wall clock in all."""
    outs = [fn() for fn in fns]
    wall, cpu = [[] for _ in fns], [[] for _ in fns]
    while len(wall[0]) < repeat or (min(sum(w) for w in wall) < min_seconds and len(wall[0]) < MAX_ROUNDS):
        for i, fn in enumerate(fns):
            t, c = time.perf_counter(), time.process_time()
            outs[i] = fn()
            cpu[i].append(time.process_time() - c)
            wall[i].append(time.perf_counter() - t)
    return [dict(out=o, wall=min(w), cpu=min(c), wall_median=statistics.median(w), cpu_median=statistics.median(c),
                 rounds=len(w)) for o, w, c in zip(outs, wall, cpu)]


def run_case(scene, size, tol, backend, repeat, scattering="single", min_seconds=1.0):
    w = h = max(8, size // 2) if scene.lit else size
    p = volkit.plan(scene, w, h, tol, backend=backend, scattering=scattering, cache=False)
    default = lambda: volkit.render(scene, w, h, backend=backend)  # noqa: E731
    tp, td, tc = timed([lambda: p.render(scene), default, default], repeat, min_seconds)
    ref, ref_bound = converged(scene, w, h, tol, backend)
    chosen = next((c for c in p.candidates if c.chosen), None)
    return dict(scene=scene.name, size=w, method=p.method, step=p.step, threshold=p.threshold,
                error=image_error(tp["out"].radiance, ref), predicted_error=p.predicted_error,
                default_error=image_error(td["out"].radiance, ref), seconds=tp["wall"],
                predicted_seconds=p.predicted_seconds, default_seconds=td["wall"], cpu_seconds=tp["cpu"],
                default_cpu_seconds=td["cpu"], seconds_median=tp["wall_median"], default_seconds_median=td["wall_median"],
                rounds=tp["rounds"], planning_seconds=p.planning_seconds, reference_bound=ref_bound,
                control=td["wall"] / tc["wall"],
                measured_by_planner=getattr(chosen, "measured_seconds", None) is not None)


def chart(rows, tol, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from volkit.figures import readable_log_ticks

    fig, ax = plt.subplots(figsize=(7.5, 5.0))
    floor = tol * 1e-4  # an exact render (error 0) drawn at the chart's floor
    for r in rows:
        xs, ys = [r["default_seconds"], r["seconds"]], [max(r["default_error"], floor), max(r["error"], floor)]
        ax.plot(xs, ys, color="0.8", lw=0.8, zorder=1)
    ax.scatter([r["default_seconds"] for r in rows], [max(r["default_error"], floor) for r in rows], s=18,
               color="tab:grey", label="default render", zorder=2)
    ax.scatter([r["seconds"] for r in rows], [max(r["error"], floor) for r in rows], s=18, color="tab:blue",
               label="planned render", zorder=3)
    ax.axhline(tol, color="tab:red", ls="--", lw=1, label=f"tolerance {tol:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    readable_log_ticks(ax.xaxis)
    ax.set_xlabel("render time (s, best of the rounds)")
    ax.set_ylabel("RMSE against the converged image")
    ax.set_title("planner: each scene's default (grey) and planned (blue) render")
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="out/bench")
    parser.add_argument("--count", type=int, default=40, help="generated scenes (default 40)")
    parser.add_argument("--size", type=int, default=48, help="image side (lit scenes: half)")
    parser.add_argument("--tolerance", type=float, default=1e-3)
    parser.add_argument("--repeat", type=int, default=3, help="timed rounds at least (default 3)")
    parser.add_argument("--min-seconds", type=float, default=1.0,
                        help="more rounds (up to 200) until each render took this long in all (default 1; at 0.3 "
                             "two identical ~5 ms GPU renders differed up to 3x on a loaded 2-core machine)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--backend", default="cpu", choices=("cpu", "gpu"))
    parser.add_argument("--no-presets", action="store_true", help="generated scenes only")
    parser.add_argument("--only", nargs="*", metavar="SCENE", help="only these scenes (names as printed)")
    parser.add_argument("--scattering", default="single", choices=("single", "auto"),
                        help="the planner's scattering model (default single: the references are the lit marcher's "
                             "converged single scattering; multiple scattering is tested in tests/test_plan.py)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")  # thick-step warnings of the default render on lit scenes: measured, not shown
    scenes = [] if args.no_presets else [volkit.load_scene(n) for n in volkit.scene_names()]
    scenes += generated_scenes(args.count, seed=args.seed)
    if args.only:
        scenes = [s for s in scenes if s.name in args.only]
    rows = []
    head = f"{'scene':16}{'method':15}{'error':>9}{'pred':>9}{'default':>9}{'t plan':>9}{'t def':>9}{'speed-up':>9}{'cpu x':>7}{'planning':>9}{'ctrl':>6}"
    print(head)
    for scene in scenes:
        try:
            r = run_case(scene, args.size, args.tolerance, args.backend, args.repeat, args.scattering,
                         args.min_seconds)
        except volkit.VolkitError as exc:
            print(f"{scene.name:16}refused: {exc}")
            rows.append(dict(scene=scene.name, refused=str(exc)))
            continue
        rows.append(r)
        print(f"{r['scene']:16}{r['method']:15}{r['error']:9.2g}{r['predicted_error']:9.2g}{r['default_error']:9.2g}"
              f"{r['seconds']:9.3g}{r['default_seconds']:9.3g}{r['default_seconds'] / r['seconds']:9.2f}"
              f"{r['default_cpu_seconds'] / max(r['cpu_seconds'], 1e-9):7.2f}"
              f"{r['planning_seconds']:9.2f}{max(r['control'], 1 / r['control']):6.2f}", flush=True)
    done = [r for r in rows if "error" in r and r["reference_bound"] < args.tolerance / 20]
    unconverged = [r["scene"] for r in rows if "error" in r and r["reference_bound"] >= args.tolerance / 20]
    hits = [r for r in done if r["error"] <= args.tolerance]
    speed = [r["default_seconds"] / r["seconds"] for r in done]
    met_default = [r for r in done if r["default_error"] <= args.tolerance]
    slower = [r["scene"] for r in done if r["default_error"] <= r["error"] and r["seconds"] > 1.1 * r["default_seconds"]]
    # the same in process CPU time: on a shared machine the wall clock also counts the other processes' turns
    slower_cpu = [r["scene"] for r in done
                  if r["default_error"] <= r["error"] and r["cpu_seconds"] > 1.1 * r["default_cpu_seconds"]]
    speed_cpu = [r["default_cpu_seconds"] / r["cpu_seconds"] for r in done if r["cpu_seconds"] > 0]
    # the same on the medians of the rounds (what this bench reported before it took the best)
    slower_median = [r["scene"] for r in done if r["default_error"] <= r["error"]
                     and r["seconds_median"] > 1.1 * r["default_seconds_median"]]
    measured = [r["scene"] for r in done if r.get("measured_by_planner")]
    # slower beyond the noise: the plan's ratio exceeds 1.1 and the control's (the default against itself) either way
    beyond = [r["scene"] for r in done if r["scene"] in slower
              and r["seconds"] / r["default_seconds"] > 1.1 * max(r["control"], 1.0 / r["control"])]
    controls = [max(r["control"], 1.0 / r["control"]) for r in done]
    planning = [r["planning_seconds"] for r in done]
    summary = dict(cases=len(done), hits=len(hits), hit_rate=len(hits) / max(1, len(done)), tolerance=args.tolerance,
                   backend=args.backend, speedup_median=statistics.median(speed) if speed else None,
                   speedup_min=min(speed) if speed else None, speedup_max=max(speed) if speed else None,
                   speedup_where_default_met=statistics.median([r["default_seconds"] / r["seconds"] for r in met_default])
                   if met_default else None, default_hit_rate=len(met_default) / max(1, len(done)),
                   speedup_cpu_median=statistics.median(speed_cpu) if speed_cpu else None,
                   speedup_cpu_min=min(speed_cpu) if speed_cpu else None,
                   slower_at_equal_or_better_default_error=slower, slower_cpu=slower_cpu,
                   slower_by_medians=slower_median, chosen_by_measurement=measured, slower_beyond_noise=beyond,
                   control_spread_median=statistics.median(controls) if controls else None,
                   control_spread_max=max(controls) if controls else None,
                   planning_seconds_median=statistics.median(planning) if planning else None,
                   planning_seconds_max=max(planning) if planning else None, unconverged_references=unconverged,
                   refused=[r["scene"] for r in rows if "refused" in r])
    print(f"\nhit rate: {len(hits)}/{len(done)} = {100 * summary['hit_rate']:.1f}% of planned renders within "
          f"{args.tolerance:g} (the default render: {100 * summary['default_hit_rate']:.1f}%)")
    if speed:
        print(f"speed-up over the default render (render time, planning not counted): median "
              f"{summary['speedup_median']:.2f}x, min {summary['speedup_min']:.2f}x, max {summary['speedup_max']:.2f}x; "
              f"where the default already meets the tolerance: median {summary['speedup_where_default_met'] or 0:.2f}x; "
              f"in CPU time: median {summary['speedup_cpu_median'] or 0:.2f}x, min {summary['speedup_cpu_min'] or 0:.2f}x")
    print(f"slower than the default at equal or better default error (>10%): wall clock {slower or 'none'}, "
          f"CPU time {slower_cpu or 'none'} (best of the rounds); on the rounds' medians {slower_median or 'none'}")
    if controls:
        print(f"noise floor (the default timed against itself, max(r, 1/r)): median {statistics.median(controls):.2f}, "
              f"max {max(controls):.2f}; slower beyond it: {beyond or 'none'}")
    print(f"the plan and the default timed by the planner (renders predicted under {MEASURE_SECONDS:g} s): "
          f"{len(measured)}/{len(done)}")
    if planning:
        print(f"planning time: median {summary['planning_seconds_median']:.2f} s, max {summary['planning_seconds_max']:.2f} s")
    if unconverged:
        print(f"not counted (reference not converged to tolerance / 20): {unconverged}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    chart(done, args.tolerance, out / "plan_hits.png")
    atomic_write_text(out / "plan_bench.json", json.dumps(dict(summary=summary, rows=rows), indent=1))
    print(f"wrote {out / 'plan_hits.png'} and {out / 'plan_bench.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
