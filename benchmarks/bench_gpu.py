"""Benchmark of the GPU ray marcher: samples per second, the ratio to a bare shader, VTK side by side.

Usage::

    python benchmarks/bench_gpu.py --out out/bench [--sizes 128 256] [--repeats 5] [--quick]

For each volume (the ``blobs`` scene's three Gaussian blobs sampled at N^3)
it renders 512 x 512 with a half-voxel step and times, interleaved in one
run so machine load affects all alike (best of ``--repeats``):

* volkit, exact path (manual trilinear and table lookup from texelFetch, the parity path);
* volkit with ``hardware_filter=True`` (the texture unit's filtering);
* ``glsl/minimal.glsl``, the least a fragment-shader ray marcher does per sample;
* VTK's GPU ray-cast mapper and its fixed-point CPU mapper through pyvista
  (off-screen), same volume, image size, camera and sample distance, the
  transfer function converted to VTK's opacity per sample distance.

Per-frame times include reading the image back (volkit: the float32 target
into numpy; VTK: a screenshot). Besides wall time (best of the repeats) it
reports CPU time per frame (``time.process_time`` of the rendering process:
llvmpipe and VTK's fixed-point mapper both render in threads of their
process), which other work on a shared machine disturbs far less. Samples per second count the CPU reference's
samples (``Image.samples``). Each timed frame's error is its RMSE against the CPU reference
(:func:`image_errors`): speed and accuracy side by side. It also measures the explorer's re-render rate
at 384 x 384 (128^3) and the error of the hardware-filtered path against the
manual one (float32, uint16 and uint8 textures).

Prints a table and writes ``bench_gpu.png`` (chart), ``bench_gpu_images.png``
(the timed frames side by side: volkit's sRGB display, VTK's linear colours)
and ``bench_gpu.json`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import volkit  # noqa: E402
from volkit import gpu  # noqa: E402
from volkit._io_util import atomic_path, atomic_write_text  # noqa: E402


def blobs_scene(n: int):
    base = volkit.load_scene("blobs")
    vol = volkit.acquire.generate("gaussian_blobs", shape=(n, n, n), centers=[[-0.35, -0.2, 0.0], [0.4, 0.15, 0.2], [0.0, 0.35, -0.35]],
                                  sigmas=[0.28, 0.22, 0.18], amplitudes=[1.0, 0.8, 0.9])
    return volkit.Scene(vol, base.transfer, base.camera, base.background, name=f"blobs {n}^3")


class MinimalShader:
    """glsl/minimal.glsl with the renderer's textures: the bare-shader reference."""

    def __init__(self, renderer):
        import moderngl

        self.r, self.ctx = renderer, renderer.ctx
        with self.ctx:  # current for the calls below (another library may have made its own current)
            self.prog = renderer.shader_program("fullscreen_vert.glsl", "minimal.glsl")  # owned by the renderer's cache
            self.vao = self.ctx.vertex_array(self.prog, [])
        self.mode = moderngl.TRIANGLES

    def render(self, scene, w, h, step):
        with self.ctx:
            return self._render(scene, w, h, step)

    def _render(self, scene, w, h, step):
        vol, cam = scene.volume, scene.camera
        tex, lo, scale = self.r.volume_texture(vol, "float32")
        table = self.r.table_texture(scene.transfer)
        fbo = self.r.target(w, h, True)[0]
        hy = cam.half_extent
        values = dict(u_shape=vol.shape, u_origin=tuple(vol.origin), u_inv_spacing=tuple(1 / vol.spacing),
                      u_lower=tuple(vol.bounds[0]), u_upper=tuple(vol.bounds[1]), u_value_offset=lo, u_value_scale=scale,
                      u_domain=scene.transfer.domain, u_eye=tuple(cam.eye), u_forward=tuple(cam.forward),
                      u_right=tuple(cam.right), u_up=tuple(cam.true_up), u_half=(hy * w / h, hy), u_size=(w, h),
                      u_step=step, u_threshold=1e-3, u_background=scene.background)
        for k, val in values.items():
            if k in self.prog:
                self.prog[k].value = val
        tex.use(0)
        table.use(1)
        self.prog["u_volume"].value, self.prog["u_transfer"].value = 0, 1
        t0 = time.perf_counter()
        fbo.use()
        self.vao.render(self.mode, vertices=3)
        self.ctx.finish()
        t1 = time.perf_counter()
        rad = np.frombuffer(fbo.read(components=4, attachment=0, dtype="f4"), np.float32)
        diag = np.frombuffer(fbo.read(components=4, attachment=1, dtype="f4"), np.float32).reshape(h, w, 4)
        t2 = time.perf_counter()
        return dict(seconds=t2 - t0, draw=t1 - t0, samples=int(diag[..., 0].sum()), image=rad)

    def release(self):
        with self.ctx:
            self.vao.release()


class _VTKScene:
    """pyvista/VTK volume rendering of the same scene, off-screen (runs in a worker process)."""

    def __init__(self, n, w, h, mapper):
        import pyvista as pv
        import vtk

        scene = blobs_scene(n)
        vol, cam, tf = scene.volume, scene.camera, scene.transfer
        step = volkit._render.default_step(vol)
        grid = pv.ImageData(dimensions=vol.shape, spacing=tuple(vol.spacing), origin=tuple(vol.origin))
        grid.point_data["v"] = vol.data.ravel(order="F").astype(np.float32)
        self.pl = pv.Plotter(off_screen=True, window_size=(w, h))
        self.pl.set_background(scene.background)
        actor = self.pl.add_volume(grid, scalars="v", mapper=mapper, show_scalar_bar=False)
        m, prop = actor.mapper, actor.prop
        # sigma_t -> VTK opacity per unit distance `step`: alpha = 1 - exp(-sigma_t step).
        otf, ctf = vtk.vtkPiecewiseFunction(), vtk.vtkColorTransferFunction()
        xs = np.linspace(*tf.domain, 128)
        s, e = tf(xs)
        for x, si, ei in zip(xs, s, e):
            otf.AddPoint(float(x), float(1 - np.exp(-si * step)))
            ctf.AddRGBPoint(float(x), *np.clip(ei, 0, 1).tolist())
        prop.SetScalarOpacity(otf)
        prop.SetColor(ctf)
        prop.SetScalarOpacityUnitDistance(step)
        prop.SetInterpolationTypeToLinear()
        prop.ShadeOff()
        m.SetAutoAdjustSampleDistances(False)
        m.SetSampleDistance(step)
        if hasattr(m, "SetLockSampleDistanceToInputSpacing"):
            m.SetLockSampleDistanceToInputSpacing(False)
        m.SetImageSampleDistance(1.0)
        if hasattr(m, "SetMinimumImageSampleDistance"):
            m.SetMinimumImageSampleDistance(1.0)
            m.SetMaximumImageSampleDistance(1.0)
        c = self.pl.camera
        c.position, c.focal_point, c.up = tuple(cam.eye), tuple(cam.target), tuple(cam.up)
        c.view_angle = cam.fov
        self.pl.ren_win.SetDesiredUpdateRate(0.0)
        self.pl.show(auto_close=False)

    def render(self):
        t0, c0 = time.perf_counter(), time.process_time()
        self.pl.render()
        img = self.pl.screenshot(return_img=True)
        return time.perf_counter() - t0, time.process_time() - c0, img


def _vtk_worker(conn, n, w, h, mapper):
    """Own process: VTK's OpenGL context must not meet moderngl's in one process."""
    try:
        scene = _VTKScene(n, w, h, mapper)
        conn.send(("ok", None))
    except Exception as exc:
        conn.send(("error", f"{type(exc).__name__}: {exc}"))
        return
    while True:
        cmd = conn.recv()
        if cmd == "render":
            conn.send(scene.render())
        else:
            scene.pl.close()
            return


class VTKRenderer:
    """A VTK mapper in a worker process, driven frame by frame from the benchmark loop."""

    def __init__(self, n, w, h, mapper):
        import multiprocessing as mp

        ctx = mp.get_context("spawn")
        self.conn, child = ctx.Pipe()
        self.proc = ctx.Process(target=_vtk_worker, args=(child, n, w, h, mapper), daemon=True)
        self.proc.start()
        status, msg = self.conn.recv()
        if status != "ok":
            self.proc.join()
            raise RuntimeError(msg)

    def render(self):
        self.conn.send("render")
        seconds, cpu, img = self.conn.recv()
        return dict(seconds=seconds, cpu=cpu, image=img)

    def close(self):
        self.conn.send("stop")
        self.proc.join(timeout=30)


def _cpu_timed(fn):
    """Add the CPU seconds of this process (all its threads: llvmpipe renders in them) to fn's result."""
    def run():
        c0 = time.process_time()
        r = fn()
        r["cpu"] = time.process_time() - c0
        return r

    return run


def bench_volume(n, args, rows, renderer, minimal):
    sc = blobs_scene(n)
    step = volkit._render.default_step(sc.volume)
    w = h = args.image
    entries = {
        "volkit exact": _cpu_timed(lambda: _img(gpu.render(sc, w, h, step=step))),
        "volkit hw filter": _cpu_timed(lambda: _img(gpu.render(sc, w, h, step=step, hardware_filter=True))),
        "minimal shader": _cpu_timed(lambda: minimal.render(sc, w, h, step)),
    }
    vtks = {}
    if not args.no_vtk:
        for label, mapper in (("VTK GPU ray cast", "gpu"), ("VTK fixed point", "fixed_point")):
            try:
                vtks[label] = VTKRenderer(n, w, h, mapper)
                entries[label] = vtks[label].render
            except Exception as exc:  # report, do not hide
                print(f"  {label}: unavailable ({type(exc).__name__}: {exc})", file=sys.stderr)
    for fn in entries.values():  # warm-up: compile, upload, first frame
        fn()
    best = {k: None for k in entries}
    cpu = {k: float("inf") for k in entries}
    for _ in range(args.repeats):  # interleaved: load spikes hit every entry alike
        for k, fn in entries.items():
            r = fn()
            cpu[k] = min(cpu[k], r["cpu"])
            if best[k] is None or r["seconds"] < best[k]["seconds"]:
                best[k] = r
    samples = best["volkit exact"]["samples"]
    errors = image_errors(sc, w, h, step, best)
    images = {}
    for k, r in best.items():
        if "image" in r and k.startswith("VTK"):
            images[k] = r["image"]
        elif k == "volkit exact":
            images[k] = r["image"].to_uint8()
        ns = r.get("samples", samples)
        rows.append(dict(volume=n, renderer=k, seconds=r["seconds"], draw=r.get("draw", r["seconds"]), samples=ns,
                         msps=ns / r["seconds"] / 1e6, cpu=cpu[k], msps_cpu=ns / cpu[k] / 1e6, rmse=errors[k]))
    for v in vtks.values():
        v.close()
    return images


def image_errors(scene, w, h, step, best):
    """RMSE of each timed frame's linear radiance against the CPU reference (float64, the GPU's table).

    volkit: the float32 radiance target. The minimal shader: its target (bottom row first).
    VTK: the 8-bit screenshot / 255. VTK composites C += (1 - A) alpha c with alpha = 1 - exp(-sigma_t step),
    which is the reference's L += T (1 - b) Lv, but its output is 8-bit, so its error cannot fall below
    the quantization floor 1 / (255 sqrt 12) = 1.1e-3.
    """
    ref = volkit.render(gpu.cpu_twin(scene), w, h, step=step, progress=False).radiance
    out = {}
    for k, r in best.items():
        img = r["image"]
        if k.startswith("VTK"):
            rad = np.asarray(img, dtype=np.float64)[..., :3] / 255.0
        elif k == "minimal shader":
            rad = np.asarray(img, dtype=np.float64).reshape(h, w, 4)[::-1, :, :3]
        else:
            rad = img.radiance
        out[k] = float(np.sqrt(np.mean((rad - ref) ** 2))) if rad.shape == ref.shape else float("nan")
    return out


def _img(image):
    return dict(seconds=image.info["seconds"], draw=image.info["draw_seconds"], samples=image.info["samples"], image=image)


def bench_explorer(args):
    """Re-renders per second of the explorer at 384 x 384 on a 128^3 volume (step-slider changes).

    ``callback``: what a control change computes (GPU render, image update, re-trace of the
    selected pixel, its plots rebuilt); ``with redraw``: plus one full Agg redraw of the figure,
    which an interactive backend does after the callback.
    """
    import matplotlib

    matplotlib.use("Agg")
    from volkit.gpu.explore import Explorer

    sc = blobs_scene(128)
    ex = Explorer(sc, 384, 384)
    ex.select_pixel(192, 192)
    ex.autodraw = False
    steps = [ex.voxel * f for f in (0.5, 0.45)]
    ex.fig.canvas.draw()
    t_cb, t_full = [], []
    for i in range(args.repeats * 2):
        t0 = time.perf_counter()
        ex.set_step(steps[i % 2])
        t1 = time.perf_counter()
        ex.fig.canvas.draw()
        t2 = time.perf_counter()
        t_cb.append(t1 - t0)
        t_full.append(t2 - t0)
    ex.close()
    # best of the repeats, like the frame times above (other work on the machine only slows things down)
    return dict(rerender_per_s=1 / min(t_cb), with_redraw_per_s=1 / min(t_full),
                rerender_ms=1e3 * min(t_cb), redraw_ms=1e3 * min(t_full),
                median_rerender_per_s=1 / np.median(t_cb), median_with_redraw_per_s=1 / np.median(t_full))


def hardware_error(args):
    sc = blobs_scene(128 if not args.quick else 64)
    out = {}
    for fmt in ("float32", "uint16", "uint8"):
        manual = gpu.render(sc, 256, 256, volume_format=fmt)
        hw = gpu.render(sc, 256, 256, volume_format=fmt, hardware_filter=True)
        d = np.abs(hw.radiance - manual.radiance)
        out[fmt] = dict(max=float(d.max()), mean=float(d.mean()))
    return out


def picture(images, n, path):
    """The frames that were timed, side by side: the renderers draw the same scene."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(images), figsize=(4 * len(images), 4.3), squeeze=False)
    for ax, (name, img) in zip(axes[0], images.items()):
        ax.imshow(img)
        ax.set_title(f"{name} ({n}^3)", fontsize=10)
        ax.set_axis_off()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)


def chart(rows, explorer, path, image=512):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sizes = sorted({r["volume"] for r in rows})
    names = list(dict.fromkeys(r["renderer"] for r in rows))
    fig, (a, b, c) = plt.subplots(1, 3, figsize=(17, 4.5), constrained_layout=True)
    width = 0.8 / len(names)
    for i, name in enumerate(names):
        ms = [next((r["seconds"] * 1e3 for r in rows if r["volume"] == s and r["renderer"] == name), 0) for s in sizes]
        sp = [next((r["msps"] for r in rows if r["volume"] == s and r["renderer"] == name), 0) for s in sizes]
        x = np.arange(len(sizes)) + (i - (len(names) - 1) / 2) * width
        a.bar(x, ms, width, label=name)
        b.bar(x, sp, width, label=name)
    for ax, label in ((a, f"ms per {image}x{image} frame (lower is better)"), (b, "M samples / s (higher is better)")):
        ax.set_xticks(range(len(sizes)), [f"{s}^3" for s in sizes])
        ax.set_ylabel(label)
        ax.grid(axis="y", alpha=0.3)
    b.axhline(150, color="k", ls=":", lw=1, label="target 150 M/s")
    b.legend(fontsize=8)
    markers = dict(zip(sizes, "os^v"))
    for i, name in enumerate(names):
        for s in sizes:
            r = next((r for r in rows if r["volume"] == s and r["renderer"] == name), None)
            if r is not None and np.isfinite(r["rmse"]):
                c.loglog(1e3 * r["seconds"], max(r["rmse"], 1e-9), markers[s], color=f"C{i}",
                         label=f"{name}" if s == sizes[0] else None)
    c.axhline(1 / (255 * np.sqrt(12)), color="k", ls=":", lw=1, label="8-bit output floor")
    c.set_xlabel("ms per frame")
    c.set_ylabel("RMSE against the CPU reference")
    c.set_title("time against error (" + ", ".join(f"{m}: {s}^3" for s, m in markers.items()) + ")", fontsize=9)
    c.grid(alpha=0.3, which="both")
    c.legend(fontsize=8)
    a.set_title(f"explorer 384x384, 128^3: {explorer['rerender_per_s']:.1f} re-renders/s "
                f"({explorer['with_redraw_per_s']:.1f}/s with figure redraw)", fontsize=9)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default="out/bench")
    p.add_argument("--sizes", type=int, nargs="+", default=[128, 256])
    p.add_argument("--image", type=int, default=512)
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--no-vtk", action="store_true", help="skip the VTK mappers")
    p.add_argument("--quick", action="store_true", help="64^3 and 128^3, 256x256, 2 repeats (a smoke run)")
    args = p.parse_args(argv)
    if args.quick:
        args.sizes, args.image, args.repeats = [64, 128], 256, 2
    ok, why = gpu.available()
    if not ok:
        print(f"bench_gpu: no OpenGL context: {why}", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    renderer = gpu.default_renderer()
    minimal = MinimalShader(renderer)
    print(f"device: {why}; {os.cpu_count()} CPU cores; LP_NUM_THREADS={os.environ.get('LP_NUM_THREADS', '(default)')}; "
          f"load average at start {os.getloadavg()[0]:.2f}")
    rows = []
    for n in args.sizes:
        print(f"volume {n}^3, {args.image}x{args.image}, step = half a voxel ...", file=sys.stderr)
        images = bench_volume(n, args, rows, renderer, minimal)
    picture(images, args.sizes[-1], out / "bench_gpu_images.png")
    minimal.release()
    explorer = bench_explorer(args)
    hw = hardware_error(args)

    print(f"\n{'volume':>7} {'renderer':<18} {'ms/frame':>9} {'shader ms':>9} {'CPU ms':>8} {'M samples':>9} "
          f"{'M samp/s':>9} {'M samp/CPU-s':>12} {'RMSE vs CPU':>11}")
    for n in args.sizes:
        for r in (r for r in rows if r["volume"] == n):
            print(f"{str(n) + '^3':>7} {r['renderer']:<18} {1e3 * r['seconds']:9.1f} {1e3 * r['draw']:9.1f} "
                  f"{1e3 * r['cpu']:8.1f} {r['samples'] / 1e6:9.1f} {r['msps']:9.1f} {r['msps_cpu']:12.1f} {r['rmse']:11.1e}")
    print("RMSE: linear radiance against the CPU reference; VTK's frames are 8-bit, a floor of 1.1e-3")
    print("\nratios, wall time per frame [CPU time per frame] (> 1: volkit is faster):")
    for n in args.sizes:
        get = {r["renderer"]: r for r in rows if r["volume"] == n}
        for mine in ("volkit exact", "volkit hw filter"):
            m = get[mine]
            parts = [f"samples/s vs minimal shader {m['msps'] / get['minimal shader']['msps']:.2f} "
                     f"[{m['msps_cpu'] / get['minimal shader']['msps_cpu']:.2f}]"]
            for other in ("VTK GPU ray cast", "VTK fixed point"):
                if other in get:
                    o = get[other]
                    parts.append(f"{other} / {mine} = {o['seconds'] / m['seconds']:.2f} [{o['cpu'] / m['cpu']:.2f}]")
            print(f"  {n}^3 {mine:<17} " + ", ".join(parts))
    print(f"\nexplorer 384x384, 128^3: {explorer['rerender_per_s']:.1f} re-renders/s ({explorer['rerender_ms']:.0f} ms: "
          f"GPU render + image + re-trace + plots), {explorer['with_redraw_per_s']:.1f}/s including a full Agg "
          f"figure redraw ({explorer['redraw_ms']:.0f} ms); medians {explorer['median_rerender_per_s']:.1f}/s and "
          f"{explorer['median_with_redraw_per_s']:.1f}/s")
    print("hardware filter vs manual trilinear (256x256 radiance):")
    for fmt, e in hw.items():
        print(f"  {fmt:8s} max {e['max']:.2e}  mean {e['mean']:.2e}")
    print(f"load average at the end {os.getloadavg()[0]:.2f} (other work on the machine slows every entry alike)")
    chart(rows, explorer, out / "bench_gpu.png", args.image)
    atomic_write_text(out / "bench_gpu.json", json.dumps(dict(device=why, rows=rows, explorer=explorer, hardware_error=hw), indent=1))
    print(f"\nwrote {out / 'bench_gpu.png'} and {out / 'bench_gpu.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
