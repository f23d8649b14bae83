"""Residual ratio tracking against ratio tracking: the time to equal variance, side by side in one run.

Usage::

    python benchmarks/bench_residual.py --out out/bench [--repeats 3] [--quick]

Two levels, each interleaving the two estimators so machine load affects both alike:

* **shadow rays** (numpy): transmittance from points inside the medium to the point light,
  :func:`volkit.montecarlo.ratio_tracking_transmittance` against the local majorants and
  :func:`volkit.montecarlo.residual_ratio_tracking_transmittance` with the same bricks' minorants as
  controls (:func:`volkit.montecarlo.tracking_residuals`); the variance is the mean over the points of
  each point's variance over its rays, the cost the CPU time and the field evaluations per ray;
* **path tracing** (:func:`volkit.montecarlo.path_trace`, ``transmittance="ratio"`` or ``"residual"``,
  numpy and the GPU twin): the variance per sample is the mean over pixels and channels of
  ``stderr^2 spp``, the cost the CPU time per sample (llvmpipe renders in threads of this process).

The time to equal variance of residual over ratio tracking is ``(var time)_residual / (var time)_ratio``
(Monte Carlo variance falls as 1 / samples, so the samples needed scale with the variance per sample):
below 1, residual ratio tracking gets there sooner. Medians over ``--repeats`` seeds.

The scenes: ``thick smoke`` (smoothed noise, ``sigma_t = 8 (0.7 + 0.3 noise)``: optical depth ~ 16
across, a small variation about a large mean, where ratio tracking's variance explodes) and
``smoke_lit`` (bench_path's three Gaussian puffs in empty space: most bricks reach down to zero, so the
controls are mostly 0 and residual tracking is ratio tracking there). Writes ``bench_residual.json``
into ``--out`` and prints a table.

Measured (2 shared cores, CPU seconds, the GPU twin on Mesa llvmpipe, 3 repeats, full mode: 100 points x
1000 shadow rays; 16 x 16 pixels, 128 spp, 16 bounces)::

    scene        level            var res/ratio CPU res/ratio time to equal var evals/ray ratio -> res
    thick smoke  shadow rays              0.021         0.337             0.007             9.4 -> 1.0
    thick smoke  path_trace cpu           0.980         0.578             0.557
    thick smoke  path_trace gpu           0.971         0.559             0.561
    smoke_lit    shadow rays              0.823         1.005             0.827             3.4 -> 3.2
    smoke_lit    path_trace cpu           0.987         0.935             0.971
    smoke_lit    path_trace gpu           0.996         1.011             1.011

In the thick smoke the shadow rays' variance drops 48x at a third of the cost; in the path tracer the
image's variance hardly changes (other terms dominate it), the time per sample halves. At 32 spp the GPU's
fixed per-render cost of the control grid and its texture (~3 ms) showed as 1.1x on smoke_lit.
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
from volkit import light as Lt  # noqa: E402
from volkit import montecarlo as MC  # noqa: E402
from volkit._io_util import atomic_write_text  # noqa: E402


def thick_smoke(n=32, k=8.0):
    """Dense smoke with small relative variation, lit by a point light outside and a little ambient light."""
    from scipy.ndimage import gaussian_filter

    noise = gaussian_filter(np.random.default_rng(8).uniform(0, 1, (n, n, n)), 2.0)
    data = 0.7 + 0.3 * (noise - noise.min()) / np.ptp(noise)
    vol = volkit.Volume(data, spacing=2.0 / (n - 1), origin=(-1, -1, -1))
    tf = volkit.TransferFunction.from_points([0, 1], [0, k], [[0.0] * 3] * 2, albedo=[[0.9] * 3] * 2)
    lights = (Lt.PointLight(position=(1.5, 1.0, 2.0), intensity=(8, 8, 8)), Lt.AmbientLight(radiance=(0.05,) * 3))
    cam = volkit.Camera(eye=(0, -3.5, 0.3), target=(0, 0, 0), up=(0, 0, 1), fov=35)
    return volkit.Scene(vol, tf, cam, background=(0.2, 0.3, 0.4), lights=lights, phase=Lt.henyey_greenstein(0.3),
                        name="thick smoke")


def smoke_lit(albedo=0.95):
    """``smoke_lit`` with bench_path's transfer function (albedo 0.95)."""
    base = volkit.load_scene("smoke_lit")
    tf = volkit.TransferFunction.from_points([0.0, 0.05, 1.0], [0.0, 0.0, 6.0], [[0, 0, 0]] * 3, albedo=[[albedo] * 3] * 3)
    return volkit.Scene(base.volume, tf, base.camera, background=base.background, lights=base.lights, phase=base.phase,
                        name="smoke_lit")


def _cpu_seconds():
    """CPU time of this process and of its waited-for children (llvmpipe's threads are this process's)."""
    import resource

    return time.process_time() + resource.getrusage(resource.RUSAGE_CHILDREN).ru_utime


def shadow_rays(scene, points, rays, seed):
    """Per estimator: the mean per-point variance of T, CPU seconds per ray and field evaluations per ray."""
    vol, tf = scene.volume, scene.transfer
    recon = volkit.reconstruct.get_filter("trilinear")
    calls = [0]

    def field(p):
        calls[0] += len(p)
        v = recon(vol, p)
        return v, tf(v)[0], None

    rng = np.random.default_rng(seed)
    g = vol.index_to_world(rng.uniform(0, 1, (50 * points, 3)) * (np.asarray(vol.shape) - 1))
    x = g[field(g)[1] > 0.5 * MC.majorant(scene)][:points]  # points inside the medium
    light = next(lt for lt in scene.lights if not isinstance(lt, Lt.AmbientLight))
    to, dist, _ = light.incident(x)
    te, tx = volkit.march.intersect_box(x, to, *vol.bounds)
    tx = np.minimum(tx, dist)
    X, D = np.repeat(x, rays, 0), np.repeat(to, rays, 0)
    TE, TX = np.repeat(te, rays), np.repeat(tx, rays)
    grid = MC.majorant_grid(scene, brick=MC._cpu_brick(vol))
    control, residual = MC.tracking_residuals(scene, grid)
    out = {}
    for name in ("ratio", "residual"):
        calls[0] = 0
        c0 = _cpu_seconds()
        if name == "ratio":
            est = MC.ratio_tracking_transmittance(field, X, D, TE, TX, grid, np.random.default_rng(seed + 1))
        else:
            est = MC.residual_ratio_tracking_transmittance(field, X, D, TE, TX, control, residual,
                                                           np.random.default_rng(seed + 2))
        seconds = _cpu_seconds() - c0
        e = est.reshape(-1, rays)
        out[name] = {"variance": float(e.var(axis=1, ddof=1).mean()), "mean_T": float(e.mean()),
                     "cpu_per_ray": seconds / len(X), "evals_per_ray": calls[0] / len(X)}
    return out


def path_tracing(scene, backend, size, spp, bounces, seed):
    """Per estimator: the variance per sample (mean over pixels) and CPU seconds per sample of path_trace."""
    out = {}
    for name in ("ratio", "residual"):
        c0 = _cpu_seconds()
        img = MC.path_trace(scene, size, size, spp=spp, max_bounces=bounces, seed=seed, backend=backend,
                            transmittance=name)
        seconds = _cpu_seconds() - c0
        out[name] = {"variance": float(np.mean(img.info["stderr"] ** 2) * spp), "mean_L": float(img.radiance.mean()),
                     "cpu_per_sample": seconds / (size * size * spp)}
    return out


def _summary(runs, cost):
    """Medians over the repeats of each estimator's variance and cost, and the time to equal variance."""
    med = {name: {k: float(np.median([r[name][k] for r in runs])) for k in runs[0][name]} for name in runs[0]}
    ratio = [r["residual"]["variance"] * r["residual"][cost] / (r["ratio"]["variance"] * r["ratio"][cost]) for r in runs]
    return {"medians": med, "variance_ratio": float(np.median([r["residual"]["variance"] / r["ratio"]["variance"]
                                                               for r in runs])),
            "cost_ratio": float(np.median([r["residual"][cost] / r["ratio"][cost] for r in runs])),
            "time_to_equal_variance_ratio": float(np.median(ratio)), "runs": runs}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/bench")
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--quick", action="store_true", help="small sizes (a smoke test of the script)")
    p.add_argument("--no-gpu", action="store_true", help="numpy only")
    a = p.parse_args(argv)
    points, rays = (20, 200) if a.quick else (100, 1000)
    size, spp, bounces = (6, 8, 4) if a.quick else (16, 128, 16)  # enough samples that fixed per-render costs weigh little
    backends = ["cpu"] + ([] if a.no_gpu else ["gpu"])
    results = []
    for scene in (thick_smoke(), smoke_lit()):
        runs = {"shadow rays": []}
        runs.update({f"path_trace {b}": [] for b in backends})
        for b in backends:  # compile the shader and warm the caches before timing
            path_tracing(scene, b, 2, 1, 1, 0)
        for rep in range(a.repeats):
            runs["shadow rays"].append(shadow_rays(scene, points, rays, 100 * rep + 1))
            for b in backends:
                runs[f"path_trace {b}"].append(path_tracing(scene, b, size, spp, bounces, 100 * rep + 7))
        for level, rs in runs.items():
            cost = "cpu_per_ray" if level == "shadow rays" else "cpu_per_sample"
            results.append({"scene": scene.name, "level": level, **_summary(rs, cost)})
    print(f"{'scene':12s} {'level':16s} {'var res/ratio':>13s} {'CPU res/ratio':>13s} {'time to equal var':>17s}"
          f" {'evals/ray ratio -> res':>22s}")
    for r in results:
        m = r["medians"]
        evals = (f"{m['ratio']['evals_per_ray']:.1f} -> {m['residual']['evals_per_ray']:.1f}"
                 if "evals_per_ray" in m["ratio"] else "")
        print(f"{r['scene']:12s} {r['level']:16s} {r['variance_ratio']:13.3f} {r['cost_ratio']:13.3f} "
              f"{r['time_to_equal_variance_ratio']:17.3f} {evals:>22s}")
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "bench_residual.json", json.dumps({"results": results, "repeats": a.repeats,
                                                              "quick": a.quick}, indent=1))
    return results


if __name__ == "__main__":
    main()
