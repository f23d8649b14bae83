"""``volkit site``: the course as a static web site, every lesson executed with its figures inline.

The lessons (``lessons/NN_<topic>.py``, jupytext percent format) are read with
jupytext, executed top to bottom in a Jupyter kernel with nbclient (quick mode
by default, ``full=True`` for the lecture's sizes; the kernel's inline backend
shows each figure :meth:`volkit.lesson.Lesson.save` saves) and rendered to one
HTML page each: markdown through markdown-it, code highlighted by pygments,
printed output as text and every figure as a PNG file beside the page. The
site is::

    index.html              the lessons (title, slides, what you will learn, exercises, downloads) and the exercises
    NN_<topic>.html         one page per lesson
    NN_<topic>/figure_K.png its figures
    downloads/NN_<topic>.py and .ipynb   the lesson as a script and as a notebook (without outputs)
    exercises/exNN_<topic>.py|.glsl      the exercise stubs
    style.css

The build fails with one line (:class:`SiteError`) naming the lesson and the
error when a lesson raises, and naming the page and the target when a page of
the finished site links to a missing file or shows a missing image
(:func:`check_site`). It is written to a temporary folder first and replaces
``out`` only when complete, so a failed build leaves the previous site as it was.
"""

from __future__ import annotations

import asyncio
import html
import os
import re
import shutil
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

from .._errors import VolkitError
from .lessons import find_lessons

__all__ = ["SiteError", "LessonHeader", "lesson_header", "build_site", "check_site"]

MARKER = ".volkit-site"  # written into every site folder: only such a folder is ever replaced
_ANSI = re.compile(r"\x1b\[[0-9;]*[A-Za-z]")
_SLIDES = re.compile(r"^\*\*Slides:?\*\*:?\s*(.+)$", re.IGNORECASE)
_LEARN = re.compile(r"^\*\*What you will learn:?\*\*:?\s*$", re.IGNORECASE)


class SiteError(VolkitError):
    """The course site cannot be built: a lesson raised, or a page links to a missing file or image."""


@dataclass
class LessonHeader:
    """What the first markdown cell of a lesson says about it (:func:`lesson_header`)."""

    title: str
    learn: list = field(default_factory=list)  # the items of its "What you will learn" list
    slides: str = ""  # the text of its "Slides" line, e.g. "30-31, 34-36, 42"

    @property
    def slide_numbers(self) -> list[int]:
        """The slides the ``Slides`` line names, ranges expanded (``"30-31, 36"`` -> ``[30, 31, 36]``)."""
        out = []
        for a, b in re.findall(r"(\d+)(?:\s*-\s*(\d+))?", self.slides):
            out.extend(range(int(a), int(b or a) + 1))
        return sorted(set(out))


def _first_markdown(path) -> str:
    """The first ``# %% [markdown]`` cell of a percent-format file, comment marks removed (read without jupytext,
    whose import costs seconds, so that the lesson files can be checked quickly)."""
    lines, inside = [], False
    for ln in Path(path).read_text(encoding="utf-8").splitlines():
        if ln.startswith("# %%"):
            if inside:
                break
            inside = "[markdown]" in ln
        elif inside:
            if ln and not ln.startswith("#"):
                break
            lines.append(ln[2:] if ln.startswith("# ") else ln[1:])
    return "\n".join(lines).strip()


def lesson_header(path) -> LessonHeader:
    """Read the title, the "What you will learn" list and the "Slides" line of a lesson's first markdown cell.

    The cell opens with ``# Lesson N: title`` and holds, in markdown::

        **What you will learn**

        * one thing
        * another

        **Slides:** 30-31, 34-36, 42

    Parameters
    ----------
    path : str or Path
        A lesson file (jupytext percent format).

    Returns
    -------
    LessonHeader
        ``title`` (the first heading, else the file name), ``learn`` (the list items, empty when the cell has no
        such list) and ``slides`` (the text after ``Slides:``, empty when there is no such line).
    """
    lines = _first_markdown(path).splitlines()
    title = next((ln.lstrip("#").strip() for ln in lines if ln.startswith("#")), Path(path).stem)
    learn, slides, in_list = [], "", False
    for ln in lines:
        s = ln.strip()
        m = _SLIDES.match(s)
        if m:
            slides, in_list = m.group(1).strip(), False
        elif _LEARN.match(s):
            in_list = True
        elif in_list and s[:2] in ("* ", "- "):
            learn.append(s[2:].strip())
        elif in_list and learn and s and not s[:2] in ("* ", "- "):
            if ln.startswith("  "):  # a continued item
                learn[-1] += " " + s
            else:
                in_list = False
    return LessonHeader(title, learn, slides)


# ----------------------------------------------------------------------------------------------------------
# executing a lesson


@dataclass
class _Run:
    path: Path
    nb: object = None
    seconds: float = 0.0
    error: str = ""


def _cell_name(nb, index) -> str:
    code = [i for i, c in enumerate(nb.cells) if c.cell_type == "code"]
    first = next((ln for ln in nb.cells[index].source.splitlines() if ln.strip() and not ln.startswith("#")), "")
    where = f"code cell {code.index(index) + 1}" if index in code else f"cell {index + 1}"
    return f"{where} ({first.strip()[:60]!r})" if first else where


def _error_cell(nb):
    for i, c in enumerate(nb.cells):
        for o in c.get("outputs", []) if c.cell_type == "code" else []:
            if o.get("output_type") == "error":
                return i, o
    return None, None


def _execute(path: Path, *, root: Path, quick: bool, timeout: float, kernel: str) -> _Run:
    """Execute one lesson in a fresh kernel (in this thread's own event loop); never raises."""
    import jupytext
    from nbclient import NotebookClient

    run = _Run(path)
    t0 = time.monotonic()
    with tempfile.TemporaryDirectory(prefix=f"volkit-site-{path.stem}-") as figures:
        env = {k: v for k, v in os.environ.items() if k not in ("MPLBACKEND", "VOLKIT_SHOW")}
        package = str(Path(__file__).resolve().parents[2])  # this volkit, also inside the kernel
        env.update(VOLKIT_QUICK="1" if quick else "0", VOLKIT_OUT=figures,
                   PYTHONPATH=os.pathsep.join(p for p in (package, os.environ.get("PYTHONPATH", "")) if p))
        log = Path(figures) / "kernel.log"  # the kernel process's own messages, shown only when it dies
        try:
            nb = jupytext.read(path, fmt="py:percent")
            run.nb = nb
            if any(c.cell_type == "code" and c.source.strip() for c in nb.cells):  # nothing to run: no kernel
                client = NotebookClient(nb, timeout=timeout, kernel_name=kernel, allow_errors=False,
                                        resources={"metadata": {"path": str(root)}})
                with open(log, "w") as stderr:
                    asyncio.run(client.async_execute(env=env, stderr=stderr))
        except Exception as exc:  # CellExecutionError, CellTimeoutError, DeadKernelError, a kernel that cannot start
            index, out = _error_cell(run.nb) if run.nb is not None else (None, None)
            if out is not None:
                what = f"{out.get('ename', 'error')}: {_ANSI.sub('', str(out.get('evalue', ''))).strip()}"
            else:
                said = [ln for ln in log.read_text(errors="replace").splitlines() if ln.strip()] if log.exists() else []
                what = f"{type(exc).__name__}: {_ANSI.sub('', str(exc)).strip()}" + (f" (kernel: {said[-1]})" if said else "")
            what = " ".join(what.split())[:300]
            cell = f" in {_cell_name(run.nb, index)}" if index is not None else ""
            run.error = f"lesson {path.stem} failed{cell}: {what}"
        _strip_wrote_lines(run.nb, figures)
    run.seconds = time.monotonic() - t0
    return run


def _strip_wrote_lines(nb, folder):
    """Drop the ``wrote <figure folder>/x.png`` lines of lesson.save from the printed output: the site shows the
    figure itself, and the folder was a temporary one."""
    if nb is None:
        return
    prefix = f"wrote {folder}"
    for c in nb.cells:
        for o in c.get("outputs", []) if c.cell_type == "code" else []:
            if o.get("output_type") == "stream":
                o["text"] = "".join(ln for ln in o["text"].splitlines(keepends=True) if not ln.startswith(prefix))


# ----------------------------------------------------------------------------------------------------------
# rendering


def _markdown():
    from markdown_it import MarkdownIt

    return MarkdownIt("commonmark", {"html": False}).enable("table")


def _highlight(code: str) -> str:
    from pygments import highlight
    from pygments.formatters import HtmlFormatter
    from pygments.lexers import PythonLexer

    return highlight(code, PythonLexer(), HtmlFormatter(cssclass="highlight"))


_CSS = """body { font-family: system-ui, sans-serif; max-width: 58rem; margin: 0 auto; padding: 1rem 1.5rem 4rem;
  line-height: 1.5; color: #1d1d1f; }
a { color: #0b5cad; } nav { font-size: 0.9rem; margin-bottom: 1rem; } nav a { margin-right: 0.8rem; }
table { border-collapse: collapse; margin: 0.8rem 0; font-size: 0.92rem; }
th, td { border: 1px solid #d0d4d9; padding: 0.3rem 0.55rem; vertical-align: top; text-align: left; }
th { background: #f2f4f6; } td ul { margin: 0; padding-left: 1.1rem; }
pre { background: #f6f8fa; padding: 0.6rem 0.8rem; overflow-x: auto; font-size: 0.85rem; border-radius: 4px; }
.highlight pre { border-left: 3px solid #7fa7d6; }
pre.output { background: #fff; border: 1px solid #e3e6e9; } pre.stderr { background: #fff6f0; }
img.figure { max-width: 100%; height: auto; display: block; margin: 0.6rem 0; }
.meta { color: #555; font-size: 0.9rem; }
"""


def _output_html(output, cell_no: int, images: list, page_dir: str) -> str:
    kind = output.get("output_type")
    if kind == "stream":
        text = output.get("text", "")
        cls = "output stderr" if output.get("name") == "stderr" else "output"
        return f'<pre class="{cls}">{html.escape(text)}</pre>\n' if text.strip() else ""
    if kind in ("display_data", "execute_result"):
        data = output.get("data", {})
        if "image/png" in data:
            import base64

            name = f"{page_dir}/figure_{len(images) + 1}.png"
            images.append((name, base64.b64decode(data["image/png"])))
            alt = html.escape(f"figure {len(images)} of {page_dir} (cell {cell_no})")
            return f'<img class="figure" src="{name}" alt="{alt}">\n'
        if "text/plain" in data:
            return f'<pre class="output">{html.escape(str(data["text/plain"]))}</pre>\n'
    return ""


def _page(title: str, body: str, nav: str) -> str:
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f'<title>{html.escape(title)}</title>\n<link rel="stylesheet" href="style.css">\n</head>\n<body>\n'
            f"<nav>{nav}</nav>\n{body}<nav>{nav}</nav>\n</body>\n</html>\n")


def _lesson_page(run: _Run, header: LessonHeader, nav: str, exercises: list) -> tuple[str, list]:
    md = _markdown()
    images: list = []
    parts = []
    first = next((j for j, c in enumerate(run.nb.cells) if c.cell_type == "markdown"), None)
    for i, cell in enumerate(run.nb.cells):
        if cell.cell_type == "markdown":
            parts.append(md.render(cell.source))
            if i == first and exercises:  # under the lesson's opening cell: its exercises
                links = ", ".join(f'<a href="exercises/{e["file"]}">exercise {e["number"]}</a> ({html.escape(e["title"])})'
                                  for e in exercises)
                parts.append(f'<p class="meta">Exercises: {links}</p>\n')
        elif cell.cell_type == "code" and cell.source.strip():
            parts.append(_highlight(cell.source))
            for o in cell.get("outputs", []):
                parts.append(_output_html(o, i + 1, images, run.path.stem))
    return _page(header.title, "".join(parts), nav), images


def _exercises(root: Path) -> list[dict]:
    """The exercise stubs of ``root/exercises``: number, title, file and the lesson each points to."""
    from .generate import _glsl_meta, _python_meta, exercise_files

    out = []
    for p in exercise_files(root / "exercises"):
        text = p.read_text()
        first, lesson = (_python_meta(p, text)[:2] if p.suffix == ".py" else _glsl_meta(p, text.splitlines()))
        m = re.match(r"(?://\s*)?Exercise\s+(\d+)\s*:\s*(.+)", first)
        out.append({"path": p, "file": p.name, "number": m.group(1) if m else p.name[2:4],
                    "title": m.group(2).strip() if m else first, "lesson": Path(lesson).stem if lesson else ""})
    return out


def _index(rows: list, exercises: list, quick: bool) -> str:
    from .. import __version__

    md = _markdown()
    body = ["<h1>Volume rendering: the course</h1>\n",
            f'<p class="meta">volkit {html.escape(__version__)}; the lessons ran in {"quick" if quick else "full"} mode '
            "(<code>volkit site" + ("" if quick else " --full") + "</code>). Each lesson is a page with its figures, "
            "and downloads as a script (<code>.py</code>, runs with <code>python</code>) and as a notebook "
            "(<code>.ipynb</code>).</p>\n",
            "<h2>Lessons</h2>\n<table>\n<tr><th>lesson</th><th>slides</th><th>what you will learn</th>"
            "<th>exercises</th><th>download</th></tr>\n"]
    for stem, header, exs in rows:
        learn = "".join(f"<li>{md.renderInline(x)}</li>" for x in header.learn)
        ex = "<br>".join(f'<a href="exercises/{e["file"]}">{e["number"]}</a> {html.escape(e["title"])}' for e in exs)
        body.append(f'<tr><td><a href="{stem}.html">{html.escape(header.title)}</a></td>'
                    f"<td>{html.escape(header.slides)}</td><td><ul>{learn}</ul></td><td>{ex}</td>"
                    f'<td><a href="downloads/{stem}.py">.py</a> <a href="downloads/{stem}.ipynb">.ipynb</a></td></tr>\n')
    body.append("</table>\n")
    if exercises:
        titles = {stem: header.title for stem, header, _ in rows}
        body.append("<h2>Exercises</h2>\n<p>Write your code where the stub raises <code>NotImplementedError</code>, "
                    "test it with <code>python -m pytest tests/exercises --impl exercises</code> and grade it with "
                    "<code>volkit grade exercises</code> (in the student pack).</p>\n<table>\n"
                    "<tr><th>exercise</th><th>title</th><th>lesson</th></tr>\n")
        for e in exercises:
            lesson = (f'<a href="{e["lesson"]}.html">{html.escape(titles[e["lesson"]])}</a>' if e["lesson"] in titles
                      else html.escape(e["lesson"]))
            body.append(f'<tr><td><a href="exercises/{e["file"]}">{html.escape(e["file"])}</a></td>'
                        f'<td>{html.escape(e["title"])}</td><td>{lesson}</td></tr>\n')
        body.append("</table>\n")
    return _page("Volume rendering: the course", "".join(body), '<a href="index.html">Course index</a>')


# ----------------------------------------------------------------------------------------------------------
# checking


class _Refs(HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs = []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("href", "src") and value is not None:
                self.refs.append((tag, value))


def check_site(folder) -> list[str]:
    """Every relative link and image of every page of a site, checked against the files there.

    Parameters
    ----------
    folder : str or Path
        The site folder (``index.html`` and the pages).

    Returns
    -------
    list of str
        One line per problem, e.g. ``missing image in 05_ray_marching.html: 05_ray_marching/figure_3.png`` or
        ``broken link in index.html: 99_none.html``; empty when every reference resolves. Links with a scheme
        (``https:``, ``mailto:``, ``data:``) and same-page anchors are not checked.
    """
    folder = Path(folder).resolve()
    problems = []
    for page in sorted(folder.rglob("*.html")):
        parser = _Refs()
        parser.feed(page.read_text(encoding="utf-8"))
        for tag, ref in parser.refs:
            parts = urlsplit(ref)
            if parts.scheme or parts.netloc or not parts.path:
                continue
            target = (page.parent / unquote(parts.path)).resolve()
            kind = "missing image" if tag == "img" else "broken link"
            name = page.relative_to(folder).as_posix()
            if not target.is_relative_to(folder):
                problems.append(f"{kind} in {name}: {ref} (points outside the site)")
            elif not target.is_file():
                problems.append(f"{kind} in {name}: {ref}")
    return problems


# ----------------------------------------------------------------------------------------------------------
# the build


def _copy_local_refs(page_html: str, source_dir: Path, site: Path):
    """Copy files a lesson's markdown references relative to the lesson (an image beside it) into the site."""
    parser = _Refs()
    parser.feed(page_html)
    for _, ref in parser.refs:
        parts = urlsplit(ref)
        if parts.scheme or parts.netloc or not parts.path:
            continue
        rel = Path(unquote(parts.path))
        src, dst = (source_dir / rel).resolve(), (site / rel).resolve()
        if src.is_file() and dst.is_relative_to(site) and not dst.exists():
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)


def _nav(stems: list, i: int) -> str:
    links = ['<a href="index.html">Course index</a>']
    if i > 0:
        links.append(f'<a href="{stems[i - 1]}.html">&larr; {stems[i - 1]}</a>')
    if i + 1 < len(stems):
        links.append(f'<a href="{stems[i + 1]}.html">{stems[i + 1]} &rarr;</a>')
    links.append(f'download <a href="downloads/{stems[i]}.py">.py</a> <a href="downloads/{stems[i]}.ipynb">.ipynb</a>')
    return " ".join(links)


def _replace(staging: Path, out: Path):
    """Put the finished site in place of ``out`` (a previous site, or nothing)."""
    old = None
    if out.exists():
        old = out.with_name(f".{out.name}.old-{os.getpid()}")
        out.rename(old)
    staging.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)


def build_site(out="out/site", *, root=None, full=False, lessons=None, jobs=1, timeout=1800.0, kernel="python3",
               log=print) -> Path:
    """Build the course site: execute every lesson, render it with its figures, index, downloads, checks.

    Parameters
    ----------
    out : str or Path
        The site folder (default ``out/site``). It is replaced only when the new site is complete; an existing
        folder that is not a volkit site (no ``.volkit-site`` marker) is refused rather than replaced.
    root : str or Path, optional
        The course folder with ``lessons/`` and ``exercises/`` (default :func:`volkit.course.impl.repo_root`).
        The lessons run with it as their working folder.
    full : bool
        Run the lessons at full quality (the lecture's sizes); default quick mode (``VOLKIT_QUICK=1``, for CI).
    lessons : list of str, optional
        Only these lessons (numbers or names, as ``volkit lesson`` takes them); default all.
    jobs : int
        Lessons executed at once, each in its own kernel (default 1).
    timeout : float
        Seconds one cell may run before the lesson counts as failed (default 1800).
    kernel : str
        The Jupyter kernel (default ``python3``: ipykernel in this Python).
    log : callable, optional
        Called with one line per lesson (``ok`` or ``FAIL``, seconds, figures); ``None`` for silence.

    Returns
    -------
    Path
        The site folder; ``index.html`` is its front page.

    Raises
    ------
    SiteError
        One line: the first lesson that raised (its cell and error), with the number of other failed lessons;
        or the first broken link or missing image of the built site (:func:`check_site`).
    """
    import jupytext

    from .impl import repo_root
    from .lessons import lesson_path

    log = log or (lambda line: None)
    root = Path(root or repo_root()).resolve()
    paths = find_lessons(root) if not lessons else [lesson_path(w, root) for w in lessons]
    if not paths:
        raise SiteError(f"no lessons in {root / 'lessons'} (lessons are named NN_<topic>.py)")
    if int(jobs) < 1:
        raise SiteError(f"jobs must be at least 1, got {jobs}")
    out = Path(out).resolve()
    if out.exists() and not (out / MARKER).is_file() and (not out.is_dir() or any(out.iterdir())):
        raise SiteError(f"{out} exists and is not a volkit site; give a new folder (or remove it)")
    stems = [p.stem for p in paths]
    headers = {p.stem: lesson_header(p) for p in paths}
    exercises = _exercises(root)

    def one(path):
        run = _execute(path, root=root, quick=not full, timeout=timeout, kernel=kernel)
        figures = sum(1 for c in (run.nb.cells if run.nb else []) for o in c.get("outputs", [])
                      if "image/png" in o.get("data", {}))
        log(f"{'ok  ' if not run.error else 'FAIL'} {path.stem:28s} {run.seconds:6.1f} s  {figures} figure(s)"
            + (f"  {run.error}" if run.error else ""))
        return run

    with ThreadPoolExecutor(max_workers=int(jobs)) as pool:
        runs = list(pool.map(one, paths))
    failed = [r for r in runs if r.error]
    if failed:
        more = f" (and {len(failed) - 1} more failed lesson(s): {', '.join(r.path.stem for r in failed[1:])})" \
            if len(failed) > 1 else ""
        raise SiteError(failed[0].error + more)

    out.parent.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=f".{out.name}.build-", dir=out.parent))
    try:
        (staging / MARKER).write_text("a course site written by `volkit site`; `volkit site` replaces this folder\n")
        (staging / "style.css").write_text(_CSS + _pygments_css())
        (staging / "downloads").mkdir()
        rows = []
        for i, run in enumerate(runs):
            stem = run.path.stem
            exs = [e for e in exercises if e["lesson"] == stem]
            rows.append((stem, headers[stem], exs))
            page, images = _lesson_page(run, headers[stem], _nav(stems, i), exs)
            for name, data in images:
                (staging / name).parent.mkdir(parents=True, exist_ok=True)
                (staging / name).write_bytes(data)
            (staging / f"{stem}.html").write_text(page, encoding="utf-8")
            _copy_local_refs(page, run.path.parent, staging)
            shutil.copy2(run.path, staging / "downloads" / run.path.name)
            jupytext.write(jupytext.read(run.path, fmt="py:percent"), str(staging / "downloads" / f"{stem}.ipynb"), fmt="ipynb")
        if exercises:
            (staging / "exercises").mkdir()
            for e in exercises:
                shutil.copy2(e["path"], staging / "exercises" / e["file"])
        (staging / "index.html").write_text(_index(rows, exercises, quick=not full), encoding="utf-8")
        problems = check_site(staging)
        if problems:
            more = f" (and {len(problems) - 1} more)" if len(problems) > 1 else ""
            raise SiteError(f"site: {problems[0]}{more}")
        _replace(staging, out)
    finally:
        if staging.exists():
            shutil.rmtree(staging, ignore_errors=True)
    log(f"wrote {out / 'index.html'} ({len(runs)} lessons, {len(exercises)} exercises)")
    return out


def _pygments_css() -> str:
    from pygments.formatters import HtmlFormatter

    return HtmlFormatter(cssclass="highlight").get_style_defs(".highlight")


# ----------------------------------------------------------------------------------------------------------
# the command line


def cmd_site(args) -> int:
    """``volkit site``: build the course site.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed command line (the options :func:`register` defines).

    Returns
    -------
    int
        The process exit status: 0 when the site is built (a failure raises :class:`SiteError`, which the command
        line prints as one line with exit status 2).
    """
    build_site(args.out, root=args.root, full=args.full, lessons=args.lesson, jobs=args.jobs, timeout=args.timeout)
    return 0


def register(sub):
    """Add ``volkit site`` to the ``volkit`` command line.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The sub-command table of the main parser (``parser.add_subparsers()``).
    """
    p = sub.add_parser("site", help="build the course web site: every lesson executed, with its figures, an index, downloads",
                       description="Execute every lesson in a Jupyter kernel (quick mode unless --full) and write a static "
                                   "HTML site: one page per lesson with its figures, an index of the lessons (slides, what "
                                   "you will learn, exercises) and the exercises, each lesson as .py and .ipynb. Fails "
                                   "with one line on a lesson that raises, a broken link or a missing image.")
    p.add_argument("--out", default="out/site", help="the site folder (default out/site/); replaced only by a complete site")
    p.add_argument("--full", action="store_true",
                   help="run the lessons at full quality, the lecture's sizes (default: quick mode, as CI)")
    p.add_argument("--lesson", action="append", default=None, metavar="N",
                   help="only this lesson, by number or name (repeatable; default every lesson)")
    p.add_argument("-j", "--jobs", type=int, default=1, help="lessons executed at once, one kernel each (default 1)")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds one cell may run (default 1800)")
    p.add_argument("--root", default=None, help="course folder with lessons/ and exercises/ (default: found from here)")
    p.set_defaults(func=cmd_site)
