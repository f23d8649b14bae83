"""Stage checks at the render boundary: a student's function of the wrong shape fails here, by name.

The renderer calls each stage many thousand times; checking every call would
cost as much as the stage. Instead :func:`check_stages` probes the
reconstruction and classification stages once per render on a few points
inside the volume (a seeded set), before any ray is marched, and
:func:`check_march_result` checks what the marcher returns for each chunk of
rays (a few vectorized comparisons per chunk). A failure raises
:class:`volkit.VolkitError` naming the stage, the signature the renderer
calls it with, and the first bad sample (its index, position and value).

Errors the stage raises itself pass through unchanged when they are already
clear: a :class:`volkit.VolkitError`, and the ``NotImplementedError`` of an
exercise stub (it names the exercise to write). Any other exception is
reported with the stage's name and contract, chained to the original (its
traceback shows the line in the student's code).
"""

from __future__ import annotations

import inspect

import numpy as np

from ._errors import VolkitError

__all__ = ["SIGNATURES", "stage_name", "probe_points", "check_stages", "check_march_result"]

SIGNATURES = {
    "reconstruct": "reconstruct(volume, points) -> values, shape points.shape[:-1] (+ (channels,) for a multi-channel volume)",
    "classify": ("classify(volume, transfer, points, reconstruct) -> (value, sigma_t, emission), shapes (N,), (N,) "
                 "(or (N, 3): one extinction per RGB channel), (N, 3)"),
    "march": ("march(field, origins, directions, t_enter, t_exit, step, background, *, threshold, jitter, record) "
              "-> MarchResult (radiance (N, 3), transmittance (N,), samples (N,), depth (N,))"),
}
_PROBE = 16  # points per probe: enough to see a wrong shape or sign, negligible next to a render


def stage_name(fn) -> str:
    """A readable name of a stage function (its ``__name__``, else its type)."""
    return getattr(fn, "__name__", None) or type(fn).__name__


def _signature(fn) -> str:
    try:
        return f"{stage_name(fn)}{inspect.signature(fn)}"
    except (TypeError, ValueError):
        return stage_name(fn)


def _check_callable(fn, kind, args, kwargs=None):
    """Refuse a stage that cannot be called the way the renderer calls it (before it runs on any ray)."""
    if not callable(fn):
        raise VolkitError(f"{kind} stage must be a function {SIGNATURES[kind]}, got {type(fn).__name__}")
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):  # a builtin or an extension: nothing to check up front
        return
    try:
        sig.bind(*args, **(kwargs or {}))
    except TypeError as exc:
        raise VolkitError(f"{kind} stage {_signature(fn)} cannot be called as the renderer calls it ({exc}); "
                          f"expected {SIGNATURES[kind]}") from None


def probe_points(volume, n: int = _PROBE, seed: int = 0) -> np.ndarray:
    """``n`` seeded points inside the volume's bounds, shape ``(n, 3)``; the first is the centre."""
    lower, upper = volume.bounds
    pts = lower + np.random.default_rng(seed).random((n, 3)) * (upper - lower)
    pts[0] = 0.5 * (lower + upper)
    return pts


def _call(fn, kind, args, n):
    try:
        return fn(*args)
    except (VolkitError, NotImplementedError):
        raise
    except Exception as exc:
        raise VolkitError(f"{kind} stage {stage_name(fn)} raised {type(exc).__name__}: {exc} when probed on {n} points "
                          f"inside the volume; expected {SIGNATURES[kind]}") from exc


def _as_array(out, kind, fn, what):
    try:
        arr = np.asarray(out, dtype=np.float64)
    except (TypeError, ValueError):
        raise VolkitError(f"{kind} stage {stage_name(fn)} returned {what} of type {type(out).__name__}, not numbers; "
                          f"expected {SIGNATURES[kind]}") from None
    return arr


def _first_bad(kind, fn, what, arr, points, bad, problem, fix=""):
    """Raise naming the first bad sample (row of ``bad``) with its position and value."""
    flat = bad.reshape(len(points), -1).any(axis=1)
    i = int(np.argmax(flat))
    value = arr[i]
    shown = float(value) if np.ndim(value) == 0 else np.round(value, 6).tolist()
    raise VolkitError(f"{kind} stage {stage_name(fn)} returned {what} {problem} at sample {i} of {len(points)} "
                      f"(point {np.round(points[i], 6).tolist()}: {what} = {shown}); " + (f"{fix}; " if fix else "")
                      + f"expected {SIGNATURES[kind]}")


def _check_values(kind, fn, what, out, points, shapes, nonnegative=False):
    arr = _as_array(out, kind, fn, what)
    if arr.shape not in shapes:
        expected = " or ".join(str(s) for s in shapes)
        raise VolkitError(f"{kind} stage {stage_name(fn)} returned {what} of shape {arr.shape} for {len(points)} "
                          f"points; expected {expected}: {SIGNATURES[kind]}")
    bad = ~np.isfinite(arr)
    if bad.any():
        _first_bad(kind, fn, what, arr, points, bad, "non-finite (NaN or inf)")
    if nonnegative and np.any(arr < 0):
        _first_bad(kind, fn, what, arr, points, arr < 0, "< 0",
                   "extinction is a density (a negative sigma_t makes T grow above 1): clip it with np.maximum(s, 0)")
    return arr


def check_stages(volume, transfer, reconstruct, classify, march=None, *, classify_arg=None):
    """Probe the reconstruction and classification stages once, before a render; check the marcher's signature.

    Parameters
    ----------
    volume : Volume
    transfer : TransferFunction
    reconstruct, classify : callable
        The stage functions the render will use (names already looked up).
    march : callable, optional
        The marcher; only its signature is checked here (its output per chunk by :func:`check_march_result`).
    classify_arg : str or callable, optional
        What the caller passed as ``classify`` (a name such as ``"post"``), for the messages.

    Returns
    -------
    bool
        True when the classification gives one extinction per RGB channel (``sigma_t`` of shape ``(N, 3)``).
        Raises :class:`volkit.VolkitError` on the first stage that does not meet its contract.
    """
    points = probe_points(volume)
    n, channels = len(points), volume.channels
    _check_callable(reconstruct, "reconstruct", (volume, points))
    values = _call(reconstruct, "reconstruct", (volume, points), n)
    _check_values("reconstruct", reconstruct, "values", values, points, [(n,)] if channels == 1 else [(n, channels)])
    _check_callable(classify, "classify", (volume, transfer, points, reconstruct))
    try:
        rgb = _check_classify(classify, volume, transfer, points, reconstruct)
    except VolkitError as exc:
        if channels > 1 and isinstance(classify_arg, str):  # a library classifier on a multi-channel volume
            raise VolkitError(
                f"classify={classify_arg!r} cannot classify the {channels}-channel volume {volume.name!r}: it hands the "
                f"transfer function all {channels} channels of each sample, and a TransferFunction maps one value per "
                "sample. Classifiers that read channels: volkit.physical.classify (2 channels: soot, temperature, with "
                "volkit.physical.SmokeMaterial) or a classify(volume, transfer, points, reconstruct) of your own; for a "
                f"scalar render pick one channel with volume.with_data(volume.data[..., k]) (the probe said: {exc})"
            ) from exc.__cause__
        raise
    if march is not None:
        o, d = points[:1], np.array([[0.0, 0.0, 1.0]])
        _check_callable(march, "march", (None, o, d, np.zeros(1), np.ones(1), 1.0, np.zeros(3)),
                        dict(threshold=0.0, jitter=None))
    return rgb


def _check_classify(classify, volume, transfer, points, reconstruct):
    n = len(points)
    out = _call(classify, "classify", (volume, transfer, points, reconstruct), n)
    if not isinstance(out, (tuple, list)) or len(out) != 3:
        got = f"a {len(out)}-tuple" if isinstance(out, (tuple, list)) else type(out).__name__
        raise VolkitError(f"classify stage {stage_name(classify)} returned {got}; expected {SIGNATURES['classify']}")
    value, sigma_t, emission = out
    _check_values("classify", classify, "value", value, points, [(n,)])
    sigma_t = _check_values("classify", classify, "sigma_t", sigma_t, points, [(n,), (n, 3)], nonnegative=True)
    _check_values("classify", classify, "emission", emission, points, [(n, 3)])
    return sigma_t.ndim == 2


def check_march_result(res, n: int, march) -> None:
    """Check one chunk's :class:`volkit.march.MarchResult` for ``n`` rays (shapes, finite, 0 <= T <= 1).

    Parameters
    ----------
    res : MarchResult
    n : int
        Rays in the chunk.
    march : callable
        The marcher (for the message).

    Returns
    -------
    None
    """
    missing = [k for k in ("radiance", "transmittance", "samples", "depth") if not hasattr(res, k)]
    if missing:
        raise VolkitError(f"march stage {stage_name(march)} returned a {type(res).__name__} without {missing}; "
                          f"expected {SIGNATURES['march']}")
    shapes = {"radiance": (n, 3), "transmittance": (n,), "samples": (n,), "depth": (n,)}
    for key, shape in shapes.items():
        got = np.shape(getattr(res, key))
        if got != shape and not (key == "transmittance" and got == (n, 3)):  # (n, 3): an RGB extinction
            raise VolkitError(f"march stage {stage_name(march)} returned {key} of shape {got} for {n} rays; "
                              f"expected {shape}: {SIGNATURES['march']}")
    L = np.asarray(res.radiance, dtype=np.float64)
    T = np.asarray(res.transmittance, dtype=np.float64)
    Tc = T.reshape(n, -1)  # an RGB extinction's (n, 3): every channel checked
    bad = ~np.isfinite(L).all(axis=1) | ~np.isfinite(Tc).all(axis=1)
    if bad.any():
        i = int(np.argmax(bad))
        raise VolkitError(f"march stage {stage_name(march)} returned non-finite values (NaN or inf) for ray {i} of the chunk "
                          f"(L = {L[i].tolist()}, T = {T[i].tolist()}); a stage returned a non-finite value")
    out = ((Tc < 0) | (Tc > 1 + 1e-9)).any(axis=1)  # exp(-tau) products with tau >= 0 stay in [0, 1]; 1e-9: rounding
    if out.any():
        i = int(np.argmax(out))
        worst = Tc[i][np.argmax(np.abs(Tc[i] - 0.5))]
        raise VolkitError(f"march stage {stage_name(march)} returned transmittance T = {worst:.6g} for ray {i} of the "
                          "chunk; T lies in [0, 1] (T > 1 means some sample had sigma_t < 0: clip the classification's "
                          "sigma_t with np.maximum(s, 0))")
