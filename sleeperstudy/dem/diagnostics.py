"""Global diagnostics: kinetic and elastic energy, contact counts."""

import numpy as np

from ._jit import auto, prange
from .contact.law import linear_stiffness
from .state import M_E, M_NU


@auto
def kinetic_energy(bodies):
    """(translational, rotational) kinetic energy [J]; rotational = 1/2 sum L_k^2 / I_k."""
    et = 0.0
    er = 0.0
    for b in prange(bodies.mass.shape[0]):
        v = bodies.vel[b]
        et += 0.5 * bodies.mass[b] * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        L = bodies.angmom[b]
        I = bodies.inertia[b]
        er += 0.5 * (L[0] * L[0] / I[0] + L[1] * L[1] / I[1] + L[2] * L[2] / I[2])
    return et, er


@auto
def pair_energy_and_count(spheres, pairs, mats):
    """(elastic energy 1/2 f_n^2/kn + 1/2 |f_s|^2/ks [J], contacts) over sphere pairs."""
    ns = spheres.radius.shape[0]
    energy = 0.0
    count = 0
    for i in prange(ns):
        mi = spheres.mat[i]
        for p in range(pairs.start[i], pairs.start[i + 1]):
            ov = pairs.overlap[p]
            if ov <= 0.0:
                continue
            j = pairs.j[p]
            mj = spheres.mat[j]
            kn, ks = linear_stiffness(
                mats[mi, M_E], spheres.radius[i], mats[mi, M_NU], mats[mj, M_E], spheres.radius[j], mats[mj, M_NU]
            )
            fs = pairs.fs[p]
            fs2 = fs[0] * fs[0] + fs[1] * fs[1] + fs[2] * fs[2]
            energy += 0.5 * kn * ov * ov + (0.5 * fs2 / ks if ks > 0.0 else 0.0)
            count += 1
    return energy, count


@auto
def wall_energy_and_count(spheres, walls, mats):
    """(elastic energy [J], contacts) over sphere-wall contacts."""
    ns = spheres.radius.shape[0]
    nw = walls.mode.shape[0]
    energy = 0.0
    count = 0
    for s in prange(ns):
        ms = spheres.mat[s]
        r = spheres.radius[s]
        for w in range(nw):
            if walls.active[w] == 0:  # a withdrawn wall's last forces are stale
                continue
            f = walls.sphere_force[s, w]
            if f[0] == 0.0 and f[1] == 0.0 and f[2] == 0.0:
                continue
            mw = walls.mat[w]
            kn, ks = linear_stiffness(mats[ms, M_E], r, mats[ms, M_NU], mats[mw, M_E], r, mats[mw, M_NU])
            h = walls.hist[s, w]
            hs2 = h[0] * h[0] + h[1] * h[1] + h[2] * h[2]
            fn = np.sqrt(max(f[0] * f[0] + f[1] * f[1] + f[2] * f[2] - hs2, 0.0))
            energy += 0.5 * fn * fn / kn + (0.5 * hs2 / ks if ks > 0.0 else 0.0)
            count += 1
    return energy, count
