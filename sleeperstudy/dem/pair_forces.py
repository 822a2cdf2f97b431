"""Sphere-sphere contacts over the half Verlet list (owner-computes per row i)."""

import math

from ._jit import dual, jit, pjit, prange
from .contact_law import contact_force, linear_stiffness, viscous_coefficient
from .state import M_E, M_MU, M_NU, P_DT, P_XI


@jit
def _pair_row(i, bodies, spheres, pairs, mats, dt, xi):
    """Row i of the Verlet list; returns its largest overlap ratio."""
    bi = spheres.body[i]
    r_i = spheres.radius[i]
    mi = spheres.mat[i]
    xi0, xi1, xi2 = spheres.pos[i, 0], spheres.pos[i, 1], spheres.pos[i, 2]
    row_worst = 0.0
    for p in range(pairs.start[i], pairs.start[i + 1]):
        j = pairs.j[p]
        r_j = spheres.radius[j]
        d0 = spheres.pos[j, 0] - xi0
        d1 = spheres.pos[j, 1] - xi1
        d2 = spheres.pos[j, 2] - xi2
        dist2 = d0 * d0 + d1 * d1 + d2 * d2
        reach = r_i + r_j
        if dist2 >= reach * reach:
            pairs.overlap[p] = 0.0
            pairs.force[p, 0] = 0.0
            pairs.force[p, 1] = 0.0
            pairs.force[p, 2] = 0.0
            pairs.fs[p, 0] = 0.0
            pairs.fs[p, 1] = 0.0
            pairs.fs[p, 2] = 0.0
            continue
        dist = math.sqrt(dist2)
        overlap = reach - dist
        n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
        lever = r_i - 0.5 * overlap
        c0 = xi0 + lever * n0
        c1 = xi1 + lever * n1
        c2 = xi2 + lever * n2
        bj = spheres.body[j]
        mj = spheres.mat[j]
        kn, ks = linear_stiffness(
            mats[mi, M_E], r_i, mats[mi, M_NU], mats[mj, M_E], r_j, mats[mj, M_NU]
        )
        mu = min(mats[mi, M_MU], mats[mj, M_MU])
        cn = 0.0
        if xi > 0.0:
            ma = bodies.mass[bi]
            mb = bodies.mass[bj]
            cn = viscous_coefficient(xi, kn, ma * mb / (ma + mb))
        # contact-point velocities from the rigid-body motion of each owner
        a0 = c0 - bodies.pos[bi, 0]
        a1 = c1 - bodies.pos[bi, 1]
        a2 = c2 - bodies.pos[bi, 2]
        b0 = c0 - bodies.pos[bj, 0]
        b1 = c1 - bodies.pos[bj, 1]
        b2 = c2 - bodies.pos[bj, 2]
        wi0, wi1, wi2 = bodies.omega[bi, 0], bodies.omega[bi, 1], bodies.omega[bi, 2]
        wj0, wj1, wj2 = bodies.omega[bj, 0], bodies.omega[bj, 1], bodies.omega[bj, 2]
        dv0 = (bodies.vel[bi, 0] + wi1 * a2 - wi2 * a1) - (bodies.vel[bj, 0] + wj1 * b2 - wj2 * b1)
        dv1 = (bodies.vel[bi, 1] + wi2 * a0 - wi0 * a2) - (bodies.vel[bj, 1] + wj2 * b0 - wj0 * b2)
        dv2 = (bodies.vel[bi, 2] + wi0 * a1 - wi1 * a0) - (bodies.vel[bj, 2] + wj0 * b1 - wj1 * b0)
        spin_n = 0.5 * ((wi0 + wj0) * n0 + (wi1 + wj1) * n1 + (wi2 + wj2) * n2)
        f0, f1, f2, f_n, sliding = contact_force(
            pairs.fs[p], n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, kn, ks, cn, mu, dt
        )
        pairs.force[p, 0] = f0
        pairs.force[p, 1] = f1
        pairs.force[p, 2] = f2
        pairs.point[p, 0] = c0
        pairs.point[p, 1] = c1
        pairs.point[p, 2] = c2
        pairs.overlap[p] = overlap
        ratio = overlap / min(r_i, r_j)
        if ratio > row_worst:
            row_worst = ratio
    return row_worst


def _pair_forces(bodies, spheres, pairs, mats, params):
    """Contact force, point and overlap of every listed pair; updates shear history.

    Geometry (ScGeom): normal n = (x_j - x_i)/|x_j - x_i|, overlap = R_i + R_j - d,
    contact point x_i + (R_i - overlap/2) n. Pairs out of contact get zero force and
    lose their history. Returns the largest overlap / min(R_i, R_j).
    """
    dt = params[P_DT]
    xi = params[P_XI]
    worst = 0.0
    for i in prange(spheres.radius.shape[0]):
        worst = max(worst, _pair_row(i, bodies, spheres, pairs, mats, dt, xi))
    return worst


pair_forces, pair_forces_serial = dual(_pair_forces)
