"""The stability atlas (issue 13): every method at its breaking point, with the theory, the error curve and the fix.

Each entry is a function ``f(quick=True) -> Breakdown``: it sweeps the parameter that breaks the method,
measures the error, states where the theory says the method breaks (``predicted``) and where it did
(``observed``), and measures the fix. ``tests/test_stability.py`` asserts, entry by entry, that the break
happens where the theory says and that the fix removes it; ``volkit stability --out DIR`` (``make stability``)
writes one figure per entry; lesson 14 walks through them.

The entries (:data:`ENTRIES`):

``step_vs_feature``      a step larger than the feature: the midpoint rule aliases a Gaussian sheet; Poisson
                         summation gives the worst-case relative error ``2 sum_k exp(-2 pi^2 k^2 (w / h)^2)``,
                         10 % at ``h = 2.56 w``. Fix: a step below the feature's width.
``sharp_tf``             a spike transfer function post-classified: the classified signal is a hat of half width
                         ``w / G``; Poisson gives ``2 sum_k sinc^2(k / x)`` at ``x = step G / w``: exact up to
                         ``x = 1``, 100 % at 2. Fix: pre-integration, or the default step ``w / G``.
``float32_exp``          optical depth past float32's ``exp`` range, on the GPU renderer: ``exp(-tau)`` is
                         subnormal beyond ``tau = 126 ln 2 = 87.3`` (zero on GPUs that flush subnormals, as
                         llvmpipe does) and rounds to zero beyond ``150 ln 2 = 104.0``, so ``-log T`` loses the
                         depth. Fix: carry ``tau``, not ``T`` (the GPU's DRR projection).
``float32_products``     ``T *= b`` over ``n`` steps in float32: relative error up to ``n (|delta_b| + u)``
                         (``u = 2^-24``, ``delta_b`` the rounding of ``b``). Fix: sum the optical depth (pairwise)
                         and take one ``exp``.
``termination``          early termination drops ``T_stop (rest)``: bias in ``[b thr L_max, thr L_max]``.
                         Fix: ``threshold = tolerance / L_max``.
``catmull_rom_overshoot`` Catmull-Rom overshoots a unit step by ``2/27`` a third of a cell past the edge (and
                         undershoots symmetrically): a transfer function above the data's range lights a ghost
                         shell. Fix: trilinear (no overshoot).
``pre_bleeding``         plain pre-classification interpolates ``Lv`` apart from ``sigma_t``: between an
                         opaque blue voxel and a transparent red one the red share of the light is the
                         interpolation weight ``t``. Fix: opacity weighting (``classify="pre"``): none.
``majorant``             delta tracking with an under-estimated majorant (x0.5, x0.9) is biased by
                         ``exp((1 - f) tau) - 1`` and refused; an over-estimated one (x10) is unbiased and costs
                         ``f`` times the tentative collisions.
``ratio_tracking``       ratio tracking's relative variance ``exp(tau / c) - 1`` (majorant ``c sigma``): past one
                         at ``tau = c ln 2``. Fix: residual ratio tracking (Novak et al. 2014): a control
                         ``sigma_c = f sigma`` taken in closed form leaves ``exp((1 - f) tau / c) - 1``, at
                         ``1 - f`` of the collisions; or a larger majorant (cost ``c``), or the marcher.
``adaptive_sheet``       adaptive steps behind a veil grow to ``h / T``, aliasing a thin glowing sheet as in
                         ``step_vs_feature`` with ``h / T`` for ``h``. Fix: cap the growth below the sheet's width.
``stored_steps_cap``     stored steps ``tau_max / sigma_max`` in a thin, bright brick cross it in one sample
                         without the cap. Fix: the cap (``max_factor`` render steps).
``bulk_lit``             bulk integration under a shadowing light: refused (one sample stands for a varying
                         in-scattering); per-step stored steps are the fix.
``llvmpipe_loop_cap``    llvmpipe ends a fragment's loops after 65535 iterations, silently. Fix: the renderer
                         refuses chords of more samples; the path tracer runs passes of ``loop_budget()``.
``mlem``                 MLEM's semi-convergence: on noisy counts the error falls, then rises as MLEM fits the
                         noise. Fix: stop at the minimum (or more counts).
``fbp_angles``           FBP with few angles: streaks until the angular Nyquist rate ``(pi / 2) N_detector``.
                         Fix: enough angles.

References
----------
Kak and Slaney, *Principles of Computerized Tomographic Imaging*, ch. 5 (angular sampling).
Novak et al., "Monte Carlo methods for volumetric light transport simulation", CGF 2018 (trackers, variance).
Goldberg, "What every computer scientist should know about floating-point arithmetic", 1991 (rounding bounds).
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field

import numpy as np

import volkit.accel as accel
import volkit.march as _march
import volkit.montecarlo as montecarlo
from ._camera import Camera
from ._dispatch import render, trace
from ._errors import VolkitError
from ._io_util import atomic_path
from ._lights import DirectionalLight
from ._scene import Scene
from ._transfer import TransferFunction
from ._volume import Volume
from .acquire import ct, pet

__all__ = ["Breakdown", "ENTRIES", "poisson_aliasing", "hat_aliasing", "run", "figure", "register", "plain_pre",
           "bleeding_scene"]

U32 = 2.0**-24  # float32's unit roundoff


@dataclass
class Breakdown:
    """One atlas entry: a method swept to its breaking point, the theory, and the fix.

    ``x`` is the swept parameter, ``error`` the method's measured error and ``theory`` the predicted one (None
    where the theory is a bound drawn as ``predicted`` only), ``fixed`` the error with the fix; ``predicted`` and
    ``observed`` are the parameter values where the error crosses ``level``. ``picture`` is ``(broken, fixed)``
    RGB images where the entry has them; ``refused`` the error message of a method volkit refuses there.
    """

    name: str
    title: str
    xlabel: str
    ylabel: str
    x: np.ndarray
    error: np.ndarray
    fixed: np.ndarray | None
    fix: str
    level: float
    predicted: float | None
    observed: float | None
    theory: np.ndarray | None = None
    logx: bool = True
    logy: bool = True
    picture: tuple | None = None
    refused: str | None = None
    extra: dict = field(default_factory=dict)


def poisson_aliasing(x, terms: int = 8):
    """Worst-case relative error of the midpoint (or any uniform) rule on a Gaussian of width ``w`` at step ``h = x w``.

    Poisson summation: ``sum_n h f(nh + s) = integral * (1 + 2 sum_k exp(-2 pi^2 k^2 / x^2) cos(2 pi k s / h))``;
    the worst offset ``s`` gives ``2 sum_k exp(-2 pi^2 k^2 / x^2)``.

    Parameters
    ----------
    x : float or array
        Step over the Gaussian's standard deviation.
    terms : int

    Returns
    -------
    float or array
    """
    x = np.asarray(x, dtype=np.float64)
    k = np.arange(1, terms + 1)[:, None]
    return 2.0 * np.sum(np.exp(-2.0 * np.pi**2 * k**2 / x.reshape(1, -1) ** 2), axis=0).reshape(x.shape)


def _crossing(x, y, level):
    """The first x where y reaches ``level`` (log-linear interpolation), None if it never does."""
    y = np.asarray(y, dtype=np.float64)
    above = np.flatnonzero(y >= level)
    if not above.size:
        return None
    i = int(above[0])
    if i == 0:
        return float(x[0])
    x0, x1, y0, y1 = x[i - 1], x[i], max(y[i - 1], 1e-300), y[i]
    f = (math.log(level) - math.log(y0)) / (math.log(y1) - math.log(y0)) if y1 > y0 else 1.0
    return float(x0 * (x1 / x0) ** f)


def _rays_1d(n, offsets=None):
    """``n`` rays along +x; ray ``i`` carries its feature offset in its y coordinate (the field reads ``x - y``)."""
    o = np.zeros((n, 3))
    if offsets is not None:
        o[:, 1] = offsets
    d = np.zeros((n, 3))
    d[:, 0] = 1.0
    return o, d


def _field_1d(sigma, emission):
    """A field of the position ``s = x - y`` along each ray: ``sigma(s)``, grey ``emission(s)``."""
    def f(points):
        s = points[:, 0] - points[:, 1]
        sig = sigma(s)
        return s, sig, np.repeat(emission(s)[:, None], 3, axis=1)
    return f


def _gaussian(center, width, peak):
    return lambda s: peak * np.exp(-0.5 * ((s - center) / width) ** 2)


def step_vs_feature(quick: bool = True) -> Breakdown:
    """The midpoint rule on a Gaussian sheet of width ``w`` (optical depth 1), steps ``h = x w``.

    Parameters
    ----------
    quick : bool
        Fewer steps and offsets.

    Returns
    -------
    Breakdown
    """
    w, tau = 1.0, 1.0
    xs = np.linspace(1.0, 6.0, 11 if quick else 26)
    m = 16 if quick else 48
    sigma = _gaussian(10.0, w, tau / (w * math.sqrt(2 * math.pi)))
    fld = _field_1d(sigma, lambda s: np.ones_like(s))

    def worst(h):
        offs = np.arange(m) * h / m
        o, d = _rays_1d(m, offs)
        res = _march.front_to_back(fld, o, d, np.zeros(m), np.full(m, 20.0), h, (0, 0, 0), threshold=0.0)
        return float(np.max(np.abs(-np.log(res.transmittance) - tau)) / tau)

    err = np.array([worst(x * w) for x in xs])
    fixed = np.array([worst(min(x, 0.5) * w) for x in xs])
    level = 0.1
    grid = np.linspace(1.0, 6.0, 2001)
    return Breakdown("step_vs_feature", "a step larger than the feature", "step / feature width", "relative error (worst offset)",
                     xs, err, fixed, "a step below half the feature's width", level,
                     _crossing(grid, poisson_aliasing(grid), level), _crossing(xs, err, level),
                     theory=poisson_aliasing(xs), logx=False)


def _gpu():
    """The GPU engine and its renderer's name, or ``(None, why)`` where no OpenGL context can be made."""
    import volkit.gpu as gpu  # only here: the atlas's GPU entries (volkit.gpu loads moderngl)

    ok, why = gpu.available()
    return (gpu, why) if ok else (None, why)


def _exp_slab(k):
    """A unit-valued cube [-1, 1]^3 under ``sigma_t = k v``, seen orthographically along z: every chord is 2."""
    vol = Volume(np.ones((4, 4, 4)), spacing=2 / 3, origin=(-1.0, -1.0, -1.0), name="slab")
    tf = TransferFunction.from_points([0.0, 1.0], [0.0, k], [[0, 0, 0]] * 2, name="linear")
    cam = Camera(eye=(0, 0, 4), target=(0, 0, 0), up=(0, 1, 0), projection="orthographic", ortho_height=1.0)
    return Scene(vol, tf, cam)


def float32_exp(quick: bool = True) -> Breakdown:
    """The GPU renderer's transmittance ``T`` (float32) of slabs of optical depth ``tau``: ``-log T`` against ``tau``.

    ``exp(-tau)`` in float32 is subnormal past ``tau = 126 ln 2 = 87.3`` and rounds to zero past ``150 ln 2 =
    104.0``; a GPU that flushes subnormals to zero (llvmpipe does) loses the depth at 87.3. The fix carries the
    optical depth, no ``exp``: the GPU's DRR projection (``march="drr"``) integrates the data along the ray, and
    ``tau = k DRR`` for ``sigma_t = k v``. Without an OpenGL context the entry falls back to numpy's float32
    ``exp`` (``extra["engine"]`` says which ran).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    taus = np.concatenate([np.geomspace(1.0, 80.0, 6 if quick else 16), np.linspace(84.0, 112.0, 15 if quick else 57)])
    gpu, engine = _gpu()
    if gpu is None:
        with np.errstate(divide="ignore", over="ignore", under="ignore"):
            t32 = np.exp(-taus.astype(np.float32)).astype(np.float64)
        depth = taus.astype(np.float32).astype(np.float64)
        engine = f"numpy float32 (no GPU here: {engine})"
    else:
        t32, depth = [], []
        for tau in taus:
            scene = _exp_slab(tau / 2.0)
            t32.append(float(gpu.render(scene, 2, 2, march="front_to_back", threshold=0.0, step=0.05).transmittance.max()))
            depth.append(float(gpu.render(scene, 2, 2, march="drr").value.max()) * tau / 2.0)
        t32, depth = np.array(t32), np.array(depth)
    with np.errstate(divide="ignore"):
        back = -np.log(t32)
    err = np.where(np.isfinite(back), np.abs(back - taus) / taus, 1.0)
    fixed = np.abs(depth - taus) / taus
    level = 1e-3
    return Breakdown("float32_exp", "optical depth past float32's exp range (GPU)", "optical depth tau",
                     "relative error of -log T", taus, np.maximum(err, 1e-12), np.maximum(fixed, 1e-12),
                     "carry the optical depth (the GPU's DRR: tau = k x integral of v), no exp", level,
                     126 * math.log(2.0), _crossing(taus, err, 1.0),
                     extra=dict(subnormal=126 * math.log(2.0), underflow=150 * math.log(2.0), engine=engine,
                                transmittance=t32))


LOOP_SHADER = """#version 330
uniform int u_start;
uniform int u_stop;
out vec4 count;
void main() {  // counts its own iterations; y's recurrence keeps the compiler from closing the loop into a formula
    float c = 0.0, y = 0.3;
    for (int i = u_start; i < u_stop; ++i) { c += 1.0; y = 0.5 * y + 0.25; }
    count = vec4(c, y, 0.0, 1.0);
}
"""


def llvmpipe_loop_cap(quick: bool = True) -> Breakdown:
    """A fragment loop of ``n`` iterations on this GPU: the iterations that ran, against ``n``.

    Mesa's llvmpipe ends a fragment's loops after :data:`volkit.gpu._marchers.LOOP_LIMIT` = 65535 iterations,
    silently: a ray of more samples would stop part-way with its radiance short and ``T`` too high. So the
    renderer refuses a render whose longest chord holds more samples (``chord_budget``: "use a larger step or
    backend='cpu'"; the lit loop counts shadow-ray iterations too), and the path tracer splits its work into
    passes of ``Renderer.loop_budget()`` iterations that resume where the last one stopped: the fix, measured
    here with the same loop run in such passes. NVIDIA drivers have no cap (the theory is then no shortfall).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    from .gpu._context import get_context  # the atlas's probe of the GPU itself
    from .gpu._marchers import LOOP_LIMIT, chord_budget

    ns = np.unique(np.geomspace(1000, 200000, 8 if quick else 24).astype(int))
    gpu, why = _gpu()
    if gpu is None:
        return Breakdown("llvmpipe_loop_cap", "the GPU's loop cap", "loop iterations asked for",
                         "share of the iterations not run", ns.astype(float), np.full(len(ns), 1e-12), None,
                         "refuse longer chords; passes of loop_budget() (path tracer)", 1e-6, None, None,
                         refused=f"not measured: no OpenGL context here ({why})", extra=dict(renderer=None))
    ctx = get_context()
    name = ctx.info.get("GL_RENDERER", "?")
    cap = LOOP_LIMIT if "llvmpipe" in name else None
    budget = LOOP_LIMIT - 512 if cap else 1 << 24  # Renderer.loop_budget()
    import moderngl

    with ctx:  # current on this thread (another EGL user, e.g. pyrender, may have made its own current)
        prog = ctx.program(vertex_shader="#version 330\nin vec2 p;\nvoid main() { gl_Position = vec4(p, 0.0, 1.0); }",
                           fragment_shader=LOOP_SHADER)
        vbo = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], dtype="f4").tobytes())
        vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
        tex = ctx.texture((1, 1), 4, dtype="f4")
        fbo = ctx.framebuffer(color_attachments=[tex])

        def iterations(start, stop):
            prog["u_start"].value, prog["u_stop"].value = int(start), int(stop)
            fbo.use()
            vao.render(moderngl.TRIANGLES)
            return float(np.frombuffer(fbo.read(components=4, dtype="f4"), dtype="f4")[0])

        try:
            ran = np.array([iterations(0, n) for n in ns])
            passes = np.array([sum(iterations(a, min(a + budget, n)) for a in range(0, int(n), budget)) for n in ns])
        finally:
            for obj in (vao, vbo, prog, fbo, tex):
                obj.release()
    refused = None
    try:  # what the renderer does with a step whose longest chord would pass the cap
        chord_budget(_exp_slab(1.0), float(np.linalg.norm(_exp_slab(1.0).volume.extent)) / (2 * LOOP_LIMIT))
    except VolkitError as exc:
        refused = str(exc)
    err = (ns - ran) / ns
    theory = np.maximum(0.0, 1.0 - cap / ns) if cap else np.zeros(len(ns))
    return Breakdown("llvmpipe_loop_cap", f"the GPU's loop cap ({name})", "loop iterations asked for",
                     "share of the iterations not run", ns.astype(float), np.maximum(err, 1e-12),
                     np.maximum((ns - passes) / ns, 1e-12), "refuse longer chords; passes of loop_budget() (path tracer)",
                     1e-6, float(cap) if cap else None, float(ran.max()) if np.any(ran < ns) else None,
                     theory=np.maximum(theory, 1e-12), refused=refused if cap else None,
                     extra=dict(renderer=name, ran=ran, passes=passes, cap=cap))


def plain_pre(volume, transfer, points, reconstruct):
    """Pre-classification without opacity weighting (the broken method of :func:`pre_bleeding`).

    Interpolates ``sigma_t`` and ``Lv`` of the classified voxels separately, so a sample between a transparent
    voxel and an opaque one takes the transparent voxel's colour in proportion to its interpolation weight,
    with the opaque voxel's extinction. A classification stage: ``render(classify=plain_pre)``.

    Parameters
    ----------
    volume : Volume
    transfer : TransferFunction
    points : (M, 3)
    reconstruct : callable

    Returns
    -------
    value, sigma_t, emission
        As :func:`volkit.classify.pre`.
    """
    import volkit.classify as classify

    optical = np.maximum(reconstruct(classify.classified_volume(volume, transfer), points), 0.0)
    return reconstruct(volume, points), optical[..., 0], optical[..., 1:4]


def bleeding_scene(n=16):
    """A blue cube (value 1, ``sigma_t`` 8) in red surroundings (value 0) that the transfer function makes invisible.

    Parameters
    ----------
    n : int
        Nodes per axis.

    Returns
    -------
    Scene
        Every value with ``sigma_t > 0`` is pure blue: red light can only come from the transparent red voxels.
    """
    g = np.abs(np.linspace(-1, 1, n))
    inside = (g[:, None, None] <= 0.45) & (g[None, :, None] <= 0.45) & (g[None, None, :] <= 0.45)
    vol = Volume(inside.astype(float), spacing=2 / (n - 1), origin=(-1, -1, -1), name="blue_cube")
    tf = TransferFunction.from_points([0.0, 0.5, 1.0], [0.0, 0.0, 8.0], [[1, 0, 0], [0, 0, 1], [0, 0, 1]], name="blue")
    return Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=30, elevation=25), background=(0, 0, 0))


def _red_share(image):
    return float(image.radiance[..., 0].sum() / max(image.radiance.sum(), 1e-300))


def pre_bleeding(quick: bool = True) -> Breakdown:
    """Plain pre-classification across the blue cube's face: the red share of the emitted light at a fraction
    ``t`` of the cell from the blue node to its red (transparent) neighbour.

    Trilinear interpolation of the classified nodes gives ``sigma_t = (1 - t) 8`` and ``Lv = (1 - t) blue + t red``:
    the red share is ``t`` (the theory), half the light at mid-cell. Opacity weighting (``classify="pre"``,
    Wittenbrink, Malzbender and Goss 1998) interpolates ``sigma_t Lv``: the red node weighs 0, no red at any ``t``.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    import volkit.classify as classify
    import volkit.reconstruct as rec

    scene = bleeding_scene()
    spacing = 2 / 15
    ts = np.linspace(0.0, 0.95, 20 if quick else 96)
    pts = np.stack([-1 + 5 * spacing - ts * spacing, np.full_like(ts, -1 + 7 * spacing),
                    np.full_like(ts, -1 + 7 * spacing)], axis=1)  # node 5 (blue) towards node 4 (red) along x

    def share(cls):
        _, sigma, emission = cls(scene.volume, scene.transfer, pts, rec.trilinear)
        return np.where(sigma > 0, emission[:, 0] / np.maximum(emission.sum(axis=1), 1e-300), 0.0)

    size = 16 if quick else 48
    broken = render(scene, size, size, classify=plain_pre, progress=False)
    weighted = render(scene, size, size, classify="pre", progress=False)
    level = 0.1
    return Breakdown("pre_bleeding", "pre-classification bleeding", "t (cell fraction towards the red node)",
                     "red share of the emitted light", ts, np.maximum(share(plain_pre), 1e-12),
                     np.maximum(share(classify.pre), 1e-12), "opacity-weighted pre-classification (classify='pre')",
                     level, level, _crossing(ts, share(plain_pre), level), theory=np.maximum(ts, 1e-12), logx=False,
                     picture=None if quick else (broken.display, weighted.display),
                     extra=dict(image_red_share=_red_share(broken), fixed_image_red_share=_red_share(weighted)))


def float32_products(quick: bool = True) -> Breakdown:
    """``T *= exp(-tau / n)`` n times in float32 (total optical depth 1) against one ``exp`` of the pairwise sum.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    ns = np.unique(np.geomspace(10, 1e5, 9 if quick else 17).astype(int))
    exact = math.exp(-1.0)
    err, fixed, bound = [], [], []
    for n in ns:
        b = math.exp(-1.0 / n)
        b32 = np.float32(b)
        t = np.multiply.accumulate(np.full(n, b32, dtype=np.float32))[-1]  # sequential, as the shader's loop
        err.append(abs(float(t) - exact) / exact)
        tau = np.sum(np.full(n, np.float32(1.0 / n), dtype=np.float32))  # pairwise in numpy
        fixed.append(abs(float(np.exp(-tau)) - exact) / exact)
        bound.append(n * (abs(float(b32) - b) / b + U32))
    err, fixed, bound = np.array(err), np.array(fixed), np.array(bound)
    level = 1e-4
    return Breakdown("float32_products", "transmittance products in float32", "steps n", "relative error of T",
                     ns.astype(float), np.maximum(err, 1e-12), np.maximum(fixed, 1e-12),
                     "sum the optical depth pairwise, one exp", level, _crossing(ns, bound, level), _crossing(ns, err, level),
                     theory=bound)


def termination(quick: bool = True) -> Breakdown:
    """Early termination's bias on a dense emitting slab (L_v = 1) before a background of 1, against its bound.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    sigma, h = 10.0, 0.01
    thresholds = np.geomspace(1e-4, 0.3, 9 if quick else 25)
    fld = _field_1d(lambda s: np.where((s > 0) & (s < 3), sigma, 0.0), lambda s: np.ones_like(s))
    o, d = _rays_1d(1)
    args = (fld, o, d, np.zeros(1), np.full(1, 4.0), h, (1.0, 1.0, 1.0))
    full = _march.front_to_back(*args, threshold=0.0).radiance[0, 0]
    bias = np.array([full - _march.front_to_back(*args, threshold=float(t)).radiance[0, 0] for t in thresholds])
    tol = 1e-3
    fixed = np.array([full - _march.front_to_back(*args, threshold=min(float(t), tol / 1.0)).radiance[0, 0]
                      for t in thresholds])
    return Breakdown("termination", "early-termination threshold against its bound", "threshold", "dropped radiance",
                     thresholds, bias, fixed, f"threshold = tolerance / L_max (tolerance {tol:g})", tol, tol,
                     _crossing(thresholds, bias, tol), theory=thresholds * 1.0,
                     extra=dict(lower=math.exp(-sigma * h), sigma_step=sigma * h))


def _step_volume(n=12, edge=6):
    data = np.zeros((n, 4, 4))
    data[edge:] = 1.0
    return Volume(data, spacing=1.0, origin=(0.0, 0.0, 0.0), name="step")


def catmull_rom_overshoot(quick: bool = True) -> Breakdown:
    """Catmull-Rom and trilinear reconstruction across a unit step (nodes 0 | 1 between index 5 and 6).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    import volkit.reconstruct as rec

    vol = _step_volume()
    xs = np.linspace(3.0, 9.0, 181 if quick else 601)
    pts = np.stack([xs, np.full_like(xs, 1.5), np.full_like(xs, 1.5)], axis=1)
    cr, tri = rec.catmull_rom(vol, pts), rec.trilinear(vol, pts)
    picture = None
    if not quick:
        picture = _ghost_pictures()
    over = cr - 1.0
    return Breakdown("catmull_rom_overshoot", "Catmull-Rom overshoot", "position (cells)", "reconstructed value", xs, cr, tri,
                     "trilinear reconstruction (no overshoot)", 1.0 + 2.0 / 27.0, 6.0 + 1.0 / 3.0,
                     float(xs[np.argmax(cr)]), logx=False, logy=False, picture=picture,
                     extra=dict(overshoot=float(over.max()), undershoot=float(cr.min()), at_min=float(xs[np.argmin(cr)])))


def ghost_scene(n=16):
    """A unit cube of value 1 in a 0 volume, under a transfer function that is zero up to 1.0 (the data's maximum).

    Parameters
    ----------
    n : int
        Nodes per axis.

    Returns
    -------
    Scene
        Only a reconstruction that overshoots 1.0 (Catmull-Rom) makes anything visible.
    """
    g = np.abs(np.linspace(-1, 1, n))
    inside = (g[:, None, None] <= 0.5) & (g[None, :, None] <= 0.5) & (g[None, None, :] <= 0.5)
    vol = Volume(inside.astype(float), (2 / (n - 1),) * 3, (-1, -1, -1), name="cube")
    tf = TransferFunction.from_points([0.0, 1.0, 1.02, 1.1], [0.0, 0.0, 40.0, 40.0],
                                      [[0, 0, 0], [0, 0, 0], [1.0, 0.3, 0.1], [1.0, 0.3, 0.1]], name="above_one")
    return Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=30, elevation=25), background=(0.02, 0.02, 0.05))


def _ghost_pictures(size=48):
    s = ghost_scene()
    return (render(s, size, size, reconstruct="catmull_rom").display, render(s, size, size).display)


def _homogeneous_rays(n, sigma, length):
    o, d = _rays_1d(n)
    return _field_1d(lambda s: np.full_like(s, sigma), lambda s: np.zeros_like(s)), o, d, np.zeros(n), np.full(n, length)


def _clamped_delta_tracking(sigma, sigma_max, length, n, rng):
    """Delta tracking that accepts with probability min(1, sigma / sigma_max): what an unchecked tracker does."""
    t, alive = np.zeros(n), np.ones(n, dtype=bool)
    escaped = np.zeros(n, dtype=bool)
    while alive.any():
        t[alive] += rng.exponential(1.0 / sigma_max, alive.sum())
        out = alive & (t >= length)
        escaped |= out
        alive &= ~out
        real = alive & (rng.random(n) < min(1.0, sigma / sigma_max))
        alive &= ~real
    return escaped.astype(float)


def majorant(quick: bool = True) -> Breakdown:
    """Delta tracking through a homogeneous slab (optical depth 2) with the majorant ``f sigma``.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    sigma, length, n = 2.0, 1.0, 4000 if quick else 40000
    factors = np.array([0.5, 0.7, 0.9, 1.0, 2.0, 5.0, 10.0])
    exact = math.exp(-sigma * length)
    bias, cost = [], []
    refused = None
    for i, f in enumerate(factors):
        rng = np.random.default_rng(100 + i)
        fld, o, d, te, tx = _homogeneous_rays(n, sigma, length)
        calls = [0]

        def counted(points, fld=fld, calls=calls):
            calls[0] += len(points)
            return fld(points)

        try:
            est = montecarlo.delta_tracking_transmittance(counted, o, d, te, tx, f * sigma, rng)
        except VolkitError as exc:
            refused = refused or str(exc)
            est = _clamped_delta_tracking(sigma, f * sigma, length, n, np.random.default_rng(100 + i))
            calls[0] = np.nan
        bias.append(abs(est.mean() - exact) / exact)
        cost.append(calls[0] / n)
    bias, cost = np.array(bias), np.array(cost)
    theory = np.where(factors < 1, np.exp((1 - np.minimum(factors, 1)) * sigma * length) - 1, 0.0)
    return Breakdown("majorant", "delta tracking with a wrong majorant", "majorant / max extinction",
                     "relative bias of T", factors, np.maximum(bias, 1e-4), cost / np.nanmin(cost), 
                     "never below the true maximum (refused); above it costs f x", 0.05, 1.0, None, theory=theory,
                     logy=True, refused=refused,
                     extra=dict(cost=cost, expected_cost=factors * (1 - exact), stderr=math.sqrt(exact * (1 - exact) / n)))


def ratio_tracking(quick: bool = True) -> Breakdown:
    """Ratio tracking's relative variance through homogeneous slabs of optical depth tau, majorant ``c sigma``.

    The fix, residual ratio tracking (:func:`volkit.montecarlo.residual_ratio_tracking_transmittance`),
    with a control ``f sigma`` (``f = 0.9``: a minorant 10 % low, as a brick's minimum is below most of
    the brick) and a residual majorant ``c`` times the residual ``(1 - f) sigma``: it tracks the residual
    optical depth ``(1 - f) tau`` only, so its relative variance is ``exp((1 - f) tau / c) - 1``.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    n = 4000 if quick else 40000
    taus = np.array([0.25, 0.5, 1.0, 1.5, 2.0, 3.0, 4.0] if quick else np.linspace(0.25, 6.0, 24))
    c, f = 1.5, 0.9

    def rel_var(seed, residual):
        out, m2, calls = [], [], 0
        for i, tau in enumerate(taus):
            fld, o, d, te, tx = _homogeneous_rays(n, tau, 1.0)
            evaluated = [0]

            def counted(points, fld=fld, evaluated=evaluated):
                evaluated[0] += len(points)
                return fld(points)

            rng = np.random.default_rng(seed + i)
            if residual:
                est = montecarlo.residual_ratio_tracking_transmittance(counted, o, d, te, tx, f * tau,
                                                                       c * (1 - f) * tau, rng)
            else:
                est = montecarlo.ratio_tracking_transmittance(counted, o, d, te, tx, c * tau, rng)
            out.append(np.mean(est**2) / math.exp(-2 * tau) - 1.0)
            m2.append(np.mean(est**2))
            calls += evaluated[0]
        return np.array(out), np.array(m2), calls / (n * len(taus))

    measured, m2, calls = rel_var(200, False)
    fixed, m2_fixed, calls_fixed = rel_var(300, True)
    return Breakdown("ratio_tracking", "ratio tracking in thick media", "optical depth tau", "relative variance of T",
                     taus, np.maximum(measured, 1e-6), np.maximum(fixed, 1e-6),
                     f"residual ratio tracking (control {f:g} sigma): exp({1 - f:.1f} tau / {c:g}) - 1",
                     1.0, c * math.log(2.0), _crossing(taus, measured, 1.0), theory=np.exp(taus / c) - 1.0, logx=False,
                     extra=dict(c=c, f=f, n=n, second_moment=m2, fixed_second_moment=m2_fixed,
                                fixed_theory=np.exp((1 - f) * taus / c) - 1.0, collisions=calls,
                                fixed_collisions=calls_fixed))


def adaptive_sheet(quick: bool = True) -> Breakdown:
    """Adaptive steps (``h / T``) behind an absorbing veil, then a thin glowing sheet of width ``w``.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    h, w, tau_s = 0.005, 0.02, 0.002
    m = 12 if quick else 32
    veils = np.geomspace(1.0, 1 / 32, 9 if quick else 21)  # transmittance behind the veil

    def worst(t_v, spec):
        sigma_v = -math.log(t_v)
        offs = np.linspace(0.0, h / t_v, m, endpoint=False)  # the sheet's position across one grown step

        def fld(points):  # a veil over [0, 1], the sheet at 1.5 + the ray's offset (its y coordinate)
            s, off = points[:, 0], points[:, 1]
            sheet = tau_s / (w * math.sqrt(2 * math.pi)) * np.exp(-0.5 * ((s - 1.5 - off) / w) ** 2)
            sig = np.where((s > 0) & (s < 1), sigma_v, 0.0) + sheet
            return s, sig, np.repeat(np.where(s > 1.2, 1.0, 0.0)[:, None], 3, axis=1)

        o, d = _rays_1d(m, offs)
        res = spec(fld, o, d, np.zeros(m), np.full(m, 3.0), h, (0, 0, 0), threshold=0.0)
        # the sheet's optical depth as marched, whatever the veil's: L = T_a (1 - e^-t), T = T_a e^-t, so t = ln(1 + L / T)
        marched = np.log1p(res.radiance[:, 0] / res.transmittance)
        return float(np.max(np.abs(marched - tau_s)) / tau_s)

    grow = accel.adaptive(power=1.0, max_factor=64.0)
    capped = accel.adaptive(power=1.0, max_factor=w / h)  # the grown step never above the sheet's width
    xs = h / veils / w
    err = np.array([worst(t, grow) for t in veils])
    fixed = np.array([worst(t, capped) for t in veils])
    level = 0.1
    grid = np.linspace(xs.min(), xs.max(), 2001)
    return Breakdown("adaptive_sheet", "adaptive steps on a thin glowing sheet", "grown step h / T over sheet width",
                     "relative error of the sheet's optical depth", xs, np.maximum(err, 1e-9), np.maximum(fixed, 1e-9),
                     "cap the growth: max_factor <= width / step", level, _crossing(grid, poisson_aliasing(grid), level),
                     _crossing(xs, err, level), theory=poisson_aliasing(xs), logx=False)


def _sheet_scene(center, width=2.0, n=65):
    x = np.arange(n, dtype=float)
    data = np.repeat(np.repeat(np.exp(-0.5 * ((x - center) / width) ** 2)[:, None, None], 3, 1), 3, 2)
    vol = Volume(data, spacing=1.0, origin=(0.0, 0.0, 0.0), name="sheet")
    # thin and bright: sigma 0.01 everywhere (no brick is empty), emission 40 at the sheet's peak
    tf = TransferFunction.from_points([0.0, 1.0], [0.01, 0.01], [[0, 0, 0], [40.0, 40.0, 40.0]], name="glow")
    return Scene(vol, tf, Camera(eye=(-5, 1, 1), target=(0, 1, 1), up=(0, 0, 1)))


def stored_steps_cap(quick: bool = True) -> Breakdown:
    """Stored steps through a thin bright sheet (width 2 cells) in 8-cell bricks, cap ``max_factor`` render steps.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    h = 0.5
    factors = np.array([1.0, 2.0, 4.0, 8.0, 16.0, 1e9])
    centers = 28.0 + np.arange(0, 8, 2.0 if quick else 0.5)
    o, d = np.array([-1.0, 1.0, 1.0]), np.array([1.0, 0.0, 0.0])
    err = np.zeros(len(factors))
    for c in centers:
        s = _sheet_scene(c)
        ref = trace(s, o, d, step=h / 8, threshold=0.0, march="front_to_back").L[0]
        grid = accel.StepGrid(s, tau_max=0.1, brick=8)
        for i, f in enumerate(factors):
            got = trace(s, o, d, step=h, threshold=0.0, march=accel.stored_steps(grid, max_factor=f)).L[0]
            err[i] = max(err[i], abs(got - ref) / ref)
    intervals = np.minimum(factors * h, 8.0)  # the brick's 8 cells bound every interval
    level = 0.1
    fine = np.geomspace(1.0, 16.0, 2001)
    return Breakdown("stored_steps_cap", "stored steps without their cap", "cap (render steps)", "relative error (worst)",
                     factors, np.maximum(err, 1e-9), np.maximum(err[[2]].repeat(len(factors)), 1e-9),
                     "keep the cap (max_factor = 4 render steps)", level,
                     _crossing(fine, poisson_aliasing(np.minimum(fine * h, 8.0) / 2.0), level), _crossing(factors, err, level),
                     theory=poisson_aliasing(intervals / 2.0), extra=dict(interval_over_width=intervals / 2.0))


def bulk_lit(quick: bool = True) -> Breakdown:
    """Bulk integration of a homogeneous cube under a directional light: refused; per-step stored steps instead.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    n, size = 9 if quick else 17, 4 if quick else 32
    g = np.abs(np.linspace(-1, 1, n))
    inside = (g[:, None, None] <= 0.5) & (g[None, :, None] <= 0.5) & (g[None, None, :] <= 0.5)
    vol = Volume(inside.astype(float), (2 / (n - 1),) * 3, (-1, -1, -1), name="cube")
    tf = TransferFunction.from_points([0.0, 0.2, 1.0], [0.0, 2.5, 10.0], [[0, 0, 0]] * 3, albedo=[[0.9] * 3] * 3)
    scene = Scene(vol, tf, Camera.orbit(distance=4.0, azimuth=25, elevation=30), background=(0.0, 0.0, 0.05),
                  lights=(DirectionalLight((1.0, -0.6, -0.4), (3.0, 3.0, 3.0)),))
    step = 0.04
    refused = None
    try:
        render(scene, 4, 4, step=step, threshold=0, march=accel.stored_steps(accel.StepGrid(scene, 0.05, 2, bulk=True)))
    except VolkitError as exc:
        refused = str(exc)
    ref = render(scene, size, size, step=step / 8, threshold=0).radiance
    taus = np.array([0.4, 0.2])  # per-step stored steps tau_max / sigma_max: 0.04 and 0.02 in the cube
    fixed = np.array([float(np.sqrt(np.mean((render(scene, size, size, step=step, threshold=0, march=accel.stored_steps(
        accel.StepGrid(scene, tau_max=t, brick=2))).radiance - ref) ** 2))) for t in taus])
    return Breakdown("bulk_lit", "bulk integration when lit (refused)", "tau_max of the per-step grid", "RMSE", taus,
                     fixed, fixed, "per-step stored steps (bulk=False)", 0.0, None, None, logx=False, refused=refused,
                     extra=dict(peak=float(ref.max())))


def mlem(quick: bool = True) -> Breakdown:
    """MLEM on noisy and on noise-free counts of a 2D PET phantom: the error against the true activity per iteration.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    shape, iters = ((24, 24, 2), 60) if quick else ((48, 48, 2), 150)
    act = pet.activity_phantom(shape=shape, bounds=((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5)))
    truth = act.data

    def curve(noise):
        errs = []
        scan = pet.pet_scan(act, counts=3e4, angles=36, seed=1, noise=noise)
        pet.mlem(scan, iterations=iters, callback=lambda k, e: errs.append(
            float(np.sqrt(np.mean((np.asarray(e).reshape(truth.shape) - truth) ** 2)) / np.sqrt(np.mean(truth**2)))))
        return np.array(errs)

    noisy, clean = curve(True), curve(False)
    k = np.arange(1, iters + 1, dtype=float)
    best = int(np.argmin(noisy))
    return Breakdown("mlem", "MLEM's semi-convergence", "iteration", "relative RMSE of the activity", k, noisy, clean,
                     f"stop at the minimum (iteration {best + 1}) or collect more counts", float(noisy[best]),
                     None, float(best + 1), logx=True, logy=True, extra=dict(best=best + 1))


def fbp_angles(quick: bool = True) -> Breakdown:
    """FBP of a 2D Shepp-Logan slice from n angles, relative RMSE against the phantom.

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    n = 32 if quick else 64
    vol = ct.shepp_logan(shape=(n, n, 2), bounds=((-10.0, -10.0, -0.5), (10.0, 10.0, 0.5)))
    counts = np.array([4, 8, 12, 24, 32, 50, 100] if quick else [4, 6, 8, 12, 16, 24, 32, 50, 64, 100, 150, 200])
    n_det = n  # detector bins: the slice's width in voxels (radon's default spacing)
    err = []
    for a in counts:
        rec = ct.fbp(ct.radon(vol, angles=int(a)))
        err.append(float(np.sqrt(np.mean((rec.data - vol.data) ** 2)) / np.sqrt(np.mean(vol.data**2))))
    err = np.array(err)
    nyquist = math.pi / 2 * n_det
    level = 1.02 * float(err[-1])  # within 2 % of the most angles' error: the angles no longer limit it
    saturated = counts[np.flatnonzero(err <= level)[0]]
    return Breakdown("fbp_angles", "FBP with few angles", "angles", "relative RMSE", counts.astype(float), err,
                     None, f"at least (pi / 2) x detector bins = {nyquist:.0f} angles", level, nyquist, float(saturated),
                     extra=dict(n_detector=n_det))


def hat_aliasing(x, terms: int = 4000):
    """Worst-case relative error of a uniform rule on a hat (triangle) of half width ``a`` at step ``h = x a``.

    Poisson summation with the hat's transform ``a sinc^2(nu a)``: ``2 sum_k sinc^2(k / x)``; zero for
    ``x <= 1`` (hats at the spacing of their half width sum to one), 1 at ``x = 2``.

    Parameters
    ----------
    x : float or array
    terms : int

    Returns
    -------
    float or array
    """
    x = np.asarray(x, dtype=np.float64)
    k = np.arange(1, terms + 1)[:, None]
    return 2.0 * np.sum(np.sinc(k / x.reshape(1, -1)) ** 2, axis=0).reshape(x.shape)


def sharp_tf(quick: bool = True) -> Breakdown:
    """Post-classification of a spike transfer function (half width ``w = 0.02`` in value) on a linear ramp
    (gradient ``G = 1``), steps ``x w / G``; the fix is pre-integration (``classify="preintegrated"``).

    Parameters
    ----------
    quick : bool

    Returns
    -------
    Breakdown
    """
    n = 33
    ramp = np.linspace(0.0, 1.0, n)
    vol = Volume(np.repeat(np.repeat(ramp[:, None, None], 2, 1), 2, 2), spacing=1 / 32, origin=(0.0, 0.0, 0.0))
    w, c, peak = 0.02, 0.5, 10.0
    tf = TransferFunction.from_points([0, c - w, c, c + w, 1], [0, 0, peak, 0, 0], [[1, 1, 1]] * 5, name="spike")
    o, d = np.array([-1.0, 1 / 64, 1 / 64]), np.array([1.0, 0.0, 0.0])
    scene = Scene(vol, tf, Camera(eye=tuple(o), target=(0, 1 / 64, 1 / 64), up=(0, 0, 1)))
    tau = peak * w  # the hat's area: the optical depth across it, in value (G = 1)
    xs = np.array([1.0, 1.25, 1.5, 2.0] if quick else np.linspace(0.5, 4.0, 15))

    def worst(x, classify, offsets):
        return max(abs(-math.log(trace(scene, o, d, step=x * w, threshold=0.0, march="front_to_back", classify=classify,
                                       jitter=float(u)).T) - tau) / tau for u in np.linspace(0, 1, offsets, endpoint=False))

    offsets = 8 if quick else 32
    err = np.array([worst(x, "post", offsets) for x in xs])
    fixed = np.array([worst(x, "preintegrated", 2 if quick else 16) for x in xs])
    # Poisson at the offsets actually taken: midpoints at t_enter + (k + 1/2 - u) h, the hat's centre at t = 1.5
    k = np.arange(1, 4001)[:, None]
    at_offsets = []
    for x in xs:
        h = x * w
        phase = ((1.5 - 1.0 - (0.5 - np.linspace(0, 1, offsets, endpoint=False)) * h) / h) % 1.0
        at_offsets.append(float(np.max(np.abs(2 * np.sum(np.sinc(k / x) ** 2 * np.cos(2 * np.pi * k * phase), axis=0)))))
    level = 0.1
    grid = np.linspace(1.0, 4.0, 601)
    return Breakdown("sharp_tf", "a sharp transfer function, post-classified", "step / (feature width / gradient)",
                     "relative error of the optical depth", xs, np.maximum(err, 1e-12), np.maximum(fixed, 1e-12),
                     "pre-integration (or a step below w / G, volkit's default)", level,
                     _crossing(grid, hat_aliasing(grid), level), _crossing(xs, err, level), theory=hat_aliasing(xs),
                     logx=False, extra=dict(at_offsets=np.array(at_offsets)))


#: Name -> entry, in the order the atlas shows them.
ENTRIES = {f.__name__: f for f in (step_vs_feature, sharp_tf, float32_exp, float32_products, termination, catmull_rom_overshoot,
                                    pre_bleeding, majorant, ratio_tracking, adaptive_sheet, stored_steps_cap, bulk_lit,
                                    llvmpipe_loop_cap, mlem, fbp_angles)}


def figure(b: Breakdown):
    """The entry's figure: its error curve with the theory and the fix, beside its picture where it has one.

    Parameters
    ----------
    b : Breakdown

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    from .figures import readable_log_ticks

    panels = 2 if b.picture is not None else 1
    fig, axes = plt.subplots(1, panels + (1 if b.picture is not None else 0), figsize=(5.2 * (panels + (1 if b.picture else 0)) - 0.4 * panels, 4.2),
                             squeeze=False)
    axes = axes[0]
    ax = axes[-1]
    ax.plot(b.x, b.error, "o-", color="tab:red", ms=4, label="method")
    if b.theory is not None:
        ax.plot(b.x, np.maximum(b.theory, 1e-12) if b.logy else b.theory, "--", color="k", lw=1, label="theory")
    if b.fixed is not None:
        ax.plot(b.x, b.fixed, "s-", color="tab:blue", ms=3, label="fix")
    if b.predicted is not None and np.isfinite(b.predicted) and b.x.min() <= b.predicted <= b.x.max():
        ax.axvline(b.predicted, color="tab:green", ls=":", lw=1.5, label="predicted break")
    if b.level and b.logy:
        ax.axhline(b.level, color="0.6", lw=0.8)
    if b.logx:
        ax.set_xscale("log")
        if b.x.max() / b.x.min() <= 120:  # 1-2-5 labels fit two decades; wider ranges keep the decades only
            readable_log_ticks(ax.xaxis)
    if b.logy:
        ax.set_yscale("log")
    ax.set_xlabel(b.xlabel)
    ax.set_ylabel(b.ylabel)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(b.title, fontsize=10)
    if b.picture is not None:
        for a, img, label in zip(axes[:2], b.picture, ("broken", "fixed")):
            a.imshow(np.clip(img, 0, 1))
            a.set_title(label, fontsize=9)
            a.set_axis_off()
    fig.text(0.5, 0.005, f"fix: {b.fix}" if b.refused is None else "refused; fix: " + b.fix, ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    return fig


def run(out, names=None, quick: bool = False) -> list:
    """Compute the atlas entries and write one figure per entry (``stability_NAME.png``) into ``out``.

    Parameters
    ----------
    out : path
    names : sequence of str, optional
        Entries of :data:`ENTRIES` (default all).
    quick : bool

    Returns
    -------
    list of (Breakdown, Path)
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from pathlib import Path

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    done = []
    for name in names or ENTRIES:
        if name not in ENTRIES:
            raise VolkitError(f"unknown atlas entry {name!r}; choose from {', '.join(ENTRIES)}")
        b = ENTRIES[name](quick=quick)
        fig = figure(b)
        path = out / f"stability_{name}.png"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=100, format="png")
        plt.close(fig)
        done.append((b, path))
    return done


def _fmt(v):
    return "-" if v is None else f"{v:.3g}"


def _cmd(args):
    for b, path in run(args.out, args.only or None, quick=args.quick):
        print(f"{b.name:24} predicted break {_fmt(b.predicted):>8}  observed {_fmt(b.observed):>8}  "
              f"{'refused; ' if b.refused else ''}fix: {b.fix}  -> {path}")
    return 0


def register(sub):
    """Add ``volkit stability`` to the command line.

    Parameters
    ----------
    sub : argparse subparsers

    Returns
    -------
    None
    """
    p = sub.add_parser("stability", help="the stability atlas: every method at its breaking point, one figure each",
                       description="Write stability_NAME.png per entry: the error curve, the theory and the fix.")
    p.add_argument("--out", default="out/stability", help="folder for the figures (default out/stability/)")
    p.add_argument("--only", nargs="*", metavar="ENTRY", help=f"some entries only: {', '.join(ENTRIES)}")
    p.add_argument("--quick", action="store_true", help="fewer points (seconds instead of a minute)")
    p.set_defaults(func=_cmd)


if __name__ == "__main__":  # pragma: no cover
    parser = argparse.ArgumentParser(prog="python -m volkit.stability")
    register(parser.add_subparsers(dest="command"))
    a = parser.parse_args(["stability"] + __import__("sys").argv[1:])
    raise SystemExit(a.func(a))
