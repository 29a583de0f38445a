"""Grids of pictures, and PNG files that are whole or absent."""

import os

import numpy as np
import pytest
from matplotlib import image as mpimg

from picksim.sim.render.png import GAP_PX, grid, write_png


def _images(n, h=10, w=20):
    return [np.full((h, w, 3), 10 * (k + 1), np.uint8) for k in range(n)]


def test_grid_puts_three_to_a_row_with_white_gaps():
    one_row = grid(_images(3))
    assert one_row.shape == (10, 3 * 20 + 2 * GAP_PX, 3)
    assert (one_row[:, 20 : 20 + GAP_PX] == 255).all()
    assert (one_row[:, 20 + GAP_PX] == 20).all()  # the second picture starts after the gap
    two_rows = grid(_images(4))
    assert two_rows.shape == (2 * 10 + GAP_PX, 3 * 20 + 2 * GAP_PX, 3)
    assert (two_rows[10 + GAP_PX :, 20:] == 255).all()  # the unfilled cells are white
    assert grid(_images(1)).shape == (10, 20, 3)
    with pytest.raises(ValueError):
        grid([])


def test_write_png_round_trips_and_leaves_nothing_on_failure(tmp_path):
    image = np.random.default_rng(0).integers(0, 256, (12, 16, 3), dtype=np.uint8)
    path = tmp_path / "a.png"
    write_png(path, image)
    back = np.round(mpimg.imread(path)[..., :3] * 255).astype(np.uint8)
    assert np.array_equal(back, image)
    umask = os.umask(0o022)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask  # as an ordinary new file
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]
    with pytest.raises(OSError):
        write_png(tmp_path / "missing" / "b.png", image)
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]
