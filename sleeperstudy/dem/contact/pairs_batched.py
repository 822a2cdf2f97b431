"""The pair block for the linear law, in passes so that the law runs as SIMD code over the
block's contacts (docs/benchmarks.md, "Batched kernels").

1. lists (scalar, branch-free): the distance test of every listed pair of the block's rows;
   touching pairs and opening ones (out of touch, history left) go to two lists;
2. opening pairs drop their history, as in dem.contact.pairs;
3. per batch of CHUNK contacts: geometry and law, reading every input where it lies
   (vectorised by LLVM with gather instructions: no call, no reduction, no branch that
   cannot become a select, and no argument sharing memory with the results), the results
   into the columns of a struct-of-arrays scratch, then written back (scalar);
4. the slip work summed in the order of the listed pairs (by the scatter, unless a pair opened).

Every contact goes through the same floating-point operations in the same order as in the
one-pass block, so the results are bit-identical to it (tests/unit/test_pairs_batched.py);
only where they are computed changes.
"""

import math

import numpy as np

from .._jit import inlined, jit, jit_unaliased, specialised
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

# rows of the results: force on i, new shear history, contact point, overlap, overlap ratio,
# slip and viscous work
(O_F0, O_F1, O_F2, O_S0, O_S1, O_S2, O_C0, O_C1, O_C2, O_OVL, O_RATIO, O_SLIP, O_VISC) = range(13)
N_OUT = 13
# contacts per batch: the results' row stride, a compile-time constant, so that LLVM sees the
# distance between any two result rows and needs no run-time alias checks
CHUNK = 64


@jit_unaliased
def _law_pass(k0, nc, slot, row, pj, pos, radius, sbody, smat, fs, bpos, bvel, bomega, bmass, mats, out, dt, xi):
    """Geometry and law response of contacts k0 .. k0+nc-1 (nc <= CHUNK) of the block's list
    (pair slot[k], row sphere row[k]) into the columns of ``out``: the arithmetic of
    dem.contact.pairs._pair_block's contact branch, operation for operation. Every input is
    read where it lies (LLVM vectorises the gathers: no argument shares memory with ``out``)."""
    for c in range(nc):
        # unsigned indices: numba wraps a signed index round (negative from the end) with a
        # compare and add per access, in SIMD code too (docs/architecture.md, "Unsigned indices")
        p = np.uint64(slot[k0 + c])
        i = np.uint64(row[k0 + c])
        j = np.uint64(pj[p])
        d0 = pos[j, 0] - pos[i, 0]
        d1 = pos[j, 1] - pos[i, 1]
        d2 = pos[j, 2] - pos[i, 2]
        dist = math.sqrt(d0 * d0 + d1 * d1 + d2 * d2)
        r_i = radius[i]
        r_j = radius[j]
        overlap = r_i + r_j - dist
        n0, n1, n2 = d0 / dist, d1 / dist, d2 / dist
        lever = r_i - 0.5 * overlap
        c0 = pos[i, 0] + lever * n0
        c1 = pos[i, 1] + lever * n1
        c2 = pos[i, 2] + lever * n2
        bi = np.uint64(sbody[i])
        bj = np.uint64(sbody[j])
        mi = np.uint64(smat[i])
        mj = np.uint64(smat[j])
        ma = bmass[bi]
        mb = bmass[bj]
        m_eff = ma * mb / (ma + mb)
        a0 = c0 - bpos[bi, 0]
        a1 = c1 - bpos[bi, 1]
        a2 = c2 - bpos[bi, 2]
        b0 = c0 - bpos[bj, 0]
        b1 = c1 - bpos[bj, 1]
        b2 = c2 - bpos[bj, 2]
        wi0, wi1, wi2 = bomega[bi, 0], bomega[bi, 1], bomega[bi, 2]
        wj0, wj1, wj2 = bomega[bj, 0], bomega[bj, 1], bomega[bj, 2]
        dv0 = (bvel[bi, 0] + wi1 * a2 - wi2 * a1) - (bvel[bj, 0] + wj1 * b2 - wj2 * b1)
        dv1 = (bvel[bi, 1] + wi2 * a0 - wi0 * a2) - (bvel[bj, 1] + wj2 * b0 - wj0 * b2)
        dv2 = (bvel[bi, 2] + wi0 * a1 - wi1 * a0) - (bvel[bj, 2] + wj0 * b1 - wj1 * b0)
        spin_n = 0.5 * ((wi0 + wj0) * n0 + (wi1 + wj1) * n1 + (wi2 + wj2) * n2)
        E_i, nu_i, mu_i = mats[mi, M_E], mats[mi, M_NU], mats[mi, M_MU]
        E_j, nu_j, mu_j = mats[mj, M_E], mats[mj, M_NU], mats[mj, M_MU]
        kn, ks = _stiffness(E_i, r_i, nu_i, E_j, r_j, nu_j)
        f0, f1, f2, _, s0, s1, s2, w_slip, w_visc, _ = _respond_with(
            kn, ks, mu_i, mu_j, m_eff, xi, fs[p, 0], fs[p, 1], fs[p, 2], n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt
        )
        out[O_F0 * CHUNK + c] = f0
        out[O_F1 * CHUNK + c] = f1
        out[O_F2 * CHUNK + c] = f2
        out[O_S0 * CHUNK + c] = s0
        out[O_S1 * CHUNK + c] = s1
        out[O_S2 * CHUNK + c] = s2
        out[O_C0 * CHUNK + c] = c0
        out[O_C1 * CHUNK + c] = c1
        out[O_C2 * CHUNK + c] = c2
        out[O_OVL * CHUNK + c] = overlap
        out[O_RATIO * CHUNK + c] = overlap / min(r_i, r_j)
        out[O_SLIP * CHUNK + c] = w_slip
        out[O_VISC * CHUNK + c] = w_visc


@jit
def _scatter(k0, nc, slot, p_lo, buf, slip_of, adds, fs, force, point, povl, visc, slip):
    """Results of contacts k0 .. k0+nc-1 into the pair records, each pair's slip work into
    ``slip_of`` (and ``adds``). Returns (the viscous and the slip work ``visc``, ``slip`` so
    far plus the batch's, each summed contact by contact, the batch's largest overlap ratio)."""
    worst = 0.0
    for c in range(nc):
        p = slot[k0 + c]
        slip_of[p - p_lo] = buf[(O_SLIP) * CHUNK + c]
        adds[p - p_lo] = True
        visc += buf[(O_VISC) * CHUNK + c]
        slip += buf[(O_SLIP) * CHUNK + c]
        for a in range(3):
            force[p, a] = buf[(O_F0 + a) * CHUNK + c]
            fs[p, a] = buf[(O_S0 + a) * CHUNK + c]
            point[p, a] = buf[(O_C0 + a) * CHUNK + c]
        povl[p] = buf[(O_OVL) * CHUNK + c]
        ratio = buf[(O_RATIO) * CHUNK + c]
        if ratio > worst:
            worst = ratio
    return visc, slip, worst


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
    for i_ in range(lo, hi):
        i = np.uint64(i_)  # unsigned: no wraparound code per access (see _law_pass)
        r_i = radius[i]
        xi0, xi1, xi2 = pos[i, 0], pos[i, 1], pos[i, 2]
        for p_ in range(start[i], start[i + np.uint64(1)]):
            p = np.uint64(p_)  # unsigned: no wraparound code per access (see _law_pass)
            j = np.uint64(pj[p])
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
            top = np.uint64(nopen - 1)
            slot[np.uint64(nc)] = p
            row[np.uint64(nc)] = i
            nc += touch
            slot[top] = p
            row[top] = i
            nopen -= held & (1 - touch)
    # each pair's slip work (a contact's, or the spring energy released as it opens), summed
    # in pair order as the one-pass block does (``adds``: the pair adds a term); with no pair
    # opening, pair order is the contacts' order and the scatter sums it on the way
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
    buf = np.empty(N_OUT * CHUNK)
    visc = 0.0
    slip = 0.0
    worst = 0.0
    for k0 in range(0, nc, CHUNK):
        m = min(CHUNK, nc - k0)
        # every argument but buf is only read, and buf is the block's own
        _law_pass(k0, m, slot, row, pj, pos, radius, sbody, smat, fs, bodies.pos, bodies.vel, bodies.omega,
                  bodies.mass, mats, buf, dt, xi)  # fmt: skip
        visc, slip, w = _scatter(k0, m, slot, p_lo, buf, slip_of, adds, fs, force, point, povl, visc, slip)
        worst = max(worst, w)
    if nopen < npair:
        # pairs opened: their terms interleave with the contacts', so the sum is redone in pair
        # order (the loop's branch is a coin toss per pair: taken only in these rare blocks)
        slip = 0.0
        for q in range(npair):
            if adds[q]:
                slip += slip_of[q]
    return worst, slip, visc, 0.0
