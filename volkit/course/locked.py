"""What a submission may not change, and what the instructor should look at.

* **Locked code** (as nbgrader locks cells and checks them by checksum): everything of the exercise
  file outside the solution regions is given. :func:`locked_changes` compares the submission with
  the generated stub statement by statement (the syntax tree, so comments, docstrings, blank lines
  and formatting do not count): every top-level statement of the stub that holds no region must be
  in the submission unchanged and not bound again later (``front_to_back = volkit.march.front_to_back``
  after the given ``def``), and in a function with a region the signature and the statements before
  and after the one holding the region must be the stub's. Students may add code (helpers, imports)
  and drop or reorder the stub's imports, but not bind an imported name to something else.
* **The shipped reference**: each exercise re-implements the library functions its module docstring
  names (``:func:`volkit.reconstruct.trilinear```). :func:`reference_notes` reports a submission that
  imports or calls one of them, and one whose exercise functions are near-copies of one: the share of
  the reference's token 5-grams (identifiers and numbers normalized, as MOSS and JPlag compare code;
  Schleimer, Wilkerson & Aiken 2003) found in the student's function.
* **Across students** (``volkit grade --batch``): :func:`written_code` takes what a student wrote (the
  solution regions and added helpers, never the given code), :func:`fingerprint` its token 5-grams, and
  :func:`pair_similarity` compares two students' fingerprints the same way.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import io
import re
import tokenize
from pathlib import Path

__all__ = ["locked_changes", "reference_names", "reference_notes", "similarity", "SIMILARITY_FLAG", "written_code",
           "fingerprint", "pair_similarity", "MIN_GRAMS"]

#: share of the reference's token 5-grams above which a submission is flagged as a near-copy
SIMILARITY_FLAG = 0.8

_REF = re.compile(r":func:`(volkit(?:\.\w+)+)`")


def _strip_docstring(body: list) -> list:
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
        return body[1:]
    return body


def _dump(node) -> str:
    if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        node = type(node)(**{f: getattr(node, f) for f in node._fields})
        node.body = _strip_docstring(list(node.body)) or [ast.Pass()]
    return ast.dump(node, annotate_fields=False, include_attributes=False)


def _is_region(stmt) -> bool:
    """The stub's placeholder: ``raise NotImplementedError("Exercise ...")`` somewhere in ``stmt``."""
    for n in ast.walk(stmt):
        if isinstance(n, ast.Raise) and isinstance(n.exc, ast.Call) and getattr(n.exc.func, "id", "") == "NotImplementedError":
            args = n.exc.args
            if args and isinstance(args[0], ast.Constant) and str(args[0].value).startswith("Exercise "):
                return True
    return False


def _bound(stmt) -> set[str]:
    if isinstance(stmt, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
        return {stmt.name}
    if isinstance(stmt, ast.Assign):
        return {t.id for t in stmt.targets if isinstance(t, ast.Name)}
    if isinstance(stmt, (ast.AnnAssign, ast.AugAssign)) and isinstance(stmt.target, ast.Name):
        return {stmt.target.id}
    if isinstance(stmt, (ast.Import, ast.ImportFrom)):
        return {(a.asname or a.name).split(".")[0] for a in stmt.names}
    return set()


def _where(node) -> str:
    return f"line {node.lineno}" if node.lineno == node.end_lineno else f"lines {node.lineno}-{node.end_lineno}"


def _first_line(source_lines, node) -> str:
    return source_lines[node.lineno - 1].strip()[:70]


def _what_changed(node, sub_top, stub_lines) -> str:
    """Name the first statement of a given definition that differs (or the whole piece, if it is gone)."""
    same = [s for s in sub_top if type(s) is type(node) and _bound(s) == _bound(node)] if _bound(node) else []
    if same and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
        mine = same[-1]
        if ast.dump(mine.args) != ast.dump(node.args):
            return f"the signature of the given {node.name}() changed: stub line {node.lineno} `{_first_line(stub_lines, node)}`"
        body, got = _strip_docstring(list(node.body)), [_dump(x) for x in _strip_docstring(list(mine.body))]
        for i, st in enumerate(body):
            if i >= len(got) or _dump(st) != got[i]:
                return f"the given {node.name}() changed: stub {_where(st)} `{_first_line(stub_lines, st)}`"
        return f"the given {node.name}() has statements added after stub {_where(body[-1])}"
    return f"given code changed or removed: stub {_where(node)} `{_first_line(stub_lines, node)}`"


def locked_changes(stub_source: str, submission_source: str) -> list[str]:
    """What the submission changed of the stub's given code (empty when nothing).

    Parameters
    ----------
    stub_source : the generated exercise file (``exercises/exNN_<topic>.py``)
    submission_source : the student's file (it compiles; :func:`volkit.course.grade.precheck` checked)

    Returns
    -------
    list of str, one per changed piece of given code, naming the stub's lines
    """
    stub, sub = ast.parse(stub_source), ast.parse(submission_source)
    stub_lines = stub_source.splitlines()
    sub_top = list(sub.body)
    dumps = [_dump(s) for s in sub_top]
    problems = []
    for node in stub.body:
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant) and isinstance(node.value.value, str):
            continue  # the module docstring
        names = _bound(node)
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            # An import is a convenience: dropping or reordering it is fine, binding its names to something
            # else is not (the given code calls them: march_rays = my_own_marcher).
            d = _dump(node)
            other = sorted({n for s, ds in zip(sub_top, dumps) if ds != d for n in _bound(s) & names
                            if not isinstance(s, (ast.Import, ast.ImportFrom))})
            if other:
                problems.append(f"given {', '.join(other)} (imported on stub {_where(node)}) is bound to something else")
            continue
        if not _is_region(node):
            d = _dump(node)
            if d not in dumps:
                problems.append(_what_changed(node, sub_top, stub_lines))
                continue
            i = dumps.index(d)
            again = sorted(n for s in sub_top[i + 1:] for n in _bound(s) & names)
            if again:
                problems.append(f"given {', '.join(again)} (stub {_where(node)}) is bound again further down")
            continue
        if not isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue  # a region outside a function cannot be generated
        mine = [s for s in sub_top if isinstance(s, (ast.FunctionDef, ast.AsyncFunctionDef)) and s.name == node.name]
        if not mine:
            continue  # a missing or differently bound exercise function: the precheck and the tests speak of it
        fn = mine[-1]
        if ast.dump(fn.args) != ast.dump(node.args):
            problems.append(f"the signature of {node.name}() changed (stub line {node.lineno}): keep "
                            f"`{_first_line(stub_lines, node)}`")
        body = _strip_docstring(list(node.body))
        k = next(i for i, s in enumerate(body) if _is_region(s))
        pre, post = [_dump(s) for s in body[:k]], [_dump(s) for s in body[k + 1:]]
        got = [_dump(s) for s in _strip_docstring(list(fn.body))]
        if got[:len(pre)] != pre:
            bad = next(s for s, g in zip(body[:k], got + [None] * len(pre)) if _dump(s) != g)
            problems.append(f"given code before the region of {node.name}() changed: stub {_where(bad)} "
                            f"`{_first_line(stub_lines, bad)}`")
        if post and (len(got) < len(pre) + len(post) or got[len(got) - len(post):] != post):
            bad = body[k + 1]
            problems.append(f"given code after the region of {node.name}() changed: stub {_where(bad)} "
                            f"`{_first_line(stub_lines, bad)}`")
    return problems


# ---------------------------------------------------------------- the shipped reference


def reference_names(solution_source: str) -> list[str]:
    """The library functions an exercise names in its module docstring (``:func:`volkit.x.y```).

    Parameters
    ----------
    solution_source : str
        The text of a solution (or stub) file.

    Returns
    -------
    list of str
        Qualified names such as ``"volkit.reconstruct.trilinear"``, in order of first mention, without repeats.
    """
    doc = ast.get_docstring(ast.parse(solution_source)) or ""
    return list(dict.fromkeys(_REF.findall(doc)))


def _tokens(source: str) -> list[str]:
    out = []
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT, tokenize.ENCODING,
            tokenize.ENDMARKER}
    try:
        for tok in tokenize.generate_tokens(io.StringIO(source).readline):
            if tok.type in skip:
                continue
            if tok.type == tokenize.STRING:
                out.append("S")
            elif tok.type == tokenize.NUMBER:
                out.append("N")
            elif tok.type == tokenize.NAME:
                out.append(tok.string if tok.string in _KEYWORDS else "I")
            else:
                out.append(tok.string)
    except (tokenize.TokenError, IndentationError, SyntaxError):
        pass
    return out


_KEYWORDS = {"def", "return", "if", "else", "elif", "for", "while", "in", "not", "and", "or", "is", "with", "as", "try",
             "except", "finally", "lambda", "None", "True", "False", "break", "continue", "pass", "raise", "yield"}


def _body_source(fn_source: str) -> str:
    """The statements of a function without its signature and docstring (what a student writes)."""
    tree = ast.parse(fn_source.strip() if not fn_source.startswith((" ", "\t")) else _dedent(fn_source))
    fn = next(n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)))
    return "\n".join(ast.unparse(s) for s in _strip_docstring(list(fn.body)))


def _dedent(text: str) -> str:
    import textwrap

    return textwrap.dedent(text)


def similarity(student: str, reference: str, k: int = 5) -> float:
    """Share of the reference's token ``k``-grams that occur in the student's code (0..1).

    Identifiers, strings and numbers are normalized (renaming variables does not hide a copy);
    1 means every k-token run of the reference is in the student's code.

    Parameters
    ----------
    student : str
        The student's code.
    reference : str
        The library function's body (:func:`_body_source`).
    k : int
        Length of the compared token runs (default 5).

    Returns
    -------
    float
        The shared fraction in [0, 1]; 0 when the reference has fewer than ``k`` tokens.
    """
    a, b = _tokens(student), _tokens(reference)
    ga = {tuple(a[i:i + k]) for i in range(len(a) - k + 1)}
    gb = {tuple(b[i:i + k]) for i in range(len(b) - k + 1)}
    return len(ga & gb) / len(gb) if gb else 0.0


def _reference_source(qualified: str) -> str | None:
    mod, _, attr = qualified.rpartition(".")
    try:
        obj = getattr(importlib.import_module(mod), attr)
        return _body_source(inspect.getsource(obj))
    except (ImportError, AttributeError, TypeError, OSError, SyntaxError, StopIteration):
        return None


def reference_notes(stub_source: str, submission_source: str, functions) -> list[str]:
    """Notes for the instructor on the submission's use of the references the exercise re-implements.

    The natural solution of a short exercise can be as close to the library as a copy, so these are for
    review, not a verdict (the grader shows them to the instructor only).

    Parameters
    ----------
    stub_source : the generated stub (its module docstring names the references; names it imports itself
        are given, not flagged)
    submission_source : the student's file
    functions : the exercise's function names

    Returns
    -------
    list of str: an import or call of a reference; an exercise function that is a near-copy of one
    """
    refs = reference_names(stub_source)
    if not refs:
        return []
    sub = ast.parse(submission_source)
    given = ast.dump(ast.parse(stub_source))
    notes = []
    for ref in refs:
        mod, _, attr = ref.rpartition(".")
        for node in ast.walk(sub):
            hit = (isinstance(node, ast.ImportFrom) and node.module == mod and any(a.name == attr for a in node.names)) or (
                isinstance(node, ast.Attribute) and node.attr == attr and ast.unparse(node.value).endswith(mod.split(".")[-1]))
            if hit and ast.dump(node) not in given:
                notes.append(f"uses the library's {ref} (line {node.lineno}), the function this exercise re-implements")
                break
    bodies = {n.name: n for n in sub.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) and n.name in set(functions)}
    for name, fn in bodies.items():
        mine = "\n".join(ast.unparse(s) for s in _strip_docstring(list(fn.body)))
        for ref in refs:
            src = _reference_source(ref)
            if src is None:
                continue
            share = similarity(mine, src)
            if share >= SIMILARITY_FLAG:
                notes.append(f"{name}() is a near-copy of the library's {ref}: {share:.0%} of its token 5-grams "
                             f"(identifiers renamed alike) occur in {name}(); review it")
    return notes


# ---------------------------------------------------------------- across students

#: fewer token 5-grams than this (a stub's ``raise``, a one-liner) are too little code to call a copy
MIN_GRAMS = 20


def written_code(stub_source: str, submission_source: str) -> str:
    """The code a student wrote in an exercise file: each solution region and every added top-level definition.

    A region is what stands in the submission's function between the stub's given statements before and after
    its ``raise NotImplementedError`` (compared by syntax tree, so formatting and comments do not count);
    helpers are the functions and classes the stub does not define. Given code is left out: two students
    share it by design.

    Parameters
    ----------
    stub_source : the generated exercise file
    submission_source : the student's file (it compiles)

    Returns
    -------
    str: the written statements, unparsed (normalized formatting); '' for an untouched stub
    """
    stub, sub = ast.parse(stub_source), ast.parse(submission_source)
    given = {n.name for n in stub.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef))}
    defs = {n.name: n for n in sub.body if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))}
    parts = []
    for node in stub.body:
        if not (isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _is_region(node)) or node.name not in defs:
            continue
        body = _strip_docstring(list(node.body))
        k = next(i for i, s in enumerate(body) if _is_region(s))
        pre, post = [_dump(s) for s in body[:k]], [_dump(s) for s in body[k + 1:]]
        got = _strip_docstring(list(defs[node.name].body))
        start = len(pre) if [_dump(s) for s in got[:len(pre)]] == pre else 0
        end = len(got) - len(post) if post and [_dump(s) for s in got[len(got) - len(post):]] == post else len(got)
        region = [s for s in got[start:max(start, end)] if not _is_region(s)]
        parts += [ast.unparse(s) for s in region]
    parts += [ast.unparse(n) for n in sub.body
              if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) and n.name not in given]
    return "\n".join(parts)


def fingerprint(source: str, k: int = 5) -> frozenset:
    """The token ``k``-grams of ``source`` (identifiers, strings and numbers normalized, as in :func:`similarity`).

    Parameters
    ----------
    source : Python code
    k : tokens per gram

    Returns
    -------
    frozenset of tuples
    """
    t = _tokens(source)
    return frozenset(tuple(t[i:i + k]) for i in range(len(t) - k + 1))


def pair_similarity(a: frozenset, b: frozenset) -> float:
    """How much of the smaller of two students' written code occurs in the other's (0..1, symmetric).

    The share of the smaller fingerprint's grams found in the larger (JPlag's "maximum similarity"), so a copy
    padded with code of its own still scores high; 0 when either has fewer than :data:`MIN_GRAMS` grams.

    Parameters
    ----------
    a, b : fingerprints (:func:`fingerprint`)

    Returns
    -------
    float
    """
    if min(len(a), len(b)) < MIN_GRAMS:
        return 0.0
    return len(a & b) / min(len(a), len(b))
