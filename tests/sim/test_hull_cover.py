"""The planning spheres, with the margins the pick planner adds, contain what MuJoCo collides:
each robot link mesh's CONVEX HULL (MuJoCo collides meshes as their hulls).

The sphere fit contains the meshes; the hulls of the long links bulge up to 30 mm past the
spheres between the motors, where the mesh is concave. OBSTACLE_MARGIN_M covers most links;
the UR upper arm and forearm get more (robot_body.hull_pads, from Robot.hull_excess), on every
built-in robot.
"""

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from scipy.spatial import ConvexHull

from picksim.planner.pick.pick_planner import OBSTACLE_MARGIN_M
from picksim.planner.pick.robot_body import hull_pads
from picksim.robots.robot import load_robot
from picksim.scenes.generators import generate
from picksim.sim.world import build_world


def _hull_points(model, data, geom, rng) -> np.ndarray:
    mesh = model.geom_dataid[geom]
    a, n = model.mesh_vertadr[mesh], model.mesh_vertnum[mesh]
    world = model.mesh_vert[a : a + n] @ data.geom_xmat[geom].reshape(3, 3).T
    world = world + data.geom_xpos[geom]
    hull = ConvexHull(world)
    faces = [rng.dirichlet(np.ones(3), 40) @ world[s] for s in hull.simplices]
    return np.vstack([world[hull.vertices], *faces])


@pytest.fixture(scope="module", params=("ur3", "ur5", "ur10"))
def posed(request):
    robot = load_robot(request.param)
    world = build_world(generate("orchard", 0, rows=1, trees_per_row=1), robot)
    data = world.new_data()
    mujoco.mj_forward(world.model, data)
    pdata = robot.model.createData()
    pin.framesForwardKinematics(robot.model, pdata, data.qpos[world.qpos_adr].copy())
    return robot, world, data, pdata


def test_the_grown_spheres_contain_every_link_hull(posed):
    robot, world, data, pdata = posed
    model, spheres = world.model, robot.spheres
    rng = np.random.default_rng(0)
    checked = 0
    for g in range(model.ngeom):
        link = model.geom(g).name.rsplit("_", 1)[0]
        if model.geom_type[g] != mujoco.mjtGeom.mjGEOM_MESH or link not in spheres.centers:
            continue
        pose = pdata.oMf[robot.model.getFrameId(link)]
        centers = np.array([pose.act(np.asarray(c, dtype=float)) for c in spheres.centers[link]])
        pad = OBSTACLE_MARGIN_M + hull_pads(robot, OBSTACLE_MARGIN_M).get(link, 0.0)
        radii = np.asarray(spheres.radii[link]) + pad
        pts = _hull_points(model, data, g, rng)
        outside = (np.linalg.norm(pts[:, None] - centers[None], axis=2) - radii).min(axis=1)
        assert outside.max() <= 0.0, (link, float(outside.max()))
        checked += 1
    assert checked >= 6  # every UR5 link with a mesh
