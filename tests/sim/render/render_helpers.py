"""What the render tests share: skip without GL, and what counts as a fruit-coloured pixel."""

from __future__ import annotations

import numpy as np
import pytest

from picksim.scenes.mujoco_bodies import FRUIT_RGBA

FRUIT_CHROMA_TOLERANCE = 0.08
"""How far (in r, g, b / (r + g + b)) a pixel's colour may be from the ripe fruit's rgba."""
MIN_LIT_VALUE = 60
"""A fruit pixel's brightest channel is at least this (0..255): lit, not a dark speck."""


def require_gl() -> None:
    """Skip the calling test, with the reason, when no offscreen GL context can be made."""
    from picksim.sim.render.gl import RenderUnavailable, make_context

    try:
        make_context(16, 16).free()
    except RenderUnavailable as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")


def _chroma(rgb: np.ndarray) -> np.ndarray:
    rgb = np.asarray(rgb, dtype=float)
    return rgb / np.maximum(rgb.sum(axis=-1, keepdims=True), 1e-9)


def fruit_pixels(image: np.ndarray) -> np.ndarray:
    """Mask of the pixels whose colour is the ripe fruit's (FRUIT_RGBA), shading aside: the
    chromaticity is kept under a white light, the brightness is not."""
    rgb = np.asarray(image)[..., :3]
    if rgb.dtype != np.uint8:  # matplotlib reads PNG as floats in [0, 1]
        rgb = np.round(rgb * 255)
    near = np.linalg.norm(_chroma(rgb) - _chroma(FRUIT_RGBA[:3]), axis=-1)
    return (near < FRUIT_CHROMA_TOLERANCE) & (rgb.max(axis=-1) >= MIN_LIT_VALUE)
