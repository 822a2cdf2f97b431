"""Per-sphere totals: pair forces gathered through the CSR rows and their transpose, plus
the analytic walls (owner-computes per sphere, so the sum order is fixed)."""

import math

from ._jit import dual, jit, pjit, prange
from .contact_law import contact_force, linear_stiffness, viscous_coefficient
from .state import M_E, M_MU, M_NU, P_DT, P_XI


@jit
def _sphere_total(s, bodies, spheres, pairs, walls, mats, dt, xi, nw):
    """Totals for sphere s; returns its largest wall overlap / R."""
    b = spheres.body[s]
    X0, X1, X2 = bodies.pos[b, 0], bodies.pos[b, 1], bodies.pos[b, 2]
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    for p in range(pairs.start[s], pairs.start[s + 1]):
        if pairs.overlap[p] > 0.0:
            g0, g1, g2 = pairs.force[p, 0], pairs.force[p, 1], pairs.force[p, 2]
            a0 = pairs.point[p, 0] - X0
            a1 = pairs.point[p, 1] - X1
            a2 = pairs.point[p, 2] - X2
            f0 += g0
            f1 += g1
            f2 += g2
            t0 += a1 * g2 - a2 * g1
            t1 += a2 * g0 - a0 * g2
            t2 += a0 * g1 - a1 * g0
    for q in range(pairs.tstart[s], pairs.tstart[s + 1]):
        p = pairs.tpair[q]
        if pairs.overlap[p] > 0.0:
            g0, g1, g2 = -pairs.force[p, 0], -pairs.force[p, 1], -pairs.force[p, 2]
            a0 = pairs.point[p, 0] - X0
            a1 = pairs.point[p, 1] - X1
            a2 = pairs.point[p, 2] - X2
            f0 += g0
            f1 += g1
            f2 += g2
            t0 += a1 * g2 - a2 * g1
            t1 += a2 * g0 - a0 * g2
            t2 += a0 * g1 - a1 * g0
    # walls
    r = spheres.radius[s]
    x0, x1, x2 = spheres.pos[s, 0], spheres.pos[s, 1], spheres.pos[s, 2]
    ms = spheres.mat[s]
    s_worst = 0.0
    for w in range(nw):
        h = walls.hist[s, w]
        e0 = x0 - walls.pos[w, 0]
        e1 = x1 - walls.pos[w, 1]
        e2 = x2 - walls.pos[w, 2]
        m0, m1, m2 = walls.normal[w, 0], walls.normal[w, 1], walls.normal[w, 2]
        d = e0 * m0 + e1 * m1 + e2 * m2
        inside = walls.active[w] != 0 and abs(d) < r
        if inside:
            u0, u1, u2 = walls.u[w, 0], walls.u[w, 1], walls.u[w, 2]
            v0 = m1 * u2 - m2 * u1
            v1 = m2 * u0 - m0 * u2
            v2 = m0 * u1 - m1 * u0
            inside = (
                abs(e0 * u0 + e1 * u1 + e2 * u2) <= walls.half[w, 0]
                and abs(e0 * v0 + e1 * v1 + e2 * v2) <= walls.half[w, 1]
            )
        if not inside:
            h[0] = 0.0
            h[1] = 0.0
            h[2] = 0.0
            walls.sphere_force[s, w, 0] = 0.0
            walls.sphere_force[s, w, 1] = 0.0
            walls.sphere_force[s, w, 2] = 0.0
            continue
        overlap = r - d
        n0, n1, n2 = -m0, -m1, -m2
        lever = r - 0.5 * overlap
        c0 = x0 + lever * n0
        c1 = x1 + lever * n1
        c2 = x2 + lever * n2
        mw = walls.mat[w]
        kn, ks = linear_stiffness(
            mats[ms, M_E], r, mats[ms, M_NU], mats[mw, M_E], r, mats[mw, M_NU]
        )
        mu = min(mats[ms, M_MU], mats[mw, M_MU])
        cn = viscous_coefficient(xi, kn, bodies.mass[b]) if xi > 0.0 else 0.0
        a0 = c0 - X0
        a1 = c1 - X1
        a2 = c2 - X2
        w0, w1, w2 = bodies.omega[b, 0], bodies.omega[b, 1], bodies.omega[b, 2]
        dv0 = bodies.vel[b, 0] + w1 * a2 - w2 * a1 - walls.vel[w, 0]
        dv1 = bodies.vel[b, 1] + w2 * a0 - w0 * a2 - walls.vel[w, 1]
        dv2 = bodies.vel[b, 2] + w0 * a1 - w1 * a0 - walls.vel[w, 2]
        spin_n = 0.5 * (w0 * n0 + w1 * n1 + w2 * n2)
        g0, g1, g2, f_n, sliding = contact_force(
            h, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, kn, ks, cn, mu, dt
        )
        walls.sphere_force[s, w, 0] = g0
        walls.sphere_force[s, w, 1] = g1
        walls.sphere_force[s, w, 2] = g2
        f0 += g0
        f1 += g1
        f2 += g2
        t0 += a1 * g2 - a2 * g1
        t1 += a2 * g0 - a0 * g2
        t2 += a0 * g1 - a1 * g0
        ratio = overlap / r
        if ratio > s_worst:
            s_worst = ratio
    spheres.force[s, 0] = f0
    spheres.force[s, 1] = f1
    spheres.force[s, 2] = f2
    spheres.torque[s, 0] = t0
    spheres.torque[s, 1] = t1
    spheres.torque[s, 2] = t2
    return s_worst


def _sphere_forces(bodies, spheres, pairs, walls, mats, params):
    """Fill spheres.force / spheres.torque (torque about the owning body's centre).

    Sphere-wall geometry: d = (x - p) . n_w, overlap = R - d for |d| < R with the centre's
    projection inside the wall's rectangle; contact normal (sphere -> wall) is -n_w,
    contact point x - n_w (R - overlap/2); both radii in kn, ks are R (PHYSICS.md sec. 3).
    Returns the largest wall overlap / R.
    """
    dt = params[P_DT]
    xi = params[P_XI]
    ns = spheres.radius.shape[0]
    nw = walls.mode.shape[0]
    worst = 0.0
    for s in prange(ns):
        worst = max(worst, _sphere_total(s, bodies, spheres, pairs, walls, mats, dt, xi, nw))
    return worst


sphere_forces, sphere_forces_serial = dual(_sphere_forces)
