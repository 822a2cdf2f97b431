"""Beds of any size for the cost-against-size bench, cut from or tiled with the bench bed.

Building a dense bed costs far more than timing it (the 27000-sphere bed takes minutes to
rain and settle; a 160000-sphere one would take hours), and the cost per sphere-step depends on
the packing (contacts and listed pairs per sphere), not on the box. So smaller beds are the
bench bed cut at an x plane and larger ones are copies of it side by side along x in a longer
box, with the same stones, material and packing.
"""

from __future__ import annotations

import numpy as np

from ..dem.state import DT_SAFETY, WALL_FLOOR, WALL_X_MAX, WALL_X_MIN, WALL_Y_MAX, WALL_Y_MIN, Bodies, Spheres
from ..scene import engine
from ..scene.assemble import box_walls, make_walls
from ..scene.edit import remove_bodies
from ..scene.engine import Scene


def _box_of(walls) -> tuple[float, float, float, int]:
    """(length, width, height, wall material) of a box made by scene.assemble.box_walls."""
    length = float(walls.p0[WALL_X_MAX, 0] - walls.p0[WALL_X_MIN, 0])
    width = float(walls.p0[WALL_Y_MAX, 1] - walls.p0[WALL_Y_MIN, 1])
    return length, width, 2.0 * float(walls.p0[WALL_X_MIN, 2]), int(walls.mat[WALL_FLOOR])


def tiled_bed(scene: Scene, copies: int) -> Scene:
    """``copies`` copies of ``scene``'s bed side by side along x, in one box as long."""
    b, s = scene.bodies, scene.spheres
    length, width, height, mat = _box_of(scene.walls)
    nb, ns = b.mass.size, s.radius.size
    shift = np.repeat((np.arange(copies) - 0.5 * (copies - 1)) * length, nb)
    pos = np.tile(b.pos, (copies, 1))
    pos[:, 0] += shift
    counts = np.tile(np.diff(b.first_sphere), copies)

    def tile(a):
        return np.tile(a, (copies,) + (1,) * (a.ndim - 1))

    fields = {f: tile(getattr(b, f)) for f in Bodies._fields}
    fields.update(pos=pos, first_sphere=np.concatenate([[0], np.cumsum(counts)]).astype(np.int64))
    bodies = Bodies(**fields)
    fields = {f: tile(getattr(s, f)) for f in Spheres._fields}
    fields["body"] = fields["body"] + np.repeat(np.arange(copies) * nb, ns)
    spheres = Spheres(**fields)
    walls = make_walls(box_walls(copies * length, width, height, mat), spheres.radius.size)
    out = engine.new_scene(bodies, spheres, walls, scene.mats.copy(), scene.params.copy(),
                           safety=float(scene.dt_info[DT_SAFETY]))  # fmt: skip
    out.laws = scene.laws.copy()
    return out


def cut_bed(scene: Scene, spheres: int) -> Scene:
    """The bodies of ``scene`` whose centres lie in the first ``spheres`` spheres' worth of x,
    with the x+ wall moved to touch the last of them."""
    order = np.argsort(scene.bodies.pos[:, 0], kind="stable")
    per_body = np.diff(scene.bodies.first_sphere)[order]
    keep = np.zeros(scene.bodies.mass.size, bool)
    keep[order[np.cumsum(per_body) <= spheres]] = True
    remove_bodies(scene, ~keep)
    reach = float((scene.spheres.pos[:, 0] + scene.spheres.radius).max())
    scene.walls.p0[WALL_X_MAX, 0] = reach
    scene.walls.pos[WALL_X_MAX, 0] = reach
    engine.rebuild(scene)
    return scene


def bed_of_size(base: Scene, spheres: int) -> Scene:
    """A bed of about ``spheres`` spheres from the bench bed ``base`` (tiled, then cut)."""
    ns = base.spheres.radius.size
    copies = max(1, -(-spheres // ns))
    scene = tiled_bed(base, copies) if copies > 1 else base
    if scene.spheres.radius.size > spheres:
        scene = cut_bed(scene, spheres)
    return scene
