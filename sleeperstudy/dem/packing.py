"""Random sequential addition of rigid clumps without overlaps (rainfall generation).

Candidates (centre, orientation) are drawn by the caller from a seeded generator and
tested here in order against the spheres already placed, using a cell hash: O(1) per
candidate instead of O(N), so placing 10^4 clumps takes well under a second.
"""

import math

import numpy as np

from ._jit import jit
from .quaternion import rotate


@jit
def place_candidates(
    centres,
    quats,
    offsets,
    radii,
    lo,
    hi,
    n_wanted,
    placed_pos,
    placed_rad,
    n_placed,
    cell_size,
    dims,
    cell_fill,
    cell_items,
):
    """Accept candidates in order until ``n_wanted`` clumps are placed.

    centres (m, 3), quats (m, 4): candidates; offsets (k, 3), radii (k,): template;
    lo, hi (3,): the box every sphere must lie inside; placed_pos (cap, 3), placed_rad (cap,)
    and the cell table (cell_fill (nc,), cell_items (nc, per_cell)) hold what is placed.
    Returns (accepted candidate indices, new n_placed sphere count, overflow flag).
    """
    k = radii.shape[0]
    per_cell = cell_items.shape[1]
    accepted = np.empty(centres.shape[0], np.int64)
    na = 0
    member = np.empty((k, 3))
    for c in range(centres.shape[0]):
        if na >= n_wanted:
            break
        ok = True
        for m in range(k):
            o = rotate(quats[c], offsets[m, 0], offsets[m, 1], offsets[m, 2])
            for a in range(3):
                x = centres[c, a] + o[a]
                if x - radii[m] < lo[a] or x + radii[m] > hi[a]:
                    ok = False
                member[m, a] = x
        if not ok:
            continue
        for m in range(k):
            if not ok:
                break
            cx = min(max(int((member[m, 0] - lo[0]) / cell_size), 0), dims[0] - 1)
            cy = min(max(int((member[m, 1] - lo[1]) / cell_size), 0), dims[1] - 1)
            cz = min(max(int((member[m, 2] - lo[2]) / cell_size), 0), dims[2] - 1)
            for gz in range(max(cz - 1, 0), min(cz + 2, dims[2])):
                for gy in range(max(cy - 1, 0), min(cy + 2, dims[1])):
                    for gx in range(max(cx - 1, 0), min(cx + 2, dims[0])):
                        cell = (gz * dims[1] + gy) * dims[0] + gx
                        for q in range(cell_fill[cell]):
                            s = cell_items[cell, q]
                            d0 = placed_pos[s, 0] - member[m, 0]
                            d1 = placed_pos[s, 1] - member[m, 1]
                            d2 = placed_pos[s, 2] - member[m, 2]
                            reach = placed_rad[s] + radii[m]
                            if d0 * d0 + d1 * d1 + d2 * d2 < reach * reach:
                                ok = False
        if not ok:
            continue
        for m in range(k):
            cx = min(max(int((member[m, 0] - lo[0]) / cell_size), 0), dims[0] - 1)
            cy = min(max(int((member[m, 1] - lo[1]) / cell_size), 0), dims[1] - 1)
            cz = min(max(int((member[m, 2] - lo[2]) / cell_size), 0), dims[2] - 1)
            cell = (cz * dims[1] + cy) * dims[0] + cx
            if cell_fill[cell] >= per_cell or n_placed >= placed_pos.shape[0]:
                return accepted[:na], n_placed, True
            cell_items[cell, cell_fill[cell]] = n_placed
            cell_fill[cell] += 1
            placed_pos[n_placed, 0] = member[m, 0]
            placed_pos[n_placed, 1] = member[m, 1]
            placed_pos[n_placed, 2] = member[m, 2]
            placed_rad[n_placed] = radii[m]
            n_placed += 1
        accepted[na] = c
        na += 1
    return accepted[:na], n_placed, False


def grid_for(lo, hi, r_max):
    """Cell size and dims for the packing hash (cells of 2 r_max hold at most ~8 spheres)."""
    cell = 2.0 * r_max
    dims = np.maximum(1, np.floor((np.asarray(hi) - np.asarray(lo)) / cell).astype(np.int64) + 1)
    return cell, dims, math.prod(int(d) for d in dims)
