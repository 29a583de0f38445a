"""`picksim hold` / `picksim run` end to end: files written, recording readable; bad input is exit
2 with one line and no output files."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from picksim.scenes import generators
from picksim.scenes.io import dumps_scene
from picksim.sim.cli.main import main
from picksim.sim.recording.recording_reader import Recording


def test_run_writes_recording_and_metrics(tmp_path, capsys):
    out = tmp_path / "run"
    assert (
        main(["hold", "--scene", "shelf", "--seed", "1", "--out", str(out), "--duration", "0.5"])
        == 0
    )
    metrics = json.loads((out / "metrics.json").read_text())
    assert metrics["scene"] == "shelf-1" and metrics["seed"] == 1
    assert metrics["sim_time_s"] == pytest.approx(0.5)
    assert metrics["robot_contact_steps"] == 0 and metrics["mujoco_warnings"] == 0
    assert metrics["versions"]["mujoco"].startswith("4.0")
    rec = Recording(out / "episode.rrd")
    times = rec.times("robot/wrist_3_link")
    assert times.min() == pytest.approx(0.0) and times.max() >= 0.45
    assert rec.values("robot/wrist_3_link", "Transform3D:translation")
    assert rec.static("robot/upper_arm_link/upper_arm_link_0", "Mesh3D:vertex_positions")
    scene = generators.generate("shelf", 1)
    for p in scene.primitives[:3]:
        assert rec.paths(f"world/{p.name}"), p.name
    assert any("holding" in t for t in rec.texts())
    assert len(rec.times("plots/joints/elbow_joint")) == len(times)
    assert not list(out.glob(".staging-*"))


def test_run_from_scene_file_matches_generator(tmp_path):
    scene_file = tmp_path / "scene.json"
    assert main(["scene", "trellis", "--seed", "2", "--out", str(scene_file)]) == 0
    out = tmp_path / "run"
    assert (
        main(
            [
                "hold",
                "--scene",
                str(scene_file),
                "--out",
                str(out),
                "--duration",
                "0.1",
                "--no-record",
            ]
        )
        == 0
    )
    assert json.loads((out / "metrics.json").read_text())["scene"] == "trellis-2"
    assert not (out / "episode.rrd").exists()


def _valid_scene_dict() -> dict:
    return json.loads(dumps_scene(generators.generate("orchard", 0)))


def _malformed(tmp_path: Path) -> list[tuple[str, str]]:
    """(file content, text the error must contain)."""
    cases: list[tuple[str, str]] = [("{ not json", "JSON"), ("[1, 2]", "object")]
    edits = [
        (lambda d: d["primitives"][0].__setitem__("size", [-0.1, 0.1, 0.1]), "size"),
        (lambda d: d["primitives"][0].__setitem__("shape", "torus"), "shape"),
        (lambda d: d["primitives"][0].__setitem__("kind", "spaceship"), "kind"),
        (lambda d: d["fruit"][0].__setitem__("radius", "big"), "radius"),
        (lambda d: d["fruit"][0].__setitem__("detach_force_n", -3), "detach_force"),
        (lambda d: d.pop("floor"), "floor"),
        (lambda d: d["base_start"].__setitem__("x", 1e6), "base_start"),
        (lambda d: d["fruit"][0].__setitem__("pos", list(d["primitives"][0]["pos"])), "fruit"),
        (lambda d: d["primitives"][1].__setitem__("name", d["primitives"][0]["name"]), "name"),
        (lambda d: d["fruit"][0].__setitem__("pos", [0.0, 1.0]), "pos"),
    ]
    for edit, needle in edits:
        d = _valid_scene_dict()
        edit(d)
        cases.append((json.dumps(d), needle))
    nan = json.dumps(_valid_scene_dict()).replace('"seed": 0', '"seed": 0, "extra": NaN', 1)
    cases.append((nan, "extra"))
    return cases


def test_malformed_scene_files_exit_2_with_one_line_and_no_outputs(tmp_path, capsys):
    cases = _malformed(tmp_path)
    assert len(cases) >= 10
    for k, (text, needle) in enumerate(cases):
        scene_file = tmp_path / f"bad_{k}.json"
        scene_file.write_text(text)
        out = tmp_path / f"out_{k}"
        code = main(["run", "--scene", str(scene_file), "--out", str(out)])
        err = capsys.readouterr().err
        assert code == 2, (k, err)
        lines = err.strip().splitlines()
        assert len(lines) == 1, (k, err)
        assert needle.lower() in lines[0].lower(), (k, lines[0])
        assert "Traceback" not in err
        assert not out.exists(), k


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["run", "--seed", "abc"], "invalid int"),
        (["hold", "--duration", "-1"], "--duration"),
        (["hold", "--duration", "nan"], "--duration"),
        (["run", "--fruits", "0"], "--fruits"),
        (["run", "--planner", "magic"], "unknown planner"),
        (["run", "--sway", "-0.1"], "--sway"),
        (["run", "--order", "random"], "invalid choice"),
        (
            ["eval", "--scene", "orchard", "--seeds", "0:1", "--order", "x", "--out", "o"],
            "invalid choice",
        ),
        (["run", "--scene", "volcano"], "unknown scene"),
        (["run", "--scene", "missing.json"], "not found"),
        (["run", "--bogus"], "unrecognized"),
        (["scene", "volcano", "--out", "x.json"], "unknown generator"),
    ],
)
def test_bad_flags_exit_2_one_line(tmp_path, capsys, argv, needle, monkeypatch):
    monkeypatch.chdir(tmp_path)
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse usage errors
        code = exc.code
    err = capsys.readouterr().err
    assert code == 2
    assert len(err.strip().splitlines()) == 1 and needle in err
    assert not (tmp_path / "out").exists()


def test_start_in_collision_exit_2(tmp_path, capsys):
    d = _valid_scene_dict()
    trunk = next(p for p in d["primitives"] if p["kind"] == "trunk")
    d["base_start"]["x"], d["base_start"]["y"] = trunk["pos"][0], trunk["pos"][1]
    scene_file = tmp_path / "collide.json"
    scene_file.write_text(json.dumps(d))
    code = main(["run", "--scene", str(scene_file), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and "collision" in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()


def test_console_script_prints_no_traceback(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": 3}')
    exe = Path(sys.executable).with_name("picksim")
    proc = subprocess.run(
        [str(exe), "run", "--scene", str(bad), "--out", str(tmp_path / "o")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_scenes_lists_every_generator(capsys):
    assert main(["scenes"]) == 0
    out = capsys.readouterr().out
    for name in generators.GENERATORS:
        assert name in out
    assert np.all([line.strip() for line in out.splitlines()])
