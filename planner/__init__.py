"""Planning: everything that decides where the robot goes, none of it runs physics.

Subpackages, each importing only those listed before it (and `budget`):
- `collision`: validity checking (the `ValidityChecker` protocol, the compiled sphere checker,
  the Pinocchio + coal reference);
- `grid`: occupancy grids and the grid A* engine with its variants;
- `arm`: joint-space queries, paths, the lattice A*, RRT-Connect, OMPL's baseline, timing;
- `smoothing`: refiners of arm paths (shortcut, DE, tightening);
- `terrain`: 3-D paths over terrain (grids, rays, DE);
- `formats`: readers of external benchmark files (MotionBenchMaker, Moving AI);
- `pick`: planning one pick for the mobile manipulator (stance, base path, approach, drop).
`budget` (work budgets and search statuses) and `registry` (arm planners by name) sit at the
top: every search shares the first; the second assembles `arm` and `smoothing`.
planner imports scenes and robots, never sim.
"""
