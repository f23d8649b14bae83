"""Course sub-commands of ``volkit``: ``exercises``, ``grade``, ``release``, ``lesson``.

Registered by :mod:`volkit.cli` through :func:`register`.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from .._errors import VolkitError


def cmd_mutants(args):
    """Run the mutation check (``volkit exercises --mutants``): mutate the solution regions, grade each mutant with
    the exercise's own tests, print the score table and write ``mutants.json``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options :func:`register` defines).

    Returns
    -------
    int
        The process exit status (0 on success).
    """
    from . import mutants as mut

    done = []

    def progress(m):
        done.append(m)
        if not args.quiet:
            print(f"  [{len(done)}] {m.status:10s} {m.seconds:5.1f} s  {m.key}", file=sys.stderr, flush=True)

    root = Path(args.src).resolve().parent
    results = mut.run(root, exercises=args.exercise, seed=args.seed, limit=args.limit, jobs=args.jobs,
                      timeout=args.timeout, progress=progress)
    print(mut.score_table(results))
    path = mut.write_report(results, Path(args.out) / "mutants.json")
    print(f"\nwrote {path}")
    return 0


def cmd_exercises(args):
    """``volkit exercises``: write the student stubs from the solutions, check them (``--check``), or run the mutation
    check (``--mutants``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options :func:`register` defines).

    Returns
    -------
    int
        The process exit status (0 on success).
    """
    from . import generate as gen

    if args.mutants:
        return cmd_mutants(args)
    if args.check:
        problems = gen.check(args.src, args.dst)
        for p in problems:
            print(p, file=sys.stderr)
        if problems:
            print(f"{args.dst}/ is stale: run `volkit exercises` and commit the result", file=sys.stderr)
            return 1
        print(f"{args.dst}/ is current with {args.src}/")
        return 0
    written = gen.generate(args.src, args.dst)
    for p in written:
        print(f"wrote {p}")
    if not written:
        print(f"{args.dst}/ is already current")
    return 0


def cmd_batch(args):
    """``volkit grade --batch DIR``: grade one submission per student, in parallel, into reports and a gradebook.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options :func:`register` defines).

    Returns
    -------
    int
        The process exit status (0 on success).
    """
    from .batch import grade_batch

    if args.submission is not None or args.results:
        raise VolkitError("--batch grades every student in its folder: drop the SUBMISSION argument and --results")
    report = grade_batch(args.batch, root=args.root, out=args.out or "out/batch", jobs=args.jobs, exercises=args.exercise,
                         hidden=not args.no_hidden, publish=args.publish, time_limit=args.time_limit,
                         memory_mb=args.memory_limit, allow_unconfined=args.allow_unconfined, budget=args.budget,
                         student_timeout=args.student_timeout, quiet=args.quiet)
    print(Path(report.paths["summary"]).read_text(), end="")
    print(f"\nwrote {report.paths['csv']}\nwrote {report.paths['summary']}\nwrote {report.paths['json']}")
    return 0


def cmd_grade(args):
    """``volkit grade``: grade one submission in the sandbox and write its report and results.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options :func:`register` defines).

    Returns
    -------
    int
        The process exit status (0 on success).
    """
    from .grade import grade, summary

    if args.batch:
        return cmd_batch(args)
    if args.jobs != 1 or args.student_timeout is not None:
        raise VolkitError("-j and --student-timeout belong to --batch DIR (a folder of students' submissions)")
    args.submission = args.submission or "exercises"
    report = grade(args.submission, root=args.root, hidden=not args.no_hidden, out=args.out or "out/grade", time_limit=args.time_limit,
                   memory_mb=args.memory_limit, exercises=args.exercise, quiet=args.quiet, publish=args.publish,
                   allow_unconfined=args.allow_unconfined, budget=args.budget)
    print(summary(report))
    if args.results:
        Path(args.results).parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(report.paths["json"], args.results)
    print(f"\nwrote {report.paths['html']}\nwrote {args.results or report.paths['json']}")
    return 0


def cmd_release(args):
    """``volkit release``: build the student pack (or, with ``--autograder``, the Gradescope autograder zip).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options :func:`register` defines).

    Returns
    -------
    int
        The process exit status (0 on success).
    """
    from .release import autograder, release

    if args.autograder:
        out = autograder(args.out, root=args.root, force=args.force)
        print(f"wrote {out} (upload it as the Gradescope autograder: setup.sh, run_autograder, tests incl. hidden, "
              f"volkit; no solutions)")
        return 0
    out = release(args.out, root=args.root, force=args.force)
    print(f"wrote the student pack to {out} (exercises, lessons, public tests, volkit; no solutions, no hidden tests)")
    return 0


def cmd_lesson(args):
    """``volkit lesson``: run one lesson (or all) and write its figures.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options :func:`register` defines).

    Returns
    -------
    int
        The process exit status (0 on success).
    """
    from .lessons import find_lessons, lesson_path, ray_animation, run_lesson

    if args.which == "animate":
        from ..cli import parse_pixel

        size = args.size or (96, 96)
        path = ray_animation(args.scene or "blobs", pixel=parse_pixel(args.pixel) if args.pixel else None, size=size,
                             out=Path(args.out) / "ray_march.gif" if not args.animation else args.animation,
                             max_frames=args.frames)
        print(f"wrote {path}")
        return 0
    paths = find_lessons() if args.which == "all" else [lesson_path(args.which)]
    if not paths:
        raise VolkitError("no lessons found in lessons/")
    failed = 0
    for p in paths:
        res = run_lesson(p, quick=args.quick, out=args.out, scene=args.scene,
                         size=None if not args.size else f"{args.size[0]}x{args.size[1]}", timeout=args.timeout)
        ok = res["returncode"] == 0
        failed += not ok
        if res["stdout"].strip():  # the lesson's own printed tables and numbers
            print(res["stdout"].rstrip("\n"))
        print(f"{'ok  ' if ok else 'FAIL'} {res['lesson']:28s} {res['seconds']:6.1f} s  {len(res['figures'])} figure(s)"
              f" in {Path(args.out) / res['lesson']}")
        if not ok:
            print(res["stderr"][-3000:], file=sys.stderr)
    if args.animation and args.which != "animate":
        path = ray_animation(args.scene or "blobs", out=args.animation, size=args.size or (96, 96), max_frames=args.frames)
        print(f"wrote {path}")
    return 1 if failed else 0


def register(sub):
    """Add the course commands (``exercises``, ``grade``, ``release``, ``lesson``) to the ``volkit`` command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-command table of the main parser (``parser.add_subparsers()``).
    """
    from ..cli import parse_size

    p = sub.add_parser("exercises", help="generate exercises/ from solutions/ (or --check that it is current)",
                       description="Generate exercises/ from solutions/, check that it is current, or (--mutants) run "
                                   "the mutation testing of the solution regions against each exercise's own tests.")
    p.add_argument("--check", action="store_true", help="exit 1 if exercises/ is stale (for CI)")
    p.add_argument("--src", default="solutions", help="the solutions folder (default solutions/)")
    p.add_argument("--dst", default="exercises", help="the generated exercises folder (default exercises/)")
    p.add_argument("--mutants", action="store_true",
                   help="mutation testing: every small change of a solution region, run against the exercise's "
                        "public and hidden tests; prints the score per exercise")
    p.add_argument("--exercise", action="append", default=None, help="--mutants: only this exercise (repeatable)")
    p.add_argument("--seed", type=int, default=0, help="--mutants: seed of the sample and the run order (default 0)")
    p.add_argument("--limit", type=int, default=None, help="--mutants: at most this many mutants per exercise")
    p.add_argument("-j", "--jobs", type=int, default=2, help="--mutants: mutants run at once (default 2)")
    p.add_argument("--timeout", type=float, default=120.0, help="--mutants: seconds per mutant (default 120)")
    p.add_argument("--out", default="out/mutants", help="--mutants: folder for mutants.json (default out/mutants/)")
    p.add_argument("--quiet", action="store_true", help="--mutants: no line per mutant")
    p.set_defaults(func=cmd_exercises)

    p = sub.add_parser("grade", help="grade a folder of exercises (or --batch a class): points, reports, results.json, a gradebook",
                       description="Run the exercise tests (public, and hidden where present) on SUBMISSION in a sandbox; "
                                   "with --batch DIR, every student's submission in DIR (one folder or .zip each), "
                                   "-j at a time, into per-student reports, a CSV gradebook and a summary with the "
                                   "pairs of near-copies.")
    p.add_argument("submission", nargs="?", default=None, help="folder with exNN_*.py files (default exercises/)")
    p.add_argument("--out", default=None, help="folder for report.html, results.json, summary.txt, figures (default "
                                               "out/grade/; with --batch out/batch/)")
    p.add_argument("--batch", default=None, metavar="DIR",
                   help="grade every student in DIR: one sub-folder or .zip per student, named by the student's id")
    p.add_argument("-j", "--jobs", type=int, default=1, help="--batch: students graded at once (default 1)")
    p.add_argument("--student-timeout", type=float, default=None,
                   help="--batch: seconds after which one student's grading is stopped (default: --budget + 60, or none)")
    p.add_argument("--results", default=None, help="also copy results.json here (Gradescope: /autograder/results/results.json)")
    p.add_argument("--root", default=None, help="course folder with tests/ and exercises/ (default: found from here)")
    p.add_argument("--no-hidden", action="store_true", help="public tests only")
    p.add_argument("--exercise", action="append", default=None, help="grade only this exercise number (repeatable)")
    p.add_argument("--time-limit", type=float, default=30.0, help="seconds per call into the student's code (default 30)")
    p.add_argument("--memory-limit", type=int, default=2048, help="MiB of address space for the student's code (default 2048)")
    p.add_argument("--quiet", action="store_true", help="no progress lines while grading")
    p.add_argument("--publish", action="store_true",
                   help="show the hidden tests' results in the summary, report and results.json (instructors, after "
                        "the deadline); without it students see public points only")
    p.add_argument("--allow-unconfined", action="store_true",
                   help="grade even where Landlock cannot confine student code (refused by default; the report says so)")
    p.add_argument("--budget", type=float, default=None,
                   help="seconds for the whole grading; results.json is always written within it (Gradescope: 540)")
    p.set_defaults(func=cmd_grade)

    p = sub.add_parser("release", help="build the student pack (no solutions, no hidden tests)",
                       description="Build the student pack from the git-tracked course files, or with --autograder "
                                   "the .zip Gradescope takes.")
    p.add_argument("out", help="new folder for the pack (with --autograder: the .zip to write)")
    p.add_argument("--root", default=None, help="course folder (default: found from here)")
    p.add_argument("--force", action="store_true", help="replace an existing folder")
    p.add_argument("--autograder", action="store_true",
                   help="write the Gradescope autograder .zip instead (tests incl. hidden, library; no solutions)")
    p.set_defaults(func=cmd_release)

    p = sub.add_parser("lesson", help="run lesson N (or all) as a script, figures into --out; `lesson animate` for a GIF",
                       description="Run a lesson (number, name or path), `all`, or `animate` (a ray-marching GIF for slides).")
    p.add_argument("which", help="lesson number (5), name (05_ray_marching), 'all', or 'animate'")
    p.add_argument("--quick", action="store_true", help="smaller images and fewer samples (CI)")
    p.add_argument("--out", default="out", help="output folder (figures go to OUT/<lesson>/)")
    p.add_argument("--scene", default=None, help="scene preset or TOML file for lessons that take one")
    p.add_argument("--size", type=parse_size, default=None, help="WxH image size for lessons that honour it / the animation")
    p.add_argument("--timeout", type=float, default=None, help="seconds per lesson")
    p.add_argument("--animation", default=None, help="also write a ray-marching animation here (.gif or .mp4; the lessons extra brings ffmpeg)")
    p.add_argument("--pixel", default=None, help="X,Y pixel of the animated ray (default: centre)")
    p.add_argument("--frames", type=int, default=48, help="at most this many animation frames")
    p.set_defaults(func=cmd_lesson)
