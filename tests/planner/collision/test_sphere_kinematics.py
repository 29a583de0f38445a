"""Packed chain + compiled FK against Pinocchio: every joint type, active subsets, the MBM UR5."""

import numpy as np
import pinocchio as pin
import pytest

from picksim.planner.collision.sphere_kinematics import (
    chain_from_model,
    sincos,
    sphere_positions,
    spheres_from_geometry,
    spheres_from_links,
)
from picksim.planner.collision.sphere_robot import adjacent_links, load_sphere_urdf
from tests.paths import MBM

needs_mbm = pytest.mark.skipif(not MBM.is_dir(), reason="../shared/benchmarks/mbm not present")

JOINTS = (
    pin.JointModelRX(),
    pin.JointModelPY(),
    pin.JointModelRevoluteUnaligned(np.array([0.3, -0.5, 0.8]) / np.sqrt(0.98)),
    pin.JointModelRZ(),
    pin.JointModelPrismaticUnaligned(np.array([1.0, 2.0, -0.5]) / np.sqrt(5.25)),
    pin.JointModelRY(),
    pin.JointModelPX(),
    pin.JointModelPZ(),
)


PARENT_LINK = (-1, 0, 1, 2, 3, 4, 1, 5)
"""Link k hangs from link PARENT_LINK[k]: a chain 0..5 -> 7 with link 6 branching off link 1."""


def tree_model() -> pin.Model:
    """Every supported joint type in a tree, frames laid out as the URDF parser does (joint
    frame, then body frame), random placements, limits +-1.5."""
    rng = np.random.default_rng(3)
    model = pin.Model()
    joint_of, body_of = [], []
    lim = np.array([1.5])
    for k, joint in enumerate(JOINTS):
        up = PARENT_LINK[k]
        placement = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.3, size=3))
        parent_joint = joint_of[up] if up >= 0 else 0
        jid = model.addJoint(parent_joint, joint, placement, f"j{k}", *(np.ones(1),) * 2, -lim, lim)
        joint_frame = model.addJointFrame(jid, body_of[up] if up >= 0 else 0)
        model.appendBodyToJoint(jid, pin.Inertia.Random(), pin.SE3.Identity())
        body = pin.SE3(pin.exp3(rng.normal(size=3)), rng.normal(scale=0.1, size=3))
        body_of.append(model.addBodyFrame(f"link{k}", jid, body, joint_frame))
        joint_of.append(jid)
    return model


def tree_spheres(model: pin.Model) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(4)
    return {f"link{k}": (rng.normal(size=(2, 3)), rng.uniform(0.01, 0.1, 2)) for k in range(8)}


def pinocchio_centres(model, links, q) -> np.ndarray:
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)
    out = []
    for name, (centres, _) in links.items():
        frame = data.oMf[model.getFrameId(name, pin.BODY)]
        out.extend(frame.act(c) for c in centres)
    return np.array(out)


def test_fk_matches_pinocchio_for_every_joint_type():
    model = tree_model()
    links = tree_spheres(model)
    chain, spheres = chain_from_model(model), spheres_from_links(model, links)
    qs = np.random.default_rng(5).uniform(-1.5, 1.5, (50, model.nq))
    ours = sphere_positions(chain, spheres, qs)
    for q, got in zip(qs, ours):
        np.testing.assert_allclose(got, pinocchio_centres(model, links, q), atol=1e-9, rtol=0)


def test_active_subset_holds_the_other_joints_at_fixed_q():
    model = tree_model()
    links = tree_spheres(model)
    fixed = np.random.default_rng(6).uniform(-1, 1, model.nq)
    active = ["j5", "j1", "j3"]  # any order: columns follow this list
    chain = chain_from_model(model, active, fixed)
    assert chain.dof == 3
    q = np.array([0.4, -0.2, 1.1])
    full = fixed.copy()
    full[[5, 1, 3]] = q
    got = sphere_positions(chain, spheres_from_links(model, links), q[None])[0]
    np.testing.assert_allclose(got, pinocchio_centres(model, links, full), atol=1e-9, rtol=0)
    np.testing.assert_array_equal(chain.lower, model.lowerPositionLimit[[5, 1, 3]])


def test_adjacent_links_skip_frames_without_spheres():
    model = tree_model()
    pairs = adjacent_links(model, ["link0", "link2", "link6", "link7"])
    # links 1, 3, 4, 5 are not in the set: their children attach to the nearest chosen ancestor
    assert set(pairs) == {("link0", "link2"), ("link0", "link6"), ("link2", "link7")}


def test_unsupported_joint_and_unknown_link_are_value_errors():
    model = pin.Model()
    model.addJoint(0, pin.JointModelFreeFlyer(), pin.SE3.Identity(), "float")
    with pytest.raises(ValueError, match="float"):
        chain_from_model(model)
    with pytest.raises(ValueError, match="nope"):
        spheres_from_links(tree_model(), {"nope": (np.zeros((1, 3)), np.ones(1))})
    with pytest.raises(ValueError, match="bad"):
        chain_from_model(tree_model(), ["j1", "bad"])


@needs_mbm
def test_mbm_ur5_sphere_centres_match_pinocchio():
    model, geom = load_sphere_urdf(MBM / "ur5_spherized.urdf")
    chain, spheres = chain_from_model(model), spheres_from_geometry(model, geom)
    assert len(spheres) == 40 and chain.dof == 6
    qs = np.random.default_rng(7).uniform(-np.pi, np.pi, (200, 6))
    ours = sphere_positions(chain, spheres, qs)
    data, geom_data = model.createData(), geom.createData()
    for q, got in zip(qs, ours):
        pin.updateGeometryPlacements(model, data, geom, geom_data, q)
        ref = np.array([geom_data.oMg[i].translation for i in range(geom.ngeoms)])
        np.testing.assert_allclose(got, ref, atol=1e-9, rtol=0)


def test_picksim_robot_sphere_centres_match_pinocchio(robot):
    """The nine-joint picksim model (slides, yaw, UR5, tool frame), planned as its arm only."""
    rng = np.random.default_rng(8)
    names = ("mobile_base", "base_link", "upper_arm_link", "wrist_3_link", "tool")
    links = {n: (rng.normal(scale=0.1, size=(3, 3)), np.full(3, 0.02)) for n in names}
    base_q = robot.configuration(0.4, -1.2, 2.0)
    chain = chain_from_model(robot.model, robot.joint_names[3:], base_q)
    arms = rng.uniform(robot.limits.lower[3:], robot.limits.upper[3:], (30, 6))
    ours = sphere_positions(chain, spheres_from_links(robot.model, links), arms)
    for arm, got in zip(arms, ours):
        expected = pinocchio_centres(robot.model, links, np.concatenate([base_q[:3], arm]))
        np.testing.assert_allclose(got, expected, atol=1e-9, rtol=0)


def test_sincos_is_accurate_over_joint_ranges():
    x = np.concatenate([np.linspace(-50, 50, 20001), [0.0, np.pi / 4, -np.pi / 2, 2 * np.pi]])
    got = np.array([sincos(v) for v in x])
    np.testing.assert_allclose(got[:, 0], np.sin(x), atol=4e-16, rtol=0)
    np.testing.assert_allclose(got[:, 1], np.cos(x), atol=4e-16, rtol=0)
