"""The settings of the sphere fit: one place, because the fit, its report and the input digest
all read them, and a change of any of them must make `robots/data/spheres.json` stale."""

from __future__ import annotations

from typing import Any

SEED = 2
CELL_M = 0.01  # no surface cell is wider than this
RESTARTS = 6
LLOYD_ITERATIONS = 40
CLIMB_STEPS = 150  # moves per sphere
COVER_ROUNDS = 10
JUMP_PROBABILITY = 0.2
BOUNDARY_DIRECTIONS = 400
RADIUS_MARGIN_M = 2e-6
ROUND_DECIMALS = 6  # 1 um
INTERIOR_GRID_POINTS = 6_000
VOLUME_GRID_POINTS = 40_000
SURFACE_SAMPLES = 20_000
# Spheres asked for per link, chosen from a sweep of counts (more stopped paying in union volume);
# a sphere left without cells is dropped, so a link may end up with fewer.
SPHERE_COUNTS: dict[str, int] = {
    "base_link": 5,  # a flat disc: spheres are loose on it whatever their number
    "shoulder_link": 5,
    "upper_arm_link": 8,
    "forearm_link": 8,
    "wrist_1_link": 4,
    "wrist_2_link": 4,
    "wrist_3_link": 3,
    "mobile_base": 14,
    "tool": 4,
}


def fit_settings() -> dict[str, Any]:
    """Every setting that changes the fitted spheres (the report-only sample sizes are not)."""
    return {
        "SEED": SEED,
        "CELL_M": CELL_M,
        "RESTARTS": RESTARTS,
        "LLOYD_ITERATIONS": LLOYD_ITERATIONS,
        "CLIMB_STEPS": CLIMB_STEPS,
        "COVER_ROUNDS": COVER_ROUNDS,
        "JUMP_PROBABILITY": JUMP_PROBABILITY,
        "BOUNDARY_DIRECTIONS": BOUNDARY_DIRECTIONS,
        "RADIUS_MARGIN_M": RADIUS_MARGIN_M,
        "ROUND_DECIMALS": ROUND_DECIMALS,
        "INTERIOR_GRID_POINTS": INTERIOR_GRID_POINTS,
        "SPHERE_COUNTS": SPHERE_COUNTS,
    }
