"""OPEN for the compiled engine: 4-ary min-heaps with lazy deletion, in two layouts.

The paper's OPEN is a binary heap plus a hash index for O(1) membership. On a grid the index is a
dense per-cell state array (unseen / open / closed) kept by the engine; the heap itself allows
duplicates (an improved node is pushed again, its stale entry is skipped when it surfaces), as
pyastar2d does. Four children per node.

Order (both layouts): smaller f first; equal f -> larger g first (the node nearer the goal); then
the larger cell index. Deterministic, no randomness.

- Two words (`push`, `pop`): (the bits of f >= 0, which order like the floats; the tie key)
  interleaved in one array, so a sift level reads one cache line. `tie` packs
  (g * 1024) << 32 | cell: g is compared at 1/1024 of a cell (saturating at g = 2^21). For any f
  (irrational step costs, weights, the angle term).
- One word (`push1`, `pop1`): an int64 key (f << (hb + cb)) | (h << cb) | (cmask - cell) for
  searches whose f, g and h are exact integers (4-connected and unit-diagonal grids, w1 = w2 = 1);
  with f equal, smaller h is larger g, so the order is the two-word heap's (without its
  saturation). One compare per child and half the memory: measured on 1024^2 random grids,
  4-connected A* went from 253 to 125 ns per expansion with it, so the engine uses it wherever
  the key fits (`int_key_bits`). With sqrt(2) diagonals f = a + b sqrt(2) would need more than
  63 bits for an exact key in this order on large grids, so the Moving AI graph and JPS stay on
  the two-word heap (a lossy one-word key, as an upper bound, made JPS only 30% faster).
"""

from __future__ import annotations

import numpy as np
from numba import njit

_G_SCALE = 1024.0
_G_MAX = 2**31 - 1


@njit(cache=True)
def tie(g, cell):
    """The secondary key of a heap entry; `cell` is recovered with `tie & 0xFFFFFFFF`."""
    q = min(np.int64(g * _G_SCALE), _G_MAX)
    return (q << 32) | np.int64(cell)


@njit(cache=True)
def push(h, size, f, t):
    """Add (f, t) to a heap holding `size` entries (capacity checked by the caller)."""
    i = size
    while i > 0:
        p = (i - 1) >> 2
        pf = h[2 * p]
        if f < pf or (f == pf and t > h[2 * p + 1]):
            h[2 * i] = pf
            h[2 * i + 1] = h[2 * p + 1]
            i = p
        else:
            break
    h[2 * i] = f
    h[2 * i + 1] = t
    return size + 1


@njit(cache=True)
def pop(h, size):
    """Remove the top entry (the caller has read it) and return the new size."""
    size -= 1
    if size == 0:
        return 0
    f = h[2 * size]
    t = h[2 * size + 1]
    i = 0
    while True:
        c = 4 * i + 1
        if c >= size:
            break
        best = c
        bf = h[2 * c]
        bt = h[2 * c + 1]
        for k in range(c + 1, min(c + 4, size)):
            kf = h[2 * k]
            if kf < bf or (kf == bf and h[2 * k + 1] > bt):
                best, bf, bt = k, kf, h[2 * k + 1]
        if bf < f or (bf == f and bt > t):
            h[2 * i] = bf
            h[2 * i + 1] = bt
            i = best
        else:
            break
    h[2 * i] = f
    h[2 * i + 1] = t
    return size


@njit(cache=True, inline="always")
def push1(h, size, key):
    """Add `key` to a one-word heap holding `size` entries (capacity checked by the caller)."""
    i = size
    while i > 0:
        p = (i - 1) >> 2
        pk = h[p]
        if key < pk:
            h[i] = pk
            i = p
        else:
            break
    h[i] = key
    return size + 1


@njit(cache=True, inline="always")
def pop1(h, size):
    """Remove the top key of a one-word heap (the caller has read it); return the new size."""
    size -= 1
    if size == 0:
        return 0
    key = h[size]
    i = 0
    while True:
        c = 4 * i + 1
        if c + 3 < size:  # four children: an unrolled, branch-free minimum
            b = c
            bk = h[c]
            k = h[c + 1]
            b = c + 1 if k < bk else b
            bk = min(k, bk)
            k = h[c + 2]
            b = c + 2 if k < bk else b
            bk = min(k, bk)
            k = h[c + 3]
            b = c + 3 if k < bk else b
            bk = min(k, bk)
        elif c < size:
            b = c
            bk = h[c]
            for j in range(c + 1, size):
                if h[j] < bk:
                    b = j
                    bk = h[j]
        else:
            break
        if bk < key:
            h[i] = bk
            i = b
        else:
            break
    h[i] = key
    return size


def int_key_bits(cells: int, h_max: int) -> tuple[int, int] | None:
    """(hb, cb) bit widths of the one-word key for a grid of `cells` flat cells whose heuristic
    is at most `h_max`, or None when f (at most cells - 1 + h_max: g is a simple path's length)
    does not fit beside them in 63 bits."""
    cb = max(1, (cells - 1).bit_length())
    hb = max(1, h_max.bit_length())
    fb = max(1, (cells - 1 + h_max).bit_length())
    return (hb, cb) if fb + hb + cb <= 63 else None
