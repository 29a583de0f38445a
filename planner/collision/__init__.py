"""Collision checking: the `ValidityChecker` protocol planners see, the robot as spheres
(kinematics, packing, compiled batch kernels), analytic obstacles, and the Pinocchio + coal
reference the tests hold it to. Imports scenes and robots; nothing else of planner.
"""
