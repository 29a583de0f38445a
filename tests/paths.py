"""Where the tests find the repository and the external benchmark data beside it."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
"""The repository (the folder holding pyproject.toml)."""
SHARED = ROOT.parent / "shared"
MBM = SHARED / "benchmarks" / "mbm"
ARENA = SHARED / "benchmarks" / "movingai" / "arena.map"
