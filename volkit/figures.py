"""Matplotlib figures: the signature per-ray view and helpers the lessons share."""

from __future__ import annotations

import numpy as np

__all__ = ["ray_figure", "plot_ray", "mark_pixel", "background_step", "ray_xlim", "figure_problems", "readable_log_ticks"]


def mark_pixel(ax, x, y, color="cyan"):
    """Mark pixel ``(x, y)`` of an image axes with a cross in a circle.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        The axes showing the image (``imshow`` coordinates: x to the right, y down, pixel centres at integers).
    x, y : float
        Column and row of the pixel.
    color : str
        Matplotlib colour of the marker (default ``"cyan"``, visible on the colour maps the lessons use).
    """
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
    # an RGB extinction (volkit.march): sigma_t and T per channel, one curve each in the channel's colour
    rgb = np.ndim(record.transmittance) == 2
    channels = list(enumerate(COLOURS)) if rgb else [(None, "k")]
    for c, colour in channels:
        ax_s.plot(t, record.sigma_t if c is None else record.sigma_t[:, c], ".-", color=colour, ms=3, lw=1)
    ax_s.set_ylabel(r"$\sigma_t$ [1/unit]")
    # T(t) as a step function: value after each sample, starting at 1 at t_enter.
    tt = np.concatenate([[record.t_enter], t + 0.5 * record.dt])
    for c, colour in (channels if rgb else [(None, "tab:blue")]):
        Tc = record.transmittance if c is None else record.transmittance[:, c]
        ax_t.step(tt, np.concatenate([[1.0], Tc]), where="post", color=colour)
        ax_t.plot(t, Tc, ".", color=colour, ms=3)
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
    """The panels' t range: entry to exit, with a small margin so the background step at the exit shows.

    Parameters
    ----------
    record : volkit.RayRecord
        The ray's samples (its ``t_enter`` and ``t_exit``).

    Returns
    -------
    lo, hi : float
        ``t_enter`` and ``t_exit`` plus 2 % of the range (a ray that misses the volume gets a range of 1).
    """
    lo, hi = record.t_enter, (record.t_exit if record.t_exit > record.t_enter else record.t_enter + 1)
    return lo, hi + 0.02 * (hi - lo)


def ray_figure(image, record, pixel, title: str | None = None, pixel_value=None, label: str = "render"):
    """The signature figure: the render with a pixel marked, and that ray's samples.

    Parameters
    ----------
    image : volkit.Image
        The render (its ``display`` is shown).
    record : volkit.RayRecord
        The samples of the pixel's ray (:func:`plot_ray` draws them in four panels).
    pixel : (x, y)
        Column and row of the pixel.
    title : str, optional
        The figure's title.
    pixel_value : array_like, shape (3,), optional
        RGB of the pixel in the image (defaults to ``image.radiance[y, x]``);
        printed next to the traced ``L`` so the two can be compared.
    label : str
        Names the image in its panel's title (default ``"render"``).

    Returns
    -------
    matplotlib.figure.Figure
        The figure, 12 x 6.2 inches; the caller saves or shows it.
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
        f"{len(record)} samples, step {record.step:.4g}, "
        + (f"T = {record.T:.4f}" if np.ndim(record.T) == 0 else f"T = {fmt(record.T)}")  # an RGB extinction: per channel
        + (" (early termination)" if record.terminated else "")
        + f"\ntraced L = {fmt(record.L)}   pixel = {fmt(pv)}",
        fontsize=9,
    )
    if title:
        fig.suptitle(title)
    return fig


def readable_log_ticks(axis):
    """Label a logarithmic axis at 1, 2 and 5 times the powers of ten, in plain numbers, and nothing else.

    Matplotlib's default labels some minor ticks as ``3x10^-1``, and those collide side by side on ranges
    of one or two decades (charts of time, whose range changes with the machine).

    Parameters
    ----------
    axis : matplotlib.axis.Axis
        e.g. ``ax.xaxis`` of an axes with a log scale.
    """
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter

    axis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    axis.set_major_formatter(FormatStrFormatter("%g"))
    axis.set_minor_formatter(NullFormatter())


def _balanced(text: str) -> bool:
    """Round and square brackets close in order, outside mathtext (``$...$``)."""
    plain = "".join(part for i, part in enumerate(text.replace(r"\$", "").split("$")) if i % 2 == 0)
    stack = []
    for ch in plain:
        if ch in "([":
            stack.append(ch)
        elif ch in ")]":
            if not stack or stack.pop() != "([" [")]".index(ch)]:
                return False
    return not stack


def _texts(fig, tick_owner):
    """The visible, non-empty text artists of ``fig`` with a name saying where each is."""
    from matplotlib.text import Text

    out = []
    for text in fig.findobj(Text):
        if not text.get_visible() or not text.get_text().strip():
            continue
        ax = tick_owner.get(id(text), text.axes)
        kind = "tick label" if id(text) in tick_owner else "text"
        where = f"axes {fig.axes.index(ax)}" if ax in fig.axes else "figure"
        out.append((text, f"{where} {kind} {text.get_text()!r}"))
    return out


def _tick_labels(ax):
    """The tick labels of ``ax`` that are drawn (inside the view limits)."""
    labels = []
    if not ax.axison:
        return labels
    box = ax.get_window_extent()
    for axis, transform, side in ((ax.xaxis, ax.get_xaxis_transform(), 0), (ax.yaxis, ax.get_yaxis_transform(), 1)):
        if not axis.get_visible():
            continue
        lo, hi = (box.x0, box.x1) if side == 0 else (box.y0, box.y1)
        for tick in axis.get_major_ticks() + axis.get_minor_ticks():
            # Where the tick sits on the screen (any scale): drawn only inside the axes, half a pixel of slack.
            at = transform.transform((tick.get_loc(), 0.0) if side == 0 else (0.0, tick.get_loc()))[side]
            if np.isfinite(at) and lo - 0.5 <= at <= hi + 0.5:
                labels += [lab for lab in (tick.label1, tick.label2) if lab.get_visible() and lab.get_text().strip()]
    return labels


def figure_problems(fig) -> list[str]:
    """What can be checked automatically in a lesson figure; an empty list when nothing is wrong.

    Checks (issue: lesson figures looked at by eye): every image is finite, no image panel (an image
    covering its axes) is constant (an all-black or all-grey panel) or, in colour, almost all black (99 % of
    its pixels below 3 % brightness), no uniform image strip has the
    axes' background colour (invisible), text lies inside the canvas,
    no two labels overlap (tick labels, axis labels, titles, colourbar labels), no label runs into
    another axes' plotting area, and round and square brackets in titles and labels balance.

    Parameters
    ----------
    fig : matplotlib.figure.Figure

    Returns
    -------
    list of str
        One line per problem, naming the axes and the text or panel.
    """
    problems = []
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    for a, ax in enumerate(fig.axes):
        if not ax.get_visible():
            continue
        for im in ax.get_images():
            data = im.get_array()
            raw = np.asarray(np.ma.getdata(data), dtype=float)
            values = np.asarray(np.ma.filled(np.ma.asarray(data, dtype=float), np.nan))
            finite = values[np.isfinite(values)]
            if np.isnan(raw).any():  # imshow masks NaN; the data under the mask still says so
                problems.append(f"axes {a} ({ax.get_title()!r}): image has NaN")
            constant = finite.size == 0 or np.ptp(finite) == 0
            if not constant and values.ndim == 3 and _fills_view(im, ax) and _almost_black(values):
                problems.append(f"axes {a} ({ax.get_title()!r}): image is almost all black "
                                "(99 % of its pixels below 3 % brightness)")
            if constant and _fills_view(im, ax):
                problems.append(f"axes {a} ({ax.get_title()!r}): image is constant "
                                f"({finite.flat[0] if finite.size else 'nan'} everywhere)")
            elif constant and values.ndim == 3 and finite.size:
                import matplotlib.colors as mcolors

                rgb = np.asarray(mcolors.to_rgb(ax.get_facecolor()))
                if np.abs(values[0, 0, :3] - rgb).max() < 1.5 / 255:
                    problems.append(f"axes {a} ({ax.get_title()!r}): a uniform image strip in the axes' "
                                    "background colour is invisible")
    # The saved canvas: savefig(bbox_inches="tight") (lesson.save, the inline backend) keeps every artist
    # that takes part in the layout, so text outside it is text left out of the layout, cut off.
    from matplotlib.transforms import Bbox

    canvas = Bbox(fig.get_tightbbox(renderer).get_points() * fig.dpi).padded(1.0)
    boxes = []
    tick_owner, undrawn = {}, set()
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis):
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                undrawn |= {id(tick.label1), id(tick.label2)}
        if ax.get_visible():
            for lab in _tick_labels(ax):
                tick_owner[id(lab)] = ax
    undrawn -= set(tick_owner)
    for text, name in _texts(fig, tick_owner):
        if id(text) in undrawn:
            continue
        if text.axes is not None and id(text) not in tick_owner and text not in (
                text.axes.title, text.axes._left_title, text.axes._right_title,
                text.axes.xaxis.label, text.axes.yaxis.label, text.axes.xaxis.offsetText,
                text.axes.yaxis.offsetText):
            # Annotations, legend entries and the tick labels matplotlib keeps outside the view: not layout.
            continue
        bb = text.get_window_extent(renderer)
        if bb.width == 0 or bb.height == 0:
            continue
        if not (canvas.contains(bb.x0, bb.y0) and canvas.contains(bb.x1, bb.y1)):
            problems.append(f"{name} runs off the canvas")
        if id(text) not in tick_owner and not _balanced(text.get_text()):
            problems.append(f"{name}: brackets do not balance")
        boxes.append((bb, text, name))
    # Overlaps: label against label (1 px of slack), and label against the plotting area of another axes.
    for i in range(len(boxes)):
        bi, ti, ni = boxes[i]
        for j in range(i + 1, len(boxes)):
            bj, tj, nj = boxes[j]
            if _overlap(bi, bj) > 1.0:
                problems.append(f"{ni} overlaps {nj}")
        owner = tick_owner.get(id(ti), ti.axes)
        for ax in fig.axes:
            if ax is owner or not ax.get_visible() or not ax.axison and not ax.get_images():
                continue
            if _overlap(bi, ax.get_window_extent(renderer)) > 1.0:
                problems.append(f"{ni} runs into axes {fig.axes.index(ax)}")
    return problems


def _almost_black(rgb) -> bool:
    """An RGB(A) image (floats in [0, 1] or bytes) whose 99th-percentile brightness (max channel) is below 3 %."""
    scale = 255.0 if np.nanmax(rgb[..., :3]) > 1.0 else 1.0
    return float(np.nanquantile(np.nanmax(rgb[..., :3], axis=-1) / scale, 0.99)) < 0.03


def _fills_view(im, ax) -> bool:
    """Whether an image covers (at least 90 % of each side of) the axes' view: a panel, not a strip or inset."""
    x0, x1, y0, y1 = im.get_extent()
    (vx0, vx1), (vy0, vy1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    wx = max(0.0, min(max(x0, x1), vx1) - max(min(x0, x1), vx0)) / max(vx1 - vx0, 1e-300)
    wy = max(0.0, min(max(y0, y1), vy1) - max(min(y0, y1), vy0)) / max(vy1 - vy0, 1e-300)
    return wx >= 0.9 and wy >= 0.9


def _overlap(a, b) -> float:
    """The smaller side of the intersection of two display boxes, in pixels (0 when they do not meet)."""
    w = min(a.x1, b.x1) - max(a.x0, b.x0)
    h = min(a.y1, b.y1) - max(a.y0, b.y0)
    return max(0.0, min(w, h))
