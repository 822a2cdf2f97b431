"""Prescribed wall motion, evaluated inside the step loop from parameters."""

import math

from ._jit import jit
from .state import ALL_WALLS, NEAR_BITS, W_AMP, W_FREQ, W_T0, W_VEL, WALL_SINUSOID, WALL_VELOCITY


@jit
def move_walls(walls, t):
    """pos, vel of each wall at time t: fixed, p0 + v (t - t0), or p0 + A sin(2 pi f (t - t0))."""
    for w in range(walls.mode.shape[0]):
        mode = walls.mode[w]
        tau = t - walls.par[w, W_T0]
        for k in range(3):
            if mode == WALL_VELOCITY:
                walls.vel[w, k] = walls.par[w, W_VEL + k]
                walls.pos[w, k] = walls.p0[w, k] + walls.par[w, W_VEL + k] * tau
            elif mode == WALL_SINUSOID:
                om = 2.0 * math.pi * walls.par[w, W_FREQ]
                walls.vel[w, k] = walls.par[w, W_AMP + k] * om * math.cos(om * tau)
                walls.pos[w, k] = walls.p0[w, k] + walls.par[w, W_AMP + k] * math.sin(om * tau)
            else:
                walls.vel[w, k] = 0.0
                walls.pos[w, k] = walls.p0[w, k]


@jit
def sum_wall_forces(walls):
    """Force of the spheres on each wall (minus the walls' forces on the spheres)."""
    ns = walls.sphere_force.shape[0]
    for w in range(walls.mode.shape[0]):
        f0 = 0.0
        f1 = 0.0
        f2 = 0.0
        for s in range(ns):
            f0 -= walls.sphere_force[s, w, 0]
            f1 -= walls.sphere_force[s, w, 1]
            f2 -= walls.sphere_force[s, w, 2]
        walls.force[w, 0] = f0
        walls.force[w, 1] = f1
        walls.force[w, 2] = f2


@jit
def refresh_near_walls(spheres, walls, skin):
    """Set ``walls.near`` (the walls each sphere may touch) and ``walls.ref`` (the wall points now).

    Bit w of sphere s is set when its centre at the last neighbour rebuild (``ref_pos``) lies
    within R + skin of wall w's plane. The list stays valid while no sphere has moved more
    than skin/2 from ``ref_pos`` (the Verlet list's own condition) and no wall more than skin/2
    from ``ref`` (:func:`walls_travelled`): a sphere without the bit is then still more than R
    from the plane. Which walls are listed changes no force (an unlisted wall cannot touch),
    only which plane tests the step skips.
    """
    nw = walls.mode.shape[0]
    ref = walls.ref
    pos = walls.pos
    normal = walls.normal
    for w in range(nw):
        for k in range(3):
            ref[w, k] = pos[w, k]
    sref = spheres.ref_pos
    radius = spheres.radius
    near = walls.near
    for s in range(radius.shape[0]):
        reach = radius[s] + skin
        bits = 0
        for w in range(min(nw, NEAR_BITS)):
            d = (
                (sref[s, 0] - pos[w, 0]) * normal[w, 0]
                + (sref[s, 1] - pos[w, 1]) * normal[w, 1]
                + (sref[s, 2] - pos[w, 2]) * normal[w, 2]
            )
            if abs(d) < reach:
                bits |= 1 << w
        near[s] = ALL_WALLS if nw > NEAR_BITS else bits


@jit
def walls_travelled(walls, skin):
    """Whether some wall moved more than skin/2 since ``walls.near`` was refreshed."""
    limit = 0.25 * skin * skin
    for w in range(walls.mode.shape[0]):
        e0 = walls.pos[w, 0] - walls.ref[w, 0]
        e1 = walls.pos[w, 1] - walls.ref[w, 1]
        e2 = walls.pos[w, 2] - walls.ref[w, 2]
        if e0 * e0 + e1 * e1 + e2 * e2 > limit:
            return True
    return False


@jit
def move_walls_checked(spheres, walls, t, skin):
    """:func:`move_walls`, then refresh ``walls.near`` if a wall travelled too far for it."""
    move_walls(walls, t)
    if walls_travelled(walls, skin):
        refresh_near_walls(spheres, walls, skin)
