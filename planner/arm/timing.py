"""Time parametrisation of a joint-space path within velocity and acceleration limits.

The planners return piecewise-linear paths whose segments were collision-checked. TOPP-RA
(`topp_ra`, compiled) times toppra's cubic spline through the path's densified knots (knots
close together keep the spline within a few milliradians of the checked segments, and corners
slow it down). TOPP-RA enforces the limits at its grid points only, and the spline's curvature
at the path's corners makes the acceleration between them exceed the limits: the grid is
refined where it does, and what is left is removed by slowing the result uniformly by exactly
as much as its sampled peaks exceed the limits. When a checker is given, the timed trajectory
is sampled densely and re-checked; if the spline leaves free space, the path is timed instead
as rest-to-rest trapezoids along the exact segments (through waypoints on a straight run
without stopping), which is slower but follows the checked path exactly. Before that, the
spline is tried once more with knots 4x closer.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from picksim.planner.arm import topp_ra
from picksim.planner.collision.validity import DEFAULT_EDGE_RESOLUTION_RAD, ValidityChecker

KNOT_SPACINGS = (0.05, 0.0125)
"""Max-norm distances between spline knots (rad or m), tried in turn: where the spline through
the first leaves free space, knots 4x closer keep it within a quarter of the deviation (orchard
seed 902: a drop with the fruit in the cup, 8.1 s as rest-to-rest segments, was the only motion
of the episode that needed them)."""
GRID_PER_KNOT = 4
"""TOPP-RA grid points per knot interval along the path, to begin with (at most 1000)."""
REFINE_ABOVE = 1.02
"""Grid intervals whose acceleration, sampled between the grid points, exceeds a limit by more
than this factor are split (with two neighbours each side) into REFINE_SPLIT, and TOPP-RA runs
again, at most REFINE_PASSES times; what overshoot is left is removed by slowing the whole
trajectory uniformly. Measured on the 56 motions of orchard seed 0's episode (arm paths of
40-65 waypoints, drives): the uniform grid alone overshoots by 7-16%; refined, the motions
take 114.9 s in all against 123.4 s with the former blanket 90% of every limit (which did
not even keep the acceleration within the limits: 2-5% over), for 0.68 s of timing against
0.42 s. A grid dense around every waypoint instead took 4.3 s for 114.1 s."""
REFINE_SPLIT = 8
REFINE_PASSES = 2
PEAK_SUBSAMPLES = 8
"""Samples per grid interval at which the velocity and acceleration are checked."""
COLLINEAR_RAD = 1e-6
"""A waypoint this close (max-norm) to the straight line between its kept neighbours is on
it: the exact segments run through it without stopping, on the same path. The planners'
paths keep runs of lattice steps in a line: orchard 10000:10050's seed 10044, a drop whose
splines both left free space, had 75 waypoints of which 40 were on such runs; timed stopping
at each it took 11.85 s, through the 35 left 7.55 s."""


def trapezoid_s(distance: float, velocity: float, acceleration: float) -> float:
    """Rest-to-rest time over `distance` within a velocity and an acceleration limit."""
    distance = abs(distance)
    if distance * acceleration >= velocity**2:
        return distance / velocity + velocity / acceleration
    return 2.0 * float(np.sqrt(distance / acceleration))


def joint_move_s(a: np.ndarray, b: np.ndarray, velocity: np.ndarray,
                 acceleration: np.ndarray) -> float:  # fmt: skip
    """A lower bound on the time of a motion from joints a to b: the slowest joint's
    rest-to-rest trapezoid over its straight-line distance."""
    d = np.abs(np.asarray(b, float) - np.asarray(a, float))
    return max(map(trapezoid_s, d, velocity, acceleration), default=0.0)


def path_move_s(waypoints: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray) -> float:
    """An estimate of the time of a path (K, dof), cheap enough to rank paths by: each
    segment at its slowest joint's velocity limit, plus one speed-up and slow-down (what
    corners cost is left out). On the 42 arm paths of orchard seed 0's episode it came to
    0.65-1.07 of the time `time_parametrize` gives them."""
    wp = np.asarray(waypoints, dtype=float)
    if len(wp) < 2:
        return 0.0
    v, a = np.asarray(velocity, dtype=float), np.asarray(acceleration, dtype=float)
    cruise = float(np.sum(np.max(np.abs(np.diff(wp, axis=0)) / v, axis=1)))
    return cruise + float(np.max(v / a))


@dataclass(frozen=True)
class Trajectory:
    """Samples of a timed path at a fixed period (positions and velocities per joint)."""

    times: np.ndarray
    positions: np.ndarray
    velocities: np.ndarray
    method: str

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """Position and velocity at time t (linear interpolation between samples; held at ends)."""
        t = min(max(t, 0.0), self.duration)
        k = int(np.searchsorted(self.times, t, side="right")) - 1
        k = min(max(k, 0), len(self.times) - 2) if len(self.times) > 1 else 0
        if len(self.times) == 1:
            return self.positions[0], self.velocities[0]
        w = (t - self.times[k]) / (self.times[k + 1] - self.times[k])
        q = (1 - w) * self.positions[k] + w * self.positions[k + 1]
        qd = (1 - w) * self.velocities[k] + w * self.velocities[k + 1]
        return q, qd

    def at_times(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`at` for every time of `ts` (N,) at once: positions and velocities (N, dof), the
        same numbers `at` gives one by one (the executor samples a whole motion before it
        steps it)."""
        t = np.clip(np.asarray(ts, dtype=float), 0.0, self.duration)
        if len(self.times) == 1:
            return (np.repeat(self.positions[:1], len(t), axis=0),
                    np.repeat(self.velocities[:1], len(t), axis=0))  # fmt: skip
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.times) - 2)
        w = ((t - self.times[k]) / (self.times[k + 1] - self.times[k]))[:, None]
        q = (1 - w) * self.positions[k] + w * self.positions[k + 1]
        qd = (1 - w) * self.velocities[k] + w * self.velocities[k + 1]
        return q, qd


def _densify(waypoints: np.ndarray, spacing: float) -> np.ndarray:
    out = [waypoints[0]]
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        n = max(1, int(np.ceil(np.max(np.abs(b - a)) / spacing)))
        out.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.asarray(out)


def _dedupe(waypoints: np.ndarray) -> np.ndarray:
    keep = [0]
    for k in range(1, len(waypoints)):
        if np.max(np.abs(waypoints[k] - waypoints[keep[-1]])) > 1e-9:
            keep.append(k)
    return waypoints[keep]


def _peaks(path, grid: np.ndarray, sd: np.ndarray, vmax: np.ndarray,
           amax: np.ndarray) -> tuple[np.ndarray, float]:  # fmt: skip
    """The timed path's acceleration over its limit, peak per grid interval, and the
    velocity's over its limit, overall, sampled between the grid points. TOPP-RA's
    constant-acceleration parametrisation makes sd^2 linear and sdd constant on each interval,
    so the joint acceleration is path''(s) sd^2 + path'(s) sdd there."""
    x = sd**2
    sdd = 0.5 * np.diff(x) / np.diff(grid)
    w = np.linspace(0.0, 1.0, PEAK_SUBSAMPLES + 1)
    s = (grid[:-1, None] + np.diff(grid)[:, None] * w).ravel()
    xs = np.maximum((x[:-1, None] + np.diff(x)[:, None] * w).ravel(), 0.0)
    us = np.repeat(sdd, len(w))
    acc = np.abs(path(s, 2) * xs[:, None] + path(s, 1) * us[:, None]) / amax
    vel = np.abs(path(s, 1) * np.sqrt(xs)[:, None]) / vmax
    return acc.max(axis=1).reshape(len(sdd), -1).max(axis=1), float(vel.max())


def _refined(grid: np.ndarray, over: np.ndarray) -> np.ndarray:
    bad = np.flatnonzero(over > REFINE_ABOVE)
    near = np.unique(np.clip(bad[:, None] + np.arange(-2, 3), 0, len(grid) - 2))
    w = np.linspace(0.0, 1.0, REFINE_SPLIT, endpoint=False)[1:]
    return np.unique(np.r_[grid, (grid[near, None] + np.diff(grid)[near, None] * w).ravel()])


def _toppra(knots: np.ndarray, vmax: np.ndarray, amax: np.ndarray, dt: float) -> Trajectory:
    import toppra as ta  # here, not at the top: it imports matplotlib.pyplot (1.2 s of the CLI)

    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(knots, axis=0), axis=1))])
    path = ta.SplineInterpolator(s / s[-1], knots)
    grid = np.linspace(0.0, 1.0, min(1000, max(100, GRID_PER_KNOT * len(knots))))
    for attempt in range(REFINE_PASSES + 1):
        speeds = topp_ra.path_speeds(path(grid, 1), path(grid, 2), grid, vmax, amax)
        if speeds is None:
            raise RuntimeError("TOPP-RA found no feasible parametrisation")
        over_a, over_v = _peaks(path, grid, speeds, vmax, amax)
        if attempt == REFINE_PASSES or not np.any(over_a > REFINE_ABOVE):
            break
        grid = _refined(grid, over_a)
    timing = topp_ra.ConstantAcceleration(grid, speeds)
    # Time scaled by k divides velocities by k and accelerations by k^2.
    k = max(1.0, over_v, float(np.sqrt(over_a.max())))
    n = max(2, int(np.ceil(k * timing.duration / dt)) + 1)
    times = np.linspace(0.0, k * timing.duration, n)
    s_t, sd_t = timing.at(times / k)
    return Trajectory(times, path(s_t), path(s_t, 1) * sd_t[:, None] / k, "toppra")


def _trapezoid_profile(dist: float, v: float, a: float, t: np.ndarray) -> tuple:
    """Distance and speed along a rest-to-rest trapezoid (triangle if too short)."""
    t_acc = v / a
    if a * t_acc * t_acc >= dist:  # triangle
        t_acc = np.sqrt(dist / a)
        v = a * t_acc
        total = 2 * t_acc
    else:
        total = t_acc + dist / v
    t = np.clip(t, 0, total)
    up = t < t_acc
    down = t > total - t_acc
    s = np.where(up, 0.5 * a * t * t, v * (t - 0.5 * t_acc))
    s = np.where(down, dist - 0.5 * a * (total - t) ** 2, s)
    sd = np.where(up, a * t, np.where(down, a * (total - t), v))
    return s, sd, total


def _without_collinear(waypoints: np.ndarray) -> np.ndarray:
    """`waypoints` less those within COLLINEAR_RAD of the straight line between the last one
    kept and the next (the same path, fewer stops)."""
    kept = [0]
    for k in range(1, len(waypoints) - 1):
        a, ab = waypoints[kept[-1]], waypoints[k + 1] - waypoints[kept[-1]]
        run = waypoints[kept[-1] + 1 : k + 1]  # every point dropped since the last kept one, k's
        ts = np.clip((run - a) @ ab / max(float(np.dot(ab, ab)), 1e-300), 0.0, 1.0)
        if 0.0 < ts[-1] < 1.0 and np.max(np.abs(a + ts[:, None] * ab - run)) <= COLLINEAR_RAD:
            continue
        kept.append(k)
    kept.append(len(waypoints) - 1)
    return waypoints[kept]


def _segments(waypoints: np.ndarray, vmax: np.ndarray, amax: np.ndarray, dt: float) -> Trajectory:
    times, pos, vel = [0.0], [waypoints[0]], [np.zeros(waypoints.shape[1])]
    t0 = 0.0
    for a, b in zip(waypoints[:-1], waypoints[1:]):
        d = b - a
        # Scale the segment so its slowest joint moves at its own limit.
        scale = np.max(np.abs(d) / vmax), np.max(np.abs(d) / amax)
        v_s, a_s = 1.0 / scale[0], 1.0 / scale[1]
        _, _, total = _trapezoid_profile(1.0, v_s, a_s, np.zeros(1))
        n = max(2, int(np.ceil(total / dt)) + 1)
        ts = np.linspace(0.0, total, n)[1:]
        s, sd, _ = _trapezoid_profile(1.0, v_s, a_s, ts)
        times.extend(t0 + ts)
        pos.extend(a + np.outer(s, d))
        vel.extend(np.outer(sd, d))
        t0 += total
    return Trajectory(np.asarray(times), np.asarray(pos), np.asarray(vel), "segments")


def time_parametrize(
    waypoints: np.ndarray,
    velocity_limits: np.ndarray,
    acceleration_limits: np.ndarray,
    *,
    dt: float = 0.01,
    checker: ValidityChecker | None = None,
    resolution: float = DEFAULT_EDGE_RESOLUTION_RAD,
) -> Trajectory:
    """Time a path (K, dof) from rest to rest. With `checker`, the result is collision-free."""
    wp = _dedupe(np.asarray(waypoints, dtype=float))
    vmax = np.asarray(velocity_limits, dtype=float)
    amax = np.asarray(acceleration_limits, dtype=float)
    if len(wp) == 1:
        zeros = np.zeros_like(wp)
        return Trajectory(np.zeros(1), wp.copy(), zeros, "hold")
    for spacing in KNOT_SPACINGS:
        try:
            traj = _toppra(_densify(wp, spacing), vmax, amax, dt)
        except (RuntimeError, ValueError):
            continue
        if checker is None or _trajectory_valid(traj, checker, resolution):
            return traj
    return _segments(_without_collinear(wp), vmax, amax, dt)


def _trajectory_valid(traj: Trajectory, checker: ValidityChecker, resolution: float) -> bool:
    a, b = traj.positions[:-1], traj.positions[1:]
    return bool(np.all(checker.edges_valid(a, b, resolution)))
