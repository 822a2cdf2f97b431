"""The ballast part of a frame (io.schema.FRAME_ARRAYS): spheres, bodies, walls and every
contact of the last step, copied out of a scene for storage."""

from __future__ import annotations

import numpy as np

from . import portable


def ballast_frame(scene) -> dict[str, np.ndarray]:
    """Arrays of ``scene`` named as in ``io.schema.FRAME_ARRAYS`` (sleeper arrays excluded)."""
    sp, b = scene.spheres, scene.bodies
    out = dict(
        sphere_pos=sp.pos.copy(),
        sphere_radius=sp.radius.copy(),
        sphere_body=sp.body.astype(np.int32),
        body_pos=b.pos.copy(),
        body_quat=b.quat.copy(),
        body_vel=b.vel.copy(),
        body_omega=b.omega.copy(),
    )
    return out | _pair_contacts(scene) | _wall_contacts(scene)


def _pair_contacts(scene) -> dict[str, np.ndarray]:
    p = scene.pairs
    ns = scene.spheres.radius.shape[0]
    rows = int(p.start[ns])
    touching = np.flatnonzero(p.overlap[:rows] > 0)
    first = np.repeat(np.arange(ns, dtype=np.int32), np.diff(p.start))  # row sphere of each pair
    return dict(
        pair_spheres=np.stack([first[touching], p.j[touching].astype(np.int32)], axis=1),
        pair_force=p.force[touching].copy(),
        pair_overlap=p.overlap[touching].copy(),
    )


def _wall_contacts(scene) -> dict[str, np.ndarray]:
    w, sp = scene.walls, scene.spheres
    # the wall kernels leave zero force where a sphere does not touch (or the wall is off)
    touching = np.any(w.sphere_force != 0.0, axis=2) & (w.active[None, :] != 0)
    s, k = np.nonzero(touching)
    distance = portable.dot_rows(sp.pos[s] - w.pos[k], w.normal[k])
    return dict(
        wall_contact=np.stack([s, k], axis=1).astype(np.int32),
        wall_contact_force=w.sphere_force[s, k].copy(),
        wall_contact_overlap=sp.radius[s] - distance,
        wall_pos=w.pos.copy(),
        wall_normal=w.normal.copy(),
        wall_u=w.u.copy(),
        wall_half=w.half.copy(),
        wall_active=w.active.astype(np.int8),
    )
