"""Cell grid plus half Verlet list with a skin; contact history carried across rebuilds.

A pair (i, j), i < j, of spheres of different bodies is listed when
|x_i - x_j| < R_i + R_j + skin. The list is valid until some sphere has moved more than
skin / 2 since the rebuild (then no unlisted pair can have come into contact).
Building is two passes (count, then fill) so the caller can grow the capacity before
anything is written: no contact is ever dropped.
"""

import math

import numpy as np

from ._jit import auto, jit, prange
from .state import PAIR_HISTORY


@jit
def build_grid(pos, cell_size, max_cells):
    """Counting sort of spheres into cubic cells covering their bounding box.

    Returns (origin (3,), dims (3,), cell_start (nc+1,), cell_items (ns,), cell_size).
    The cell size grows if the box would need more than ``max_cells`` cells (a stray
    sphere far away must not exhaust memory).
    """
    ns = pos.shape[0]
    lo = np.empty(3)
    hi = np.empty(3)
    for k in range(3):
        lo[k] = pos[0, k]
        hi[k] = pos[0, k]
    for s in range(ns):
        for k in range(3):
            lo[k] = min(lo[k], pos[s, k])
            hi[k] = max(hi[k], pos[s, k])
    dims = np.empty(3, np.int64)
    while True:
        total = 1
        for k in range(3):
            dims[k] = max(1, int(math.floor((hi[k] - lo[k]) / cell_size)) + 1)
            total *= dims[k]
        if total <= max_cells:
            break
        cell_size *= 1.26
    cell_of = np.empty(ns, np.int64)
    counts = np.zeros(total + 1, np.int64)
    for s in range(ns):
        cx = min(int((pos[s, 0] - lo[0]) / cell_size), dims[0] - 1)
        cy = min(int((pos[s, 1] - lo[1]) / cell_size), dims[1] - 1)
        cz = min(int((pos[s, 2] - lo[2]) / cell_size), dims[2] - 1)
        c = (cz * dims[1] + cy) * dims[0] + cx
        cell_of[s] = c
        counts[c + 1] += 1
    for c in range(total):
        counts[c + 1] += counts[c]
    fill = counts[:-1].copy()
    items = np.empty(ns, np.int64)
    for s in range(ns):
        c = cell_of[s]
        items[fill[c]] = s
        fill[c] += 1
    return lo, dims, counts, items, cell_size


@jit
def _scan_row(i, pos, radius, body, skin, lo, dims, cell_size, cell_start, items, out_j, write_at):
    """Count (write_at < 0) or write the partners j > i of sphere i; returns the count."""
    x0, x1, x2 = pos[i, 0], pos[i, 1], pos[i, 2]
    cx = min(int((x0 - lo[0]) / cell_size), dims[0] - 1)
    cy = min(int((x1 - lo[1]) / cell_size), dims[1] - 1)
    cz = min(int((x2 - lo[2]) / cell_size), dims[2] - 1)
    n = 0
    bi = body[i]
    ri = radius[i]
    for gz in range(max(cz - 1, 0), min(cz + 2, dims[2])):
        for gy in range(max(cy - 1, 0), min(cy + 2, dims[1])):
            for gx in range(max(cx - 1, 0), min(cx + 2, dims[0])):
                c = (gz * dims[1] + gy) * dims[0] + gx
                for q in range(cell_start[c], cell_start[c + 1]):
                    j = items[q]
                    if j <= i or body[j] == bi:
                        continue
                    d0 = pos[j, 0] - x0
                    d1 = pos[j, 1] - x1
                    d2 = pos[j, 2] - x2
                    reach = ri + radius[j] + skin
                    if d0 * d0 + d1 * d1 + d2 * d2 < reach * reach:
                        if write_at >= 0:
                            out_j[write_at + n] = j
                        n += 1
    return n


@auto
def count_pairs(pos, radius, body, skin, lo, dims, cell_size, cell_start, items, counts):
    dummy = np.empty(0, np.int64)
    for i in prange(pos.shape[0]):
        counts[i] = _scan_row(i, pos, radius, body, skin, lo, dims, cell_size, cell_start, items, dummy, -1)


@auto
def fill_pairs(pos, radius, body, skin, lo, dims, cell_size, cell_start, items, start, out_j):
    for i in prange(pos.shape[0]):
        _scan_row(i, pos, radius, body, skin, lo, dims, cell_size, cell_start, items, out_j, start[i])
    # sort each row by j: the list (and so every sum over it) depends only on which pairs
    # are near, not on the cell traversal order
    for i in prange(pos.shape[0]):
        a = start[i]
        b = start[i + 1]
        out_j[a:b] = np.sort(out_j[a:b])


@jit
def build_transpose(start, pair_j, tstart, tpair):
    """Pairs grouped by their j sphere, in increasing pair index (a fixed sum order)."""
    ns = start.shape[0] - 1
    npairs = start[ns]
    tstart[:] = 0
    for p in range(npairs):
        tstart[pair_j[p] + 1] += 1
    for s in range(ns):
        tstart[s + 1] += tstart[s]
    fill = tstart[:-1].copy()
    for p in range(npairs):
        j = pair_j[p]
        tpair[fill[j]] = p
        fill[j] += 1


@auto
def match_pairs(old_start, old_j, new_start, new_j, src):
    """src[p] = the index in the old list of new pair p, or -1 if the old list did not hold
    it; rows are sorted by j, so one merge pass per row finds them."""
    ns = new_start.shape[0] - 1
    for i in prange(ns):
        q = old_start[i]
        q_end = old_start[i + 1]
        for p in range(new_start[i], new_start[i + 1]):
            j = new_j[p]
            while q < q_end and old_j[q] < j:
                q += 1
            src[p] = q if q < q_end and old_j[q] == j else -1


def carry_history(old, new):
    """Copy each surviving pair's contact state (every field of dem.state.PAIR_HISTORY: the
    shear spring, and this step's force, point and overlap, which diagnostics and the time
    step read) into the new list. Pairs new to the list were not in contact (the old list
    held every possible contact) and start from zero."""
    n = int(new.start[-1])
    src = np.empty(n, np.int64)
    match_pairs(old.start, old.j, new.start, new.j, src)
    hit = src >= 0
    for name in PAIR_HISTORY:
        rows = getattr(new, name)[:n]
        rows[...] = 0.0
        rows[hit] = getattr(old, name)[src[hit]]
