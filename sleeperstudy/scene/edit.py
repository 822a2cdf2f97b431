"""Edits between chunks: remove bodies (trimming), change a material (vectorised numpy)."""

from __future__ import annotations

import numpy as np

from ..dem.state import Bodies, Pairs, Spheres, Walls
from .engine import Scene, refresh_dt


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
    walls = Walls(**{f: (getattr(w, f)[keep_s].copy() if f in ("hist", "sphere_force") else getattr(w, f)) for f in Walls._fields})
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
    cap = p.j.shape[0]
    pairs = Pairs(
        start=start,
        j=np.zeros(cap, np.int64),
        fs=np.zeros((cap, 3)),
        force=np.zeros((cap, 3)),
        point=np.zeros((cap, 3)),
        overlap=np.zeros(cap),
        tstart=np.zeros(ns + 1, np.int64),
        tpair=np.zeros(cap, np.int64),
    )
    pairs.j[:n] = new_s[cols[keep_p]]
    for f in ("fs", "force", "point", "overlap"):
        getattr(pairs, f)[:n] = getattr(p, f)[:npairs][keep_p]
    from ..dem.neighbours import build_transpose

    build_transpose(pairs.start, pairs.j, pairs.tstart, pairs.tpair)
    scene.bodies, scene.spheres, scene.walls, scene.pairs = bodies, spheres, walls, pairs
    from .engine import rebuild

    rebuild(scene)
    return int(remove.sum())


def set_material(scene: Scene, row: int, E=None, nu=None, mu=None) -> None:
    """Change a material row; contacts use it from the next step (kn, ks are computed from
    the current materials every step), and the time step is refreshed."""
    if E is not None:
        scene.mats[row, 0] = E
    if nu is not None:
        scene.mats[row, 1] = nu
    if mu is not None:
        scene.mats[row, 2] = mu
    refresh_dt(scene)
