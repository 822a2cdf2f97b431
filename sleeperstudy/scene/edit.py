"""Edits between chunks: remove bodies (trimming), change a material (vectorised numpy)."""

from __future__ import annotations

import numpy as np

from ..dem.neighbours import build_transpose
from ..dem.state import M_E, M_MU, M_NU, PAIR_HISTORY, WALL_HISTORY, Bodies, Spheres, Walls, empty_pairs
from .engine import Scene, rebuild, refresh_dt


def remove_bodies(scene: Scene, remove: np.ndarray) -> int:
    """Drop the bodies where ``remove`` (nb,) is True, with their spheres and contacts.

    Surviving contacts keep their shear history: the pair list is renumbered (it stays
    sorted by i, then j) and the next rebuild carries it over. Returns the count removed.
    """
    remove = np.asarray(remove, bool)
    if not remove.any():
        return 0
    b, s, w, p = scene.bodies, scene.spheres, scene.walls, scene.pairs
    keep_b = ~remove
    keep_s = keep_b[s.body]
    new_body = np.cumsum(keep_b) - 1
    counts = np.diff(b.first_sphere)[keep_b]
    first = np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)
    bodies = Bodies(**{f: (first if f == "first_sphere" else getattr(b, f)[keep_b].copy()) for f in Bodies._fields})
    spheres = Spheres(**{f: getattr(s, f)[keep_s].copy() for f in Spheres._fields})
    spheres.body[:] = new_body[spheres.body]
    walls = Walls(**{f: (getattr(w, f)[keep_s].copy() if f in WALL_HISTORY else getattr(w, f)) for f in Walls._fields})
    ns_old = s.radius.size
    npairs = int(p.start[-1])
    rows = np.repeat(np.arange(ns_old), np.diff(p.start))
    cols = p.j[:npairs]
    keep_p = keep_s[rows] & keep_s[cols]
    new_s = np.cumsum(keep_s) - 1
    ri = new_s[rows[keep_p]]
    ns = int(keep_s.sum())
    start = np.zeros(ns + 1, np.int64)
    np.cumsum(np.bincount(ri, minlength=ns), out=start[1:])
    n = int(keep_p.sum())
    pairs = empty_pairs(ns, p.j.shape[0])
    pairs.start[:] = start
    pairs.j[:n] = new_s[cols[keep_p]]
    for f in PAIR_HISTORY:
        getattr(pairs, f)[:n] = getattr(p, f)[:npairs][keep_p]
    build_transpose(pairs.start, pairs.j, pairs.tstart, pairs.tpair)
    scene.bodies, scene.spheres, scene.walls, scene.pairs = bodies, spheres, walls, pairs
    rebuild(scene)
    return int(remove.sum())


def set_material(scene: Scene, row: int, E=None, nu=None, mu=None) -> None:
    """Change a material row; contacts use it from the next step (kn, ks are computed from
    the current materials every step), and the time step is refreshed."""
    if E is not None:
        scene.mats[row, M_E] = E
    if nu is not None:
        scene.mats[row, M_NU] = nu
    if mu is not None:
        scene.mats[row, M_MU] = mu
    refresh_dt(scene)


def spatial_sort(scene: Scene, cell: float | None = None) -> None:
    """Renumber bodies (and their spheres, walls' histories and the pair list) in cell
    order, so that neighbours in space are neighbours in memory: the kernels then read
    partners from cache instead of from RAM. Contacts keep their history. Only for a
    scene whose bodies all own spheres (before a sleeper is added)."""
    b, s, w, p = scene.bodies, scene.spheres, scene.walls, scene.pairs
    nb = b.mass.size
    counts = np.diff(b.first_sphere)
    if nb == 0 or np.any(counts == 0):
        return
    if cell is None:
        cell = 4.0 * float(s.radius.max())
    ijk = np.floor((b.pos - b.pos.min(axis=0)) / cell).astype(np.int64)
    order = np.lexsort((ijk[:, 0], ijk[:, 1], ijk[:, 2]))  # z slowest, x fastest
    if np.array_equal(order, np.arange(nb)):
        return
    sphere_order = np.concatenate([np.arange(b.first_sphere[k], b.first_sphere[k + 1]) for k in order])
    new_of_old_s = np.empty_like(sphere_order)
    new_of_old_s[sphere_order] = np.arange(sphere_order.size)
    new_of_old_b = np.empty_like(order)
    new_of_old_b[order] = np.arange(nb)
    first = np.concatenate([[0], np.cumsum(counts[order])]).astype(np.int64)
    bodies = Bodies(**{f: (first if f == "first_sphere" else getattr(b, f)[order].copy()) for f in Bodies._fields})
    spheres = Spheres(**{f: getattr(s, f)[sphere_order].copy() for f in Spheres._fields})
    spheres.body[:] = new_of_old_b[spheres.body]
    walls = Walls(**{f: (getattr(w, f)[sphere_order].copy() if f in WALL_HISTORY else getattr(w, f))
                     for f in Walls._fields})  # fmt: skip
    ns = s.radius.size
    npairs = int(p.start[-1])
    rows = new_of_old_s[np.repeat(np.arange(ns), np.diff(p.start))]
    cols = new_of_old_s[p.j[:npairs]]
    flip = rows > cols
    i = np.where(flip, cols, rows)
    j = np.where(flip, rows, cols)
    sign = np.where(flip, -1.0, 1.0)  # odd history (fs, force) is stored for the row sphere
    key = np.lexsort((j, i))
    pairs = empty_pairs(ns, p.j.shape[0])
    np.cumsum(np.bincount(i, minlength=ns), out=pairs.start[1:])
    pairs.j[:npairs] = j[key]
    for f, odd in PAIR_HISTORY.items():
        old = getattr(p, f)[:npairs]
        if odd:
            old = old * sign.reshape((-1,) + (1,) * (old.ndim - 1))
        getattr(pairs, f)[:npairs] = old[key]
    build_transpose(pairs.start, pairs.j, pairs.tstart, pairs.tpair)
    scene.bodies, scene.spheres, scene.walls, scene.pairs = bodies, spheres, walls, pairs
    rebuild(scene)
