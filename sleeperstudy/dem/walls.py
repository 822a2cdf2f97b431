"""Prescribed wall motion, evaluated inside the step loop from parameters."""

import math

from ._jit import jit
from .state import W_AMP, W_FREQ, W_T0, W_VEL, WALL_SINUSOID, WALL_VELOCITY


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
