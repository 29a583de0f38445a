"""The OpenGL context for offscreen rendering: EGL unless the user chose another backend.

MuJoCo picks its GL backend from `MUJOCO_GL` when `mujoco` is first imported, which in picksim
happens long before anything renders (glfw by default, which needs a display). So the context
is made here directly: `MUJOCO_GL` is set to `egl` when unset, and `egl` / `osmesa` contexts
are created from their own modules; any other value goes through MuJoCo's own choice.
"""

from __future__ import annotations

import os
from typing import Any


class RenderUnavailable(RuntimeError):
    """No OpenGL context could be made (no EGL/OSMesa library, no device): one-line reason."""


def backend() -> str:
    """The GL backend to use: `MUJOCO_GL`, set to `egl` first when unset."""
    return os.environ.setdefault("MUJOCO_GL", "egl").strip().lower()


def make_context(width: int, height: int) -> Any:
    """A current GL context for buffers up to width x height; RenderUnavailable if none."""
    name = backend()
    try:
        if name == "egl":
            from mujoco.egl import GLContext
        elif name == "osmesa":
            from mujoco.osmesa import GLContext
        else:
            from mujoco import GLContext  # MuJoCo's own pick (glfw, glx, ...)
        context = GLContext.__new__(GLContext)
        # MuJoCo's OSMesa context reads `_context` in __del__ even when __init__ failed before
        # setting it, which would print a traceback at garbage collection.
        context._context = None
        context.__init__(width, height)
        context.make_current()
    except Exception as exc:  # ImportError, RuntimeError, OpenGL errors: all mean "no GL here"
        text = str(exc).strip().splitlines()
        why = text[0] if text else type(exc).__name__
        raise RenderUnavailable(f"no OpenGL context (MUJOCO_GL={name}): {why}") from exc
    return context
