"""The CPU renderer's budget: samples and memory estimated before a render, and its progress bar.

A render's cost is its number of samples, ``sum over pixels of chord / step``.
:func:`ray_samples` computes it per ray from the camera rays and the volume's
box (one ray-box intersection per pixel, a small fraction of the render), in
floating point, so a step of ``1e-20`` or a spacing of ``1e30`` gives a huge
number instead of overflowing the integer interval count. :func:`check_samples`
refuses a render above the budget with the fix named (raise the step, lower
the size, render on the GPU), unless the caller raises the budget
(``render(..., max_samples=...)``, or ``VOLKIT_MAX_SAMPLES`` for the command
line). :func:`check_image_memory` refuses an image whose buffers do not fit
before they are allocated. :class:`Progress` shows a bar with the time left on
renders longer than a second.
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from ._errors import VolkitError
from .march import intersect_box

__all__ = ["DEFAULT_MAX_SAMPLES", "available_memory", "max_samples", "ray_samples", "check_samples",
           "check_image_memory", "Progress"]

# About 1e9 samples: minutes to an hour on one CPU core (the reference renders 0.5-20 million samples/s,
# `make bench`); a 1024 x 1024 render with 256 steps per ray is 2.7e8, well inside it.
DEFAULT_MAX_SAMPLES = 1e9
_EXACT = 2.0**53  # interval counts above this are not exact integers in float64 (nor int64-safe after ceil)
_PIXEL_BYTES = 8 * (3 + 1 + 1 + 1) + 8 * (3 + 3) + 8 + 8  # L, T, samples, depth; ray origins, directions; jitter; t


def available_memory() -> int:
    """Bytes of memory available to a new allocation (``MemAvailable``; a fallback of 4 GiB if unknown).

    Returns
    -------
    int
    """
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (ValueError, OSError, AttributeError):
        return 4 * 2**30


def max_samples(value=None) -> float:
    """The sample budget: ``value`` if given, else ``VOLKIT_MAX_SAMPLES``, else :data:`DEFAULT_MAX_SAMPLES`.

    Parameters
    ----------
    value : float, optional
        An explicit budget (``float('inf')`` lifts it).

    Returns
    -------
    float
    """
    source = "max_samples"
    if value is None:
        value, source = os.environ.get("VOLKIT_MAX_SAMPLES"), "VOLKIT_MAX_SAMPLES"
        if value is None:
            return DEFAULT_MAX_SAMPLES
    try:
        budget = float(value)
    except (TypeError, ValueError):
        raise VolkitError(f"{source} must be a number of samples (e.g. 5e9), got {value!r}") from None
    if not budget > 0:  # NaN too
        raise VolkitError(f"{source} must be a positive number of samples (e.g. 5e9, or inf for no limit), got {value!r}")
    return budget


def ray_samples(origins, directions, lower, upper, step) -> np.ndarray:
    """Estimated samples of each ray, ``chord / step`` (+1 for a ray that hits), as float64 (never overflows).

    Parameters
    ----------
    origins, directions : (N, 3)
    lower, upper : (3,) the volume's box
    step : float

    Returns
    -------
    (N,) float64
    """
    te, tx = intersect_box(origins, directions, lower, upper)
    chord = tx - te
    with np.errstate(over="ignore"):
        return np.where(chord > 0, np.ceil(chord / step) + 1.0, 0.0)


def check_samples(per_ray, step, width, height, budget=None) -> float:
    """Refuse a render whose samples exceed the budget or overflow the interval count.

    Parameters
    ----------
    per_ray : (N,) float
        :func:`ray_samples`.
    step : float
    width, height : int
    budget : float, optional
        See :func:`max_samples`.

    Returns
    -------
    float
        The estimated total number of samples.
    """
    limit = max_samples(budget)
    with np.errstate(over="ignore"):
        total = float(np.sum(per_ray))
    longest = float(np.max(per_ray, initial=0.0))
    size = f"{width}x{height} pixels, step {step:.3g}"
    if not np.isfinite(total) or longest > _EXACT:
        raise VolkitError(f"this render needs more than 2^53 samples on one ray ({size}): the step is absurdly small for "
                          "the volume's size (or its spacing absurdly large); use a step near half the voxel spacing "
                          "(the default when step is not given)")
    if total > limit:
        fix = f"{step * total / (0.5 * limit):.3g}"  # the step that halves the budget
        raise VolkitError(
            f"this render needs about {total:.3g} samples ({size}, up to {longest:.3g} per ray), more than the CPU budget "
            f"of {limit:.3g} (hours of CPU time); use a larger step (e.g. {fix}) or a smaller image, or backend='gpu'; "
            "to render it anyway raise the budget: render(..., max_samples=...) or VOLKIT_MAX_SAMPLES=... on the "
            "command line")
    return total


def check_image_memory(width, height, chunk) -> None:
    """Refuse an image whose per-pixel buffers would not fit in memory, before anything is allocated.

    Parameters
    ----------
    width, height : int
    chunk : int
        Rays marched together (their temporaries are about ``chunk * 32 * 200`` bytes).

    Returns
    -------
    None
    """
    need = width * height * _PIXEL_BYTES + min(chunk, width * height) * 32 * 200
    have = available_memory()
    if need > 0.8 * have:
        raise VolkitError(f"a {width}x{height} image needs about {need / 2**30:.1f} GiB for its buffers, more than the "
                          f"{0.8 * have / 2**30:.1f} GiB available; render a smaller image (or tiles of it)")


class Progress:
    """A progress bar on stderr with the time left, shown once a render has run for more than a second.

    On a terminal it redraws one line (``\\r``); in a log (stderr not a terminal) it writes a plain line at
    most every 10 % so the log holds no carriage returns.

    Parameters
    ----------
    total : float
        The work to do, in any unit (samples, rays, paths).
    enabled : bool
    stream : file, optional
        Default ``sys.stderr``.
    """

    def __init__(self, total, enabled, stream=None):
        self.total, self.enabled = float(total), bool(enabled)
        self.stream = sys.stderr if stream is None else stream
        isatty = getattr(self.stream, "isatty", None)
        self.tty = bool(isatty()) if callable(isatty) else False
        self.start, self.shown, self.logged = time.perf_counter(), False, -1

    def update(self, done) -> None:
        """Report ``done`` units of ``total`` finished."""
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.start
        if elapsed < 1.0 and not self.shown:
            return
        frac = min(max(float(done) / self.total, 0.0), 1.0) if self.total > 0 else 1.0
        eta = elapsed / max(frac, 1e-9) - elapsed
        if self.tty:
            bar = "#" * int(30 * frac)
            self.stream.write(f"\rrendering [{bar:<30}] {100 * frac:5.1f}%  {elapsed:5.1f}s elapsed, ~{eta:4.1f}s left")
        else:
            tenth = int(10 * frac)
            if tenth <= self.logged:
                return
            self.logged = tenth
            self.stream.write(f"rendering {100 * frac:3.0f}%  {elapsed:.1f}s elapsed, ~{eta:.1f}s left\n")
        self.shown = True
        self.stream.flush()

    def close(self) -> None:
        """End the bar's line (terminal only)."""
        if self.shown and self.tty:
            self.stream.write("\n")
            self.stream.flush()
