"""Speed at equal error of the path tracers: RMSE against a converged reference versus time.

Usage::

    python benchmarks/bench_path.py --out out/bench [--size 24] [--spp 16 64 256] [--repeats 3] [--quick]

(``make bench-path``). The scene is ``smoke_lit`` (three Gaussian puffs, a point light and ambient light)
with albedo 0.95 and up to 64 bounces: multiple scattering dominates. For each spp of the series it renders
with the GPU path tracer (:func:`volkit.montecarlo.path_trace`, ``backend="gpu"``: ``glsl/march_path.glsl``)
tracking against the global majorant and against local (per-brick) majorants, and with the numpy one
(``backend="cpu"``, local majorants), interleaved in one run so machine load affects all alike, and records
wall time, CPU time (``time.process_time`` of this process plus its children: llvmpipe renders in threads
of this process, so it counts the GPU's work too; on a machine shared with other work it is the steadier
measure) and the error. Each configuration runs ``--repeats`` times (other seeds); times are medians.

The error is the relative RMSE against a reference render of ``--ref-spp`` samples (GPU, local majorants,
its own seed): ``sqrt(mean((L - L_ref)^2) - mean(stderr_ref^2)) / mean(L_ref)`` over pixels and channels.
The reference's own noise is subtracted (its per-pixel standard error is known), so the error is that of
the render alone even where the reference is not far more converged.

The time to 2 % relative RMSE is extrapolated from the series: Monte Carlo error falls like
``c / sqrt(spp)`` (``c^2`` the mean of ``error^2 spp`` over the series and repeats), so ``spp_2% = (c / 0.02)^2``, and time grows
in proportion to spp (from the largest spp measured, its median time): ``t_2% = t_last spp_2% / spp_last``.
Prints a table and writes ``path_speed_accuracy.png`` (error against CPU time, the extrapolations to 2 %
dashed) and ``bench_path.json``
into ``--out``.

There is no Mitsuba in this environment: the comparison with Mitsuba 3 in issue 15 cannot be re-measured
here; only volkit's engines are compared, side by side.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import volkit  # noqa: E402
from volkit import gpu  # noqa: E402
from volkit import montecarlo as MC  # noqa: E402
from volkit._io_util import atomic_path, atomic_write_text  # noqa: E402

TARGET = 0.02  # relative RMSE


def scene(albedo=0.95):
    """``smoke_lit`` with the given albedo (heterogeneous, lit by a point light and ambient light)."""
    base = volkit.load_scene("smoke_lit")
    tf = volkit.TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 6.0], [[0, 0, 0]] * 3, albedo=[[albedo] * 3] * 3)
    return volkit.Scene(base.volume, tf, base.camera, background=base.background, lights=base.lights, phase=base.phase,
                        name=f"smoke_lit, albedo {albedo}")


def relative_rmse(img, ref, ref_se):
    """The render's relative RMSE against the reference, the reference's own variance subtracted."""
    mse = np.mean((img - ref) ** 2) - np.mean(ref_se ** 2)
    return float(np.sqrt(max(mse, 0.0)) / np.mean(ref))


def _cpu_seconds():
    """CPU time of this process and of its waited-for children (llvmpipe's threads are this process's)."""
    import resource

    return time.process_time() + resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime


def _timed(fn):
    w, c = time.perf_counter(), _cpu_seconds()
    out = fn()
    return out, time.perf_counter() - w, _cpu_seconds() - c


def time_to_target(rows, target=TARGET, key="seconds"):
    """``(spp, seconds)`` at which the fitted error reaches ``target``.

    Error ``c / sqrt(spp)``, ``c^2`` the mean of ``rel_rmse^2 spp`` over the series and its repeats (each an
    unbiased estimate of the variance per sample, up to the reference's; a mean of logarithms would be biased
    low by the spread of the errors), time proportional to spp from the largest spp of the series (where
    fixed costs weigh least; the median over its repeats). ``key``: ``"seconds"`` (wall) or ``"cpu_seconds"``.
    """
    spp = np.array([r["spp"] for r in rows], float)
    err = np.array([r["rel_rmse"] for r in rows])
    c = float(np.sqrt(np.mean(err * err * spp)))
    last = max(r["spp"] for r in rows)
    t_last = float(np.median([r[key] for r in rows if r["spp"] == last]))
    n = (c / target) ** 2
    return n, t_last * n / last


def medians(rows):
    """One row per (engine, spp): the median times and error over the repeats."""
    out = []
    for key in dict.fromkeys((r["engine"], r["spp"]) for r in rows):
        rs = [r for r in rows if (r["engine"], r["spp"]) == key]
        out.append({"engine": key[0], "spp": key[1], "repeats": len(rs),
                    **{k: float(np.median([r[k] for r in rs])) for k in ("seconds", "cpu_seconds", "rel_rmse")}})
    return out


def chart(rows, ref_info, path, summary=None):
    """Error against CPU time per engine (medians), with each engine's extrapolation to 2 % (``summary``) dashed."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import NullFormatter

    fig, ax = plt.subplots(figsize=(7, 5))
    for engine in dict.fromkeys(r["engine"] for r in rows):
        rs = [r for r in rows if r["engine"] == engine]
        line, = ax.loglog([r["cpu_seconds"] for r in rs], [r["rel_rmse"] for r in rs], "o-", label=engine)
        for r in rs:
            ax.annotate(f"{r['spp']}", (r["cpu_seconds"], r["rel_rmse"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
        if summary and engine in summary:
            last = max(rs, key=lambda r: r["spp"])
            t2 = summary[engine]["cpu_seconds_to_2pct"]
            ax.loglog([last["cpu_seconds"], t2], [last["rel_rmse"], TARGET], "--", color=line.get_color(), lw=0.8)
            ax.annotate(f"{t2:.0f} s", (t2, TARGET), fontsize=7, xytext=(-10, -12), textcoords="offset points",
                        color=line.get_color())
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.axhline(TARGET, color="grey", lw=0.8, ls="--", label="2 % relative RMSE")
    ax.set_xlabel("render time [CPU s] (median over repeats)")
    ax.set_ylabel("relative RMSE vs converged reference")
    ax.set_title(f"path tracing, {ref_info}: time against error (labels: spp)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/bench", help="folder for the chart and bench_path.json")
    p.add_argument("--size", type=int, default=24, help="image width and height in pixels")
    p.add_argument("--bounces", type=int, default=64, help="collisions per path")
    p.add_argument("--spp", type=int, nargs="+", default=[16, 64, 256], help="the series of samples per pixel")
    p.add_argument("--ref-spp", type=int, default=4096, help="samples per pixel of the reference")
    p.add_argument("--repeats", type=int, default=3, help="renders per configuration (other seeds); times are medians")
    p.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run)")
    args = p.parse_args(argv)
    if args.quick:
        args.size, args.spp, args.ref_spp, args.bounces, args.repeats = 6, [2, 8], 32, 8, 1
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sc, w = scene(), args.size
    ref, t_ref, _ = _timed(lambda: MC.path_trace(sc, w, w, spp=args.ref_spp, max_bounces=args.bounces, seed=10**6,
                                                 backend="gpu"))
    L_ref, se_ref = ref.radiance, ref.info["stderr"]
    twin = gpu.cpu_twin(sc)  # the GPU's tabulated transfer function: all estimate the same image
    label = "GPU (llvmpipe)" if "llvmpipe" in gpu.default_renderer().ctx.info.get("GL_RENDERER", "") else "GPU"
    engines = {f"{label}, global majorant": lambda n, s: MC.path_trace(sc, w, w, spp=n, max_bounces=args.bounces,
                                                                        seed=s, backend="gpu", majorants="global"),
               f"{label}, local majorants": lambda n, s: MC.path_trace(sc, w, w, spp=n, max_bounces=args.bounces,
                                                                        seed=s, backend="gpu"),
               "numpy, local majorants": lambda n, s: MC.path_trace(twin, w, w, spp=n, max_bounces=args.bounces, seed=s)}
    for fn in engines.values():  # compile the shaders, build the grids: not part of any timing
        fn(1, 0)
    rows = []
    for rep in range(args.repeats):
        for n in args.spp:
            for name, fn in engines.items():  # interleaved: the same machine load for all
                img, wall, cpu = _timed(lambda: fn(n, 1000 + n + 7919 * rep))
                rows.append({"engine": name, "spp": n, "repeat": rep, "seconds": wall, "cpu_seconds": cpu,
                             "rel_rmse": relative_rmse(img.radiance, L_ref, se_ref), "passes": img.info.get("passes", 1)})
    table = medians(rows)
    print(f"\n== path tracing {sc.name}, {w}x{w}, {args.bounces} bounces; reference {args.ref_spp} spp "
          f"(its own relative error {np.sqrt(np.mean(se_ref ** 2)) / np.mean(L_ref):.2%}, {t_ref:.1f} s); "
          f"medians of {args.repeats} ==")
    print(f"{'engine':34s} {'spp':>5s} {'wall [s]':>9s} {'CPU [s]':>8s} {'rel. RMSE':>10s}")
    for r in table:
        print(f"{r['engine']:34s} {r['spp']:5d} {r['seconds']:9.2f} {r['cpu_seconds']:8.2f} {r['rel_rmse']:10.2%}")
    summary = {}
    print(f"\n{'engine':34s} {'spp to 2%':>10s} {'wall [s]':>9s} {'CPU [s]':>8s}")
    for name in engines:
        n, t = time_to_target([r for r in rows if r["engine"] == name])
        _, tc = time_to_target([r for r in rows if r["engine"] == name], key="cpu_seconds")
        summary[name] = {"spp_to_2pct": n, "seconds_to_2pct": t, "cpu_seconds_to_2pct": tc}
        print(f"{name:34s} {n:10.0f} {t:9.1f} {tc:8.1f}")
    glob, loc, cpu = (summary[k] for k in engines)
    ratios = {"cpu_numpy_over_gpu_local": cpu["cpu_seconds_to_2pct"] / loc["cpu_seconds_to_2pct"],
              "cpu_numpy_over_gpu_global": cpu["cpu_seconds_to_2pct"] / glob["cpu_seconds_to_2pct"],
              "cpu_gpu_global_over_local": glob["cpu_seconds_to_2pct"] / loc["cpu_seconds_to_2pct"],
              "wall_numpy_over_gpu_local": cpu["seconds_to_2pct"] / loc["seconds_to_2pct"]}
    print(f"CPU time to 2 %: numpy / GPU local {ratios['cpu_numpy_over_gpu_local']:.2f}x, numpy / GPU global "
          f"{ratios['cpu_numpy_over_gpu_global']:.2f}x, GPU global / GPU local {ratios['cpu_gpu_global_over_local']:.2f}x "
          f"(wall: numpy / GPU local {ratios['wall_numpy_over_gpu_local']:.2f}x; same run)")
    chart(table, f"{sc.name}, {w}x{w}, {args.bounces} bounces", out / "path_speed_accuracy.png", summary)
    atomic_write_text(out / "bench_path.json", json.dumps({"rows": rows, "medians": table, "summary": summary,
                                                           **ratios, "reference_spp": args.ref_spp, "size": w,
                                                           "bounces": args.bounces, "repeats": args.repeats}, indent=1))
    print(f"wrote {out / 'path_speed_accuracy.png'}\nwrote {out / 'bench_path.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
