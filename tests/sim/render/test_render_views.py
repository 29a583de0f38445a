"""Viewpoints: the whole-scene views see every corner of the scene's content box, stand no
further back than needed, and follow the scene (no fixed coordinates)."""

import math
from functools import cache

import numpy as np
import pytest

from picksim.scenes import generators
from picksim.sim.render.views import (
    MARGIN,
    VIEWS,
    camera_axes,
    content_box,
    viewpoint,
)

FOVY, ASPECT = 45.0, 4 / 3


@cache
def _scene(name):
    return generators.generate(name, 0)


def _corners(scene):
    lo, hi = content_box(scene)
    return np.array([[a[0], b[1], c[2]] for a in (lo, hi) for b in (lo, hi) for c in (lo, hi)])


def _projected(view, points):
    """Each point's |x| / (depth tan(fovx/2)) and |y| / (depth tan(fovy/2)), and its depth."""
    forward, right, up = camera_axes(view.azimuth_deg, view.elevation_deg)
    eye = np.asarray(view.lookat) - view.distance * forward
    rel = points - eye
    depth = rel @ forward
    t = math.tan(math.radians(FOVY) / 2)
    return np.abs(rel @ right) / (depth * t * ASPECT), np.abs(rel @ up) / (depth * t), depth


@pytest.mark.parametrize("name", sorted(generators.GENERATORS))
@pytest.mark.parametrize("view", ["overview", "side", "top"])
def test_whole_scene_views_frame_the_content_box(name, view):
    scene = _scene(name)
    vp = viewpoint(view, scene, fovy_deg=FOVY, aspect=ASPECT)
    x, y, depth = _projected(vp, _corners(scene))
    assert (depth > 0).all()
    assert x.max() <= 1 and y.max() <= 1  # everything inside the picture
    assert max(x.max(), y.max()) > 0.8 / MARGIN  # and not absurdly small


def test_views_follow_the_scene_and_the_robot():
    scene = _scene("orchard")
    top = viewpoint("top", scene)
    assert top.elevation_deg == -90 and top.azimuth_deg == 90  # +y up in the picture
    lo, hi = content_box(scene)
    assert np.allclose(top.lookat[:2], ((lo + hi) / 2)[:2])
    b = scene.base_start
    turned = viewpoint("overview", scene, base=(b.x, b.y, b.yaw + math.pi / 2))
    assert turned.azimuth_deg == pytest.approx(viewpoint("overview", scene).azimuth_deg + 90)
    close = viewpoint("robot", scene, base=(1.0, 2.0, 0.0))
    assert close.lookat[:2] == (1.0, 2.0)
    assert viewpoint("robot", scene, focus=(3.0, 4.0, 1.0)).lookat == (3.0, 4.0, 1.0)
    assert set(VIEWS) == {"overview", "side", "top", "robot"}


def test_unknown_view_is_a_value_error():
    with pytest.raises(ValueError, match="unknown view 'front'"):
        viewpoint("front", _scene("shelf"))
