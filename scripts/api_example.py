"""picksim's public API from a script: a generated scene, one episode, its metrics and recording.

.venv/bin/python scripts/api_example.py [--generator orchard] [--seed 3] [--fruits 2]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import picksim


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--generator", default="orchard", choices=sorted(picksim.GENERATORS))
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--fruits", type=int, default=2)
    p.add_argument("--planner", default=picksim.DEFAULT_PLANNER, choices=picksim.planners())
    p.add_argument("--out", type=Path, default=Path("out/api"))
    a = p.parse_args()
    scene = picksim.generate_scene(a.generator, seed=a.seed)
    result = picksim.run_episode(
        scene, seed=a.seed, planner=a.planner, fruits=a.fruits,
        recording=a.out / f"{a.generator}{a.seed}.rrd",
    )  # fmt: skip
    m = result.metrics
    print(f"{a.generator} seed {a.seed}: picked {m['fruits_picked']} of {m['fruits_total']}")
    for fruit in m["fruit"]:
        print(f"  {fruit['name']}: {'picked' if fruit['picked'] else fruit['reason']}")
    recording = picksim.read_recording(result.recording)
    print(f"recording {result.recording}: {len(recording.entities)} entities")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
