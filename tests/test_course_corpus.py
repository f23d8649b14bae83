"""Correct code always gets full marks: a corpus of valid variants per exercise, graded by the exercise's tests.

``tests/course_corpus.toml`` describes solutions written differently in ways the exercise allows (a binding
the precheck must accept, another padded length, another loop structure, ...), each as edits of
``solutions/<exercise>.py``. Every public and hidden test of the exercise must pass on each (the runner of
``volkit exercises --mutants``: a variant is a "mutant" that must survive), and one goes through the whole grader.
"""

import tomllib
from pathlib import Path

import pytest

from volkit.course import mutants as mut
from volkit.course.grade import grade, summary

ROOT = Path(__file__).resolve().parents[1]
VARIANTS = tomllib.loads((ROOT / "tests" / "course_corpus.toml").read_text())["variant"]


def build(variant) -> str:
    """The variant's file: the solution with each replacement applied once, then the appendix."""
    text = (ROOT / "solutions" / f"{variant['exercise']}.py").read_text()
    for old, new in variant.get("replace", []):
        assert text.count(old) >= 1, f"corpus variant {variant['name']}: {old[:60]!r} is no longer in the solution"
        text = text.replace(old, new, 1)
    return text + variant.get("append", "")


def test_the_corpus_covers_the_named_freedoms():
    names = {f"{v['exercise']}/{v['name']}" for v in VARIANTS}
    assert {"ex01_trilinear/try_except_binding", "ex07_ramp_filter/pad_exactly_2n", "ex07_ramp_filter/integer_offsets"} <= names
    from volkit.course.locked import locked_changes

    for v in VARIANTS:
        assert len(v["doc"]) > 20, f"{v['name']}: say what differs"
        compile(build(v), v["name"], "exec")
        # A valid variant changes only what the student writes: the given code stays the stub's.
        assert locked_changes((ROOT / "exercises" / f"{v['exercise']}.py").read_text(), build(v)) == [], v["name"]


@pytest.mark.slow
def test_every_variant_passes_every_test_of_its_exercise():
    todo = [mut.Mutant(v["exercise"], 0, "corpus", f"{v['exercise']} | corpus | {v['name']}", source=build(v)) for v in VARIANTS]
    done = mut.execute(todo, ROOT, jobs=2, timeout=300)
    failed = [f"{m.key}: {m.status} ({m.detail})" for m in done if m.status != "survived"]
    assert not failed, "valid variants that lose points:\n" + "\n".join(failed)


@pytest.mark.slow
def test_a_binding_in_try_except_gets_full_marks_from_the_grader(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "ex01_trilinear.py").write_text(build(next(v for v in VARIANTS if v["name"] == "try_except_binding")))
    report = grade(sub, out=tmp_path / "out", time_limit=20, quiet=True, exercises=["1"], publish=True)
    ex = report.exercises[0]
    assert not ex.problem and ex.score == ex.max_score > 0, summary(report)


def test_the_reference_ramp_filter_takes_any_padded_length():
    """ct.ramp_filter(size=): without a window every length >= 2 n is the same linear convolution with Kak &
    Slaney's kernel (integer offsets exact for any length, not only powers of two); a shorter one is refused."""
    import numpy as np

    import volkit
    from volkit.acquire import ct

    n, tau = 21, 0.5
    p = np.zeros((1, n))
    p[0, 7] = 1.0
    k = np.arange(n) - 7
    kernel = np.where(k % 2 == 1, -1.0 / (np.pi * np.maximum(np.abs(k), 1) * tau) ** 2, 0.0)
    kernel = tau * np.where(k == 0, 1.0 / (4 * tau * tau), kernel)
    for size in (2 * n, 2 * n + 1, 3 * n + 4, 64, 1000):
        # the impulse response is the kernel itself; FFT rounding only (~1e-15 of 1 / (4 tau))
        np.testing.assert_allclose(ct.ramp_filter(p, tau, size=size)[0], kernel, atol=1e-12, err_msg=f"size {size}")
    with pytest.raises(volkit.VolkitError, match="shorter than 2"):
        ct.ramp_filter(p, tau, size=2 * n - 1)
