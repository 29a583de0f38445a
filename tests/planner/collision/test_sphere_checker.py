"""`SphereChecker` against the Pinocchio + coal reference, edges, margins and bad input."""

import numpy as np
import pytest

from picksim.planner.collision.coal_reference import CoalChecker
from picksim.planner.collision.sphere_checker import SphereChecker
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD
from picksim.planner.formats.mbm import load_scenario, load_validity
from picksim.scenes.model import Primitive
from tests.paths import MBM

needs_mbm = pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")
MBM_IGNORE = [("fts_robotside", "wrist_2_link")]  # always touching (benchmarks README)
SCENARIOS = ("table_pick", "bookshelf_small", "box")

ARM_URDF = """<robot name="arm">
  <link name="base"><collision><geometry><sphere radius="0.05"/></geometry></collision></link>
  <link name="upper">{upper}</link>
  <link name="fore">{fore}</link>
  <joint name="shoulder" type="revolute"><parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="elbow" type="revolute"><parent link="upper"/><child link="fore"/>
    <origin xyz="0.5 0 0"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/>
  </joint>
</robot>"""
SPHERE = (
    '<collision><origin xyz="{x} 0 0"/><geometry><sphere radius="0.04"/></geometry></collision>'
)
ARM_SRDF = """<robot name="arm"><disable_collisions link1="base" link2="upper" reason="Adjacent"/>
  <disable_collisions link1="upper" link2="fore" reason="Adjacent"/></robot>"""


@pytest.fixture(scope="module")
def arm_files(tmp_path_factory):
    """A planar two-link arm of spheres (links 0.5 m and 0.4 m) and its SRDF."""
    folder = tmp_path_factory.mktemp("arm")
    upper = "".join(SPHERE.format(x=x) for x in (0.1, 0.2, 0.3, 0.4))
    fore = "".join(SPHERE.format(x=x) for x in (0.05, 0.15, 0.25, 0.35))
    (folder / "arm.urdf").write_text(ARM_URDF.format(upper=upper, fore=fore))
    (folder / "arm.srdf").write_text(ARM_SRDF)
    return folder / "arm.urdf", folder / "arm.srdf"


def plate(x: float) -> Primitive:
    """A 2 mm plate across the +x axis, x metres out: both ends of the sweep below miss it."""
    return Primitive("plate", "box", (0.02, 0.001, 0.02), (x, 0.0, 0.0))


def test_edge_check_catches_a_thin_obstacle_between_free_configurations(arm_files):
    checker = SphereChecker.from_urdf(*arm_files, obstacles=[plate(0.75)])
    a, b = np.array([[-0.5, 0.0]]), np.array([[0.5, 0.0]])
    assert checker.valid(np.vstack([a, b])).all()
    assert not checker.valid(np.zeros((1, 2)))[0]
    assert not checker.edges_valid(a, b, DEFAULT_EDGE_RESOLUTION_RAD)[0]
    assert checker.edges_valid(a, b, 2.0)[0]  # only the endpoints: the plate slips through
    reference = CoalChecker.from_urdf(*arm_files, obstacles=[plate(0.75)])
    assert not reference.edges_valid(a, b, DEFAULT_EDGE_RESOLUTION_RAD)[0]
    assert [c[:2] for c in checker.contacts(np.zeros(2))] == [("fore", "plate")]
    free = SphereChecker.from_urdf(*arm_files, obstacles=[plate(2.0)])
    before = free.n_checked
    assert free.edges_valid(a, b, DEFAULT_EDGE_RESOLUTION_RAD)[0]
    assert free.n_checked - before == 201  # every sample of 200 steps, endpoints included
    checked = checker.n_checked
    checker.edges_valid(a, b, DEFAULT_EDGE_RESOLUTION_RAD)
    assert checker.n_checked - checked < 10  # coarse to fine: the midpoint hits at once


def test_bad_rows_are_invalid_and_never_raise(arm_files):
    checker = SphereChecker.from_urdf(*arm_files)
    qs = np.array([[0.1, 0.2], [np.nan, 0.0], [0.0, np.inf], [3.5, 0.0], [0.3, -0.4]])
    np.testing.assert_array_equal(checker.valid(qs), [True, False, False, False, True])
    clearance = checker.clearance(qs)
    assert np.all(clearance[[1, 2, 3]] == -np.inf) and np.all(np.isfinite(clearance[[0, 4]]))
    assert not checker.valid(np.zeros((3, 5))).any() and len(checker.valid(np.zeros((3, 5)))) == 3
    assert not checker.edges_valid(qs[:2], qs[2:4], 0.01).any()
    assert checker.valid_one(qs[0]) and not checker.valid_one(qs[1])
    assert not checker.valid_one(np.zeros(3))


def test_constructor_errors_are_one_line_value_errors(arm_files, tmp_path):
    urdf, srdf = arm_files
    cases = [
        (dict(urdf_path=tmp_path / "none.urdf"), "URDF not found"),
        (dict(urdf_path=urdf, srdf_path=tmp_path / "none.srdf"), "SRDF not found"),
        (dict(urdf_path=urdf, ignore_pairs=[("upper", "wrist")]), "wrist"),
        (dict(urdf_path=urdf, margin=-0.1), "margin"),
    ]
    for kwargs, message in cases:
        with pytest.raises(ValueError, match=message) as err:
            SphereChecker.from_urdf(**kwargs)
        assert "\n" not in str(err.value)


def test_margin_shifts_clearance_and_matches_coal_security_margin(arm_files):
    obstacles = [Primitive("post", "cylinder", (0.05, 0.3), (0.6, 0.3, 0.0))]
    qs = np.random.default_rng(2).uniform(-3, 3, (500, 2))
    plain = SphereChecker.from_urdf(*arm_files, obstacles=obstacles)
    padded = SphereChecker.from_urdf(*arm_files, obstacles=obstacles, margin=0.05)
    reference = CoalChecker.from_urdf(*arm_files, obstacles=obstacles, margin=0.05)
    np.testing.assert_allclose(padded.clearance(qs), plain.clearance(qs) - 0.05, atol=1e-12)
    np.testing.assert_array_equal(padded.valid(qs), plain.clearance(qs) >= 0.05)
    np.testing.assert_array_equal(padded.valid(qs), reference.valid(qs))
    assert 0 < (plain.valid(qs) & ~padded.valid(qs)).sum()


@pytest.fixture(scope="module")
def mbm_checker():
    return SphereChecker.from_urdf(MBM / "ur5_spherized.urdf", MBM / "ur5.srdf", MBM_IGNORE)


@needs_mbm
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_agrees_with_coal_on_5000_random_configurations(mbm_checker, scenario):
    problems = load_scenario(MBM / f"{scenario}.json").problems
    rng = np.random.default_rng(1)
    mismatches = invalid = 0
    for problem in problems[:5]:
        ours = mbm_checker.with_obstacles(problem.obstacles)
        reference = CoalChecker.from_urdf(
            MBM / "ur5_spherized.urdf", MBM / "ur5.srdf", MBM_IGNORE, problem.obstacles
        )
        qs = rng.uniform(-np.pi, np.pi, (1000, 6))
        valid = ours.valid(qs)
        mismatches += int((valid != reference.valid(qs)).sum())
        invalid += int((~valid).sum())
        free = qs[valid][:200]
        np.testing.assert_allclose(ours.clearance(free), reference.clearance(free), atol=1e-9)
    assert mismatches == 0
    assert 1000 < invalid < 4000  # both outcomes were exercised


@needs_mbm
@pytest.mark.parametrize("scenario", SCENARIOS)
def test_reproduces_the_published_start_and_goal_validity(mbm_checker, scenario):
    expected = load_validity(MBM / "validity.json")[scenario]
    valid = []
    for problem in load_scenario(MBM / f"{scenario}.json").problems:
        checker = mbm_checker.with_obstacles(problem.obstacles)
        if checker.valid(np.stack([problem.start, problem.goal])).all():
            valid.append(problem.index)
    assert tuple(valid) == expected


def test_obstacles_out_of_reach_are_dropped_and_those_in_reach_kept(arm_files):
    """The arm reaches 0.89 m (0.5 + 0.35 + a 0.04 sphere): a pebble 0.885 m out still counts."""
    pebble = Primitive("pebble", "sphere", (0.01,), (0.895, 0.0, 0.0))
    far = Primitive("far", "box", (0.1, 0.1, 0.1), (1.2, 0.0, 0.0))
    checker = SphereChecker.from_urdf(*arm_files, obstacles=[pebble, far])
    assert checker.reachable.names == ("pebble",)
    assert not checker.valid(np.zeros((1, 2)))[0] and checker.valid(np.array([[0.2, 0.0]]))[0]
    assert ("fore", "pebble") in [c[:2] for c in checker.contacts(np.zeros(2))]


def test_an_obstacle_on_the_fixed_base_invalidates_every_configuration(arm_files):
    on_base = [Primitive("crate", "box", (0.1, 0.1, 0.1), (0.0, 0.0, 0.12))]
    checker = SphereChecker.from_urdf(*arm_files, obstacles=on_base)
    qs = np.random.default_rng(3).uniform(-3, 3, (50, 2))
    assert not checker.valid(qs).any()
    np.testing.assert_allclose(checker.clearance(qs), -0.03, atol=1e-12)  # 0.05 - (0.12 - 0.1)
    reference = CoalChecker.from_urdf(*arm_files, obstacles=on_base)
    assert not reference.valid(qs).any()


LINKS = ("mobile_base", "base_link", "shoulder_link", "upper_arm_link", "forearm_link")
LINKS += ("wrist_1_link", "wrist_2_link", "wrist_3_link", "tool")
TOY_SPHERES = {
    name: (np.array([[0, 0, 0], [0.03, 0.02, 0.05]]), np.array([0.03, 0.02])) for name in LINKS
}
"""Two small spheres per picksim link: a stand-in that exercises the plumbing."""
AROUND = [
    Primitive("crate", "box", (0.2, 0.2, 0.2), (0.8, 0.2, 0.6)),
    Primitive("trunk", "cylinder", (0.05, 0.5), (-0.5, 0.6, 0.5)),
    Primitive("fruit", "sphere", (0.1,), (0.3, -0.5, 0.9)),
]


def test_picksim_robot_agrees_with_coal_whole_body_and_arm_only(robot):
    rng = np.random.default_rng(4)
    qs = rng.uniform(robot.limits.lower, robot.limits.upper, (1500, robot.nq))
    qs[:, :2] = rng.uniform(-1.0, 1.0, (1500, 2))
    ours = SphereChecker.from_robot(robot, TOY_SPHERES, AROUND)
    reference = CoalChecker.from_robot(robot, TOY_SPHERES, AROUND)
    valid = ours.valid(qs)
    np.testing.assert_array_equal(valid, reference.valid(qs))
    assert 0.2 < valid.mean() < 0.95
    base_q = robot.configuration(0.3, -0.2, 0.5)
    arm = np.arange(robot.nq)[robot.arm_slice]
    ours = SphereChecker.from_robot(robot, TOY_SPHERES, AROUND, active_joints=arm, base_q=base_q)
    by_name = SphereChecker.from_robot(
        robot, TOY_SPHERES, AROUND, active_joints=robot.joint_names[3:], base_q=base_q
    )
    reference = CoalChecker.from_robot(robot, TOY_SPHERES, AROUND, active_joints=arm, base_q=base_q)
    assert ours.dof == 6 and ours.groups.env_from > 0  # the base is checked once, up front
    valid = ours.valid(qs[:, 3:])
    np.testing.assert_array_equal(valid, reference.valid(qs[:, 3:]))
    np.testing.assert_array_equal(valid, by_name.valid(qs[:, 3:]))
    free = qs[valid, 3:][:200]
    np.testing.assert_allclose(ours.clearance(free), reference.clearance(free), atol=1e-9)


def test_memoised_robot_parts_pack_what_a_fresh_build_packs(robot):
    """Checkers of one sphere set at other base poses reuse its grouping (memoised by
    content): the packed arrays equal a build from an empty memo, and the verdicts agree
    with coal at a pose the memo never saw."""
    from picksim.planner.collision import sphere_batch, sphere_robot

    arm = np.arange(robot.nq)[robot.arm_slice]
    rng = np.random.default_rng(8)
    qs = rng.uniform(robot.limits.lower, robot.limits.upper, (600, robot.nq))[:, 3:]
    for x, y, yaw in ((0.3, -0.2, 0.5), (-0.1, 0.4, -1.2)):
        base_q = robot.configuration(x, y, yaw)
        warm = SphereChecker.from_robot(robot, TOY_SPHERES, AROUND, arm, base_q)
        sphere_batch._PARTS.clear()
        sphere_robot._LINK_SPHERES.clear()
        cold = SphereChecker.from_robot(robot, TOY_SPHERES, AROUND, arm, base_q)
        np.testing.assert_array_equal(warm._floats, cold._floats)
        np.testing.assert_array_equal(warm._ints, cold._ints)
    reference = CoalChecker.from_robot(robot, TOY_SPHERES, AROUND, active_joints=arm, base_q=base_q)
    np.testing.assert_array_equal(warm.valid(qs), reference.valid(qs))


def test_environment_packing_is_each_primitives_own():
    """Packing a list of primitives (rows cached by identity) gives each primitive's own
    arrays, hashable or not, in order, a primitive asked for twice included."""
    from picksim.planner.collision.environment import _packed, environment_from_primitives

    prims = [*AROUND, Primitive("l", "box", [0.1, 0.2, 0.3], [1.0, 2.0, 3.0]), AROUND[0]]
    env = environment_from_primitives(prims)
    for i, p in enumerate(prims):
        kind, pos, rot, size = _packed.__wrapped__(p)
        assert env.kinds[i] == kind and env.names[i] == p.name
        np.testing.assert_array_equal(env.positions[i], pos)
        np.testing.assert_array_equal(env.rotations[i], rot)
        np.testing.assert_array_equal(env.sizes[i], size)


def test_picksim_sphere_model_errors(robot):
    with pytest.raises(ValueError, match="hand"):
        SphereChecker.from_robot(robot, {"hand": (np.zeros((1, 3)), np.ones(1))})
    with pytest.raises(ValueError, match="index 12"):
        SphereChecker.from_robot(robot, TOY_SPHERES, active_joints=[3, 12])


def test_fitted_picksim_spheres_home_pose_is_free_and_agrees_with_coal(robot):
    """The robot starts and drives at home: that pose must be free, with the pick planner's
    1 cm margin (its nearest pair is the upper arm over the base, about 18 mm apart)."""
    sphere_model = pytest.importorskip("picksim.robots.sphere_model").load_sphere_model()
    home = robot.configuration(0.0, 0.0, 0.0)
    whole = SphereChecker.from_robot(robot, sphere_model, margin=0.01)
    assert whole.valid(home[None])[0], whole.contacts(home)
    arm = robot.joint_names[3:]
    ours = SphereChecker.from_robot(robot, sphere_model, AROUND, active_joints=arm, base_q=home)
    reference = CoalChecker.from_robot(robot, sphere_model, AROUND, active_joints=arm, base_q=home)
    qs = np.random.default_rng(5).uniform(robot.limits.lower[3:], robot.limits.upper[3:], (2000, 6))
    np.testing.assert_array_equal(ours.valid(qs), reference.valid(qs))
