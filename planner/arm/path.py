"""Joint-space paths as (K, dof) waypoint arrays: length, densification and the dense re-check.

Length is the sum of L2 segment lengths (rad), the MBM convention. Sampling uses the max-norm
(no joint moves more than `resolution` between samples), as `ValidityChecker.edges_valid` does.
"""

from __future__ import annotations

import numpy as np

from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD, ValidityChecker


def segment_lengths(path: np.ndarray) -> np.ndarray:
    """(K, dof) -> (K-1,) L2 length of each segment."""
    return np.linalg.norm(np.diff(path, axis=0), axis=1)


def path_length(path: np.ndarray) -> float:
    """Sum of joint-space L2 segment lengths; 0 for fewer than two waypoints."""
    return float(segment_lengths(path).sum()) if len(path) > 1 else 0.0


def densify(path: np.ndarray, resolution: float) -> np.ndarray:
    """Every waypoint plus samples between them, consecutive samples <= resolution apart."""
    if len(path) < 2:
        return np.array(path, dtype=np.float64)
    d = np.abs(np.diff(path, axis=0)).max(axis=1)
    counts = np.maximum(np.ceil(d / resolution).astype(np.int64), 1)
    parts = [
        path[i] + np.linspace(0.0, 1.0, n, endpoint=False)[:, None] * (path[i + 1] - path[i])
        for i, n in enumerate(counts)
    ]
    return np.vstack([*parts, path[-1:]])


def invalid_segments(
    checker: ValidityChecker, path: np.ndarray, resolution: float = DEFAULT_EDGE_RESOLUTION_RAD
) -> np.ndarray:
    """(K-1,) bool: which segments fail the check at `resolution` (one batched call)."""
    if len(path) < 2:
        return np.zeros(0, dtype=bool)
    return ~np.asarray(checker.edges_valid(path[:-1], path[1:], resolution), dtype=bool)


def path_valid(
    checker: ValidityChecker, path: np.ndarray, resolution: float = DEFAULT_EDGE_RESOLUTION_RAD
) -> bool:
    """True when the whole path (a single waypoint included) passes the check at `resolution`."""
    if len(path) == 0:
        return False
    if len(path) == 1:
        return bool(checker.valid(path[:1])[0])
    return not invalid_segments(checker, path, resolution).any()


def drop_repeats(path: np.ndarray, tol: float = 1e-12) -> np.ndarray:
    """The path without consecutive duplicate waypoints (zero-length segments), ends kept."""
    if len(path) < 2:
        return path
    keep = np.ones(len(path), dtype=bool)
    keep[1:] = np.abs(np.diff(path, axis=0)).max(axis=1) > tol
    keep[-1] = True
    out = path[keep]
    if len(out) > 2 and np.abs(out[-1] - out[-2]).max() <= tol:
        out = np.delete(out, -2, axis=0)
    return out
