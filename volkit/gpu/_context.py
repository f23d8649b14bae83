"""The headless OpenGL context: created once per process, on first use."""

from __future__ import annotations

import os

from .._errors import VolkitError

__all__ = ["GPUError", "get_context", "available", "release_context"]

_REQUIRE = 330  # OpenGL 3.3 core: 3-D float textures, multiple render targets, texelFetch


class GPUError(VolkitError):
    """The GPU renderer cannot run: no OpenGL context, a shader that does not compile, a limit exceeded.

    The message says what is missing and how to fix it; the CPU renderer
    (``volkit.render(..., backend="cpu")``) keeps working either way.
    """


_state = {"ctx": None, "error": None}


def _backends():
    env = os.environ.get("VOLKIT_GL_BACKEND")
    if env:
        return [None if env == "default" else env]
    return ["egl", None]  # headless EGL first (Mesa llvmpipe, NVIDIA), then the platform default (X11/WGL/CGL)


def get_context():
    """The shared moderngl context; raises :class:`GPUError` saying why when none can be made."""
    if _state["ctx"] is not None:
        return _state["ctx"]
    if _state["error"] is not None:
        raise GPUError(_state["error"])
    try:
        import moderngl
    except ImportError as exc:  # pragma: no cover - moderngl is a core dependency
        _state["error"] = f"the GPU renderer needs the moderngl package ({exc}); pip install moderngl, or use backend='cpu'"
        raise GPUError(_state["error"]) from None
    failures = []
    for backend in _backends():
        try:
            kwargs = {"require": _REQUIRE}
            if backend:
                kwargs["backend"] = backend
            ctx = moderngl.create_standalone_context(**kwargs)
        except Exception as exc:  # moderngl raises plain Exception subclasses that vary by backend
            failures.append(f"{backend or 'default'}: {str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__}")
            continue
        _state["ctx"] = ctx
        return ctx
    _state["error"] = (
        "no OpenGL 3.3 context could be created (" + "; ".join(failures) + "). Headless rendering needs EGL: "
        "Mesa's libEGL with the llvmpipe driver (Debian/Ubuntu: apt install libegl1 libgl1-mesa-dri) or an NVIDIA "
        "driver; set VOLKIT_GL_BACKEND=default to try the windowing system instead. "
        "The CPU renderer still works: volkit.render(..., backend='cpu')."
    )
    raise GPUError(_state["error"])


def available() -> tuple[bool, str]:
    """``(True, "renderer, GL version")`` when the GPU renderer can run, else ``(False, reason)``. Never raises."""
    try:
        ctx = get_context()
        info = ctx.info
        return True, f"{info.get('GL_RENDERER', '?')}, OpenGL {info.get('GL_VERSION', '?')}"
    except GPUError as exc:
        return False, str(exc)
    except Exception as exc:  # never raise from a probe
        return False, f"{type(exc).__name__}: {exc}"


def release_context():
    """Release the shared context (the next use creates a new one)."""
    ctx, _state["ctx"], _state["error"] = _state["ctx"], None, None
    if ctx is not None:
        try:
            ctx.release()
        except Exception:  # pragma: no cover
            pass
