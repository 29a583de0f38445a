"""The settings of the sphere fit: one place, because the fit, its report and the input digest
all read them, and a change of any of them must make the shipped sphere files stale."""

from __future__ import annotations

from typing import Any

from picksim.robots.arm_description import ArmDescription
from picksim.robots.arm_meshes import arm_link_meshes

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
PART_SPHERE_COUNTS: dict[str, int] = {"mobile_base": 14, "tool": 4}
"""Spheres asked for on picksim's own parts (the arm's links: `ArmDescription.sphere_counts`)."""


def sphere_counts(arm: ArmDescription) -> dict[str, int]:
    """Spheres asked for per link: the arm's mesh links in URDF order, then the parts."""
    return {link: arm.spheres_for(link) for link in arm_link_meshes(arm)} | PART_SPHERE_COUNTS


def fit_settings(arm: ArmDescription) -> dict[str, Any]:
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
        "SPHERE_COUNTS": sphere_counts(arm),
    }
