"""Matplotlib figures: the signature per-ray view and helpers the lessons share."""

from __future__ import annotations

import numpy as np

__all__ = ["ray_figure", "plot_ray", "mark_pixel", "background_step", "ray_xlim"]


def mark_pixel(ax, x, y, color="cyan"):
    ax.plot([x], [y], marker="+", markersize=14, markeredgewidth=2, color=color)
    ax.plot([x], [y], marker="o", markersize=10, fillstyle="none", markeredgewidth=1.2, color=color)


COLOURS = ("tab:red", "tab:green", "tab:blue")


def background_step(record):
    """Where and by how much slide 36's final ``L += T * background`` raises the accumulated radiance.

    Parameters
    ----------
    record : volkit.RayRecord

    Returns
    -------
    x_end : float
        The ray parameter where the march stopped: ``t_exit``, or the end of the last sample's interval
        after early termination.
    before, after : ndarray, shape (3,)
        The sum of the samples' contributions, and the pixel's ``L`` (``before + T * background``, or
        ``before`` when the march terminated early and added no background).
    """
    before = record.radiance[-1] if len(record) else np.zeros(3)
    if record.terminated and len(record):
        x_end = float(record.t[-1] + 0.5 * record.dt[-1])
    else:
        x_end = float(record.t_exit if record.t_exit > record.t_enter else record.t_enter)
    return x_end, np.asarray(before, dtype=float), np.asarray(record.L, dtype=float)


def _ray_legend(ax):
    """Say what the accumulated-L panel's colours and line styles are (proxy artists: ``ax.lines`` is untouched)."""
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color=c, lw=1.5, label=n) for c, n in zip(COLOURS, ("R", "G", "B"))]
    handles.append(Line2D([], [], color="0.3", lw=1.5, label=r"$\sum$ contributions"))
    handles.append(Line2D([], [], color="0.3", ls="--", marker="o", ms=3, label=r"$+\,T\cdot$background"))
    handles.append(Line2D([], [], color="0.3", ls=":", label="pixel L"))
    ax.legend(handles=handles, loc="best", fontsize=7, ncol=3, framealpha=0.8, handlelength=1.6,
              columnspacing=0.8, borderaxespad=0.3)


def plot_ray(axes, record, highlight: int | None = None):
    """Draw a :class:`volkit.RayRecord` on four axes: sigma_t, T(t), contribution, accumulated radiance.

    The accumulated-radiance panel shows the running sum of the contributions (solid), slide 36's final
    ``L += T * background`` as a dashed step at the end of the march (:func:`background_step`), so the
    curve ends at the pixel's ``L`` (dotted), and a legend naming the colours and line styles.

    Parameters
    ----------
    axes : four matplotlib Axes
    record : volkit.RayRecord
    highlight : int, optional
        One sample index to mark (the step control of the explorer).
    """
    ax_s, ax_t, ax_c, ax_l = axes
    t = record.t
    for ax in axes:
        ax.clear()
        ax.grid(alpha=0.3)
    ax_s.plot(t, record.sigma_t, ".-", color="k", ms=3, lw=1)
    ax_s.set_ylabel(r"$\sigma_t$ [1/unit]")
    # T(t) as a step function: value after each sample, starting at 1 at t_enter.
    tt = np.concatenate([[record.t_enter], t + 0.5 * record.dt])
    TT = np.concatenate([[1.0], record.transmittance])
    ax_t.step(tt, TT, where="post", color="tab:blue")
    ax_t.plot(t, record.transmittance, ".", color="tab:blue", ms=3)
    ax_t.set_ylim(-0.02, 1.02)
    ax_t.set_ylabel("T after sample")
    for c in range(3):
        ax_c.plot(t, record.contribution[:, c], ".-", color=COLOURS[c], ms=3, lw=1)
        ax_l.plot(t, record.radiance[:, c], "-", color=COLOURS[c], lw=1.5)
        ax_l.axhline(record.L[c], color=COLOURS[c], ls=":", lw=1)
    # Slide 36's last line, L += T * background: a dashed step at the end of the march up to the pixel's L.
    x_end, before, after = background_step(record)
    for c in range(3):
        ax_l.plot([x_end, x_end], [before[c], after[c]], "--", color=COLOURS[c], lw=1.5, marker="o", ms=3, markevery=[1])
    ax_c.set_ylabel(r"$T\,(1-b)\,L_v$")
    ax_l.set_ylabel("accumulated L")
    _ray_legend(ax_l)
    ax_l.set_xlabel("t along ray [world units]")
    if highlight is not None and len(t):
        i = int(np.clip(highlight, 0, len(t) - 1))
        for ax in axes:
            ax.axvline(t[i], color="orange", lw=1.5, alpha=0.8)
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    if len(t):
        for ax in axes:
            ax.set_xlim(*ray_xlim(record))


def ray_xlim(record):
    """The panels' t range: entry to exit, with a small margin so the background step at the exit shows."""
    lo, hi = record.t_enter, (record.t_exit if record.t_exit > record.t_enter else record.t_enter + 1)
    return lo, hi + 0.02 * (hi - lo)


def ray_figure(image, record, pixel, title: str | None = None, pixel_value=None, label: str = "render"):
    """The signature figure: the render with a pixel marked, and that ray's samples.

    Parameters
    ----------
    image : volkit.Image (its ``display`` is shown)
    record : volkit.RayRecord of the pixel's ray
    pixel : (x, y)
    pixel_value : RGB of the pixel in the image (defaults to ``image.radiance[y, x]``);
        printed next to the traced ``L`` so the two can be compared.
    """
    import matplotlib.pyplot as plt

    x, y = pixel
    fig = plt.figure(figsize=(12, 6.2), constrained_layout=True)
    gs = fig.add_gridspec(4, 2, width_ratios=[1.05, 1])
    ax_img = fig.add_subplot(gs[:, 0])
    ax_img.imshow(image.display, interpolation="nearest")
    mark_pixel(ax_img, x, y)
    ax_img.set_title(f"{label} ({image.radiance.shape[1]}x{image.radiance.shape[0]}), pixel ({x}, {y})")
    ax_img.set_axis_off()
    axes = [fig.add_subplot(gs[i, 1]) for i in range(4)]
    plot_ray(axes, record)
    pv = image.radiance[y, x] if pixel_value is None else np.asarray(pixel_value)
    fmt = lambda v: "(" + ", ".join(f"{c:.5f}" for c in v) + ")"
    axes[0].set_title(
        f"{len(record)} samples, step {record.step:.4g}, T = {record.T:.4f}" + (" (early termination)" if record.terminated else "")
        + f"\ntraced L = {fmt(record.L)}   pixel = {fmt(pv)}",
        fontsize=9,
    )
    if title:
        fig.suptitle(title)
    return fig
