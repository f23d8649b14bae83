"""CPU reference benchmarks: throughput, memory, and time against error.

Run ``python -m volkit.bench --out out/bench`` (or ``make bench``). It prints
tables and writes ``cpu_speed_accuracy.png`` and ``cpu_bench.json``:

1. Throughput of the reference renderer for a 128^3 volume at 256x256 with
   256 steps per ray, side by side with a naive per-step fancy-indexing
   marcher in the same run (the ratio is what to compare across machines).
2. Peak memory of a 1024x1024 render (measured in a child process).
3. Time against error: each marcher and reconstruction filter over a series
   of step sizes, the error measured against a fine-step reference.
4. Time against error of the accelerations (empty-space skipping, adaptive
   steps, early termination) on a sparse scene.
5. Time against error for a lit scene: the ray marcher's shadow-step series
   and the Monte Carlo path tracer's samples-per-pixel series.
6. Reconstruction time against error of the acquisitions: CT FBP over the
   number of angles, PET MLEM over iterations (noisy counts: the error turns
   back up once MLEM fits the noise), radial MRI over the number of spokes
   (``acquisition_speed_accuracy.png``).
7. Radial MRI's adjoint NUDFT: exact summation against Kaiser-Bessel gridding
   over kernel widths (``gridding_speed_accuracy.png``).
8. A volume read from a file (``volkit.load`` of a Fortran-ordered raw file,
   the order the loaders see) against the same samples built in memory, one
   render each in the same run: the ratio is 1 when loading costs nothing at
   render time (a loaded volume once rendered 19-38x slower).

Speed targets are checked here, never in unit tests.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import volkit.accel as accel
import volkit.montecarlo as montecarlo
from . import Camera, Scene, TransferFunction, load_scene, render
from ._io_util import atomic_path, atomic_write_text
from .acquire import ct, gaussian_blobs, mri, pet
from .io import load
from .march import intersect_box, interval_count


def throughput_scene(n=128):
    """The throughput benchmark's scene: two Gaussian blobs in an ``n^3`` volume, the fire preset, orthographic.

    Parameters
    ----------
    n : int
        Nodes per axis of the volume (default 128).

    Returns
    -------
    Scene
        Named ``blobs{n}``; an orthographic camera on the +z axis, 2 world units high: the default [-1, 1] box fills it.
    """
    vol = gaussian_blobs(shape=(n, n, n), centers=[[-0.3, 0.0, 0.0], [0.35, 0.2, 0.1]], sigmas=[0.3, 0.25])
    tf = TransferFunction.preset("fire", density=1.0)
    cam = Camera(eye=(0, 0, 3.0), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=2.0)
    return Scene(vol, tf, cam, name=f"blobs{n}")


def naive_render(scene, width, height, step):
    """A straightforward marcher: one numpy pass per step, trilinear by 3-index fancy indexing.

    Same sample positions and result as the reference (no early termination);
    kept only as the speed baseline.

    Parameters
    ----------
    scene : Scene
        Volume, transfer function and camera (lights, phase and the scene's marcher are ignored).
    width, height : int
        Image size in pixels.
    step : float
        Distance between samples along each ray, in world units.

    Returns
    -------
    radiance : ndarray, shape (width * height, 3)
        Emitted radiance per ray (no background).
    transmittance : ndarray, shape (width * height,)
        Transmittance left along each ray.
    samples : int
        Number of samples taken, summed over the rays.
    """
    vol, tf = scene.volume, scene.transfer

    o, d = scene.camera.rays(width, height)
    o, d = o.reshape(-1, 3), d.reshape(-1, 3)
    te, tx = intersect_box(o, d, *vol.bounds)
    n = interval_count(te, tx, step)
    L = np.zeros((len(o), 3))
    T = np.ones(len(o))
    data = vol.data
    shape = np.array(vol.shape)
    for k in range(int(n.max())):
        start = te + k * step
        end = np.where(k + 1 == n, tx, np.minimum(start + step, tx))
        dt = np.where(k < n, end - start, 0.0)
        p = o + (start + dt / 2)[:, None] * d
        g = np.clip((p - vol.origin) / vol.spacing, 0, shape - 1)
        i = np.minimum(g.astype(int), shape - 2)
        w = g - i
        x, y, z = i[:, 0], i[:, 1], i[:, 2]
        wx, wy, wz = w[:, 0], w[:, 1], w[:, 2]
        c00 = data[x, y, z] * (1 - wx) + data[x + 1, y, z] * wx
        c10 = data[x, y + 1, z] * (1 - wx) + data[x + 1, y + 1, z] * wx
        c01 = data[x, y, z + 1] * (1 - wx) + data[x + 1, y, z + 1] * wx
        c11 = data[x, y + 1, z + 1] * (1 - wx) + data[x + 1, y + 1, z + 1] * wx
        v = (c00 * (1 - wy) + c10 * wy) * (1 - wz) + (c01 * (1 - wy) + c11 * wy) * wz
        s, e = tf(v)
        b = np.exp(-s * dt)
        L += (T * (1 - b))[:, None] * e
        T *= b
    return L, T, int(n.sum())


def _time(fn, repeat=3):
    best = np.inf
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def bench_throughput(size=256, n=128, steps=256, repeat=3):
    """Reference renderer against :func:`naive_render` on :func:`throughput_scene`, in the same run.

    Parameters
    ----------
    size : int
        Image width and height in pixels (default 256).
    n : int
        Volume nodes per axis (default 128).
    steps : int
        Steps across the volume's width of 2 world units (``step = 2 / steps``, default 256).
    repeat : int
        Timing repeats; the best is kept (the naive marcher runs ``repeat - 1`` times, at least once).

    Returns
    -------
    dict
        Seconds and million samples per second of both, their ratio ``speedup_vs_naive``, their largest
        radiance difference, and the time and sample count with the default early termination.
    """
    scene = throughput_scene(n)
    step = 2.0 / steps
    render(scene, 16, 16, step=step)  # warm caches
    t_ref, img = _time(lambda: render(scene, size, size, step=step, threshold=0.0), repeat)
    samples = img.info["samples"]
    t_naive, (L, _, s_naive) = _time(lambda: naive_render(scene, size, size, step), max(1, repeat - 1))
    diff = float(np.abs(L.reshape(img.radiance.shape) - img.radiance).max())
    t_et, img_et = _time(lambda: render(scene, size, size, step=step), repeat)
    return {
        "volume": f"{n}^3", "image": f"{size}x{size}", "steps_per_ray": steps,
        "reference_s": t_ref, "reference_Msamples_s": samples / t_ref / 1e6,
        "naive_s": t_naive, "naive_Msamples_s": s_naive / t_naive / 1e6,
        "speedup_vs_naive": t_naive / t_ref, "max_abs_diff_vs_naive": diff,
        "early_termination_s": t_et, "early_termination_samples": img_et.info["samples"],
        "samples": samples,
    }


def bench_loaded(size=64, n=256, repeat=3):
    """Render time of a loaded volume over that of the same array built in memory (same scene, same run).

    Parameters
    ----------
    size : int
        Image width and height in pixels (default 64: small, so a per-call cost of the volume would show).
    n : int
        Volume nodes per axis (default 256), written to a Fortran-ordered float32 raw file and loaded back.
    repeat : int
        Timing repeats; the best is kept.

    Returns
    -------
    dict
        ``memory_s``, ``loaded_s``, their ratio ``loaded_over_memory`` (1 when loading costs nothing at render
        time) and the largest radiance difference (0: the same samples).
    """
    import tempfile

    scene = throughput_scene(n)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "blobs.raw"
        np.asfortranarray(scene.volume.data, dtype=np.float32).ravel(order="F").tofile(path)  # x fastest
        loaded = load(path, shape=scene.volume.shape, dtype="float32", order="F", spacing=scene.volume.spacing,
                      origin=scene.volume.origin)
    memory = loaded.replace(data=np.ascontiguousarray(loaded.data))  # the same float32-rounded samples
    step = 2.0 / 256
    results = {}
    for name, vol in (("memory", memory), ("loaded", loaded)):
        s = Scene(vol, scene.transfer, scene.camera)
        render(s, 8, 8, step=step, progress=False)
        results[name] = _time(lambda s=s: render(s, size, size, step=step, threshold=0.0, progress=False), repeat)
    diff = float(np.abs(results["loaded"][1].radiance - results["memory"][1].radiance).max())
    return {"volume": f"{n}^3", "image": f"{size}x{size}", "memory_s": results["memory"][0],
            "loaded_s": results["loaded"][0], "loaded_over_memory": results["loaded"][0] / results["memory"][0],
            "max_abs_diff": diff}


_MEM_CHILD = r"""
import resource, sys, numpy as np
from volkit.bench import throughput_scene
from volkit import render
scene = throughput_scene(128)
render(scene, 8, 8)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
render(scene, {size}, {size}, step=2.0 / 256, threshold=0.0)
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(base, peak)
"""


def bench_memory(size=1024):
    """Peak resident memory (MiB) of a render in a fresh process, and the increase over the loaded scene.

    Parameters
    ----------
    size : int
        Image width and height of the render (default 1024), of the 128^3 :func:`throughput_scene`.

    Returns
    -------
    dict
        ``peak_rss_MiB`` and ``render_increase_MiB`` (peak minus the resident memory after a tiny warm-up render).
    """
    r = subprocess.run([sys.executable, "-c", _MEM_CHILD.format(size=size)], capture_output=True, text=True, check=True)
    base, peak = (int(v) / 1024 for v in r.stdout.split())
    return {"image": f"{size}x{size}", "peak_rss_MiB": peak, "render_increase_MiB": peak - base}


def bench_accuracy(size=48, quick=False):
    """Time against error for each marcher and filter on the blobs scene.

    Parameters
    ----------
    size : int
        Image width and height (default 48).
    quick : bool
        Three step sizes instead of five (CI smoke run).

    Returns
    -------
    list of dict
        One row per (marcher, filter, step): ``march``, ``reconstruct``, ``step``, ``seconds`` and ``rmse``
        against a trapezoid render at step 0.002.
    """
    scene = load_scene("blobs")
    ref = render(scene, size, size, step=0.002, march="trapezoid", threshold=0.0).radiance
    steps = [0.2, 0.1, 0.05, 0.025, 0.0125] if not quick else [0.2, 0.05, 0.0125]
    rows = []
    configs = [("front_to_back", "trilinear"), ("left_riemann", "trilinear"), ("trapezoid", "trilinear"),
               ("front_to_back", "nearest"), ("front_to_back", "catmull_rom")]
    for march, filt in configs:
        for h in steps:
            t, img = _time(lambda: render(scene, size, size, step=h, march=march, reconstruct=filt, threshold=0.0), 2)
            rows.append({"march": march, "reconstruct": filt, "step": h, "seconds": t,
                         "rmse": float(np.sqrt(np.mean((img.radiance - ref) ** 2)))})
    return rows


def bench_acceleration(size=64):
    """Front-to-back versus skipping, adaptive steps and early termination on a sparse scene.

    Parameters
    ----------
    size : int
        Image width and height (default 64).

    Returns
    -------
    list of dict
        One row per (method, step): ``method``, ``step``, ``seconds`` and ``rmse`` against a render at step 0.0025.
    """
    vol = gaussian_blobs(shape=(64, 64, 64), centers=[[-0.4, -0.3, 0.0], [0.45, 0.3, 0.2]], sigmas=[0.18, 0.15])
    tf = TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 12.0], [[0, 0, 0], [0.2, 0.1, 0.0], [1.0, 0.7, 0.3]])

    scene = Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=30, elevation=20))
    ref = render(scene, size, size, step=0.0025, threshold=0.0).radiance
    grid = accel.MacroGrid(scene, brick=8)
    methods = {"front_to_back": dict(threshold=0.0), "skip_empty": dict(threshold=0.0, march=accel.skip_empty(grid)),
               "adaptive": dict(threshold=0.0, march=accel.adaptive(1.0, 4.0)), "early_termination": dict(threshold=1e-2)}
    rows = []
    for name, kw in methods.items():
        for h in (0.02, 0.01, 0.005):
            t, img = _time(lambda: render(scene, size, size, step=h, **kw), 2)
            rows.append({"method": name, "step": h, "seconds": t, "rmse": float(np.sqrt(np.mean((img.radiance - ref) ** 2)))})
    return rows


def bench_lit(size=32, quick=False):
    """A lit scene two ways: ray marching with shadow rays, and path tracing with one bounce.

    Parameters
    ----------
    size : int
        Image width and height (default 32).
    quick : bool
        Three points per method instead of four.

    Returns
    -------
    list of dict
        One row per point: ``method``, ``parameter``, ``seconds`` (best of the repeats) and ``rmse`` against a ray-marched render at step 0.005.
    """
    scene = load_scene("smoke_lit")
    ref = render(scene, size, size, step=0.005, shadow_step=0.005, threshold=0.0).radiance
    rows = []
    for h in (0.12, 0.06, 0.03) if quick else (0.12, 0.06, 0.03, 0.015):
        t, img = _time(lambda: render(scene, size, size, step=h, shadow_step=h, threshold=0.0), 1)
        rows.append({"method": "ray marcher", "parameter": f"step {h}", "seconds": t,
                     "rmse": float(np.sqrt(np.mean((img.radiance - ref) ** 2)))})
    for spp in (4, 16, 64) if quick else (4, 16, 64, 256):
        t, img = _time(lambda: montecarlo.path_trace(scene, size, size, spp=spp, max_bounces=1, seed=spp), 1)
        rows.append({"method": "path tracer (1 bounce)", "parameter": f"{spp} spp", "seconds": t,
                     "rmse": float(np.sqrt(np.mean((img.radiance - ref) ** 2)))})
    return rows


def bench_acquisition(n=64, quick=False):
    """Reconstruction time against error: CT FBP over angles, PET MLEM over iterations, radial MRI over spokes.

    Errors are RMSEs against each phantom, relative to its maximum (so the three share one axis).
    PET uses noisy counts (1e6): its error first falls, then rises as MLEM fits the noise.

    Parameters
    ----------
    n : int
        Phantom size in x and y (two slices; default 64).
    quick : bool
        Fewer angles, iterations and spokes.

    Returns
    -------
    list of dict
        One row per point: ``method``, ``parameter``, ``seconds`` and the relative ``rmse``; PET's seconds include
        the scan and all iterations so far.
    """
    slab = ((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5))
    rows = []
    rel = lambda rec, truth: float(np.sqrt(np.mean((rec - truth) ** 2)) / np.abs(truth).max())
    mu = ct.shepp_logan((n, n, 2), bounds=slab)
    for angles in (16, 32, 64) if quick else (16, 32, 64, 128, 256):
        t, rec = _time(lambda: ct.scan(mu, angles)[1], 1)
        rows.append({"method": "CT filtered back-projection", "parameter": f"{angles} angles", "seconds": t, "rmse": rel(rec.data, mu.data)})
    act = pet.activity_phantom((n, n, 2), bounds=slab)
    t0 = time.perf_counter()
    scan = pet.pet_scan(act, pet.mu_511_from_ct(mu), counts=1e6, angles=96, seed=1)
    t_scan = time.perf_counter() - t0
    marks = (2, 5, 10, 20) if quick else (2, 5, 10, 20, 40, 80)
    t0 = time.perf_counter()

    def watch(k, lam):
        if k in marks:
            rows.append({"method": "PET MLEM (noisy, 1e6 counts)", "parameter": f"{k} iterations",
                         "seconds": t_scan + time.perf_counter() - t0, "rmse": rel(lam, act.data)})

    pet.mlem(scan, max(marks), callback=watch)
    img = mri.spin_echo(mri.mri_phantom((n, n, 2), bounds=slab), 500, 15)
    for spokes in (12, 24, 48) if quick else (12, 24, 48, 100, 200):
        t, rec = _time(lambda: mri.gridding(mri.radial_kspace(img, spokes)), 1)
        rows.append({"method": "radial MRI gridding", "parameter": f"{spokes} spokes", "seconds": t, "rmse": rel(rec.data, img.data)})
    return rows


def bench_gridding(n=128, quick=False):
    """Radial MRI's adjoint NUDFT: exact summation against Kaiser-Bessel gridding over kernel widths.

    Error: the relative difference from the exact adjoint (which is 0 up to rounding; charted at 1e-16).

    Parameters
    ----------
    n : int
        Image size (``n x n``, one slice; default 128), sampled by ``pi n / 2`` spokes of ``2 n`` samples.
    quick : bool
        Four kernel widths instead of six.

    Returns
    -------
    list of dict
        The exact sum's row, then one per kernel width: ``method``, ``parameter``, ``seconds``, ``rmse``.
    """
    nu = mri.radial_trajectory(int(np.pi / 2 * n), 2 * n).reshape(-1, 2)
    rng = np.random.default_rng(0)
    y = rng.standard_normal((nu.shape[0], 1)) + 1j * rng.standard_normal((nu.shape[0], 1))
    t_exact, exact = _time(lambda: mri.nudft_adjoint(y, nu, n, n), 1)
    rows = [{"method": "exact NUDFT (direct sum)", "parameter": "-", "seconds": t_exact, "rmse": 1e-16}]
    for w in (2, 3, 4, 6) if quick else (2, 3, 4, 5, 6, 7):
        t, approx = _time(lambda: mri.kaiser_bessel_adjoint(y, nu, n, n, w), 2)
        rows.append({"method": "Kaiser-Bessel gridding, 2x grid", "parameter": f"width {w}", "seconds": t,
                     "rmse": float(np.linalg.norm(approx - exact) / np.linalg.norm(exact))})
    return rows


def _chart_rows(rows, key, path, title, xlabel, ylabel="RMSE vs converged reference"):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for name in dict.fromkeys(r[key] for r in rows):
        rs = [r for r in rows if r[key] == name]
        ax.loglog([r["seconds"] for r in rs], [r["rmse"] for r in rs], "o-", label=name)
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)


def chart(acc, path, size=48):
    """Chart :func:`bench_accuracy`'s rows: render time against RMSE, one line per marcher and filter.

    Parameters
    ----------
    acc : list of dict
        Rows of :func:`bench_accuracy`.
    path : str or Path
        The PNG to write (atomically).
    size : int
        The image width and height the rows were rendered at (the axis label says it; default 48).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 5))
    for key in sorted({(r["march"], r["reconstruct"]) for r in acc}):
        rs = [r for r in acc if (r["march"], r["reconstruct"]) == key]
        ax.loglog([r["seconds"] for r in rs], [r["rmse"] for r in rs], "o-", label=f"{key[0]} / {key[1]}")
    ax.set_xlabel(f"render time [s] ({size}x{size} blobs)")
    ax.set_ylabel("RMSE vs fine-step reference")
    ax.set_title("CPU reference: time against error (each point one step size)")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png", bbox_inches="tight")
    plt.close(fig)


def _report(rows, title, error, w_method, w_param):
    """Print rows with method, parameter, seconds and rmse as a table."""
    print(f"\n== {title} ==")
    print(f"{'method':{w_method}s} {'parameter':>{w_param}s} {'time [s]':>9s} {error:>10s}")
    for r in rows:
        print(f"{r['method']:{w_method}s} {r['parameter']:>{w_param}s} {r['seconds']:9.3f} {r['rmse']:10.2e}")


def main(argv=None):
    """``python -m volkit.bench``: run the benchmarks, print their tables, write the charts and ``cpu_bench.json``.

    Parameters
    ----------
    argv : list of str, optional
        Command-line arguments (default ``sys.argv[1:]``): ``--out FOLDER``, ``--quick``, ``--no-memory``.
    """
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/bench")
    p.add_argument("--quick", action="store_true", help="smaller sizes (CI smoke run)")
    p.add_argument("--no-memory", action="store_true")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    size = 64 if args.quick else 256
    thr = bench_throughput(size=size, n=64 if args.quick else 128, steps=256, repeat=1 if args.quick else 3)
    print("\n== throughput (threshold 0: every ray takes all 256 steps) ==")
    print(f"{'renderer':28s} {'time [s]':>9s} {'M samples/s':>12s}")
    print(f"{'volkit reference':28s} {thr['reference_s']:9.3f} {thr['reference_Msamples_s']:12.2f}")
    print(f"{'naive per-step fancy index':28s} {thr['naive_s']:9.3f} {thr['naive_Msamples_s']:12.2f}")
    print(f"speed-up over naive, same run: {thr['speedup_vs_naive']:.2f}x   (max |diff| {thr['max_abs_diff_vs_naive']:.2e})")
    print(f"with early termination (1e-3): {thr['early_termination_s']:.3f} s, {thr['early_termination_samples']:,} samples")
    # a large volume and a small image: the regime where a per-call copy of the volume would dominate
    ld = bench_loaded(size=32 if args.quick else 64, n=64 if args.quick else 256, repeat=1 if args.quick else 3)
    print(f"\n== loaded against in-memory volume ({ld['volume']}, {ld['image']}, same run) ==")
    print(f"in memory {ld['memory_s']:.3f} s, loaded from a raw file {ld['loaded_s']:.3f} s: "
          f"ratio {ld['loaded_over_memory']:.2f} (max |diff| {ld['max_abs_diff']:.1e})")
    mem = None
    if not args.no_memory:
        mem = bench_memory(256 if args.quick else 1024)
        print(f"\n== memory ==\n{mem['image']} render: peak RSS {mem['peak_rss_MiB']:.0f} MiB "
              f"(+{mem['render_increase_MiB']:.0f} MiB over the loaded scene)")
    acc_size = 24 if args.quick else 48  # quick: a smoke run of every row (CI), not numbers to compare
    acc = bench_accuracy(size=acc_size, quick=args.quick)
    print(f"\n== time against error ({acc_size}x{acc_size} blobs, RMSE vs trapezoid at step 0.002) ==")
    print(f"{'march':14s} {'filter':12s} {'step':>7s} {'time [s]':>9s} {'RMSE':>10s}")
    for r in acc:
        print(f"{r['march']:14s} {r['reconstruct']:12s} {r['step']:7.4f} {r['seconds']:9.3f} {r['rmse']:10.2e}")
    chart(acc, out / "cpu_speed_accuracy.png", acc_size)
    acc_rows = bench_acceleration(size=32 if args.quick else 64)
    print("\n== accelerations (sparse blobs, RMSE vs step 0.0025) ==")
    print(f"{'method':18s} {'step':>7s} {'time [s]':>9s} {'RMSE':>10s}")
    for r in acc_rows:
        print(f"{r['method']:18s} {r['step']:7.4f} {r['seconds']:9.3f} {r['rmse']:10.2e}")
    _chart_rows(acc_rows, "method", out / "accel_speed_accuracy.png", "accelerations: time against error", "render time [s]")
    lit_rows = bench_lit(size=16 if args.quick else 32, quick=args.quick)
    _report(lit_rows, "lit smoke: ray marcher vs path tracer (RMSE vs marcher at step 0.005)", "RMSE", 24, 10)
    _chart_rows(lit_rows, "method", out / "lit_speed_accuracy.png", "single scattering: deterministic vs Monte Carlo",
                "render time [s]")
    grid_rows = bench_gridding(n=48 if args.quick else 128, quick=args.quick)
    _report(grid_rows, "radial MRI adjoint: exact against Kaiser-Bessel gridding (relative error vs exact)", "rel. error", 32, 10)
    _chart_rows(grid_rows, "method", out / "gridding_speed_accuracy.png", "radial MRI: gridding time against error",
                "time [s]", "relative error vs the exact adjoint (exact: 1e-16)")
    acq_rows = bench_acquisition(n=48 if args.quick else 96, quick=args.quick)
    _report(acq_rows, "acquisition: reconstruction time against error (RMSE / phantom maximum)", "rel. RMSE", 30, 14)
    _chart_rows(acq_rows, "method", out / "acquisition_speed_accuracy.png", "reconstruction: time against error",
                "time [s]", "RMSE against the phantom / its maximum")

    atomic_write_text(out / "cpu_bench.json", json.dumps({"throughput": thr, "loaded": ld, "memory": mem, "accuracy": acc,
                                                          "acceleration": acc_rows, "lit": lit_rows,
                                                          "acquisition": acq_rows, "gridding": grid_rows}, indent=1))
    for name in ("cpu_speed_accuracy.png", "accel_speed_accuracy.png", "lit_speed_accuracy.png",
                 "acquisition_speed_accuracy.png", "gridding_speed_accuracy.png", "cpu_bench.json"):
        print(f"wrote {out / name}")


if __name__ == "__main__":
    main()
