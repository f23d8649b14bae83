"""volkit.figures.figure_problems, the automatic look at every lesson figure (tests/test_lessons.py runs it on
each lesson's figures in quick mode): each kind of defect in a small figure made to have it is reported, and a
tidy figure has none."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from volkit.figures import _balanced, figure_problems


@pytest.fixture
def fig():
    figure = plt.figure(figsize=(6, 3))
    yield figure
    plt.close(figure)


def test_a_tidy_figure_has_no_problem():
    fig = plt.figure(figsize=(6, 3), layout="constrained")
    axes = fig.subplots(1, 2)
    im = axes[0].imshow(np.random.default_rng(0).random((8, 8)))
    fig.colorbar(im, ax=axes[0])
    axes[0].set_title("noise (uniform on [0, 1])")
    axes[1].loglog([1, 10, 100], [1, 0.1, 0.01], "o-", label="error")
    axes[1].legend()
    axes[1].set_xlabel("samples [count]")
    fig.suptitle("a tidy figure")
    assert figure_problems(fig) == []
    plt.close(fig)


@pytest.mark.parametrize("value", [0.0, 0.5])
def test_constant_image_panel(fig, value):
    fig.subplots().imshow(np.full((4, 4), value))
    assert any("image is constant" in p for p in figure_problems(fig))


def test_almost_black_colour_panel(fig):
    """Lesson 11's soot panels before the fix: a black square with a glowing spot on 0.5 % of its pixels."""
    rgb = np.zeros((40, 40, 3))
    rgb[30:32, 20:24] = (1.0, 0.6, 0.2)  # 8 of 1600 pixels
    ax = fig.subplots()
    ax.imshow(rgb)
    assert any("almost all black" in p for p in figure_problems(fig))
    rgb[:, :] += 0.2  # the same spot on a grey sky: fine
    ax.images[0].set_data(np.clip(rgb, 0, 1))
    assert figure_problems(fig) == []


def test_nan_in_an_image_even_where_imshow_masks_it(fig):
    data = np.random.default_rng(1).random((4, 4))
    data[0, 0] = np.nan
    fig.subplots().imshow(data)
    assert any("NaN" in p for p in figure_problems(fig))
    plt.close(fig)
    tidy = plt.figure()
    tidy.subplots().imshow(np.ma.masked_where(data != data, np.nan_to_num(data)))  # masked, finite: fine
    assert figure_problems(tidy) == []
    plt.close(tidy)


def test_invisible_strip(fig):
    """A white strip on a white axes (the lesson 04 'uniform' preset row) is invisible; on grey it shows."""
    ax = fig.subplots()
    ax.imshow(np.ones((1, 16, 3)), extent=(0, 1, 0, 0.25), aspect="auto")
    ax.plot([0, 1], [1, 1])
    ax.set_ylim(0, 1.2)
    assert any("invisible" in p for p in figure_problems(fig))
    ax.set_facecolor("0.88")
    assert figure_problems(fig) == []


def test_colliding_tick_labels(fig):
    ax = fig.subplots()
    ax.plot(range(30))
    ax.set_xticks(range(30), [f"label {i}" for i in range(30)])
    assert any("overlaps" in p and "tick label" in p for p in figure_problems(fig))


def test_labels_running_into_the_next_axes(fig):
    """Side-by-side panels with long y tick labels and no layout engine: the labels sit on the left neighbour."""
    axes = fig.subplots(1, 3, gridspec_kw=dict(wspace=0.02))
    for ax in axes:
        ax.plot([0, 1], [-1e6, 1e6])
        ax.yaxis.set_major_formatter(matplotlib.ticker.FormatStrFormatter("%.1f"))
    problems = figure_problems(fig)
    assert any("runs into axes 0" in p for p in problems), problems


def test_unbalanced_brackets_in_titles_and_labels(fig):
    ax = fig.subplots()
    ax.set_xlabel("ms per frame (96x96, llvmpipe (LLVM 15.0.6)")
    fig.suptitle("a [note")
    problems = figure_problems(fig)
    assert sum("brackets do not balance" in p for p in problems) == 2, problems


def test_balanced_ignores_mathtext():
    assert _balanced("error (max $[0, 1)$)") and _balanced("f(x) [a (b)]")
    assert not _balanced("(a]") and not _balanced("a)") and not _balanced("((a)")


def test_text_left_out_of_the_layout_is_cut(fig):
    ax = fig.subplots()
    ax.plot([0, 1])
    fig.text(1.5, 0.5, "outside").set_in_layout(False)  # bbox_inches="tight" does not make room for it
    assert any("runs off the canvas" in p for p in figure_problems(fig))
