"""Shader sources: ``.glsl`` files looked up by name and pasted into the template's slots."""

from __future__ import annotations

import re
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .._errors import VolkitError
from ._marchers import MARCHERS, GPUMarcher, string_marchers

__all__ = ["SLOTS", "SLOT_CHOICES", "MARCH_RULES", "glsl", "slot_source", "assemble", "expand", "glsl_files"]

#: The template's slots, in the order they are pasted, with the function each snippet must define.
SLOTS = {
    "jitter": "float jitter_offset(uint pixel_index, uint seed)",
    "reconstruct": "vec4 reconstruct(sampler3D tex, vec3 g)",
    "transfer": "vec4 transfer(float value)",
    "classify": "void classify(vec3 g, out float value, out float sigma_t, out vec3 Lv)",
    "composite": "void composite(inout vec3 L, inout float T, float sigma_t, vec3 Lv, float dt)",
    "terminate": "bool terminate(float T)",
}

#: The snippets shipped with volkit, by slot and stage name (the file names in ``volkit/gpu/glsl``).
SLOT_CHOICES = {
    "jitter": {"pcg": "jitter_pcg.glsl"},
    "reconstruct": {
        "nearest": "reconstruct_nearest.glsl",
        "trilinear": "reconstruct_trilinear.glsl",
        "hardware": "reconstruct_hardware.glsl",
        "catmull_rom": "reconstruct_catmull_rom.glsl",
    },
    "transfer": {"table": "transfer_table.glsl", "hardware": "transfer_hardware.glsl"},
    "classify": {"post": "classify_post.glsl", "pre": "classify_pre.glsl", "preintegrated": "classify_preintegrated.glsl",
                 "post2d": "classify_post2d.glsl", "labels": "classify_labels.glsl"},
    "composite": {"front_to_back": "composite_front_to_back.glsl"},
    "terminate": {"threshold": "terminate_threshold.glsl"},
}

#: ``march=`` names the GPU takes as plain strings, each the name of its row in the
#: dispatch table (:data:`volkit.gpu._marchers.MARCHERS`).
MARCH_RULES = {name: name for name in string_marchers()}

_DIRECTIVE = re.compile(r"^//@(slot|include) ([\w.]+)[ \t]*$", re.M)  # the newline is not part of it
_CONTRACTS = dict(SLOTS, march="the marcher's rule hooks or march_ray (raymarch.glsl; volkit.gpu._marchers)")


def glsl_files() -> list[str]:
    """Names of the shader files shipped in ``volkit/gpu/glsl``."""
    return sorted(p.name for p in resources.files("volkit.gpu").joinpath("glsl").iterdir() if p.name.endswith(".glsl"))


@lru_cache(maxsize=None)
def glsl(name: str) -> str:
    """The text of a shipped shader file, e.g. ``glsl("composite_front_to_back.glsl")``."""
    path = resources.files("volkit.gpu").joinpath("glsl", name)
    if not path.is_file():
        raise VolkitError(f"no shader file {name!r} in volkit/gpu/glsl; shipped: {', '.join(glsl_files())}")
    return path.read_text()


def slot_source(slot: str, choice: str) -> str:
    """The shipped snippet for ``slot`` (e.g. ``"reconstruct"``) and stage ``choice`` (e.g. ``"nearest"``)."""
    if slot not in SLOT_CHOICES:
        raise VolkitError(f"unknown shader slot {slot!r}; slots: {', '.join(SLOTS)}")
    try:
        return glsl(SLOT_CHOICES[slot][choice])
    except KeyError:
        raise VolkitError(f"no shipped {slot!r} snippet named {choice!r}; choose one of {sorted(SLOT_CHOICES[slot])}") from None


def _user_snippet(slot: str, source) -> str:
    if isinstance(source, Path) or (isinstance(source, str) and source.endswith(".glsl") and "\n" not in source):
        try:
            return Path(source).read_text()
        except OSError as exc:
            raise VolkitError(f"slots[{slot!r}]: cannot read {str(source)!r}: {exc.strerror}") from None
    if not isinstance(source, str):
        raise VolkitError(f"slots[{slot!r}] must be GLSL source text or a path to a .glsl file, got {type(source).__name__}")
    return source


def expand(text: str, snippets=None, *, name: str = "raymarch.glsl (template)", load=None) -> tuple[str, dict]:
    """Resolve ``//@slot NAME`` and ``//@include FILE.glsl`` lines, recursively, keeping line origins.

    Parameters
    ----------
    text : str
        GLSL source whose lines are numbered from 1 (block 0).
    snippets : dict, optional
        Slot name -> source for the ``//@slot`` lines (a missing one is an internal error).
    name : str
        What block 0 is, for error messages.
    load : callable, optional
        File name -> source for ``//@include`` (default :func:`glsl`, the shipped files).

    Returns
    -------
    source : str
        ``text`` with every directive replaced by its source. Each pasted block
        ``k`` is preceded by ``#line 1000 k + 1`` (compilers ignore ``#line``'s
        source-string number in their logs) and followed by a ``#line`` that
        restores the numbering of the text around it, so a message at line
        ``3012`` is line 12 of block 3. A file is pasted once per shader (a second
        include of it is dropped, like ``#pragma once``); an include loop is an error.
    origins : dict
        Block number -> what it is: ``name``, ``"slot 'NAME'"`` or the file name.
    """
    snippets = {} if snippets is None else snippets
    load = glsl if load is None else load
    origins = {0: name}
    seen = set()

    def paste(source, block, stack):
        out, pos, line = [], 0, 1
        base = 1000 * block
        for m in _DIRECTIVE.finditer(source):
            kind, target = m.groups()
            chunk = source[pos:m.start()]
            out.append(chunk)
            line += chunk.count("\n")
            pos = m.end() + 1
            line += 1  # the directive line itself
            if kind == "slot":
                if target not in snippets:
                    raise VolkitError(f"internal: no snippet for slot {target!r}")
                child, head, label = snippets[target], f"// ---- slot {target}: {_CONTRACTS.get(target, '')}\n", f"slot {target!r}"
            else:
                if target in stack:
                    raise VolkitError(f"shader include loop: {' -> '.join(stack + (target,))}")
                if target in seen:
                    continue
                seen.add(target)
                child, head, label = load(target), f"// ---- {target}\n", target
            number = len(origins)
            origins[number] = label
            out.append(f"{head}#line {1000 * number + 1}\n")
            out.append(paste(child.rstrip("\n") + "\n", number, stack + ((target,) if kind == "include" else ())))
            out.append(f"#line {base + line}\n")
        out.append(source[pos:])
        return "".join(out)

    return paste(text, 0, ()), origins


def assemble(snippets: dict, march="front_to_back", version: int = 400, defines=()) -> tuple[str, dict]:
    """The full fragment shader: the template with every slot filled and every include resolved.

    Parameters
    ----------
    snippets : dict
        Slot -> GLSL source (every slot of :data:`SLOTS`).
    march : str or GPUMarcher
        The marcher: a row of the dispatch table (:data:`volkit.gpu._marchers.MARCHERS`) or its
        name. Its file fills the ``march`` slot and its defines come first.
    version : int
        GLSL version for the ``#version`` line.
    defines : tuple of str
        More names to ``#define`` (``"VOLKIT_SKIP_EMPTY"``, ``"VOLKIT_LIGHTS"``).

    Returns
    -------
    source : str
    origins : dict
        Block number -> what it is (``"raymarch.glsl (template)"``, ``"slot NAME"`` or an
        included file's name); see :func:`expand` for the line numbering.
    """
    row = march if isinstance(march, GPUMarcher) else MARCHERS.get(march)
    if row is None:
        raise VolkitError(f"unknown marcher {march!r} for the GPU; choose one of {sorted(MARCHERS)}")
    body, origins = expand(glsl("raymarch.glsl"), dict(snippets, march=row.source(glsl)))
    origins = {k: (f"{v} ({Path(str(row.glsl)).name})" if v == "slot 'march'" else v) for k, v in origins.items()}
    extra = "".join(f"#define {name} 1\n" for name in (*row.defines, *defines))
    return f"#version {version} core\n{extra}#line 1\n" + body, origins


def user_snippets(slots) -> dict:
    """Validate ``slots=`` of :func:`volkit.gpu.render`: slot name -> source text."""
    if slots is None:
        return {}
    if not isinstance(slots, dict):
        raise VolkitError("slots must be a dict mapping a slot name to GLSL source, e.g. {'composite': src}")
    unknown = set(slots) - set(SLOTS)
    if unknown:
        raise VolkitError(f"unknown shader slot(s) {sorted(unknown)}; slots: {', '.join(SLOTS)}")
    return {k: _user_snippet(k, v) for k, v in slots.items()}
