"""The layering of volkit (docs/ARCHITECTURE.md): imports run one way, from applications down to core types.

Every import statement in ``volkit/`` is read with ``ast`` (those inside functions too: an import placed
in a function to dodge a loop still makes the lower module depend on the higher one) and checked against
the layer of the importing module: a module may import its own layer or a lower one, never a higher one;
the CPU engine and the GPU engine, side by side, never import each other; and the module graph has no
cycle. A new module is placed by :func:`layer_of` (its prefix) or listed in ``LAYERS``.
"""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1] / "volkit"

#: Layers from the bottom; see docs/ARCHITECTURE.md ("The layers").
CORE, STAGES, PIPELINE, ENGINES, DISPATCH, FACE, APPS = range(7)
NAMES = ["core", "stages", "scene & pipeline", "engines", "dispatcher", "package face", "applications"]
LAYERS = {
    "volkit._errors": CORE, "volkit.registry": CORE, "volkit._volume": CORE, "volkit._io_util": CORE,
    "volkit._camera": CORE, "volkit._transfer": CORE, "volkit._transfer2d": CORE, "volkit._lights": CORE, "volkit._surfaces": CORE, "volkit.post": CORE, "volkit._scene": CORE,
    "volkit._render": PIPELINE, "volkit.scenes": PIPELINE,
    "volkit._cpu": ENGINES, "volkit.gpu": ENGINES,
    "volkit._dispatch": DISPATCH, "volkit._plan": DISPATCH,
    "volkit": FACE,
    "volkit.cli": APPS, "volkit.demo": APPS, "volkit._outputs": APPS, "volkit.figures": APPS, "volkit.bench": APPS,
    "volkit.lesson": APPS, "volkit.gpu.cli": APPS, "volkit.stability": APPS, "volkit.gpu.explore": APPS, "volkit.course": APPS,
}
CPU_ENGINE, GPU_ENGINE = "volkit._cpu", "volkit.gpu"


def modules():
    out = {}
    for path in ROOT.rglob("*.py"):
        parts = ("volkit",) + path.relative_to(ROOT).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = modules()


def layer_of(module: str) -> int:
    """The layer of a module: its own entry in LAYERS, else its longest listed prefix, else a stage."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        hit = LAYERS.get(".".join(parts[:n]))
        if hit is not None and (n == len(parts) or parts[:n] != ["volkit"]):
            return hit
    return STAGES  # volkit.acquire.*, volkit.march, volkit.accel, ... and any new stage module


def imports(module: str, path: Path):
    """``(line, imported module)`` for every volkit module an import statement in ``path`` names."""
    tree = ast.parse(path.read_text(), filename=str(path))
    package = module if path.name == "__init__.py" else module.rsplit(".", 1)[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif (isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", "")) in
              ("import_module", "__import__") and node.args and isinstance(node.args[0], ast.Constant)
              and str(node.args[0].value).startswith("volkit")):
            targets = [node.args[0].value]  # importlib.import_module("volkit.gpu") is an import too
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - (node.level - 1)]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            # "from . import march" imports volkit.march; "from .. import load_scene" the package face
            targets = [f"{mod}.{a.name}" if f"{mod}.{a.name}" in MODULES else mod for a in node.names]
        else:
            continue
        for t in targets:
            while t and t not in MODULES:
                t = t.rpartition(".")[0]
            if t and t != module:
                yield node.lineno, t


EDGES = {m: sorted(set(imports(m, p))) for m, p in MODULES.items()}


def test_every_import_runs_downwards():
    bad = []
    for m, edges in EDGES.items():
        for line, t in edges:
            if layer_of(t) > layer_of(m):
                bad.append(f"{MODULES[m].relative_to(ROOT.parent)}:{line}: {m} ({NAMES[layer_of(m)]}) imports {t} "
                           f"({NAMES[layer_of(t)]})")
    assert not bad, "imports against the layering:\n" + "\n".join(bad)


def test_the_engines_do_not_import_each_other():
    def engine(m):
        if m == CPU_ENGINE:
            return "cpu"
        if (m == GPU_ENGINE or m.startswith(GPU_ENGINE + ".")) and layer_of(m) == ENGINES:
            return "gpu"
        return None

    bad = [f"{m} imports {t}" for m, edges in EDGES.items() for _, t in edges
           if engine(m) and engine(t) and engine(m) != engine(t)]
    assert not bad, bad


def test_no_import_cycles():
    graph = {m: {t for _, t in edges} for m, edges in EDGES.items()}
    state, stack = {}, []

    def visit(m):
        state[m] = "open"
        stack.append(m)
        for t in graph[m]:
            if state.get(t) == "open":
                return stack[stack.index(t):] + [t]
            if t not in state:
                cycle = visit(t)
                if cycle:
                    return cycle
        state[m] = "done"
        stack.pop()
        return None

    for m in graph:
        if m not in state:
            cycle = visit(m)
            assert cycle is None, "import cycle: " + " -> ".join(cycle)


def _probe(source: str) -> list:
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "probe.py"
        p.write_text(source)
        return list(imports("volkit.march", p))


@pytest.mark.parametrize("source", ["from .gpu import render\n", "def f():\n    from . import gpu\n",
                                    "def f():\n    import volkit.gpu as g\n", "from . import _dispatch\n",
                                    "import importlib\ndef f():\n    return importlib.import_module('volkit.gpu')\n"])
def test_the_check_sees_upward_imports_also_inside_functions(source):
    """The checker itself: an upward import written at the top or inside a function, relative or absolute, or by a
    literal module name through importlib, is found."""
    found = _probe(source)
    assert found and all(layer_of(t) > layer_of("volkit.march") for _, t in found), found


def test_import_volkit_does_not_load_the_gpu_engine_and_lazy_modules_resolve():
    import subprocess
    import sys

    code = ("import sys, volkit; assert 'volkit.gpu' not in sys.modules, 'eager GPU import'; "
            "assert 'moderngl' not in sys.modules; "
            "mods = [volkit.accel, volkit.montecarlo, volkit.iso, volkit.physical, volkit.gpu]; "
            "assert [m.__name__ for m in mods] == ['volkit.accel', 'volkit.montecarlo', 'volkit.iso', 'volkit.physical', 'volkit.gpu']; "
            "assert 'accel' in dir(volkit)")
    env_path = str(ROOT.parent)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={"PYTHONPATH": env_path, "PATH": "/usr/bin:/bin"})
    assert res.returncode == 0, res.stderr


def test_a_missing_attribute_is_still_an_attribute_error():
    import volkit

    with pytest.raises(AttributeError, match="no attribute 'acel'"):
        volkit.acel  # noqa: B018
