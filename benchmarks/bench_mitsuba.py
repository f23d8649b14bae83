"""Speed at equal error against Mitsuba 3: time to 2 % relative RMSE, Mitsuba's LLVM backend and volkit's tracers.

Usage::

    python benchmarks/bench_mitsuba.py --out out/bench [--size 24] [--spp 64 256 1024] [--repeats 3] [--quick]

Issue 15, item 6: Mitsuba 3 (``llvm_ad_rgb``, its ``volpath`` integrator), volkit's GPU path tracer
(:func:`volkit.montecarlo.path_trace`, ``backend="gpu"``, local majorants; llvmpipe here) and volkit's numpy
one (``backend="cpu"``, local majorants), interleaved in one run so machine load affects all alike. Needs
``pip install mitsuba`` (exits 2 without it). Dr.Jit loads a libLLVM at run time (``DRJIT_LIBLLVM_PATH`` or
``--libllvm``); Dr.Jit 1.5 (Mitsuba 3.9) aborts with LLVM 15's "Cannot select: fminimum": give it a newer one
(LLVM 22, the ``libLLVM.so`` of a rustup toolchain, works, in one process with llvmpipe's LLVM 15).

The scene is :func:`bench_path.scene` (``smoke_lit``, albedo 0.95, 64 bounces) exported so that both
renderers render the *same* model:

* extinction: volkit renders with ``classify="pre"`` (sigma_t classified at the voxels, through the GPU's
  tabulated transfer function, then trilinear); Mitsuba's ``gridvolume`` (trilinear) holds the same voxel
  sigma_t. Its texel centres sit at ``(i + 0.5) / N`` of its box, so the grid's box is widened by half a
  voxel on each side, which puts them on volkit's grid points; the medium is the interior of a ``cube``
  with a ``null`` BSDF spanning volkit's box (the grid points' extent), so inside it both interpolate
  the same voxels;
* albedo 0.95 everywhere (the transfer function's), Henyey-Greenstein phase with the scene's ``g`` (0.3;
  Mitsuba's ``hg``, forward for ``g > 0`` in both);
* the camera: perspective, vertical fov, eye, target and up (``look_at``); image row 0 is the top in both;
* the point light: Mitsuba ``point`` with the same radiant intensity (irradiance ``I / d^2`` in both);
* the ambient light is **dropped from both**: volkit's :class:`~volkit.AmbientLight` adds its radiance to
  the in-scattered light at every collision, never shadowed, which no Mitsuba emitter does (a ``constant``
  environment is shadowed by the medium);
* the background is **black in both**: volkit's backdrop is seen only by camera rays that escape (it lights
  nothing), unlike a Mitsuba environment emitter;
* bounces: volkit's ``max_bounces=64`` is 64 collisions with next-event estimation at each; Mitsuba's
  ``volpath`` counts depth so that ``max_depth=2`` is single scattering (the null-BSDF boundary adds no
  depth), hence ``max_depth = bounces + 1``. Russian roulette: volkit's starts after the first collision
  with ``q = max(throughput * albedo)``; Mitsuba's ``rr_depth=1`` starts there too with
  ``q = min(max(throughput), 0.95)``: the same rule up to the cap.

One difference stays: volkit traces every sample of a pixel through the pixel's centre, Mitsuba spreads
them over the pixel (box filter). The agreement check therefore compares Mitsuba's reference with volkit's
rendered at ``--agree-ss`` times the resolution and averaged over blocks (a pixel average, as Mitsuba's),
and reports the mean relative difference and the per-pixel z-scores (difference over the combined standard
error; Mitsuba's from the spread of independent batches). The timings measure each engine against a
reference of its own estimator: volkit's engines against a GPU reference of ``--ref-spp`` (as
``bench_path.py``), Mitsuba against its own reference of ``--ref-spp``, each with its own noise subtracted
(:func:`bench_path.relative_rmse`); time to 2 % is extrapolated as in ``bench_path.py``
(:func:`bench_path.time_to_target`). Times are CPU seconds (this process and its children: Mitsuba's LLVM
threads and llvmpipe's run in this process) and wall seconds, medians over ``--repeats``; the JIT
compilation of Mitsuba's kernels and volkit's shaders is done before timing (a warm-up render per spp).

Prints a table and writes ``mitsuba_speed_accuracy.png`` (error against CPU time, all three engines, the
extrapolations to 2 % dashed) and ``bench_mitsuba.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent))
sys.path.insert(0, str(HERE))

mi = None  # mitsuba, imported in main() (after --libllvm)

import bench_path  # noqa: E402
import volkit  # noqa: E402
from volkit import gpu  # noqa: E402
from volkit import montecarlo as MC  # noqa: E402
from volkit._io_util import atomic_write_text  # noqa: E402
from volkit._lights import PointLight  # noqa: E402

MITSUBA = "Mitsuba 3 LLVM (volpath)"


def comparable_scene():
    """:func:`bench_path.scene` with the point light only (no ambient light) and a black background."""
    sc = bench_path.scene()
    point = tuple(l for l in sc.lights if isinstance(l, PointLight))
    assert len(point) == 1, sc.lights
    return volkit.Scene(sc.volume, sc.transfer, sc.camera, background=(0.0, 0.0, 0.0), lights=point, phase=sc.phase,
                        name=f"{sc.name}, point light only, black background")


def voxel_sigma_t(sc):
    """sigma_t at the voxels through the GPU's tabulated transfer function (what ``classify="pre"`` interpolates)."""
    twin = gpu.cpu_twin(sc)
    sig, _ = twin.transfer(twin.volume.data)
    return np.asarray(sig, dtype=np.float64), float(np.mean(twin.transfer.albedo(twin.volume.data)))


def mitsuba_scene(sc, width, height, bounces):
    """The Mitsuba 3 scene of the same model (see the module notes)."""
    vol, cam = sc.volume, sc.camera
    assert cam.projection == "perspective"
    sig, _ = voxel_sigma_t(sc)
    albedos = np.asarray(sc.transfer.albedo(vol.data))
    assert np.allclose(albedos, albedos.flat[0]), "a spatially constant albedo is exported as a constant"
    T = mi.ScalarTransform4f
    lower, upper = (np.asarray(b, float) for b in vol.bounds)
    n, sp = np.asarray(vol.shape, float), np.asarray(vol.spacing, float)
    grid = mi.VolumeGrid(np.ascontiguousarray(sig.transpose(2, 1, 0)[..., None], dtype=np.float32))  # [z, y, x, c]
    g = float(getattr(sc.phase, "g", 0.0)) if sc.phase is not None else 0.0
    (light,) = sc.lights
    return mi.load_dict({
        "type": "scene",
        "integrator": {"type": "volpath", "max_depth": bounces + 1, "rr_depth": 1},
        "sensor": {"type": "perspective", "fov": cam.fov, "fov_axis": "y",
                   "to_world": T().look_at(origin=cam.eye.tolist(), target=cam.target.tolist(), up=cam.up.tolist()),
                   "sampler": {"type": "independent"},
                   "film": {"type": "hdrfilm", "width": width, "height": height, "rfilter": {"type": "box"},
                            "pixel_format": "rgb"}},
        "light": {"type": "point", "position": np.asarray(light.position, float).tolist(),
                  "intensity": {"type": "rgb", "value": np.asarray(light.intensity, float).tolist()}},
        "medium_box": {"type": "cube", "bsdf": {"type": "null"},
                       "to_world": T().translate(((lower + upper) / 2).tolist()).scale(((upper - lower) / 2).tolist()),
                       "interior": {"type": "heterogeneous", "albedo": float(albedos.flat[0]),
                                    "phase": {"type": "hg", "g": g} if g else {"type": "isotropic"},
                                    "sigma_t": {"type": "gridvolume", "grid": grid, "filter_type": "trilinear",
                                                "to_world": T().translate((vol.origin - 0.5 * sp).tolist())
                                                .scale((n * sp).tolist())},
                                    "scale": 1.0}},
    })


def mitsuba_render(ms, spp, seed):
    return np.array(mi.render(ms, spp=int(spp), seed=int(seed)), dtype=np.float64)[..., :3]


def mitsuba_reference(ms, spp, batches, seed):
    """Mean of ``batches`` independent renders and the standard error of that mean (their spread)."""
    imgs = np.stack([mitsuba_render(ms, max(spp // batches, 1), seed + b) for b in range(batches)])
    return imgs.mean(0), imgs.std(0, ddof=1) / np.sqrt(batches)


def agreement(L_m, se_m, L_v, se_v):
    """Mean relative difference and per-pixel z-scores of two converged images."""
    se = np.sqrt(se_m ** 2 + se_v ** 2 + 1e-300)
    z = (L_m - L_v) / se
    # the standard error of the image mean's difference: pixels independent, a pixel's channels taken as fully
    # correlated (the same paths carry them)
    se_mean = float(np.sqrt(np.sum(se.mean(-1) ** 2)) / se[..., 0].size / L_v.mean())
    return {"mean_mitsuba": float(L_m.mean()), "mean_volkit": float(L_v.mean()),
            "mean_relative_difference": float(L_m.mean() / L_v.mean() - 1),
            "mean_relative_difference_stderr": se_mean,
            "per_channel_relative_difference": (L_m.mean((0, 1)) / L_v.mean((0, 1)) - 1).tolist(),
            "rms_relative_difference": float(np.sqrt(np.mean((L_m - L_v) ** 2)) / L_v.mean()),
            "z_mean": float(z.mean()), "z_rms": float(np.sqrt(np.mean(z * z))),
            "z_abs_max": float(np.abs(z).max()), "fraction_abs_z_over_3": float(np.mean(np.abs(z) > 3)),
            "pixels_x_channels": int(z.size)}


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", default="out/bench", help="folder for the chart and bench_mitsuba.json")
    p.add_argument("--size", type=int, default=24, help="image width and height in pixels")
    p.add_argument("--bounces", type=int, default=64, help="collisions per path (Mitsuba: max_depth = bounces + 1)")
    p.add_argument("--spp", type=int, nargs="+", default=[64, 256, 1024], help="the series of samples per pixel")
    p.add_argument("--ref-spp", type=int, default=8192, help="samples per pixel of each reference")
    p.add_argument("--ref-batches", type=int, default=16, help="independent batches of Mitsuba's reference (its error)")
    p.add_argument("--agree-ss", type=int, default=2, help="volkit's supersampling (per axis) for the agreement check")
    p.add_argument("--repeats", type=int, default=3, help="renders per configuration (other seeds); times are medians")
    p.add_argument("--variant", default="llvm_ad_rgb", help="Mitsuba variant")
    p.add_argument("--libllvm", help="the libLLVM.so Dr.Jit's LLVM backend loads (sets DRJIT_LIBLLVM_PATH; Dr.Jit 1.5 "
                   "needs a recent LLVM: LLVM 15 aborts with 'Cannot select: fminimum')")
    p.add_argument("--quick", action="store_true", help="tiny sizes (a smoke run)")
    args = p.parse_args(argv)
    global mi
    if args.libllvm:
        os.environ["DRJIT_LIBLLVM_PATH"] = args.libllvm
    try:
        import mitsuba as mi
    except ImportError:
        print("bench_mitsuba: Mitsuba 3 is not installed; install it with `pip install mitsuba`", file=sys.stderr)
        return 2
    if args.quick:
        args.size, args.spp, args.ref_spp, args.bounces, args.repeats, args.ref_batches = 6, [2, 8], 64, 8, 1, 4
    mi.set_variant(args.variant)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    sc, w, B = comparable_scene(), args.size, args.bounces
    ms = mitsuba_scene(sc, w, w, B)

    def volkit_gpu(n, s, size=w):
        return MC.path_trace(sc, size, size, spp=n, max_bounces=B, seed=s, backend="gpu", classify="pre")

    twin = gpu.cpu_twin(sc)  # the GPU's tabulated transfer function: all volkit engines estimate the same image
    label = "volkit GPU (llvmpipe)" if "llvmpipe" in gpu.default_renderer().ctx.info.get("GL_RENDERER", "") \
        else "volkit GPU"
    engines = {MITSUBA: lambda n, s: (mitsuba_render(ms, n, s), None),
               f"{label}, local majorants": lambda n, s: (volkit_gpu(n, s).radiance, None),
               "volkit numpy, local majorants": lambda n, s: (MC.path_trace(twin, w, w, spp=n, max_bounces=B, seed=s,
                                                                              classify="pre").radiance, None)}
    for fn in engines.values():  # compile kernels and shaders, build the grids: not part of any timing
        fn(1, 0)
    mitsuba_render(ms, args.spp[0], 1)
    for n in args.spp:
        mitsuba_render(ms, n, 2)

    # references and the agreement check
    ref_v, t_ref_v, _ = bench_path._timed(lambda: volkit_gpu(args.ref_spp, 10**6))
    L_ref, se_ref = ref_v.radiance, ref_v.info["stderr"]
    (L_mref, se_mref), t_ref_m, _ = bench_path._timed(lambda: mitsuba_reference(ms, args.ref_spp, args.ref_batches,
                                                                                 2 * 10**6))
    ss = max(args.agree_ss, 1)
    if ss > 1:
        sup = volkit_gpu(max(args.ref_spp // (ss * ss), 1), 3 * 10**6, w * ss)
        L_s = sup.radiance.reshape(w, ss, w, ss, 3).mean((1, 3))
        se_s = np.sqrt((sup.info["stderr"] ** 2).reshape(w, ss, w, ss, 3).sum((1, 3))) / (ss * ss)
    else:
        L_s, se_s = L_ref, se_ref
    agree = agreement(L_mref, se_mref, L_s, se_s)
    agree_centre = agreement(L_mref, se_mref, L_ref, se_ref)  # pixel centres against pixel averages
    agree["supersampling"] = ss

    rows = []
    for rep in range(args.repeats):
        for n in args.spp:
            for name, fn in engines.items():  # interleaved: the same machine load for all
                (img, _), wall, cpu = bench_path._timed(lambda: fn(n, 1000 + n + 7919 * rep))
                ref, se = (L_mref, se_mref) if name == MITSUBA else (L_ref, se_ref)
                rows.append({"engine": name, "spp": n, "repeat": rep, "seconds": wall, "cpu_seconds": cpu,
                             "rel_rmse": bench_path.relative_rmse(img, ref, se)})
    table = bench_path.medians(rows)

    print(f"\n== {sc.name}, {w}x{w}, {B} bounces (Mitsuba max_depth {B + 1}, {args.variant}); references "
          f"{args.ref_spp} spp: volkit GPU {t_ref_v:.1f} s (own rel. error "
          f"{np.sqrt(np.mean(se_ref ** 2)) / np.mean(L_ref):.2%}), Mitsuba {t_ref_m:.1f} s (own rel. error "
          f"{np.sqrt(np.mean(se_mref ** 2)) / np.mean(L_mref):.2%}); medians of {args.repeats} ==")
    print(f"agreement (Mitsuba reference vs volkit GPU {ss}x{ss}-supersampled, {agree['pixels_x_channels']} pixel "
          f"channels): mean relative difference {agree['mean_relative_difference']:+.2%} +- "
          f"{agree['mean_relative_difference_stderr']:.2%} (per channel "
          f"{', '.join(f'{d:+.2%}' for d in agree['per_channel_relative_difference'])}), RMS difference "
          f"{agree['rms_relative_difference']:.2%} of the mean; z-scores mean {agree['z_mean']:+.2f}, rms "
          f"{agree['z_rms']:.2f}, max |z| {agree['z_abs_max']:.1f}, |z| > 3: {agree['fraction_abs_z_over_3']:.1%}")
    print(f"  (against volkit's pixel-centre reference: mean {agree_centre['mean_relative_difference']:+.2%}, "
          f"z rms {agree_centre['z_rms']:.2f}, max |z| {agree_centre['z_abs_max']:.1f})")
    print(f"{'engine':34s} {'spp':>5s} {'wall [s]':>9s} {'CPU [s]':>8s} {'rel. RMSE':>10s}")
    for r in table:
        print(f"{r['engine']:34s} {r['spp']:5d} {r['seconds']:9.2f} {r['cpu_seconds']:8.2f} {r['rel_rmse']:10.2%}")
    summary = {}
    print(f"\n{'engine (each vs its own reference)':34s} {'spp to 2%':>10s} {'wall [s]':>9s} {'CPU [s]':>8s}")
    for name in engines:
        n, t = bench_path.time_to_target([r for r in rows if r["engine"] == name])
        _, tc = bench_path.time_to_target([r for r in rows if r["engine"] == name], key="cpu_seconds")
        summary[name] = {"spp_to_2pct": n, "seconds_to_2pct": t, "cpu_seconds_to_2pct": tc}
        print(f"{name:34s} {n:10.0f} {t:9.1f} {tc:8.1f}")
    mit, vg, vn = (summary[k] for k in engines)
    ratios = {"cpu_gpu_over_mitsuba": vg["cpu_seconds_to_2pct"] / mit["cpu_seconds_to_2pct"],
              "cpu_numpy_over_mitsuba": vn["cpu_seconds_to_2pct"] / mit["cpu_seconds_to_2pct"],
              "cpu_numpy_over_gpu": vn["cpu_seconds_to_2pct"] / vg["cpu_seconds_to_2pct"],
              "wall_gpu_over_mitsuba": vg["seconds_to_2pct"] / mit["seconds_to_2pct"],
              "wall_numpy_over_mitsuba": vn["seconds_to_2pct"] / mit["seconds_to_2pct"]}
    print(f"CPU time to 2 %: volkit GPU / Mitsuba {ratios['cpu_gpu_over_mitsuba']:.2f}x, volkit numpy / Mitsuba "
          f"{ratios['cpu_numpy_over_mitsuba']:.2f}x, numpy / GPU {ratios['cpu_numpy_over_gpu']:.2f}x (wall: GPU / "
          f"Mitsuba {ratios['wall_gpu_over_mitsuba']:.2f}x, numpy / Mitsuba {ratios['wall_numpy_over_mitsuba']:.2f}x;"
          f" same run)")
    bench_path.chart(table, f"{sc.name}, {w}x{w}, {B} bounces", out / "mitsuba_speed_accuracy.png", summary)
    atomic_write_text(out / "bench_mitsuba.json", json.dumps(
        {"rows": rows, "medians": table, "summary": summary, **ratios, "agreement": agree,
         "agreement_pixel_centres": agree_centre, "reference_spp": args.ref_spp, "size": w, "bounces": B,
         "mitsuba_max_depth": B + 1, "mitsuba_variant": args.variant, "mitsuba_version": mi.__version__,
         "repeats": args.repeats, "scene": sc.name,
         "left_out": ["ambient light (volkit's is unshadowed in-scattering; no Mitsuba emitter matches)",
                      "background (black in both: volkit's backdrop lights nothing)",
                      "pixel footprint (volkit samples pixel centres, Mitsuba the pixel area: the agreement check "
                      "supersamples volkit; the timings compare each engine with its own reference)"]}, indent=1))
    print(f"wrote {out / 'mitsuba_speed_accuracy.png'}\nwrote {out / 'bench_mitsuba.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
