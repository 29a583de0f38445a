"""The robot's limits are ones its simulated servos can follow: the longest swings of every arm
joint and of the base, timed by TOPP-RA at the joint limits the planner is given, executed by
the MuJoCo servos in an empty world, keep every actuator below its effort limit (a saturated
servo loses its damping and leaves the checked path) and the tracking error far inside the
tube that stops a motion. Raised limits that the servos could not follow fail here."""

import numpy as np
import pytest

from picksim.planner.arm.timing import time_parametrize
from picksim.scenes.model import BasePose, FloorBounds, Scene
from picksim.sim.episode.contact_monitor import ContactMonitor
from picksim.sim.episode.executor import Executor
from picksim.sim.episode.guarded_motion import TRACKING_TUBE_RAD
from picksim.sim.episode.stem_monitor import StemMonitor
from picksim.sim.world import build_world

EFFORT_USED_MAX = 0.9
TRACKING_MAX_RAD = TRACKING_TUBE_RAD / 2


@pytest.fixture(scope="module")
def executor(robot):
    scene = Scene("empty", "test", 0, (), FloorBounds(-5.0, 5.0, -5.0, 5.0),
                  BasePose(0.0, 0.0, 0.0))  # fmt: skip
    world = build_world(scene, robot)
    data = world.new_data()
    return Executor(world, data, ContactMonitor(world), StemMonitor(world))


def _run(executor, waypoints, joints):
    robot = executor.world.robot
    lim = robot.limits
    traj = time_parametrize(waypoints, lim.velocity[joints], lim.acceleration[joints])
    model, data = executor.world.model, executor.data
    acts = executor.world.actuator_ids
    peak = np.zeros(len(acts))
    real_step = executor.step

    def step():
        real_step()
        peak[:] = np.maximum(peak, np.abs(data.actuator_force[acts]))

    executor.step = step
    try:
        result = executor.follow(traj, joints)
    finally:
        executor.step = real_step
    return traj, result, peak / model.actuator_forcerange[acts, 1]


def test_arm_swings_at_the_limits_stay_within_effort_and_tracking(executor):
    robot = executor.world.robot
    arm = np.arange(robot.arm_slice.start, robot.arm_slice.stop)
    folded = np.asarray(robot.home_arm_q, float)
    # Every arm joint at once through its largest swing the picks use (the pan round to the
    # bin and back, the shoulder and elbow unfolding from home), out and back.
    reach = folded + np.array([2.5, 1.0, -1.5, -1.9, 1.5, 2.5])
    path = np.array([folded, reach, folded])
    traj, result, used = _run(executor, path, arm)
    assert result.completed
    assert traj.duration < 4.0  # the swing is at speed, not crawling
    assert result.tracking_error_max < TRACKING_MAX_RAD, result.tracking_error_max
    assert used[arm].max() < EFFORT_USED_MAX, dict(zip(robot.joint_names, used.round(2)))


def test_base_drives_at_the_limits_stay_within_effort_and_tracking(executor):
    robot = executor.world.robot
    base = np.arange(3)
    start = executor.q()[base]
    path = np.array([start, start + [2.0, 1.0, np.pi], start + [0.0, -1.5, -np.pi / 2]])
    traj, result, used = _run(executor, path, base)
    assert result.completed
    assert result.tracking_error_max < TRACKING_MAX_RAD, result.tracking_error_max
    assert used[base].max() < EFFORT_USED_MAX, dict(zip(robot.joint_names, used.round(2)))
    assert float(np.abs(executor.q()[base] - path[-1]).max()) < 0.01
