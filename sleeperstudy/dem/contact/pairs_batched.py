"""The pair block for the linear law, in passes so that the law runs as SIMD code over the
block's contacts (docs/benchmarks.md, "Batched kernels").

1. lists (scalar, branch-free): the distance test of every listed pair of the block's rows;
   touching pairs and opening ones (out of touch, history left) go to two lists;
2. opening pairs drop their history, as in dem.contact.pairs;
3. per batch of CHUNK contacts: their inputs copied into the columns of a struct-of-arrays
   scratch (scalar), geometry and law over the columns (vectorised by LLVM: no call, no
   reduction, no branch that cannot become a select), the results written back (scalar);
4. the slip work summed in the order of the listed pairs.

Every contact goes through the same floating-point operations in the same order as in the
one-pass block, so the results are bit-identical to it (tests/unit/test_pairs_batched.py);
only where they are computed changes.
"""

import math

import numpy as np

from .._jit import inlined, jit, specialised
from ..state import M_E, M_MU, M_NU
from . import linear
from .law import released_energy_linear

# the linear law's step inlined by numba (LLVM vectorises no loop that calls a function):
# the same functions, compiled into the loop body
_respond_with = inlined(
    specialised(
        linear.respond_with.py_func,
        "_inlined",
        viscous_coefficient=inlined(linear.viscous_coefficient.py_func),
        shear_and_normal=inlined(linear.shear_and_normal.py_func),
    )
)
_stiffness = inlined(linear.linear_stiffness.py_func)

# rows of the scratch inputs: the pair's separation and distance, both radii, sphere i's
# centre, both bodies' centres, velocities and spins, masses, materials, the shear history
(I_D0, I_D1, I_D2, I_DIST, I_RI, I_RJ, I_XI0, I_XI1, I_XI2, I_BI0, I_BI1, I_BI2, I_BJ0, I_BJ1, I_BJ2,
 I_VI0, I_VI1, I_VI2, I_WI0, I_WI1, I_WI2, I_VJ0, I_VJ1, I_VJ2, I_WJ0, I_WJ1, I_WJ2, I_MI, I_MJ,
 I_EI, I_NUI, I_MUI, I_EJ, I_NUJ, I_MUJ, I_FS0, I_FS1, I_FS2) = range(38)  # fmt: skip
N_IN = 38
# rows of the results: force on i, new shear history, contact point, overlap, overlap ratio,
# slip and viscous work
(O_F0, O_F1, O_F2, O_S0, O_S1, O_S2, O_C0, O_C1, O_C2, O_OVL, O_RATIO, O_SLIP, O_VISC) = range(13)
N_OUT = 13
# contacts per batch: the scratch's row stride, a compile-time constant, so that LLVM sees the
# distance between any input and result row and needs no run-time alias checks (with a
# run-time stride the 51 rows need too many, and it leaves the loop scalar)
CHUNK = 64


@jit
def _law_pass(nc, buf, dt, xi):
    """Geometry and law response of the nc <= CHUNK gathered contacts (input rows of ``buf``
    -> its result rows): the arithmetic of dem.contact.pairs._pair_block's contact branch,
    operation for operation."""
    for k in range(nc):
        d0 = buf[I_D0 * CHUNK + k]
        d1 = buf[I_D1 * CHUNK + k]
        d2 = buf[I_D2 * CHUNK + k]
        dist = buf[I_DIST * CHUNK + k]
        r_i = buf[I_RI * CHUNK + k]
        r_j = buf[I_RJ * CHUNK + k]
        overlap = r_i + r_j - dist
        n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
        lever = r_i - 0.5 * overlap
        c0 = buf[I_XI0 * CHUNK + k] + lever * n0
        c1 = buf[I_XI1 * CHUNK + k] + lever * n1
        c2 = buf[I_XI2 * CHUNK + k] + lever * n2
        ma = buf[I_MI * CHUNK + k]
        mb = buf[I_MJ * CHUNK + k]
        m_eff = ma * mb / (ma + mb)
        a0 = c0 - buf[I_BI0 * CHUNK + k]
        a1 = c1 - buf[I_BI1 * CHUNK + k]
        a2 = c2 - buf[I_BI2 * CHUNK + k]
        b0 = c0 - buf[I_BJ0 * CHUNK + k]
        b1 = c1 - buf[I_BJ1 * CHUNK + k]
        b2 = c2 - buf[I_BJ2 * CHUNK + k]
        wi0, wi1, wi2 = buf[I_WI0 * CHUNK + k], buf[I_WI1 * CHUNK + k], buf[I_WI2 * CHUNK + k]
        wj0, wj1, wj2 = buf[I_WJ0 * CHUNK + k], buf[I_WJ1 * CHUNK + k], buf[I_WJ2 * CHUNK + k]
        dv0 = (buf[I_VI0 * CHUNK + k] + wi1 * a2 - wi2 * a1) - (buf[I_VJ0 * CHUNK + k] + wj1 * b2 - wj2 * b1)
        dv1 = (buf[I_VI1 * CHUNK + k] + wi2 * a0 - wi0 * a2) - (buf[I_VJ1 * CHUNK + k] + wj2 * b0 - wj0 * b2)
        dv2 = (buf[I_VI2 * CHUNK + k] + wi0 * a1 - wi1 * a0) - (buf[I_VJ2 * CHUNK + k] + wj0 * b1 - wj1 * b0)
        spin_n = 0.5 * ((wi0 + wj0) * n0 + (wi1 + wj1) * n1 + (wi2 + wj2) * n2)
        E_i, nu_i, mu_i = buf[I_EI * CHUNK + k], buf[I_NUI * CHUNK + k], buf[I_MUI * CHUNK + k]
        E_j, nu_j, mu_j = buf[I_EJ * CHUNK + k], buf[I_NUJ * CHUNK + k], buf[I_MUJ * CHUNK + k]
        fs0, fs1, fs2 = buf[I_FS0 * CHUNK + k], buf[I_FS1 * CHUNK + k], buf[I_FS2 * CHUNK + k]
        kn, ks = _stiffness(E_i, r_i, nu_i, E_j, r_j, nu_j)
        f0, f1, f2, _, s0, s1, s2, w_slip, w_visc, _ = _respond_with(
            kn, ks, mu_i, mu_j, m_eff, xi, fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt
        )
        buf[(N_IN + O_F0) * CHUNK + k] = f0
        buf[(N_IN + O_F1) * CHUNK + k] = f1
        buf[(N_IN + O_F2) * CHUNK + k] = f2
        buf[(N_IN + O_S0) * CHUNK + k] = s0
        buf[(N_IN + O_S1) * CHUNK + k] = s1
        buf[(N_IN + O_S2) * CHUNK + k] = s2
        buf[(N_IN + O_C0) * CHUNK + k] = c0
        buf[(N_IN + O_C1) * CHUNK + k] = c1
        buf[(N_IN + O_C2) * CHUNK + k] = c2
        buf[(N_IN + O_OVL) * CHUNK + k] = overlap
        buf[(N_IN + O_RATIO) * CHUNK + k] = overlap / min(r_i, r_j)
        buf[(N_IN + O_SLIP) * CHUNK + k] = w_slip
        buf[(N_IN + O_VISC) * CHUNK + k] = w_visc


@jit
def _scatter(nc, buf, slot, p_lo, slip_of, adds, fs, force, point, povl):
    """Results of a batch into the pair records; each pair's slip work into ``slip_of`` (and
    ``adds``).
    Returns (viscous work, largest overlap ratio) of the batch."""
    visc = 0.0
    worst = 0.0
    for k in range(nc):
        p = slot[k]
        slip_of[p - p_lo] = buf[(N_IN + O_SLIP) * CHUNK + k]
        adds[p - p_lo] = True
        visc += buf[(N_IN + O_VISC) * CHUNK + k]
        for c in range(3):
            force[p, c] = buf[(N_IN + O_F0 + c) * CHUNK + k]
            fs[p, c] = buf[(N_IN + O_S0 + c) * CHUNK + k]
            point[p, c] = buf[(N_IN + O_C0 + c) * CHUNK + k]
        povl[p] = buf[(N_IN + O_OVL) * CHUNK + k]
        ratio = buf[(N_IN + O_RATIO) * CHUNK + k]
        if ratio > worst:
            worst = ratio
    return visc, worst


@jit
def _gather(k0, nc, slot, row, pj, pos, radius, sbody, smat, bpos, bvel, bomega, bmass, mats, fs, buf):
    """Inputs of contacts k0 .. k0+nc-1 of the block's list (pair slot[k], row sphere row[k])
    into the columns of ``buf``."""
    for c in range(nc):
        k = k0 + c
        p = slot[k]
        i = row[k]
        j = pj[p]
        bi = sbody[i]
        bj = sbody[j]
        mi = smat[i]
        mj = smat[j]
        r_i = radius[i]
        r_j = radius[j]
        d0 = pos[j, 0] - pos[i, 0]
        d1 = pos[j, 1] - pos[i, 1]
        d2 = pos[j, 2] - pos[i, 2]
        buf[I_D0 * CHUNK + c] = d0
        buf[I_D1 * CHUNK + c] = d1
        buf[I_D2 * CHUNK + c] = d2
        buf[I_DIST * CHUNK + c] = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        buf[I_RI * CHUNK + c] = r_i
        buf[I_RJ * CHUNK + c] = r_j
        for a in range(3):
            buf[(I_XI0 + a) * CHUNK + c] = pos[i, a]
            buf[(I_BI0 + a) * CHUNK + c] = bpos[bi, a]
            buf[(I_BJ0 + a) * CHUNK + c] = bpos[bj, a]
            buf[(I_VI0 + a) * CHUNK + c] = bvel[bi, a]
            buf[(I_WI0 + a) * CHUNK + c] = bomega[bi, a]
            buf[(I_VJ0 + a) * CHUNK + c] = bvel[bj, a]
            buf[(I_WJ0 + a) * CHUNK + c] = bomega[bj, a]
            buf[(I_FS0 + a) * CHUNK + c] = fs[p, a]
        buf[I_MI * CHUNK + c] = bmass[bi]
        buf[I_MJ * CHUNK + c] = bmass[bj]
        buf[I_EI * CHUNK + c] = mats[mi, M_E]
        buf[I_NUI * CHUNK + c] = mats[mi, M_NU]
        buf[I_MUI * CHUNK + c] = mats[mi, M_MU]
        buf[I_EJ * CHUNK + c] = mats[mj, M_E]
        buf[I_NUJ * CHUNK + c] = mats[mj, M_NU]
        buf[I_MUJ * CHUNK + c] = mats[mj, M_MU]


@jit
def _scatter(k0, nc, slot, p_lo, buf, slip_of, adds, fs, force, point, povl, visc):
    """Results of contacts k0 .. k0+nc-1 into the pair records, each pair's slip work into
    ``slip_of`` (and ``adds``). Returns (the viscous work ``visc`` so far plus the batch's,
    summed contact by contact, the batch's largest overlap ratio)."""
    worst = 0.0
    for c in range(nc):
        p = slot[k0 + c]
        slip_of[p - p_lo] = buf[(N_IN + O_SLIP) * CHUNK + c]
        adds[p - p_lo] = True
        visc += buf[(N_IN + O_VISC) * CHUNK + c]
        for a in range(3):
            force[p, a] = buf[(N_IN + O_F0 + a) * CHUNK + c]
            fs[p, a] = buf[(N_IN + O_S0 + a) * CHUNK + c]
            point[p, a] = buf[(N_IN + O_C0 + a) * CHUNK + c]
        povl[p] = buf[(N_IN + O_OVL) * CHUNK + c]
        ratio = buf[(N_IN + O_RATIO) * CHUNK + c]
        if ratio > worst:
            worst = ratio
    return visc, worst


@jit
def pair_block_batched(lo, hi, bodies, spheres, pairs, mats, dt, xi, model, law):
    """dem.contact.pairs._pair_block for the linear law (``LINEAR``), same arguments and
    results (largest overlap ratio, slip, viscous and plastic work)."""
    pos = spheres.pos
    radius = spheres.radius
    sbody = spheres.body
    smat = spheres.mat
    start = pairs.start
    pj = pairs.j
    fs = pairs.fs
    force = pairs.force
    point = pairs.point
    povl = pairs.overlap
    p_lo = start[lo]
    npair = start[hi] - p_lo
    # 1. the distance test of every listed pair, without a branch (touching or not is a coin
    # toss in a dense bed): touching pairs and opening ones (out of touch, history left) are
    # appended to their lists, each list in pair order
    slot = np.empty(npair, np.int64)
    row = np.empty(npair, np.int64)
    nc = 0
    nopen = npair  # opening pairs fill the same arrays from the top
    for i in range(lo, hi):
        r_i = radius[i]
        xi0, xi1, xi2 = pos[i, 0], pos[i, 1], pos[i, 2]
        for p in range(start[i], start[i + 1]):
            j = pj[p]
            d0 = pos[j, 0] - xi0
            d1 = pos[j, 1] - xi1
            d2 = pos[j, 2] - xi2
            dist2 = d0 * d0 + d1 * d1 + d2 * d2
            reach = r_i + radius[j]
            # out of contact, or touching to round-off only: as in dem.contact.pairs
            touch = int(dist2 < reach * reach) & int(reach - math.sqrt(dist2) > 0.0)
            held = int(povl[p] != 0.0) | int(fs[p, 0] != 0.0) | int(fs[p, 1] != 0.0) | int(fs[p, 2] != 0.0)
            # both entries are written, and kept if their count moves (where the two lists
            # meet, both write the same pair)
            slot[nc] = p
            row[nc] = i
            nc += touch
            slot[nopen - 1] = p
            row[nopen - 1] = i
            nopen -= held & (1 - touch)
    # each pair's slip work (a contact's, or the spring energy released as it opens), summed
    # in pair order at the end as the one-pass block does (``adds``: the pair adds a term)
    slip_of = np.empty(npair)
    adds = np.zeros(npair, np.bool_)
    # 2. opening pairs: the shear spring's energy is dissipated, the history dropped
    for k in range(npair - 1, nopen - 1, -1):
        p = slot[k]
        i = row[k]
        j = pj[p]
        fs2 = fs[p, 0] * fs[p, 0] + fs[p, 1] * fs[p, 1] + fs[p, 2] * fs[p, 2]
        mi = smat[i]
        mj = smat[j]
        slip_of[p - p_lo] = released_energy_linear(
            model, law, mats[mi, M_E], radius[i], mats[mi, M_NU], mats[mj, M_E], radius[j], mats[mj, M_NU],
            povl[p], 0.0, 0.0, fs2,
        )  # fmt: skip
        adds[p - p_lo] = True
        povl[p] = 0.0
        for a in range(3):
            force[p, a] = 0.0
            fs[p, a] = 0.0
    # 3. contacts in batches: gather, the law as SIMD code, scatter
    buf = np.empty((N_IN + N_OUT) * CHUNK)
    visc = 0.0
    worst = 0.0
    for k0 in range(0, nc, CHUNK):
        m = min(CHUNK, nc - k0)
        _gather(k0, m, slot, row, pj, pos, radius, sbody, smat, bodies.pos, bodies.vel, bodies.omega, bodies.mass,
                mats, fs, buf)  # fmt: skip
        _law_pass(m, buf, dt, xi)
        visc, w = _scatter(k0, m, slot, p_lo, buf, slip_of, adds, fs, force, point, povl, visc)
        worst = max(worst, w)
    slip = 0.0
    for q in range(npair):
        if adds[q]:
            slip += slip_of[q]
    return worst, slip, visc, 0.0
