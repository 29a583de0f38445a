"""Grid search: occupancy grids (floor, voxels) and the grid A* engine (`astar`: one compiled
engine, its variants by name, the searcher that runs them) with its typed result. Imports
planner.budget only: grid search never imports arm planning.
"""
