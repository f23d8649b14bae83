"""Batch grading of a generated class: wall time and CPU per submission, peak memory (issue 14 item 10).

    python benchmarks/bench_batch.py                       # 200 submissions of exercise 03, -j 2
    python benchmarks/bench_batch.py --count 20 --jobs 4 --exercise 3 --exercise 14 --out out/bench/batch

The class is generated from the course itself, deterministically (``--seed``): a quarter the reference solution,
a quarter the untouched stub, a quarter a renamed copy of the solution (flagged as near-copies), a quarter a
mutant of the solution (one small change, :mod:`volkit.course.mutants`; most fail a test). Each is graded as ``volkit grade --batch`` grades a
real class: its own ``volkit grade`` process, runner and sandboxed worker. Peak memory is the largest sum of
the resident memory of the batch's whole process tree (sampled every 0.2 s from ``/proc``) and the largest
single process. Not part of the test suite: it runs for minutes (about 3-10 s of CPU per submission and
exercise on a laptop core).
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import resource
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def _tree_rss(pid: int) -> int:
    """Resident bytes of ``pid`` and all its descendants (Linux /proc)."""
    from volkit.course.batch import _descendants

    total = 0
    for p in [pid, *_descendants(pid)]:
        try:
            with open(f"/proc/{p}/statm") as f:
                total += int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
        except (OSError, IndexError, ValueError):
            continue
    return total


class PeakSampler(threading.Thread):
    """The largest resident memory of this process's tree, sampled until stopped."""

    def __init__(self, every=0.2):
        super().__init__(daemon=True)
        self.every, self.peak, self._halt = every, 0, threading.Event()

    def run(self):
        while not self._halt.is_set():
            self.peak = max(self.peak, _tree_rss(os.getpid()))
            self._halt.wait(self.every)

    def stop(self):
        self._halt.set()
        self.join()


def _renamed_regions(solution: str) -> str:
    """A copier's solution: the variables the solution regions introduce renamed (``x`` -> ``x_mine``).

    Names given before a region (arguments, the stub's own assignments) keep theirs, so the given code is unchanged.
    """
    import ast

    lines = solution.splitlines()
    regions = [(a + 1, b + 1) for a, b in zip([i for i, ln in enumerate(lines) if ln.strip() == "# BEGIN SOLUTION"],
                                              [i for i, ln in enumerate(lines) if ln.strip() == "# END SOLUTION"])]
    inside = lambda n: any(a < n.lineno < b for a, b in regions)
    tree = ast.parse(solution)
    stored = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store) and inside(n)}
    given = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name) and isinstance(n.ctx, ast.Store) and not inside(n)}
    given |= {a.arg for n in ast.walk(tree) if isinstance(n, ast.arguments) for a in n.args + n.kwonlyargs}
    for n in ast.walk(tree):
        if isinstance(n, ast.Name) and inside(n) and n.id in stored - given:
            n.id += "_mine"
    return ast.unparse(tree) + "\n"


def generate_class(folder: Path, count: int, exercises: list, seed: int) -> dict:
    """``count`` student folders in ``folder``; returns student id -> kind."""
    from volkit.course.grade import discover
    from volkit.course.mutants import mutants

    rng = random.Random(seed)
    chosen = [e for e in discover(ROOT, hidden=False) if e.number in exercises or e.number.lstrip("0") in exercises]
    variants = {e.name: mutants(ROOT / "solutions" / f"{e.name}.py") for e in chosen}
    kinds = {}
    for i in range(count):
        sid, kind = f"student{i:03d}", ("solution", "stub", "copy", "mutant")[i % 4]
        (folder / sid).mkdir(parents=True)
        for ex in chosen:
            solution = (ROOT / "solutions" / f"{ex.name}.py").read_text()
            text = {"solution": solution, "stub": (ROOT / "exercises" / f"{ex.name}.py").read_text(),
                    "copy": _renamed_regions(solution)}.get(kind)
            if text is None:  # one small change of the solution region (a mutant: most fail a test)
                text = rng.choice(variants[ex.name]).source if variants[ex.name] else solution
            (folder / sid / f"{ex.name}.py").write_text(text)
        kinds[sid] = kind
    return kinds


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=200, help="submissions to generate (default 200)")
    ap.add_argument("--jobs", "-j", type=int, default=2, help="students graded at once (default 2)")
    ap.add_argument("--exercise", action="append", default=None, help="exercise numbers (default 3; repeatable)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the generated class (default 0)")
    ap.add_argument("--out", default="out/bench/batch", help="folder for the batch outputs and bench_batch.json")
    args = ap.parse_args(argv)
    from volkit.course.batch import grade_batch

    exercises = args.exercise or ["3"]
    out = Path(args.out).resolve()
    with tempfile.TemporaryDirectory(prefix="volkit-bench-class-") as tmp:
        kinds = generate_class(Path(tmp) / "class", args.count, exercises, args.seed)
        sampler = PeakSampler()
        sampler.start()
        t0, c0 = time.monotonic(), resource.getrusage(resource.RUSAGE_CHILDREN)
        report = grade_batch(Path(tmp) / "class", root=ROOT, out=out, jobs=args.jobs, exercises=exercises, quiet=True,
                             time_limit=30)
        wall = time.monotonic() - t0
        c1 = resource.getrusage(resource.RUSAGE_CHILDREN)
        sampler.stop()
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    graded = [s for s in report.students if s.status == "graded"]
    # the solutions and their copies at full marks, the stubs at 0 (mutants may pass: survivors and equivalents)
    right = sum((s.score == s.max_score) if kinds[s.student] in ("solution", "copy") else s.score == 0
                for s in graded if kinds[s.student] != "mutant")
    result = {"submissions": args.count, "exercises": [n for n, _ in report.exercises], "jobs": args.jobs,
              "cpus": os.cpu_count(), "wall_s": round(wall, 1), "wall_per_submission_s": round(wall / args.count, 2),
              "cpu_per_submission_s": round(cpu / args.count, 2),
              "peak_tree_rss_mib": round(sampler.peak / 2**20), "peak_single_process_mib": round(c1.ru_maxrss / 1024),
              "graded": len(graded), "solutions_copies_stubs_scored_as_expected": f"{right} of {args.count - args.count // 4}", "similar_pairs": len(report.pairs)}
    (out / "bench_batch.json").write_text(json.dumps(result, indent=1))
    width = max(map(len, result))
    for k, v in result.items():
        print(f"{k:{width}s}  {v}")
    print(f"\nwrote {out / 'bench_batch.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
