"""Arm motion planning in joint space: the query and its outcome (`problem`), paths (`path`),
the lattice A* (classic and improved), RRT-Connect, their hybrid, OMPL's RRTConnect baseline,
and time parametrization (`timing`, on the compiled TOPP-RA of `topp_ra`). Imports
planner.budget and planner.collision.
"""
