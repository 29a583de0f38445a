"""TOPP-RA for joint velocity and acceleration limits, compiled: the fastest path velocity a
geometric path allows, grid point by grid point (Pham & Pham 2018, "A new approach to
time-optimal path parameterization based on reachability analysis").

The same problem as toppra's `TOPPRA` with `JointVelocityConstraint`, `JointAcceleration
Constraint` (interpolation discretisation) and its seidel solver, the same two passes and the
same numerical safeguards, without its Python per grid point: toppra spent 2.2 s of a 16-fruit
orchard episode there (83 motions, 127 parametrisations; 96% of its time in that loop), this
takes milliseconds. Each stage's problem has two variables (u = s'', x = s'^2), so its
projection onto x is exact by eliminating u (Fourier-Motzkin) instead of a general LP.
`tests/planner/arm/test_topp_ra.py` holds it to toppra's own numbers.

Stage i (grid interval [s_i, s_i+1], length d_i) has the rows alpha u + beta x <= gamma:
|q'(s_i) u + q''(s_i) x| <= amax, the same at s_i+1 with x_i+1 = x + 2 d_i u substituted,
0 <= x <= (vmax / |q'(s_i)|)^2 per joint, and x + 2 d_i u within the next stage's set.
"""

from __future__ import annotations

import numba as nb
import numpy as np

TINY = 1e-8
"""The forward pass keeps each state this far (or 0.01%) inside the controllable set, and
retreats by it (or 0.1%) where rounding made a stage infeasible (toppra's margins)."""
START_TOLERANCE = 1e-5
"""A rest start must lie within this of the first controllable set (toppra's SMALL)."""
MAX_TRIES = 10
"""Retreats at one stage before the forward pass gives up."""
FEASIBILITY_TOLERANCE = 1e-9
"""An empty interval narrower than this (in x, or in u at a fixed x) is taken as a single
point: rounding, not infeasibility (the last stage ends at rest, where the set is a point)."""


@nb.njit(cache=True)
def _stage_rows(d1, d2, amax, xmax, deltas, i, k_lo, k_hi, alpha, beta, gamma):
    """Fill the rows of stage i; returns their number."""
    dof = d1.shape[1]
    two_d = 2.0 * deltas[i]
    n = 0
    for j in range(dof):
        a_own, b_own = d1[i, j], d2[i, j]
        a_next, b_next = d1[i + 1, j] + two_d * d2[i + 1, j], d2[i + 1, j]
        alpha[n], beta[n], gamma[n] = a_own, b_own, amax[j]
        alpha[n + 1], beta[n + 1], gamma[n + 1] = -a_own, -b_own, amax[j]
        alpha[n + 2], beta[n + 2], gamma[n + 2] = a_next, b_next, amax[j]
        alpha[n + 3], beta[n + 3], gamma[n + 3] = -a_next, -b_next, amax[j]
        n += 4
    alpha[n], beta[n], gamma[n] = 0.0, 1.0, xmax[i]
    alpha[n + 1], beta[n + 1], gamma[n + 1] = 0.0, -1.0, 0.0
    alpha[n + 2], beta[n + 2], gamma[n + 2] = two_d, 1.0, k_hi
    alpha[n + 3], beta[n + 3], gamma[n + 3] = -two_d, -1.0, -k_lo
    return n + 4


@nb.njit(cache=True)
def _bound_x(lo, hi, b, c):
    """[lo, hi] cut by b x <= c, and whether that constraint is infeasible (0 x <= c < 0)."""
    if b > 0.0:
        return lo, min(hi, c / b), False
    if b < 0.0:
        return max(lo, c / b), hi, False
    return lo, hi, c < -FEASIBILITY_TOLERANCE


@nb.njit(cache=True)
def _x_interval(alpha, beta, gamma, n):
    """[min x, max x] over {(u, x): alpha u + beta x <= gamma}, u eliminated; NaNs if empty."""
    lo, hi = -np.inf, np.inf
    for k in range(n):
        if alpha[k] == 0.0:
            lo, hi, empty = _bound_x(lo, hi, beta[k], gamma[k])
            if empty:
                return np.nan, np.nan
        elif alpha[k] > 0.0:
            for m in range(n):
                if alpha[m] < 0.0:  # positive weights -alpha[m], alpha[k] cancel u
                    b = -alpha[m] * beta[k] + alpha[k] * beta[m]
                    c = -alpha[m] * gamma[k] + alpha[k] * gamma[m]
                    lo, hi, empty = _bound_x(lo, hi, b, c)
                    if empty:
                        return np.nan, np.nan
    if lo > hi:
        if lo - hi > FEASIBILITY_TOLERANCE:
            return np.nan, np.nan
        hi = lo
    return lo, hi


@nb.njit(cache=True)
def _max_u(alpha, beta, gamma, n, x):
    """The largest u with (u, x) in the stage's set; NaN if there is none."""
    lo, hi = -np.inf, np.inf
    for k in range(n):
        r = gamma[k] - beta[k] * x
        if alpha[k] > 0.0:
            hi = min(hi, r / alpha[k])
        elif alpha[k] < 0.0:
            lo = max(lo, r / alpha[k])
        elif r < -FEASIBILITY_TOLERANCE:
            return np.nan
    if lo > hi + FEASIBILITY_TOLERANCE:
        return np.nan
    return hi


@nb.njit(cache=True)
def _squared_speeds(d1, d2, deltas, vmax, amax):
    """The time-optimal x = s'^2 at every grid point from rest to rest; NaNs if none."""
    n_grid, dof = d1.shape
    N = n_grid - 1
    xmax = np.empty(n_grid)
    for i in range(n_grid):
        m = np.inf
        for j in range(dof):
            if d1[i, j] != 0.0:
                m = min(m, (vmax[j] / abs(d1[i, j])) ** 2)
        xmax[i] = m
    rows = 4 * dof + 4
    alpha, beta, gamma = np.empty(rows), np.empty(rows), np.empty(rows)
    xs = np.full(n_grid, np.nan)
    # Backward: the controllable sets K_i, ending at rest.
    K = np.zeros((n_grid, 2))
    for i in range(N - 1, -1, -1):
        n = _stage_rows(d1, d2, amax, xmax, deltas, i, K[i + 1, 0], K[i + 1, 1],
                        alpha, beta, gamma)  # fmt: skip
        lo, hi = _x_interval(alpha, beta, gamma, n)
        if np.isnan(lo):
            return xs
        K[i, 0], K[i, 1] = max(lo, 0.0), hi
    if K[0, 0] > START_TOLERANCE or K[0, 1] + START_TOLERANCE < 0.0:
        return xs
    # Forward: the greatest acceleration that stays controllable.
    xs[0] = 0.0
    i, tries = 0, 0
    while i < N:
        n = _stage_rows(d1, d2, amax, xmax, deltas, i, K[i + 1, 0], K[i + 1, 1],
                        alpha, beta, gamma)  # fmt: skip
        u = _max_u(alpha, beta, gamma, n, xs[i])
        if np.isnan(u):
            if tries >= MAX_TRIES:
                xs[i + 1 :] = np.nan
                return xs
            xs[i] = max(xs[i] - TINY, 0.999 * xs[i])
            tries += 1
            continue
        tries = 0
        x_next = xs[i] + 2.0 * deltas[i] * u
        x_next = max(x_next - TINY, 0.9999 * x_next)
        xs[i + 1] = min(K[i + 1, 1], max(K[i + 1, 0], x_next))
        i += 1
    return xs


def path_speeds(d1: np.ndarray, d2: np.ndarray, grid: np.ndarray, velocity_limits: np.ndarray,
                acceleration_limits: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """The time-optimal path velocity s' at each point of `grid` (N+1,), from rest to rest,
    given the path's first and second derivatives there (N+1, dof); None if the path cannot be
    parametrised (a numerical failure: with box limits every path can be, slowly)."""
    xs = _squared_speeds(
        np.ascontiguousarray(d1, dtype=float),
        np.ascontiguousarray(d2, dtype=float),
        np.diff(np.asarray(grid, dtype=float)),
        np.asarray(velocity_limits, dtype=float),
        np.asarray(acceleration_limits, dtype=float),
    )
    if np.isnan(xs).any():
        return None
    return np.sqrt(xs)


class ConstantAcceleration:
    """The path position s(t) of a parametrisation with s'' constant between grid points
    (toppra's ParametrizeConstAccel, vectorised)."""

    def __init__(self, grid: np.ndarray, speeds: np.ndarray) -> None:
        self.grid = np.asarray(grid, dtype=float)
        self.speeds = np.asarray(speeds, dtype=float)
        ds = np.diff(self.grid)
        x = self.speeds**2
        self.accels = 0.5 * np.diff(x) / ds
        steps = 2.0 * ds / (self.speeds[:-1] + self.speeds[1:])
        self.times = np.concatenate([[0.0], np.cumsum(steps)])

    @property
    def duration(self) -> float:
        return float(self.times[-1])

    def at(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Path position s and velocity s' at the times t (N,)."""
        t = np.asarray(t, dtype=float)
        k = np.clip(np.searchsorted(self.times, t, side="right") - 1, 0, len(self.accels) - 1)
        tau = t - self.times[k]
        u = self.accels[k]
        return self.grid[k] + tau * self.speeds[k] + 0.5 * tau**2 * u, self.speeds[k] + tau * u
