"""Pictures side by side in one image, and PNG files written all-or-nothing."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np

from picksim.sim.outputs import atomic_write

GRID_COLUMNS = 3
GAP_PX = 4
GAP_RGB = (255, 255, 255)


def grid(images: list[np.ndarray], columns: int = GRID_COLUMNS) -> np.ndarray:
    """Equal-sized RGB pictures in rows of `columns` (one row for up to three), left to right,
    separated by a white gap; an unfilled last row is white."""
    if not images:
        raise ValueError("no pictures to put in a grid")
    h, w, _ = images[0].shape
    cols = min(columns, len(images))
    rows = math.ceil(len(images) / cols)
    out = np.empty((rows * h + (rows - 1) * GAP_PX, cols * w + (cols - 1) * GAP_PX, 3), np.uint8)
    out[:] = GAP_RGB
    for k, image in enumerate(images):
        r, c = divmod(k, cols)
        y, x = r * (h + GAP_PX), c * (w + GAP_PX)
        out[y : y + h, x : x + w] = image
    return out


def png_bytes(image: np.ndarray) -> bytes:
    """The RGB picture encoded as PNG (matplotlib's writer)."""
    from matplotlib import image as mpimg

    buf = io.BytesIO()
    mpimg.imsave(buf, np.ascontiguousarray(image), format="png")
    return buf.getvalue()


def write_png(path: Path, image: np.ndarray) -> None:
    """Write `image` to `path` all-or-nothing (`outputs.atomic_write`): the file is the whole
    picture or absent (OSError if the folder is not writable)."""
    atomic_write(Path(path), png_bytes(image))
