"""Simulation: MuJoCo runs what planner decided, records it, and evaluates it.

Subpackages, each importing only those listed before it (and the top-level modules `world`,
`errors`, `provenance`, `scene_source`, `outputs`):
- `recording`: Rerun recordings, written and read back;
- `render`: offscreen pictures (a render-only copy of the model with lights and sky);
- `episode`: one episode in MuJoCo (executor, monitors, guarded motions, the pick sequence);
- `evaluation`: episode jobs, metrics, seeded evaluations over backends, statistics, plots;
- `cli`: the `picksim` command line, one module per subcommand.
sim imports scenes, robots and planner.
"""
