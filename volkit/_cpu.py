"""The CPU engine: the numpy reference renderer (:func:`render`) and the single-ray trace (:func:`trace`).

It composes the stages chosen in :mod:`volkit._render` and marches the
camera's rays in chunks. Beside it, not above or below, sits the GPU engine
(:mod:`volkit.gpu`); :mod:`volkit._dispatch` picks between them.
"""

from __future__ import annotations

import sys
import time

import numpy as np

import volkit._budget as _budget
import volkit._oblique as _oblique
import volkit._validate as _validate
import volkit.clip as _clip
import volkit.march as _march
import volkit.post as _post
from ._camera import check_image_size
from ._errors import VolkitError
from ._render import _stages, jitter_offsets, resolve_march, surface_stage
from ._budget import Progress
from ._scene import Image, RayRecord, Scene

__all__ = ["render", "trace", "trace_pixel"]


def render(
    scene: Scene,
    width: int = 256,
    height: int = 256,
    *,
    step: float | None = None,
    reconstruct="trilinear",
    classify="post",
    march="auto",
    post=None,
    threshold: float = _march.DEFAULT_THRESHOLD,
    seed: int | None = None,
    chunk: int = 8192,
    progress=None,
    shadow=None,
    shadow_step: float | None = None,
    max_samples: float | None = None,
    clip=None,
    shading=None,
    surface_shade=None,
) -> Image:
    """Render a scene with the chosen pipeline stages: the CPU engine (numpy reference).

    GPU twin: :func:`volkit.gpu.render` (``glsl/raymarch.glsl`` and its slots).

    :func:`volkit.render` dispatches here for ``backend="cpu"``; it documents the arguments.

    Parameters
    ----------
    scene : Scene
    width, height : int
    step, reconstruct, classify, march, post, threshold, seed, chunk, progress, shadow, shadow_step, max_samples, clip, \
    shading, surface_shade
        As for :func:`volkit.render`.

    Returns
    -------
    Image
    """
    if not isinstance(scene, Scene):
        raise VolkitError(f"render expects a volkit.Scene, got {type(scene).__name__}")
    width, height = check_image_size(width, height)
    march = resolve_march(scene, march, reconstruct, classify)
    planes = _clip.clip_planes(clip)
    # a thick-step warning points at the caller of volkit.render (through the dispatcher)
    field_fn, march_fn, step = _stages(scene, step, reconstruct, classify, march, shadow, shadow_step, threshold,
                                       stacklevel=5, clip=planes, shading=shading)
    surfaces = surface_stage(scene, field_fn, step, reconstruct, classify, shadow, shadow_step, threshold, march_fn,
                             surface_shade)
    post_fn = _post.get_post(post)
    chunk = int(chunk)
    if chunk < 1:
        raise VolkitError(f"chunk must be >= 1, got {chunk}")

    _budget.check_image_memory(width, height, chunk)
    origins, directions = scene.camera.rays(width, height)
    origins, directions = origins.reshape(-1, 3), directions.reshape(-1, 3)
    jitter = None if seed is None else jitter_offsets(width, height, seed).reshape(-1)
    lower, upper = scene.volume.bounds
    per_ray = _budget.ray_samples(origins, directions, lower, upper, step)
    _budget.check_samples(per_ray, step, width, height, max_samples)
    done = np.cumsum(per_ray)
    n = width * height
    L = np.zeros((n, 3))
    T = np.ones((n, 3)) if getattr(field_fn, "rgb_extinction", False) else np.ones(n)  # (n, 3): per channel
    samples = np.zeros(n, dtype=np.int64)
    depth = np.zeros(n)
    value = None  # the projected data value, where the marcher returns one (volkit.project)
    bar = Progress(done[-1], sys.stderr.isatty() if progress is None else progress)
    t0 = time.perf_counter()
    for s in range(0, n, chunk):
        sl = slice(s, min(s + chunk, n))
        te, tx = _oblique.ray_interval(scene.volume, origins[sl], directions[sl])  # the rotated box, if oblique
        te, tx = _clip.clip_interval(origins[sl], directions[sl], te, tx, planes)  # the cut-away, if any
        tx, behind = _behind(surfaces, origins[sl], directions[sl], te, tx, scene.background)
        res = march_fn(field_fn, origins[sl], directions[sl], te, tx, step, scene.background if behind is None else 0.0,
                       threshold=threshold, jitter=None if jitter is None else jitter[sl])
        _validate.check_march_result(res, sl.stop - sl.start, march_fn)
        _add_behind(res, behind)
        L[sl], T[sl], samples[sl], depth[sl] = res.radiance, res.transmittance, res.samples, res.depth
        if getattr(res, "value", None) is not None:
            value = np.zeros(n) if value is None else value
            value[sl] = res.value
        bar.update(done[sl.stop - 1])
    bar.close()
    elapsed = time.perf_counter() - t0
    if not (np.all(np.isfinite(L)) and np.all(np.isfinite(T))):
        bad = int(np.count_nonzero(~np.isfinite(L).all(axis=1) | ~np.isfinite(T.reshape(n, -1)).all(axis=1)))
        raise VolkitError(f"render produced {bad} non-finite pixel(s); a stage returned NaN or inf (check the transfer function and any custom stage)")
    info = dict(step=step, seconds=elapsed, samples=int(samples.sum()), backend="cpu", threshold=threshold, seed=seed,
                reconstruct=getattr(reconstruct, "__name__", reconstruct), classify=getattr(classify, "__name__", classify),
                march=getattr(march, "__name__", march))
    if shading is not None:
        info["shading"] = getattr(shading, "__name__", shading)
    if planes:
        info["clip"] = [(p.normal, p.offset) for p in planes]
    return Image(L.reshape(height, width, 3), T.reshape(height, width, *T.shape[1:]), samples.reshape(height, width),
                 depth.reshape(height, width), post=post_fn, info=info,
                 value=None if value is None else value.reshape(height, width))


def _behind(surfaces, origins, directions, t_enter, t_exit, background):
    """Slide 36's ``trace()`` behind the volume: ``(t_exit, radiance)`` with the chord clipped at the first surface.

    Without surfaces: ``(t_exit, None)``, and the marcher composites the background itself.
    """
    if surfaces is None:
        return t_exit, None
    t_exit, radiance, _ = surfaces.behind(origins, directions, t_enter, t_exit, background)
    return t_exit, radiance


def _add_behind(res, behind):
    """``L += T * behind`` for the rays that did not terminate (the marcher ran with a black background).

    ``T`` is ``(N,)``, or ``(N, 3)`` per channel through a coloured medium (an RGB extinction).
    """
    if behind is not None:
        T = res.transmittance[:, None] if res.transmittance.ndim == 1 else res.transmittance  # (N, 1) or (N, 3)
        res.radiance = res.radiance + np.where(np.reshape(res.terminated, (-1, 1)), 0.0, T) * behind


def trace(
    scene: Scene,
    origin,
    direction,
    *,
    step: float | None = None,
    reconstruct="trilinear",
    classify="post",
    march="auto",
    threshold: float = _march.DEFAULT_THRESHOLD,
    jitter: float = 0.0,
    shadow=None,
    shadow_step: float | None = None,
    clip=None,
    shading=None,
    surface_shade=None,
) -> RayRecord:
    """March one ray and record every sample (the per-ray view of the lessons).

    Uses exactly the sample positions :func:`render` uses for a pixel whose
    ray is ``(origin, direction)`` and whose jitter offset is ``jitter``, so
    ``trace(...).L`` equals that pixel's radiance. ``direction`` is normalised.

    Parameters
    ----------
    scene : Scene
    origin, direction : (3,)
    step, reconstruct, classify, march, threshold, shadow, shadow_step, clip, shading, surface_shade
        As for :func:`volkit.render`.
    jitter : float in [0, 1)
        The pixel's jitter offset (:func:`volkit._render.jitter_offsets`).

    Returns
    -------
    RayRecord
    """
    if not isinstance(scene, Scene):
        raise VolkitError(f"trace expects a volkit.Scene, got {type(scene).__name__}")
    o = np.asarray(origin, dtype=np.float64).reshape(3)
    d = np.asarray(direction, dtype=np.float64).reshape(3)
    norm = np.linalg.norm(d)
    if not np.isfinite(norm) or norm == 0:
        raise VolkitError("trace: direction must be a finite non-zero vector")
    if abs(norm - 1.0) > 1e-12:
        d = d / norm
    planes = _clip.clip_planes(clip)
    field_fn, march_fn, step = _stages(scene, step, reconstruct, classify, march, shadow, shadow_step, threshold,
                                       clip=planes, shading=shading)
    surfaces = surface_stage(scene, field_fn, step, reconstruct, classify, shadow, shadow_step, threshold, march_fn,
                             surface_shade)
    te, tx = _clip.clip_interval(o[None], d[None], *_oblique.ray_interval(scene.volume, o[None], d[None]), planes)
    tx, behind = _behind(surfaces, o[None], d[None], te, tx, scene.background)
    res = march_fn(field_fn, o[None], d[None], te, tx, step, scene.background if behind is None else 0.0,
                   threshold=threshold, jitter=np.array([jitter], dtype=np.float64), record=True)
    _add_behind(res, behind)
    r = res.record
    if r is None:
        raise VolkitError("trace: the marcher returned no record; a custom marcher must support record=True")
    return RayRecord(t=r["t"], dt=r["dt"], position=r["position"], value=r["value"], sigma_t=r["sigma_t"],
                     emission=r["emission"], transmittance=r["transmittance"], contribution=r["contribution"],
                     radiance=r["radiance"], L=res.radiance[0], origin=o, direction=d,
                     T=float(res.transmittance[0]) if np.ndim(res.transmittance) == 1 else res.transmittance[0],
                     t_enter=float(te[0]), t_exit=float(tx[0]), terminated=bool(res.terminated[0]),
                     background=np.asarray(scene.background), step=step)


def trace_pixel(scene: Scene, x: int, y: int, width: int, height: int, *, seed: int | None = None, **stages) -> RayRecord:
    """:func:`trace` the ray of pixel ``(x, y)`` (column, row from the top) of a ``width x height`` render.

    Parameters
    ----------
    scene : Scene
    x, y : int
    width, height : int
    seed : int, optional
        The render's jitter seed.
    **stages
        As for :func:`trace`.

    Returns
    -------
    RayRecord
    """
    o, d = scene.camera.ray(x, y, width, height)
    jitter = 0.0 if seed is None else float(jitter_offsets(width, height, seed)[y, x])
    return trace(scene, o, d, jitter=jitter, **stages)
