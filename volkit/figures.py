"""Matplotlib figures: the signature per-ray view and helpers the lessons share."""

from __future__ import annotations

import numpy as np

__all__ = ["ray_figure", "plot_ray", "mark_pixel"]


def mark_pixel(ax, x, y, color="cyan"):
    ax.plot([x], [y], marker="+", markersize=14, markeredgewidth=2, color=color)
    ax.plot([x], [y], marker="o", markersize=10, fillstyle="none", markeredgewidth=1.2, color=color)


def plot_ray(axes, record, highlight: int | None = None):
    """Draw a :class:`volkit.RayRecord` on four axes: sigma_t, T(t), contribution, accumulated radiance.

    ``highlight`` marks one sample index (the step control of the explorer).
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
    colours = ("tab:red", "tab:green", "tab:blue")
    for c in range(3):
        ax_c.plot(t, record.contribution[:, c], ".-", color=colours[c], ms=3, lw=1)
        ax_l.plot(t, record.radiance[:, c], "-", color=colours[c], lw=1.5)
        ax_l.axhline(record.L[c], color=colours[c], ls=":", lw=1)
    ax_c.set_ylabel(r"$T\,(1-b)\,L_v$")
    ax_l.set_ylabel("accumulated L")
    ax_l.set_xlabel("t along ray [world units]")
    if highlight is not None and len(t):
        i = int(np.clip(highlight, 0, len(t) - 1))
        for ax in axes:
            ax.axvline(t[i], color="orange", lw=1.5, alpha=0.8)
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    if len(t):
        for ax in axes:
            ax.set_xlim(record.t_enter, record.t_exit if record.t_exit > record.t_enter else record.t_enter + 1)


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
