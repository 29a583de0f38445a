"""Welds at run time: the fruit stems (break when pulled hard enough) and the suction cup.

MuJoCo weld data (mjNEQDATA = 12, MuJoCo 4.0): [0:3] anchor in body2's frame, [3:6] the same
point in body1's frame, [6:10] orientation of body2 relative to body1 (w, x, y, z),
[10] torquescale, [11] = 0 so the explicit relative pose is kept. The suction weld holds the
tool as body1 (the holder) and the fruit as body2; the relative pose is written from the current
state just before activation, so switching it on moves nothing.
"""

from __future__ import annotations

import mujoco
import numba as nb
import numpy as np


@nb.njit(cache=True)
def _first_rows(kinds, ids, nefc, kind, eq_id, out):
    """Fill `out` with the first len(out) rows r < nefc where kinds[r] == kind and
    ids[r] == eq_id; how many were found."""
    found = 0
    for r in range(nefc):
        if kinds[r] == kind and ids[r] == eq_id:
            out[found] = r
            found += 1
            if found == len(out):
                break
    return found


def weld_rows(
    model: mujoco.MjModel, data: mujoco.MjData, eq_id: int, at_most: int = 6
) -> np.ndarray:
    """Indices of the (first `at_most`) constraint rows of equality `eq_id` in the current
    `efc_*` arrays (compiled: the stem monitor asks every physics step of a pull)."""
    out = np.empty(at_most, dtype=np.int64)
    kind = int(mujoco.mjtConstraint.mjCNSTR_EQUALITY)
    found = _first_rows(data.efc_type, data.efc_id, data.nefc, kind, eq_id, out)
    return out[:found]


def weld_force(model: mujoco.MjModel, data: mujoco.MjData, eq_id: int) -> float:
    """Magnitude (N) of the translational force the weld transmits now; 0 when inactive."""
    rows = weld_rows(model, data, eq_id, 3)
    if len(rows) < 3:
        return 0.0
    return float(np.linalg.norm(data.efc_force[rows]))


def activate_weld_here(model: mujoco.MjModel, data: mujoco.MjData, eq_id: int) -> None:
    """Switch a body-body weld on, holding body2 where it is relative to body1 right now."""
    b1, b2 = int(model.eq_obj1id[eq_id]), int(model.eq_obj2id[eq_id])
    p1, p2 = data.xpos[b1], data.xpos[b2]
    q1, q2 = data.xquat[b1], data.xquat[b2]
    r1 = data.xmat[b1].reshape(3, 3)
    rel = np.zeros(4)
    q1_inv = np.zeros(4)
    mujoco.mju_negQuat(q1_inv, q1)
    mujoco.mju_mulQuat(rel, q1_inv, q2)
    d = model.eq_data[eq_id]
    d[0:3] = 0.0  # anchor: body2's origin (the fruit centre)
    d[3:6] = r1.T @ (p2 - p1)
    d[6:10] = rel
    d[10] = 1.0
    d[11] = 0.0
    data.eq_active[eq_id] = 1
