"""`picksim render`: a lit PNG with fruit in it, the same picture as the library's, MUJOCO_GL
set to egl when unset; bad input is exit 2 with one line and no file, no GL is exit 1."""

import os
import subprocess
import sys

import numpy as np
import pytest
from matplotlib import image as mpimg

from picksim.scenes import generators
from picksim.sim.cli.main import main
from picksim.sim.render import renderer as renderer_module
from picksim.sim.render.gl import RenderUnavailable
from picksim.sim.render.pictures import scene_picture
from picksim.sim.render.png import GAP_PX
from picksim.sim.world import build_world
from tests.paths import ROOT
from tests.sim.render.render_helpers import fruit_pixels, require_gl

SIZE = ["--width", "320", "--height", "240"]


def test_render_writes_a_lit_png_with_fruit(tmp_path, capsys, robot):
    require_gl()
    out = tmp_path / "scene.png"
    assert main(["render", "--scene", "orchard", "--seed", "0", "--out", str(out), *SIZE]) == 0
    assert out.read_bytes()[:4] == b"\x89PNG"
    assert "orchard-0: 3 views (overview, side, top)" in capsys.readouterr().out
    image = np.round(mpimg.imread(out)[..., :3] * 255).astype(np.uint8)
    assert image.shape == (240, 3 * 320 + 2 * GAP_PX, 3)  # three views in a row
    assert image.mean() > 100  # the unlit model gave 7-75 per view (test_renderer)
    assert fruit_pixels(image).sum() >= 30  # 57 measured: the overview, side and top
    world = build_world(generators.generate("orchard", 0), robot)
    expected = scene_picture(world, 320, 240)
    assert np.abs(image.astype(int) - expected).mean() < 1.0  # what the library renders
    assert [p.name for p in tmp_path.iterdir()] == ["scene.png"]


def test_views_in_the_order_asked(tmp_path):
    require_gl()
    out = tmp_path / "s.png"
    argv = ["render", "--scene", "shelf", "--out", str(out), "--width", "64", "--height", "48"]
    assert main([*argv, "--view", "top", "--view", "robot", "--view", "side", "--view", "top"]) == 0
    image = mpimg.imread(out)
    assert image.shape[:2] == (2 * 48 + GAP_PX, 3 * 64 + 2 * GAP_PX)  # four views: two rows
    first, last = image[:48, :64, :3], image[48 + GAP_PX :, :64, :3]
    assert np.array_equal(first, last)  # "top" twice, the same picture


def test_mujoco_gl_unset_renders_with_egl(tmp_path):
    """MuJoCo chooses glfw (a display) when imported without MUJOCO_GL; picksim makes its own
    EGL context, so the command works headless all the same."""
    require_gl()
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.pop("DISPLAY", None)
    out = tmp_path / "s.png"
    code = (
        "import sys; from picksim.sim.cli.main import main; "
        f"sys.exit(main(['render', '--scene', 'shelf', '--out', {str(out)!r}, "
        "'--width', '64', '--height', '48', '--view', 'top']))"
    )
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    assert "MUJOCO_GL=egl" in proc.stdout and out.read_bytes()[:4] == b"\x89PNG"


def _exit_code(argv: list[str]) -> int:
    try:
        return main(argv)
    except SystemExit as exc:  # argparse's own errors (a bad --view choice)
        return int(exc.code)


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--scene", "nowhere"], "unknown scene 'nowhere'"),
        (["--scene", "missing.json"], "scene file not found"),
        (["--seed", "-1"], "--seed must be >= 0"),
        (["--width", "8"], "--width must be in [16, 4096]"),
        (["--height", "5000"], "--height must be in [16, 4096]"),
        (["--view", "front"], "invalid choice: 'front'"),
        (["--out", "{tmp}/no/such/folder/s.png"], "does not exist"),
        (["--out", "{tmp}/afile/s.png"], "does not exist"),
        (["--out", "{tmp}/s.jpg"], "must be a .png file"),
        (["--out", "{tmp}/adir.png"], "is a folder"),
    ],
)
def test_bad_input_exit_2_one_line_no_file(tmp_path, capsys, argv, needle):
    (tmp_path / "afile").write_text("x")
    (tmp_path / "adir.png").mkdir()
    before = sorted(p.name for p in tmp_path.iterdir())
    given = dict(zip(argv[::2], (a.replace("{tmp}", str(tmp_path)) for a in argv[1::2])))
    options = {"--scene": "shelf", "--out": str(tmp_path / "s.png"), "--width": "64",
               "--height": "48", **given}  # fmt: skip
    assert _exit_code(["render", *(x for kv in options.items() for x in kv)]) == 2
    err = capsys.readouterr().err
    assert needle in err and len(err.strip().splitlines()) == 1, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_no_gl_is_exit_1_one_line_no_file(tmp_path, capsys, monkeypatch):
    def unavailable(width, height):
        raise RenderUnavailable("no OpenGL context (MUJOCO_GL=egl): test")

    monkeypatch.setattr(renderer_module, "make_context", unavailable)
    out = tmp_path / "s.png"
    assert main(["render", "--scene", "shelf", "--out", str(out), *SIZE]) == 1
    err = capsys.readouterr().err
    assert err == "picksim: cannot render: no OpenGL context (MUJOCO_GL=egl): test\n"
    assert not list(tmp_path.iterdir())


def test_a_write_that_fails_is_exit_2_one_line_no_file(tmp_path, capsys, monkeypatch):
    require_gl()
    from picksim.sim import outputs

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(outputs.tempfile, "mkstemp", refuse)
    out = tmp_path / "s.png"
    argv = ["render", "--scene", "shelf", "--out", str(out), "--width", "64", "--height", "48"]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err == f"picksim: error: cannot write {out}: Permission denied\n"
    assert not list(tmp_path.iterdir())
