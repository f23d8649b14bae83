"""Renders of every preset, CPU and GPU, with each marcher family, saved to / compared against an .npz.

Used to check that a refactoring leaves every image unchanged (to float rounding)::

    python benchmarks/render_snapshot.py save /tmp/before.npz     # on the old tree
    python benchmarks/render_snapshot.py compare /tmp/before.npz  # on the new tree: max |difference| per render

Small images (16 x 16) so the whole set runs in about a minute on two cores.
"""

from __future__ import annotations

import sys

import numpy as np

#: Equal "to float rounding": a refactoring that reorders float64 operations may change the last bits.
TOLERANCE = 1e-12


def renders(gpu: bool = True):
    """Yield ``(name, array)`` for every render of the set."""
    import volkit
    from volkit import accel as A
    from volkit import iso, montecarlo, splat

    size = 16
    for name in volkit.scene_names():
        scene = volkit.load_scene(name)
        backends = ("cpu", "gpu") if gpu else ("cpu",)
        for backend in backends:
            img = volkit.render(scene, size, size, backend=backend, seed=3)
            yield f"{name}/{backend}/default", np.concatenate([img.radiance, img.transmittance[..., None]], axis=-1)
            if scene.lit:
                continue
            for kw in (dict(march="left_riemann"), dict(march="trapezoid"), dict(classify="pre"),
                       dict(reconstruct="nearest"), dict(reconstruct="catmull_rom"),
                       dict(march=A.adaptive(power=1.0, max_factor=4.0)),
                       dict(march=A.stored_steps(A.StepGrid(volkit.gpu.cpu_twin(scene) if backend == "gpu" else scene, tau_max=0.1, brick=4)))):
                if backend == "gpu" and kw.get("reconstruct") == "nearest" and not isinstance(kw.get("march", ""), str):
                    continue
                img = volkit.render(scene, size, size, backend=backend, threshold=0, **kw)
                label = ",".join(f"{k}={getattr(v, '__name__', v)}" for k, v in kw.items())
                yield f"{name}/{backend}/{label}", np.concatenate([img.radiance, img.transmittance[..., None]], axis=-1)
    scene = volkit.load_scene("blobs")
    for backend in ("cpu", "gpu") if gpu else ("cpu",):
        img = volkit.render(scene, size, size, backend=backend, march=iso.raycast_isosurface(0.5))
        yield f"blobs/{backend}/isosurface", img.radiance
        img = splat.render(scene, size, size, backend=backend)
        yield f"blobs/{backend}/splat", img.radiance
    lit = volkit.load_scene("smoke_lit")
    for backend in ("cpu", "gpu") if gpu else ("cpu",):
        img = montecarlo.path_trace(lit, 8, 8, spp=4, max_bounces=2, seed=1, backend=backend)
        yield f"smoke_lit/{backend}/path_trace", img.radiance
    rec = volkit.trace_pixel(lit, 8, 8, size, size, seed=3)
    yield "smoke_lit/trace_pixel", np.concatenate([rec.radiance.reshape(-1), rec.transmittance])


def main(argv):
    mode, path = argv[1], argv[2]
    gpu = "--no-gpu" not in argv
    if mode == "save":
        out = dict(renders(gpu))
        np.savez(path, **out)
        print(f"saved {len(out)} renders to {path}")
        return 0
    ref = np.load(path)
    worst, missing = 0.0, []
    seen = set()
    for name, arr in renders(gpu):
        seen.add(name)
        if name not in ref:
            missing.append(name)
            continue
        diff = float(np.max(np.abs(arr - ref[name]))) if arr.shape == ref[name].shape else np.inf
        worst = max(worst, diff)
        print(f"{diff:10.3g}  {name}")
    missing += [n for n in ref.files if n not in seen and (gpu or "/gpu/" not in n)]
    print(f"max |difference| {worst:.3g} over {len(seen)} renders; missing: {missing or 'none'}")
    return 0 if worst <= TOLERANCE and not missing else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv))
