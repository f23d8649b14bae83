"""The public docstrings: their Examples sections run (scikit-image style), so they stay true as the code changes,
and every public function documents its parameters and what it returns in numpydoc sections."""

import ast
import doctest
import importlib
import re
from pathlib import Path

import pytest

MODULES = ["volkit._volume", "volkit._transfer", "volkit.reconstruct", "volkit.grids", "volkit.accel", "volkit.acquire.pet",
           "volkit.acquire.ultrasound", "volkit.acquire.mri", "volkit.slices"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    module = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE, verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} docstring example(s) in {name} failed (run python -m doctest -v)"
    assert result.attempted > 0, f"{name} has no docstring examples"


# ---------------------------------------------------------------- numpydoc sections (issue 10, CONTRIBUTING.md)

VOLKIT = Path(__file__).resolve().parents[1] / "volkit"
_SECTION = r"^[ \t]*{}[ \t]*\n[ \t]*-{{3,}}[ \t]*$"
_SKIPPED_DECORATORS = {"property", "cached_property", "functools.cached_property", "overload", "typing.overload"}


def _has_section(doc: str, *names) -> bool:
    return any(re.search(_SECTION.format(name), doc, re.M) for name in names)


def _own_nodes(fn):
    """The nodes of ``fn``'s body, not descending into nested functions, lambdas or classes."""
    scopes = (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)
    todo = [n for n in fn.body if not isinstance(n, scopes)]
    while todo:
        node = todo.pop()
        yield node
        todo.extend(n for n in ast.iter_child_nodes(node) if not isinstance(n, scopes))


def _returns_and_yields(fn) -> tuple:
    """``(returns a value, yields)``: a ``return`` with a value other than None, a ``yield`` of ``fn`` itself."""
    returns = yields = False
    for n in _own_nodes(fn):
        if isinstance(n, ast.Return) and n.value is not None and not (isinstance(n.value, ast.Constant) and n.value.value is None):
            returns = True
        elif isinstance(n, (ast.Yield, ast.YieldFrom)):
            yields = True
    return returns, yields


def _parameters(fn, method: bool) -> list:
    a = fn.args
    names = [p.arg for p in a.posonlyargs + a.args]
    if method and names and names[0] in ("self", "cls") and not any(
            ast.unparse(d) == "staticmethod" for d in fn.decorator_list):
        names = names[1:]
    names += [p.arg for p in a.kwonlyargs]
    names += [f"*{a.vararg.arg}"] if a.vararg else []
    names += [f"**{a.kwarg.arg}"] if a.kwarg else []
    return names


def public_functions():
    """``(where, function node, is a method)`` for every public function and method of the public modules."""
    for path in sorted(VOLKIT.rglob("*.py")):
        rel = path.relative_to(VOLKIT.parent)
        if any(part.startswith("_") and part != "__init__.py" for part in rel.parts):
            continue  # a private module (volkit/_render.py, volkit/course/_worker.py, ...)
        tree = ast.parse(path.read_text(), filename=str(path))

        def visit(body, owner):
            for node in body:
                if isinstance(node, ast.ClassDef) and not node.name.startswith("_") and owner is None:
                    yield from visit(node.body, node.name)
                elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and not node.name.startswith("_"):
                    decorators = {ast.unparse(d) for d in node.decorator_list}
                    if decorators & _SKIPPED_DECORATORS or any(d.endswith((".setter", ".deleter")) for d in decorators):
                        continue  # a property documents an attribute; an overload stub is not the function
                    name = f"{owner}.{node.name}" if owner else node.name
                    yield f"{rel}:{node.lineno} {name}", node, owner is not None

        yield from visit(tree.body, None)


def docstring_problems(functions) -> list:
    """One line per documented function of ``functions`` (:func:`public_functions`) that lacks a section."""
    out = []
    for where, fn, method in functions:
        doc = ast.get_docstring(fn)
        if doc is None:
            continue
        missing = []
        if _parameters(fn, method) and not _has_section(doc, "Parameters"):
            missing.append("Parameters")
        returns, yields = _returns_and_yields(fn)
        if (returns or yields) and not _has_section(doc, "Returns", "Yields"):
            missing.append("Returns" if returns else "Yields")
        if missing:
            out.append(f"{where}: no {' or '.join(missing)} section")
    return out


def test_the_checker_sees_a_missing_section():
    """The ast rules on small cases: what counts as a parameter, a returned value, a section."""
    src = '''
def takes(a, *, b=1):
    """Doc only."""
def gives():
    """Doc.

    Returns
    -------
    int
    """
    return 1
def silent():
    """Returns None only."""
    def inner():
        return 2
    return None
class C:
    def method(self):
        """No parameter but self, nothing returned."""
    @staticmethod
    def static(self):
        """A static method's first argument is a parameter."""
'''
    tree = ast.parse(src)
    takes, gives, silent, cls = tree.body
    method, static = cls.body
    assert _parameters(takes, False) == ["a", "b"] and not _has_section(ast.get_docstring(takes), "Parameters")
    assert _returns_and_yields(gives) == (True, False) and _has_section(ast.get_docstring(gives), "Returns")
    assert _returns_and_yields(silent) == (False, False)  # the nested function's return is its own
    assert _parameters(method, True) == [] and _parameters(static, True) == ["self"]
    found = [("takes", takes, False), ("gives", gives, False), ("silent", silent, False), ("method", method, True),
             ("static", static, True)]
    assert docstring_problems(found) == ["takes: no Parameters section", "static: no Parameters section"]
    no_returns = ast.parse('def f(x):\n    """Doc.\n\n    Parameters\n    ----------\n    x : int\n    """\n    yield x\n')
    assert docstring_problems([("f", no_returns.body[0], False)]) == ["f: no Yields section"]


def test_public_functions_document_parameters_and_returns():
    """Every documented public function or method (name without ``_``, in a module without ``_``) that takes
    parameters has a numpydoc ``Parameters`` section, and one that returns a value has ``Returns`` (or
    ``Yields``): the promise of CONTRIBUTING.md ("numpydoc docstrings with Parameters/Returns")."""
    found = list(public_functions())
    assert len(found) > 200, "the walk over volkit/ found too few public functions"
    problems = docstring_problems(found)
    assert not problems, f"{len(problems)} public docstring(s) without numpydoc sections:\n" + "\n".join(problems)
