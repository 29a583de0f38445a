"""Shared fixtures: the robot is built once per test session (it reads the UR5 from disk)."""

import atexit
import os
import shutil
import tempfile

import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
# Sphere models fitted for robot files go to a folder of this run, never the user's cache.
# Removed when the run ends: every run used to leave one in /tmp.
os.environ["PICKSIM_CACHE"] = tempfile.mkdtemp(prefix="picksim-test-cache-")
atexit.register(shutil.rmtree, os.environ["PICKSIM_CACHE"], ignore_errors=True)


@pytest.fixture(scope="session")
def robot():
    from picksim.robots.robot import load_robot

    return load_robot()


def _hypothesis_profile() -> None:
    """Property tests draw the same examples on every run (CI must not flake on a new draw;
    run `pytest --hypothesis-profile=explore` to search further)."""
    from hypothesis import settings

    settings.register_profile("repeatable", derandomize=True, deadline=None)
    settings.register_profile("explore", deadline=None)
    settings.load_profile("repeatable")


_hypothesis_profile()
