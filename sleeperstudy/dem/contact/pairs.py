"""Sphere-sphere contacts over the half Verlet list (owner-computes per row i).

Rows are processed in blocks: each block unpacks the namedtuple fields once into local
arrays (reading a field inside the pair loop costs a reference-count round trip, which
also serialises threads on the shared counter) and touches no array views.
"""

import math

import numpy as np

from .._jit import BLOCK, dual, folded, jit, prange, specialised
from ..state import FAMILY_PAIR, L_MODEL, M_E, M_MU, M_NU, P_DT, P_E_PLASTIC, P_E_SLIP, P_E_VISC, P_XI
from .law import (
    LINEAR,
    SCALED,
    _hertzian,
    is_linear,
    law_tuple,
    released_energy,
    released_energy_linear,
    respond,
    respond_linear,
)
from .pairs_batched import pair_block_batched

# False in the block compiled for the laws without damage (_pair_block_linear): its damage
# branches and the Hertzian laws' code compile away (docs/benchmarks.md: they cost the
# linear law 8 ns per sphere-step when compiled in). The linear law itself runs the batched
# twin of that block (dem.contact.pairs_batched), the scaled test double this one.
HERTZIAN = True

# False in the traversal compiled for scenes whose pair law has no damage (pair_forces_linear):
# numba prunes the branch to the Hertzian block before typing it, so a linear run neither
# compiles nor loads that block (its laws, layer iteration and damage code)
HERTZIAN_CHAIN = True


@jit
def _pair_block(lo, hi, bodies, spheres, pairs, mats, dt, xi, model, law):
    """Rows lo .. hi-1 of the Verlet list with contact law ``model`` and its record ``law``
    (dem.contact.law); returns (largest overlap ratio, slip, viscous and plastic work) [-, J, J, J].

    Fused on purpose: geometry, the law's response and the ledger of a pair in one pass over the
    Verlet rows.
    """
    pos = spheres.pos
    radius = spheres.radius
    sbody = spheres.body
    smat = spheres.mat
    bpos = bodies.pos
    bvel = bodies.vel
    bomega = bodies.omega
    bmass = bodies.mass
    start = pairs.start
    pj = pairs.j
    fs = pairs.fs
    force = pairs.force
    point = pairs.point
    povl = pairs.overlap
    pdmg = pairs.damage
    splastic = spheres.plastic
    # only the CDM keeps a damage per contact: the linear laws leave the array untouched
    damaging = HERTZIAN and model != LINEAR and model != SCALED
    law_t = law_tuple(law)  # no reference-count round trip per contact (dem.contact.law.law_tuple)
    worst = 0.0
    slip = 0.0
    visc = 0.0
    plastic = 0.0
    for i_ in range(lo, hi):
        # unsigned: no wraparound code per access (docs/architecture.md, "Unsigned indices")
        i = np.uint64(i_)
        bi = np.uint64(sbody[i])
        r_i = radius[i]
        mi = np.uint64(smat[i])
        E_i = mats[mi, M_E]
        nu_i = mats[mi, M_NU]
        mu_i = mats[mi, M_MU]
        xi0, xi1, xi2 = pos[i, 0], pos[i, 1], pos[i, 2]
        X0, X1, X2 = bpos[bi, 0], bpos[bi, 1], bpos[bi, 2]
        wi0, wi1, wi2 = bomega[bi, 0], bomega[bi, 1], bomega[bi, 2]
        vi0, vi1, vi2 = bvel[bi, 0], bvel[bi, 1], bvel[bi, 2]
        for p_ in range(start[i], start[i + np.uint64(1)]):
            p = np.uint64(p_)
            j = np.uint64(pj[p])
            r_j = radius[j]
            d0 = pos[j, 0] - xi0
            d1 = pos[j, 1] - xi1
            d2 = pos[j, 2] - xi2
            dist2 = d0 * d0 + d1 * d1 + d2 * d2
            reach = r_i + r_j
            # out of contact, or touching to round-off only (the overlap would be 0): an open
            # pair holds no force, which the sphere totals rely on (they sum every listed pair)
            if dist2 >= reach * reach or not reach - math.sqrt(dist2) > 0.0:
                if povl[p] != 0.0 or fs[p, 0] != 0.0 or fs[p, 1] != 0.0 or fs[p, 2] != 0.0:
                    # the opening contact's shear spring is dropped: its energy is dissipated
                    fs2 = fs[p, 0] * fs[p, 0] + fs[p, 1] * fs[p, 1] + fs[p, 2] * fs[p, 2]
                    mj = np.uint64(smat[j])
                    slip += released_energy(
                        model, law_t, E_i, r_i, nu_i, mats[mj, M_E], r_j, mats[mj, M_NU], povl[p], pdmg[p], 0.0, fs2
                    )
                    povl[p] = 0.0
                    if damaging:
                        pdmg[p] = 0.0  # separated: the damage is forgotten
                    for k in range(3):
                        force[p, k] = 0.0
                        fs[p, k] = 0.0
                continue
            dist = math.sqrt(dist2)
            overlap = reach - dist
            n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
            lever = r_i - 0.5 * overlap
            c0 = xi0 + lever * n0
            c1 = xi1 + lever * n1
            c2 = xi2 + lever * n2
            bj = np.uint64(sbody[j])
            mj = np.uint64(smat[j])
            ma = bmass[bi]
            mb = bmass[bj]
            m_eff = ma * mb / (ma + mb)
            # contact-point velocities from the rigid-body motion of each owner
            a0 = c0 - X0
            a1 = c1 - X1
            a2 = c2 - X2
            b0 = c0 - bpos[bj, 0]
            b1 = c1 - bpos[bj, 1]
            b2 = c2 - bpos[bj, 2]
            wj0, wj1, wj2 = bomega[bj, 0], bomega[bj, 1], bomega[bj, 2]
            dv0 = (vi0 + wi1 * a2 - wi2 * a1) - (bvel[bj, 0] + wj1 * b2 - wj2 * b1)
            dv1 = (vi1 + wi2 * a0 - wi0 * a2) - (bvel[bj, 1] + wj2 * b0 - wj0 * b2)
            dv2 = (vi2 + wi0 * a1 - wi1 * a0) - (bvel[bj, 2] + wj0 * b1 - wj1 * b0)
            spin_n = 0.5 * ((wi0 + wj0) * n0 + (wi1 + wj1) * n1 + (wi2 + wj2) * n2)
            f0, f1, f2, f_n, s0, s1, s2, w_slip, w_visc, _, dmg, w_plastic = respond(
                model, law_t, E_i, r_i, nu_i, mu_i, mats[mj, M_E], r_j, mats[mj, M_NU], mats[mj, M_MU], m_eff, xi,
                fs[p, 0], fs[p, 1], fs[p, 2], n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt,
                pdmg[p] if damaging else 0.0,
            )  # fmt: skip
            slip += w_slip
            visc += w_visc
            if damaging:
                pdmg[p] = dmg
                plastic += w_plastic
                splastic[i] += w_plastic  # where the work is done: at the row's sphere (race-free)
            fs[p, 0] = s0
            fs[p, 1] = s1
            fs[p, 2] = s2
            force[p, 0] = f0
            force[p, 1] = f1
            force[p, 2] = f2
            point[p, 0] = c0
            point[p, 1] = c1
            point[p, 2] = c2
            povl[p] = overlap
            ratio = overlap / min(r_i, r_j)
            if ratio > worst:
                worst = ratio
    return worst, slip, visc, plastic


def _pair_forces(bodies, spheres, pairs, mats, params, laws):
    """Contact force, point and overlap of every listed pair; updates shear history.

    Geometry (ScGeom): normal n = (x_j - x_i)/|x_j - x_i|, overlap = R_i + R_j - d,
    contact point x_i + (R_i - overlap/2) n. Pairs out of contact get zero force and
    lose their history. The law is row FAMILY_PAIR of ``laws`` (Scene.laws). Adds the
    dissipated energy to the ledger (params[P_E_SLIP], P_E_VISC, P_E_PLASTIC, summed in
    block order: independent of the thread count). Returns the largest overlap / min(R_i, R_j).
    """
    dt = params[P_DT]
    xi = params[P_XI]
    law = laws[FAMILY_PAIR]
    model = int(law[L_MODEL])
    hertzian = _hertzian(model)
    ns = spheres.radius.shape[0]
    nblocks = (ns + BLOCK - 1) // BLOCK
    worst = 0.0
    work = np.zeros((nblocks, 3))
    for q in prange(nblocks):
        c = folded(q, nblocks)
        lo = c * BLOCK
        hi = min(ns, lo + BLOCK)
        if HERTZIAN_CHAIN and hertzian:
            w, work[c, 0], work[c, 1], work[c, 2] = _pair_block(
                lo, hi, bodies, spheres, pairs, mats, dt, xi, model, law
            )
        elif model == LINEAR:
            w, work[c, 0], work[c, 1], work[c, 2] = pair_block_batched(
                lo, hi, bodies, spheres, pairs, mats, dt, xi, model, law
            )
        else:
            w, work[c, 0], work[c, 1], work[c, 2] = _pair_block_linear(
                lo, hi, bodies, spheres, pairs, mats, dt, xi, model, law
            )
        worst = max(worst, w)
    for c in range(nblocks):
        params[P_E_SLIP] += work[c, 0]
        params[P_E_VISC] += work[c, 1]
        params[P_E_PLASTIC] += work[c, 2]
    return worst


_pair_block_linear = jit(
    specialised(_pair_block.py_func, "_linear", HERTZIAN=False, respond=respond_linear,
                released_energy=released_energy_linear)
)  # fmt: skip
pair_forces, pair_forces_serial = dual(_pair_forces)
# for scenes whose pair law is linear or scaled (chosen in Python: dem.contact.law.is_linear)
pair_forces_linear, pair_forces_linear_serial = dual(specialised(_pair_forces, "_linear_chain", HERTZIAN_CHAIN=False))


def pair_kernels(laws):
    """(parallel, serial) pair force kernels for Scene.laws (the linear chain when it may)."""
    if is_linear(laws, FAMILY_PAIR):
        return pair_forces_linear, pair_forces_linear_serial
    return pair_forces, pair_forces_serial
