"""`volkit exercises --mutants`: mutants of the solution regions, run against each exercise's own tests."""

import ast
from pathlib import Path

import pytest

from volkit.course import generate as gen
from volkit.course import mutants as mut

ROOT = Path(__file__).resolve().parents[1]
PLANCK = ROOT / "solutions" / "ex14_planck.py"


def test_mutants_change_only_the_solution_regions():
    ex = gen.parse(PLANCK)
    inside = {i + 1 for r in ex.regions for i in range(r.start + 1, r.end)}
    ms = mut.mutants(PLANCK)
    assert ms and len({m.key for m in ms}) == len(ms), "each mutant has its own stable key"
    assert all(m.line in inside for m in ms)
    original = ast.unparse(ast.parse(PLANCK.read_text()))
    ops = {m.operator for m in ms}
    assert {"* -> /", "/ -> *", "** -> *", "statement removed", "return value -> None"} <= ops, ops
    for m in ms:
        assert m.source != original
        compile(m.source, "mutant", "exec")
        # Outside the region nothing changed: the module's other top-level statements are the same.
        a, b = ast.parse(original).body, ast.parse(m.source).body
        assert [ast.dump(n) for n in a if not isinstance(n, ast.FunctionDef)] == [ast.dump(n) for n in b if not isinstance(n, ast.FunctionDef)]


def test_the_same_seed_draws_the_same_sample(monkeypatch):
    drawn = []
    monkeypatch.setattr(mut, "execute", lambda todo, root, **kw: drawn.append([m.key for m in todo]) or todo)
    for seed in (3, 3, 4):
        mut.run(ROOT, exercises=["14"], seed=seed, limit=5)
    assert drawn[0] == drawn[1] and len(drawn[0]) == 5 and sorted(drawn[0]) != sorted(drawn[2])


@pytest.mark.slow
def test_runner_kills_a_wrong_mutant_and_keeps_the_solution():
    """Both directions of the runner: the unchanged solution passes its tests, a broken one is killed."""
    ms = {m.operator: m for m in mut.mutants(PLANCK)}
    wrong = ms["return value -> None"]
    same = mut.Mutant("ex14_planck", 0, "none", "ex14_planck | unchanged", source=PLANCK.read_text())
    done = mut.execute([wrong, same], ROOT, jobs=2, timeout=120)
    assert [m.status for m in done] == ["killed", "survived"], [(m.status, m.detail) for m in done]
    assert "test_ex14" in wrong.detail
    table = mut.score_table(done)
    assert "ex14_planck" in table and "50.0%" in table and "ex14_planck | unchanged" in table


@pytest.mark.slow  # generates the mutants of every exercise named in the list: ~14 s of CPU
def test_equivalent_mutants_are_listed_with_a_reason():
    listed = mut.load_equivalent(ROOT)
    named = {k.split(" | ")[0] for k in listed}
    keys = {m.key for p in gen.exercise_files(ROOT / "solutions") if p.stem in named for m in mut.mutants(p)}
    stale = [k for k in listed if k not in keys]
    assert not stale, f"{mut.EQUIVALENT_FILE} lists mutants that no longer exist: {stale[:5]}"
    assert all(len(reason) > 20 for reason in listed.values()), "each equivalent mutant says why"
