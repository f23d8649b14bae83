"""Feedback that shows *where* an implementation is wrong, not just that it is.

The exercise tests call these helpers instead of bare ``assert``; on failure
they raise ``AssertionError`` with a message a student can act on:

* :func:`assert_close` -- inputs, expected and actual values of the worst
  (and the first) entries outside the tolerance, and how many there are;
* :func:`assert_march_matches` -- for ray marching, the first sample where a
  student's march diverges from the reference, as a small table of
  ``t, dt, T, contribution, L`` expected vs actual around it;
* :func:`assert_images_close` -- a difference picture (expected, actual,
  ``|difference|``) written as PNG, with the worst pixel named;
* :func:`t_test` and :func:`chi_square` -- statistical tests for random
  estimators and samplers, with the p-value and a plot. Passing one is
  evidence, not proof: a wrong estimator can pass by chance (probability
  ``alpha``) and a biased one can hide below the test's power.

Figures go to ``$VOLKIT_FEEDBACK_DIR`` (default ``out/feedback``); each
message names its figure on a line ``figure: PATH``, which the grader's HTML
report embeds.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np

__all__ = ["assert_close", "assert_close_to_one_of", "precision_hint", "assert_march_matches", "first_divergence", "divergence_table", "assert_images_close",
           "difference_figure", "t_test", "chi_square", "feedback_dir", "FIGURE_LINE"]

FIGURE_LINE = re.compile(r"^figure: (.+\.png)\s*$", re.MULTILINE)


def feedback_dir() -> Path:
    """The folder feedback figures go to, created if missing.

    Returns
    -------
    Path
        ``$VOLKIT_FEEDBACK_DIR`` (the grader sets it per exercise), else ``out/feedback`` below the working folder.
    """
    d = Path(os.environ.get("VOLKIT_FEEDBACK_DIR", Path("out") / "feedback"))
    d.mkdir(parents=True, exist_ok=True)
    return d


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_")[:80] or "figure"


def _fmt(v) -> str:
    a = np.asarray(v)
    if a.ndim == 0:
        return f"{float(a):.6g}" if np.issubdtype(a.dtype, np.number) else str(a)
    if a.size <= 4:
        return "(" + ", ".join(f"{float(x):.6g}" for x in a.ravel()) + ")"
    return f"array{a.shape}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(header)]
    line = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths))
    return "\n".join([line(header), line(["-" * w for w in widths])] + [line(r) for r in rows])


_EPS32 = float(np.finfo(np.float32).eps)  # 1.19e-7


def precision_hint(actual, expected, bad=None) -> str:
    """A sentence for a failure whose size is that of float32 rounding ("float64 expected"), else ''.

    Said when the result itself is float32 (or float16), or when the worst failing error lies between
    ``eps32 / 16`` and ``64 eps32`` of the values' scale (``eps32 = 2^-23``, float32's spacing at 1: a few
    roundings in float32 anywhere in the computation). A slip of the formula makes errors of the size of the
    values, and float64 rounding errors ``1e-16`` of them, far outside that band.

    Parameters
    ----------
    actual, expected : array_like
    bad : boolean array of the entries outside the tolerance (default: all)

    Returns
    -------
    str
    """
    raw = actual if hasattr(actual, "dtype") else np.asarray(actual)
    if raw.dtype in (np.float32, np.float16, np.complex64):
        return (f"Your result is {raw.dtype}: float64 expected (compute in float64; "
                f"{raw.dtype} keeps only about {7 if raw.dtype != np.float16 else 3} significant digits).")
    try:
        a = np.asarray(actual, dtype=np.float64)
        e = np.asarray(expected, dtype=np.float64)
        err = np.abs(a - e)
    except (TypeError, ValueError):
        return ""
    sel = np.isfinite(err) if bad is None else (np.asarray(bad) & np.isfinite(err))
    scale = float(np.max(np.abs(e[np.isfinite(e)]), initial=0.0))
    if not sel.any() or scale == 0.0:
        return ""
    worst = float(err[sel].max()) / scale
    if _EPS32 / 16 <= worst <= 64 * _EPS32:
        return (f"The errors (at most {worst:.2g} of the values' scale) match float32 rounding: float64 expected "
                "(is something computed in float32, e.g. an array created with dtype=np.float32?).")
    return ""


def _as_array(actual, name):
    try:
        return np.asarray(actual, dtype=np.float64)
    except (TypeError, ValueError):
        raise AssertionError(f"{name}: expected a numeric array, got {type(actual).__name__}: {actual!r:.200}") from None


def assert_close(actual, expected, *, atol=0.0, rtol=0.0, name="result", inputs=None, input_names=None, max_rows=5):
    """Assert ``|actual - expected| <= atol + rtol |expected|`` elementwise, with a table of where it is not.

    Parameters
    ----------
    actual, expected : array_like (same shape)
    atol, rtol : the tolerance (derive it in the test and say why in a comment)
    name : what the values are ("trilinear(volume, points)")
    inputs : array or tuple of arrays with the same leading shape as ``expected``,
        printed beside the failing entries (e.g. the query points)
    input_names : names for ``inputs``
    """
    a = _as_array(actual, name)
    e = np.asarray(expected, dtype=np.float64)
    if a.shape != e.shape:
        raise AssertionError(f"{name}: shape {a.shape}, expected {e.shape}")
    nonfinite = ~np.isfinite(a) & np.isfinite(e)
    err = np.abs(a - e)
    tol = atol + rtol * np.abs(e)
    bad = nonfinite | (err > tol) | (np.isnan(a) != np.isnan(e))
    if not bad.any():
        return
    # One row per entry of the leading axes; a short last axis (RGB, channels) is shown together.
    lead = e.shape[:-1] if e.ndim >= 2 and e.shape[-1] <= 4 else e.shape
    nrows = int(np.prod(lead)) if lead else 1
    bad_rows = bad.reshape(nrows, -1).any(axis=1)
    err_rows = np.where(np.isfinite(err) & ~(np.isnan(a) != np.isnan(e)), err, np.inf).reshape(nrows, -1).max(axis=1)
    idx_bad = np.flatnonzero(bad_rows)
    worst = idx_bad[np.argsort(-err_rows[idx_bad], kind="stable")][:max_rows]
    pick = list(dict.fromkeys([int(idx_bad[0])] + [int(i) for i in worst]))
    ins = inputs if isinstance(inputs, tuple) else ((inputs,) if inputs is not None else ())
    in_names = list(input_names or [f"input{k}" for k in range(len(ins))])
    a_rows, e_rows = a.reshape(nrows, -1), e.reshape(nrows, -1)
    header = ["index", *in_names, "expected", "actual", "|error|"]
    rows = []
    for i in pick:
        pos = np.unravel_index(i, lead) if lead else ()
        cells = [str(int(pos[0])) if len(pos) == 1 else str(tuple(int(q) for q in pos))]
        for arr in ins:
            arr = np.asarray(arr)
            cells.append(_fmt(arr.reshape(nrows, -1)[i]) if arr.size and arr.size % nrows == 0 else _fmt(arr))
        cells += [_fmt(e_rows[i]), _fmt(a_rows[i]), f"{err_rows[i]:.3g}"]
        rows.append(cells)
    hint = precision_hint(actual, e, bad)
    raise AssertionError(
        f"{name}: {int(bad_rows.sum())} of {len(bad_rows)} entries differ from the reference by more than "
        f"atol={atol:g} + rtol={rtol:g}*|expected| (first failing entry first, then the worst):\n" + _table(header, rows)
        + (f"\n{hint}" if hint else "")
    )


def assert_close_to_one_of(actual, candidates: dict, *, atol=0.0, rtol=0.0, name="result", what="choice"):
    """Assert ``actual`` is close to at least one of several equally valid results.

    Where the exercise leaves a choice open (a padded length, an ordering), the test lists the result of
    each allowed choice in ``candidates`` (label -> array); on failure the message compares against the
    closest one, with :func:`assert_close`'s table, and says which ``what`` it was.

    Parameters
    ----------
    actual : array_like
    candidates : dict of label -> array_like, each of ``actual``'s shape
    atol, rtol : the tolerance, as in :func:`assert_close`
    name : what the values are
    what : what the labels name ("padded length")

    Returns
    -------
    label of the candidate that matched
    """
    a = _as_array(actual, name)
    best, best_err = None, np.inf
    for label, cand in candidates.items():
        e = np.asarray(cand, dtype=np.float64)
        if e.shape != a.shape:
            continue
        excess = np.nanmax(np.where(np.isfinite(a), np.abs(a - e) - (atol + rtol * np.abs(e)), np.inf)) if a.size else -1.0
        if excess <= 0:
            return label
        if excess < best_err:
            best, best_err = label, excess
    if best is None:
        raise AssertionError(f"{name}: shape {a.shape}, expected {np.shape(next(iter(candidates.values())))}")
    assert_close(a, candidates[best], atol=atol, rtol=rtol,
                 name=f"{name} (matches no allowed {what}; compared with the closest, {what} {best})")
    return best


# ---------------------------------------------------------------- ray marching


def _rec(r, key):
    if isinstance(r, dict):
        return np.asarray(r[key], dtype=np.float64)
    return np.asarray(getattr(r, key), dtype=np.float64)


def first_divergence(expected, actual, *, atol=1e-9, rtol=1e-9):
    """Index of the first sample where two per-sample records differ (None when they agree).

    Records are :class:`volkit.RayRecord` objects or dicts with keys ``t``,
    ``dt``, ``transmittance``, ``contribution`` ((n, 3)) and ``radiance`` ((n, 3)).
    A different number of samples diverges at the end of the shorter record.

    Parameters
    ----------
    expected, actual : volkit.RayRecord or dict
        The reference's record and the student's, one ray each.
    atol, rtol : float
        A value differs when ``|actual - expected| > atol + rtol |expected|`` (default 1e-9 each); a non-finite
        actual value always differs.

    Returns
    -------
    int or None
        The first differing sample's index (``min(n_expected, n_actual)`` when only the lengths differ), or None.
    """
    n_e, n_a = len(_rec(expected, "t")), len(_rec(actual, "t"))
    n = min(n_e, n_a)
    bad = np.zeros(n, dtype=bool)
    for key in ("t", "dt", "transmittance", "contribution", "radiance"):
        e, a = _rec(expected, key)[:n], _rec(actual, key)[:n]
        d = np.abs(a - e) > atol + rtol * np.abs(e)
        if n:  # (an empty record has no sample to compare, only its length)
            bad |= d.reshape(n, -1).any(axis=1) | ~np.isfinite(a).reshape(n, -1).all(axis=1)
    if bad.any():
        return int(np.argmax(bad))
    return None if n_e == n_a else n


def divergence_table(expected, actual, index, context=2) -> str:
    """A table of samples ``index - context .. index + context``: t, dt, T, contribution, L, expected vs actual.

    Parameters
    ----------
    expected, actual : volkit.RayRecord or dict
        The reference's record and the student's, one ray each.
    index : int
        The sample to centre on (marked ``<``), e.g. :func:`first_divergence`'s answer.
    context : int
        Samples shown before and after it (default 2).

    Returns
    -------
    str
        The table in plain text, one row per sample (``-`` where a record has no such sample).
    """
    n_e, n_a = len(_rec(expected, "t")), len(_rec(actual, "t"))
    lo, hi = max(0, index - context), min(max(n_e, n_a), index + context + 1)
    header = ["i", "t exp", "t act", "dt exp", "dt act", "T exp", "T act", "contrib exp", "contrib act", "L exp", "L act"]
    rows = []
    for i in range(lo, hi):
        cells = [f"{i}{' <' if i == index else ''}"]
        for key in ("t", "dt", "transmittance", "contribution", "radiance"):
            for rec, n in ((expected, n_e), (actual, n_a)):
                cells.append(_fmt(_rec(rec, key)[i]) if i < n else "-")
        rows.append(cells)
    return _table(header, rows)


def assert_march_matches(expected, actual, *, atol=1e-9, rtol=1e-9, name="march"):
    """Assert two single-ray records agree sample by sample; on failure show the first diverging sample.

    ``expected`` is the reference (e.g. :func:`volkit.trace`), ``actual`` the
    record of the student's march. ``L`` and ``T`` (final radiance and
    transmittance) are compared too when both carry them.

    Parameters
    ----------
    expected, actual : volkit.RayRecord or dict
        The reference's record and the student's, one ray each.
    atol, rtol : float
        Tolerances of :func:`first_divergence` and of the final ``L`` and ``T`` (default 1e-9 each).
    name : str
        Names the check in the message (default ``"march"``).

    Raises
    ------
    AssertionError
        With the table of samples around the first divergence and a hint when the error looks like float32.
    """
    i = first_divergence(expected, actual, atol=atol, rtol=rtol)
    if i is not None:
        n_e, n_a = len(_rec(expected, "t")), len(_rec(actual, "t"))
        what = f"{n_a} samples, expected {n_e}; " if n_e != n_a else ""
        if n_a == 0 and n_e > 0:
            what += "(no samples were recorded: does your loop run, and does it record each sample?) "
        n = min(n_e, n_a)
        hint = precision_hint(_rec(actual, "radiance")[:n], _rec(expected, "radiance")[:n]) if n and n_e == n_a else ""
        raise AssertionError(
            f"{name}: {what}the first sample that differs from the reference (atol={atol:g}, rtol={rtol:g}) is "
            f"sample {i} (marked <); T is the transmittance after the sample, L the radiance accumulated so far:\n"
            + divergence_table(expected, actual, i) + (f"\n{hint}" if hint else "")
        )
    for key in ("L", "T"):
        try:
            e, a = _rec(expected, key), _rec(actual, key)
        except (AttributeError, KeyError):
            continue
        assert_close(a, e, atol=atol, rtol=rtol, name=f"{name}: final {key} (every sample agrees, so check what you add after the loop)")


# ---------------------------------------------------------------- images


def difference_figure(expected, actual, title="", path=None, scale=None) -> Path:
    """Write a PNG with the expected image, the actual one and ``|actual - expected|`` (max over channels).

    Parameters
    ----------
    expected, actual : array_like, shape (H, W) or (H, W, 3)
        The two images (NaN in ``actual`` shows as an infinite difference).
    title : str
        The figure's title; also names the file when ``path`` is not given.
    path : str or Path, optional
        The PNG to write (default ``<feedback_dir()>/<title>.png``).
    scale : float, optional
        Radiance shown as white (default the expected image's maximum).

    Returns
    -------
    Path
        The PNG written (atomically).
    """
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    e = np.asarray(expected, dtype=np.float64)
    a = np.asarray(actual, dtype=np.float64)
    diff = np.abs(np.nan_to_num(a, nan=np.inf) - e)
    diff = diff.max(axis=-1) if diff.ndim == 3 else diff
    vmax = scale or max(float(np.max(e)), 1e-12)
    show = lambda x: np.clip(np.nan_to_num(x) / vmax, 0, 1)
    fig, axes = plt.subplots(1, 3, figsize=(10, 3.6), constrained_layout=True)
    axes[0].imshow(show(e), interpolation="nearest")
    axes[0].set_title("expected (reference)")
    axes[1].imshow(show(a), interpolation="nearest")
    axes[1].set_title("actual (yours)")
    im = axes[2].imshow(np.where(np.isfinite(diff), diff, np.nan), cmap="magma", interpolation="nearest")
    axes[2].set_title("|actual - expected|")
    fig.colorbar(im, ax=axes[2], shrink=0.85)
    for ax in axes:
        ax.set_axis_off()
    if title:
        fig.suptitle(title)
    path = Path(path) if path else (feedback_dir() / f"{_slug(title or 'difference')}.png").resolve()
    from .._io_util import atomic_path

    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
    return path


def assert_images_close(actual, expected, *, atol, name="image", max_fraction=0.0):
    """Assert two ``(H, W[, 3])`` images agree within ``atol`` per pixel; on failure write a difference picture.

    Parameters
    ----------
    actual, expected : array_like, shape (H, W) or (H, W, 3)
        The student's image and the reference.
    atol : float
        Largest allowed absolute difference per pixel (the maximum over its channels).
    name : str
        Names the check in the message and the figure (default ``"image"``).
    max_fraction : float
        Fraction of pixels allowed to exceed ``atol`` (default 0: none).

    Raises
    ------
    AssertionError
        Naming the first and the worst differing pixel, with the path of a :func:`difference_figure`.
    """
    a = _as_array(actual, name)
    e = np.asarray(expected, dtype=np.float64)
    if a.shape != e.shape:
        raise AssertionError(f"{name}: image shape {a.shape}, expected {e.shape}")
    err = np.abs(a - e)
    err = np.where(np.isfinite(err), err, np.inf)
    per_pixel = err.max(axis=-1) if err.ndim == 3 else err
    bad = per_pixel > atol
    if bad.mean() <= max_fraction:
        return
    y, x = np.unravel_index(int(np.argmax(per_pixel)), per_pixel.shape)
    fy, fx = np.unravel_index(int(np.argmax(bad)), bad.shape)
    path = difference_figure(e, a, title=name)
    hint = precision_hint(actual, e)
    raise AssertionError(
        f"{name}: {int(bad.sum())} of {bad.size} pixels differ by more than {atol:g} "
        f"(first in reading order: pixel x={fx}, y={fy}; worst: pixel x={x}, y={y}, expected {_fmt(e[y, x])}, "
        f"actual {_fmt(a[y, x])}, |error| {per_pixel[y, x]:.3g})" + (f"\n{hint}" if hint else "") + f"\nfigure: {path}"
    )


# ---------------------------------------------------------------- statistics


def t_test(samples, expected_mean, *, alpha=1e-3, name="estimator", plot=True):
    """Two-sided one-sample Student t-test of ``mean(samples) == expected_mean``.

    Returns the p-value; raises AssertionError (with the p-value, the sample
    mean and its standard error, and a histogram figure) when ``p < alpha``.
    With ``alpha = 1e-3`` a correct estimator fails one run in a thousand;
    seed the samples so a test run is reproducible.

    Parameters
    ----------
    samples : array_like
        Independent estimates (flattened), at least 2, all finite.
    expected_mean : float
        The mean a correct estimator has.
    alpha : float
        Significance level (default 1e-3).
    name : str
        Names the estimator in the message and the figure.
    plot : bool
        Write a histogram figure on failure (default True).

    Returns
    -------
    float
        The p-value (when it is at least ``alpha``).
    """
    from scipy import stats

    x = np.asarray(samples, dtype=np.float64).ravel()
    if x.size < 2 or not np.all(np.isfinite(x)):
        raise AssertionError(f"{name}: need at least 2 finite samples, got {x.size} ({int(np.sum(~np.isfinite(x)))} non-finite)")
    mean, sem = float(x.mean()), float(x.std(ddof=1) / np.sqrt(x.size))
    if sem == 0.0:
        p = 1.0 if mean == expected_mean else 0.0
    else:
        p = float(stats.ttest_1samp(x, expected_mean).pvalue)
    if p >= alpha:
        return p
    msg = (f"{name}: Student t-test rejects mean == {expected_mean:.6g}: sample mean {mean:.6g} +- {sem:.3g} "
           f"(standard error, n={x.size}), t = {(mean - expected_mean) / sem if sem else float('inf'):.3g}, "
           f"p = {p:.3g} < alpha = {alpha:g}")
    if plot:
        def draw(ax):
            ax.hist(x, bins=min(60, max(10, x.size // 50)), color="tab:blue", alpha=0.7)
            ax.axvline(expected_mean, color="k", lw=2, label=f"expected mean {expected_mean:.4g}")
            ax.axvline(mean, color="tab:red", lw=2, ls="--", label=f"your mean {mean:.4g}")

        msg += f"\nfigure: {_test_figure(draw, f'{name}: t-test p = {p:.3g}', f'{_slug(name)}_ttest.png')}"
    raise AssertionError(msg)


def _test_figure(draw, title, filename):
    """A small figure of a failed statistical test in the feedback folder: ``draw(ax)``, a legend, ``title``."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 3.5), constrained_layout=True)
    draw(ax)
    ax.legend()
    ax.set_title(title)
    path = feedback_dir() / filename
    fig.savefig(path, dpi=90)
    plt.close(fig)
    return path


def chi_square(counts, probabilities, *, alpha=1e-3, min_expected=5.0, name="sampler", plot=True):
    """Pearson chi-square goodness-of-fit test of histogram ``counts`` against bin ``probabilities``.

    Bins whose expected count is below ``min_expected`` are pooled (the chi-square
    approximation needs about 5 per bin). Returns the p-value; raises
    AssertionError with the statistic, the p-value and an observed-vs-expected
    figure when ``p < alpha``.

    Parameters
    ----------
    counts : array_like
        Observed counts per bin.
    probabilities : array_like
        Probability of each bin under the expected distribution (normalised here; the same number of bins).
    alpha : float
        Significance level (default 1e-3).
    min_expected : float
        Smallest expected count of a pooled bin (default 5).
    name : str
        Names the sampler in the message and the figure.
    plot : bool
        Write an observed-against-expected figure on failure (default True).

    Returns
    -------
    float
        The p-value (when it is at least ``alpha``).
    """
    from scipy import stats

    obs = np.asarray(counts, dtype=np.float64).ravel()
    prob = np.asarray(probabilities, dtype=np.float64).ravel()
    if obs.shape != prob.shape:
        raise AssertionError(f"{name}: {obs.size} histogram bins but {prob.size} probabilities")
    prob = prob / prob.sum()
    exp = prob * obs.sum()
    if np.any(obs[exp == 0] > 0):
        k = int(np.flatnonzero((exp == 0) & (obs > 0))[0])
        raise AssertionError(f"{name}: {int(obs[k])} samples fell in bin {k}, which has probability 0")
    order = np.argsort(exp)
    pooled_o, pooled_e, acc_o, acc_e = [], [], 0.0, 0.0
    for i in order:  # pool the smallest bins together until each pool expects min_expected
        acc_o, acc_e = acc_o + obs[i], acc_e + exp[i]
        if acc_e >= min_expected:
            pooled_o.append(acc_o)
            pooled_e.append(acc_e)
            acc_o = acc_e = 0.0
    if acc_e > 0 and pooled_e:
        pooled_o[-1] += acc_o
        pooled_e[-1] += acc_e
    if len(pooled_e) < 2:
        raise AssertionError(f"{name}: too few samples for a chi-square test ({obs.sum():.0f}); use more")
    res = stats.chisquare(pooled_o, pooled_e)
    p = float(res.pvalue)
    if p >= alpha:
        return p
    msg = (f"{name}: chi-square test rejects the expected distribution: statistic {float(res.statistic):.4g} "
           f"with {len(pooled_e) - 1} degrees of freedom, p = {p:.3g} < alpha = {alpha:g}; "
           f"the worst bin is {int(np.argmax(np.abs(obs - exp) / np.sqrt(np.maximum(exp, 1e-300))))}")
    if plot:
        def draw(ax):
            ax.bar(np.arange(obs.size), obs, color="tab:blue", alpha=0.6, label="observed")
            ax.step(np.arange(obs.size), exp, where="mid", color="k", label="expected")

        msg += f"\nfigure: {_test_figure(draw, f'{name}: chi-square p = {p:.3g}', f'{_slug(name)}_chi2.png')}"
    raise AssertionError(msg)
