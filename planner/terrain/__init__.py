"""Paths over terrain: voxel-grid search refined by DE with ray checks against the terrain.
Imports picksim.planner.grid.occupancy, planner.arm (paths) and planner.smoothing (DE).
"""
