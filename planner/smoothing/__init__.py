"""Refiners of arm paths: shortcutting, differential evolution over waypoints, tightening.
Each takes a valid path and returns a shorter one that passes the same checks. Imports
planner.arm (queries, paths) and planner.collision.
"""
