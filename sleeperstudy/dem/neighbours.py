"""Cell grid plus half Verlet list with a skin; contact history carried across rebuilds.

A pair (i, j), i < j, of spheres of different bodies is listed when
|x_i - x_j| < R_i + R_j + skin. The list is valid until some sphere has moved more than
skin / 2 since the rebuild (then no unlisted pair can have come into contact).
Building is one scan that writes each sphere's partners into a row of a fixed-width scratch
(``ROW_WIDTH``) and counts them; the caller grows the capacity from the counts and then
gathers the rows, each sorted, into the list. A sphere with more partners than the width (a
scene of very mixed sizes) sends the caller to a second scan that writes into the list itself,
so no contact is ever dropped. Both give the same list.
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


# partners j > i a sphere may have for the one-scan build: a dense bed of similar stones has
# up to about 10 within the reach of the skin (docs/benchmarks.md, "Rebuilds")
ROW_WIDTH = 16


@auto
def cell_ordered(items, pos, radius, body, cdat, cbody):
    """Each sphere's centre and radius (``cdat`` row: x, y, z, r) and body in cell order, so
    that a scan reads a cell's candidates from consecutive memory."""
    for q in prange(items.shape[0]):
        s = items[q]
        cdat[q, 0] = pos[s, 0]
        cdat[q, 1] = pos[s, 1]
        cdat[q, 2] = pos[s, 2]
        cdat[q, 3] = radius[s]
        cbody[q] = body[s]


@jit
def _scan_row(i, pos, radius, body, skin, lo, dims, cell_size, cell_start, items, cdat, cbody, out_j, write_at,
              limit):  # fmt: skip
    """Write the first ``limit`` partners j > i of sphere i from ``out_j[write_at]`` on
    (``limit`` 0: count only); returns how many there are. The candidates come from the
    cell-ordered copies (:func:`cell_ordered`); the three cells of a row along x are
    consecutive in cell order, so each row of the 3 x 3 x 3 block is one run."""
    x0, x1, x2 = pos[i, 0], pos[i, 1], pos[i, 2]
    cx = min(int((x0 - lo[0]) / cell_size), dims[0] - 1)
    cy = min(int((x1 - lo[1]) / cell_size), dims[1] - 1)
    cz = min(int((x2 - lo[2]) / cell_size), dims[2] - 1)
    n = 0
    bi = body[i]
    ri = radius[i]
    for gz in range(max(cz - 1, 0), min(cz + 2, dims[2])):
        for gy in range(max(cy - 1, 0), min(cy + 2, dims[1])):
            row = (gz * dims[1] + gy) * dims[0]
            for q in range(cell_start[row + max(cx - 1, 0)], cell_start[row + min(cx + 2, dims[0])]):
                j = items[q]
                if j <= i or cbody[q] == bi:
                    continue
                d0 = cdat[q, 0] - x0
                d1 = cdat[q, 1] - x1
                d2 = cdat[q, 2] - x2
                reach = ri + cdat[q, 3] + skin
                if d0 * d0 + d1 * d1 + d2 * d2 < reach * reach:
                    if n < limit:
                        out_j[write_at + n] = j
                    n += 1
    return n


@auto
def fill_pairs(pos, radius, body, skin, lo, dims, cell_size, cell_start, items, cdat, cbody, start, out_j):
    """The two-pass build's second pass: every sphere's partners (``start`` from the counts of
    :func:`scan_pairs`) written into the list and sorted by j."""
    for i in prange(pos.shape[0]):
        n = start[i + 1] - start[i]
        _scan_row(i, pos, radius, body, skin, lo, dims, cell_size, cell_start, items, cdat, cbody, out_j, start[i], n)
    # sort each row by j: the list (and so every sum over it) depends only on which pairs
    # are near, not on the cell traversal order
    for i in prange(pos.shape[0]):
        _sort_run(out_j, start[i], start[i + 1])


@auto
def scan_pairs(pos, radius, body, skin, lo, dims, cell_size, cell_start, items, cdat, cbody, rows, counts):
    """One scan: sphere i's first ``ROW_WIDTH`` partners into ``rows[i*ROW_WIDTH:]``, all of
    them counted in ``counts[i]``."""
    for i in prange(pos.shape[0]):
        counts[i] = _scan_row(i, pos, radius, body, skin, lo, dims, cell_size, cell_start, items, cdat, cbody, rows,
                              i * ROW_WIDTH, ROW_WIDTH)  # fmt: skip


@auto
def gather_rows(start, rows, out_j):
    """The scanned rows, each sorted by j, into the list (every count within ``ROW_WIDTH``)."""
    for i in prange(start.shape[0] - 1):
        a = start[i]
        n = start[i + 1] - a
        for k in range(n):
            out_j[a + k] = rows[i * ROW_WIDTH + k]
        _sort_run(out_j, a, a + n)


@jit
def _sort_run(v, a, b):
    """Sort ``v[a:b]`` in place (insertion sort: the rows hold a few partners each, and a
    library sort call costs more than sorting them)."""
    for k in range(a + 1, b):
        x = v[k]
        m = k - 1
        while m >= a and v[m] > x:
            v[m + 1] = v[m]
            m -= 1
        v[m + 1] = x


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
    for name in PAIR_HISTORY:
        target, source = getattr(new, name), getattr(old, name)
        copy_rows(src, source.reshape(source.shape[0], -1), target.reshape(target.shape[0], -1))


@auto
def copy_rows(src, old, new):
    """new[p] = old[src[p]] for the pairs the old list held, zeros for the others."""
    for p in prange(src.shape[0]):
        q = src[p]
        for k in range(new.shape[1]):
            new[p, k] = old[q, k] if q >= 0 else 0.0
