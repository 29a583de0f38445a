"""Robot files: what a user's arm description must say, and the one-line errors when it does not;
a file with the UR10's inputs is the built-in UR10 (same model, same spheres)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from picksim.robots.arm_description import (
    UR_SPHERE_COUNTS,
    RobotFileError,
    builtin_arm,
    load_arm_file,
    resolve_arm,
)
from picksim.robots.fit_spheres import input_digest
from picksim.robots.robot import load_robot
from tests.robots.robot_files import ur10_file


def test_a_file_with_the_ur10_inputs_is_the_ur10(tmp_path: Path) -> None:
    arm = load_arm_file(ur10_file(tmp_path))
    assert arm.urdf == builtin_arm("ur10").urdf.resolve() or arm.urdf.samefile(
        builtin_arm("ur10").urdf
    )
    assert input_digest(arm) == input_digest(builtin_arm("ur10"))
    mine, theirs = load_robot(str(ur10_file(tmp_path))), load_robot("ur10")
    assert mine.name == "my-ur10" and theirs.name == "ur10"
    assert mine.joint_names == theirs.joint_names and mine.disabled_pairs == theirs.disabled_pairs
    for field in ("lower", "upper", "velocity", "acceleration", "effort"):
        assert np.array_equal(getattr(mine.limits, field), getattr(theirs.limits, field))
    q = theirs.configuration(0.3, -0.2, 0.4, theirs.reach_arm_q)
    assert np.allclose(mine.tcp_pose(q).homogeneous, theirs.tcp_pose(q).homogeneous, atol=0)
    assert mine.spheres.input_digest == theirs.spheres.input_digest


def test_mount_pose_moves_the_arm(tmp_path: Path) -> None:
    moved = load_robot(str(ur10_file(tmp_path, mount={"xyz": [0.10, 0.05, 0.65]})))
    q = moved.configuration(0.0, 0.0, 0.0)
    shift = moved.tcp_pose(q).translation - load_robot("ur10").tcp_pose(q).translation
    assert np.allclose(shift, [-0.05, 0.05, 0.05])


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"urdf": None}, "missing field 'urdf'"),
        ({"urdf": "nowhere.urdf"}, "urdf 'nowhere.urdf' not found"),
        ({"home_q": [0.0] * 5}, "'home_q' must be 6 finite numbers"),
        ({"reach_q": [0.0, 0.0, "x", 0.0, 0.0, 0.0]}, "'reach_q' must be 6 finite numbers"),
        ({"home_q": None}, "missing field 'home_q'"),
        ({"wheels": 4}, "unknown field(s) wheels"),
        ({"limits": {"speed": [1] * 6}}, "'limits' keys must be among"),
        ({"limits": {"velocity": [1, 1, 1, 0, 1, 1]}}, "limits.velocity must be > 0"),
        ({"limits": {"lower": [0] * 6, "upper": [1, 1, 1, 1, 1, 0]}}, "lower must be below"),
        ({"mount": {"xyz": [0, 0]}}, "'xyz' must be 3 finite numbers"),
        ({"sphere_counts": {"base_link": 0}}, "'sphere_counts' must map links to 1..32"),
        ({"name": "a b"}, "bad name 'a b'"),
    ],
)
def test_bad_robot_files_name_the_problem(tmp_path: Path, changes: dict, message: str) -> None:
    with pytest.raises(RobotFileError, match=message.replace("(", r"\(").replace(")", r"\)")):
        load_arm_file(ur10_file(tmp_path, **changes))


def test_not_json_and_unknown_names_are_one_line_errors(tmp_path: Path) -> None:
    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    with pytest.raises(RobotFileError, match="not readable JSON"):
        resolve_arm(bad)
    with pytest.raises(RobotFileError, match="unknown robot 'ur7'"):
        resolve_arm("ur7")
    with pytest.raises(RobotFileError, match="not found"):
        resolve_arm(tmp_path / "missing.json")


def test_a_urdf_that_is_not_a_6_dof_arm_is_refused(tmp_path: Path) -> None:
    urdf = tmp_path / "one.urdf"
    urdf.write_text(
        '<robot name="one"><link name="a"/><link name="tool0"/>'
        '<joint name="j" type="revolute"><parent link="a"/><child link="tool0"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
        "</robot>"
    )
    with pytest.raises(ValueError, match="must have 6 one-DoF joints"):
        load_robot(str(ur10_file(tmp_path, urdf=str(urdf), srdf=None)))


def test_a_new_arm_is_fitted_once_then_read_from_the_cache(tmp_path, monkeypatch) -> None:
    from picksim.robots import fit_spheres, sphere_model

    monkeypatch.setenv("PICKSIM_CACHE", str(tmp_path / "cache"))
    counts = dict(UR_SPHERE_COUNTS, wrist_3_link=2)  # new inputs: no shipped file has them
    arm = load_arm_file(ur10_file(tmp_path, sphere_counts=counts))
    fits = []

    def fake_fit(a):  # the real fit takes about a minute; its output is tested elsewhere
        fits.append(a.name)
        doc = json.loads(sphere_model._shipped()[input_digest(builtin_arm("ur10"))])
        return {**doc, "input_digest": input_digest(a)}

    monkeypatch.setattr(fit_spheres, "fit_model", fake_fit)
    first = sphere_model.load_sphere_model(arm)
    second = sphere_model.load_sphere_model(arm)
    assert fits == ["my-ur10"]
    assert first.input_digest == second.input_digest == input_digest(arm)
    assert first.input_digest != input_digest(builtin_arm("ur10"))
    cached = list((tmp_path / "cache" / "spheres").glob("*.json"))
    assert [p.stem for p in cached] == [input_digest(arm)]
