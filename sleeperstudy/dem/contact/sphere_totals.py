"""Per-sphere totals: pair forces gathered through the CSR rows and their transpose, plus
the analytic walls (owner-computes per sphere, so the sum order is fixed). Blocks of
spheres unpack the namedtuple fields once (see pair_forces)."""

import math

import numpy as np

from .._jit import BLOCK, dual, folded, inlined, jit, prange, specialised
from ..state import (
    FAMILY_WALL,
    L_MODEL,
    M_E,
    M_MU,
    M_NU,
    NEAR_BITS,
    P_DT,
    P_E_PLASTIC,
    P_E_SLIP,
    P_E_VISC,
    P_E_WALLS,
    P_XI,
    WALL_FLOOR,
)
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
from .layer import contact_share, contact_share_linear, layer_stiffness

# False in the kernels compiled for the laws without damage (the *_linear twins at the end):
# their damage branches and the Hertzian laws' code compile away (see dem.contact.pairs)
HERTZIAN = True
# False in the traversals compiled for scenes whose wall law has no damage (see
# dem.contact.pairs.HERTZIAN_CHAIN)
HERTZIAN_CHAIN = True


@jit
def _add_force_and_moment(f0, f1, f2, t0, t1, t2, g0, g1, g2, a0, a1, a2):
    """(f + g, t + a x g): one contact's force g at lever a added to a sphere's totals."""
    return f0 + g0, f1 + g1, f2 + g2, t0 + (a1 * g2 - a2 * g1), t1 + (a2 * g0 - a0 * g2), t2 + (a0 * g1 - a1 * g0)


@inlined
def _gather_pairs(s, X0, X1, X2, start, tstart, tpair, pforce, ppoint):
    """Force and torque about the body centre X of sphere s's pair contacts, rows (where s
    is i) then transpose rows (where s is j, force negated).

    Inlined: LLVM left it a call per sphere (its ~40 arguments and six results passed through
    memory), which cost about a fifth of the sphere totals (docs/benchmarks.md)."""
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    t0 = 0.0
    t1 = 0.0
    t2 = 0.0
    s1 = s + np.uint64(1)  # stays unsigned (numba 0.68 types uint64 + int64 as a signed int64)
    for side in range(2):
        q_lo = start[s] if side == 0 else tstart[s]
        q_hi = start[s1] if side == 0 else tstart[s1]
        sign = 1.0 if side == 0 else -1.0
        for q in range(q_lo, q_hi):
            # no test for contact: a listed pair out of contact holds a zero force (set when
            # it opens), and summing its zeros is cheaper than a branch that is taken half
            # the time at random
            p = np.uint64(q) if side == 0 else np.uint64(tpair[np.uint64(q)])  # unsigned: no wraparound code
            g0 = sign * pforce[p, 0]
            g1 = sign * pforce[p, 1]
            g2 = sign * pforce[p, 2]
            a0 = ppoint[p, 0] - X0
            a1 = ppoint[p, 1] - X1
            a2 = ppoint[p, 2] - X2
            f0, f1, f2, t0, t1, t2 = _add_force_and_moment(f0, f1, f2, t0, t1, t2, g0, g1, g2, a0, a1, a2)
    return f0, f1, f2, t0, t1, t2


def _wall_contact(w, r, x0, x1, x2, X0, X1, X2, mat_s, wall, mat_w, body, old, dt, xi, model, law):
    """Contact of a sphere (centre x, radius r, its body at X) with wall w, on scalars only.

    mat_s = (E, nu, mu) of the sphere, mat_w those of the wall; wall = (active, point (3),
    normal (3), u (3), half extents (2), velocity (3)); body = (velocity (3), spin (3), mass);
    old = the contact's history (shear spring (3), force (3), damage). Returns (in contact,
    force g on the sphere, lever a = c - X, overlap / r (with a mat: the contact's share), slip
    work, viscous work, work of the wall, plastic work, new history) [-, N, m, -, J, J, J, J];
    a contact that opens drops its shear spring as slip work and forgets its damage. With an
    under-ballast mat (law[L_LAYER] > 0) the floor (wall WALL_FLOOR) is a bedding in series
    with each of its contacts: the law runs at the contact's share of the overlap
    (dem.contact.layer).

    Inlined into sphere_block by numba (``inlined`` below), which reads and writes the arrays:
    an array passed into an inlined function costs a reference-count round trip (two atomic
    operations) per call, and the 14 arrays this took before cost about 140 ns per wall
    contact (docs/benchmarks.md)."""
    damaging = HERTZIAN and model != LINEAR and model != SCALED
    E_s, nu_s, mu_s = mat_s
    E_w, nu_w, mu_w = mat_w
    active, p0, p1, p2, m0, m1, m2, u0, u1, u2, half0, half1, vw0, vw1, vw2 = wall
    bv0, bv1, bv2, w0, w1, w2, mass = body
    oh0, oh1, oh2, of0, of1, of2, odmg = old
    held = of0 != 0.0 or of1 != 0.0 or of2 != 0.0 or oh0 != 0.0
    if active == 0:
        if held:
            oh0 = oh1 = oh2 = of0 = of1 = of2 = 0.0
        if damaging:
            odmg = 0.0
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (oh0, oh1, oh2, of0, of1, of2, odmg)
    e0 = x0 - p0
    e1 = x1 - p1
    e2 = x2 - p2
    d = e0 * m0 + e1 * m1 + e2 * m2
    inside = abs(d) < r
    # contact normal (sphere centre -> contact) and overlap: the face's -m in front of it
    n0, n1, n2 = -m0, -m1, -m2
    overlap = r - d
    if inside:
        v0 = m1 * u2 - m2 * u1
        v1 = m2 * u0 - m0 * u2
        v2 = m0 * u1 - m1 * u0
        a = e0 * u0 + e1 * u1 + e2 * u2
        c = e0 * v0 + e1 * v1 + e2 * v2
        if abs(a) > half0 or abs(c) > half1 or d < 0.0:
            # A wall is a rectangle, solid on both sides: beside it (its centre does not project
            # into it) a sphere touches the nearest point of its rim, behind it the face from
            # there. Box walls and the whole-bed plate reach past the box, so their spheres
            # never get here in a run that keeps its overlaps below max_overlap; the rail-seat
            # plates (docs/tamping.md) need it where stones beside a plate meet its edges.
            a = min(max(a, -half0), half0)
            c = min(max(c, -half1), half1)
            q0 = a * u0 + c * v0 - e0  # centre -> nearest point of the rectangle
            q1 = a * u1 + c * v1 - e1
            q2 = a * u2 + c * v2 - e2
            dist = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2)
            inside = 0.0 < dist < r
            if inside:
                n0, n1, n2 = q0 / dist, q1 / dist, q2 / dist
                overlap = r - dist
    if not inside:
        released = 0.0
        if held:
            # the opening contact's shear spring is dropped: its energy is dissipated
            h2 = oh0 * oh0 + oh1 * oh1 + oh2 * oh2
            f2 = of0 * of0 + of1 * of1 + of2 * of2
            f_n = math.sqrt(max(f2 - h2, 0.0)) if damaging else 0.0
            dmg = odmg if damaging else 0.0
            released = released_energy(model, law, E_s, r, nu_s, E_w, r, nu_w, 0.0, dmg, f_n, h2)
            oh0 = oh1 = oh2 = of0 = of1 = of2 = 0.0
        if damaging:
            odmg = 0.0  # separated: the damage is forgotten
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, released, 0.0, 0.0, 0.0, (oh0, oh1, oh2, of0, of1, of2, odmg)
    lever = r - 0.5 * overlap
    c0 = x0 + lever * n0
    c1 = x1 + lever * n1
    c2 = x2 + lever * n2
    a0 = c0 - X0
    a1 = c1 - X1
    a2 = c2 - X2
    dv0 = bv0 + w1 * a2 - w2 * a1 - vw0
    dv1 = bv1 + w2 * a0 - w0 * a2 - vw1
    dv2 = bv2 + w0 * a1 - w1 * a0 - vw2
    spin_n = 0.5 * (w0 * n0 + w1 * n1 + w2 * n2)
    u = overlap
    if w == WALL_FLOOR:
        k_mat = layer_stiffness(law, r)
        if k_mat > 0.0:
            u = contact_share(model, law, E_s, r, nu_s, E_w, r, nu_w, overlap, odmg if damaging else 0.0, k_mat)
    g0, g1, g2, f_n, h0, h1, h2, w_slip, w_visc, _, dmg, w_plastic = respond(
        model, law, E_s, r, nu_s, mu_s, E_w, r, nu_w, mu_w, mass, xi,
        oh0, oh1, oh2, n0, n1, n2, dv0, dv1, dv2, spin_n, u, dt, odmg if damaging else 0.0,
    )  # fmt: skip
    if damaging:
        odmg = dmg
    # the wall's contact point moves with the wall: power g . v_wall
    wall_work = (g0 * vw0 + g1 * vw1 + g2 * vw2) * dt
    # the stability guard watches the stones' own overlap, not a mat's (physical) compression
    return (True, g0, g1, g2, a0, a1, a2, u / r, w_slip, w_visc, wall_work, w_plastic,
            (h0, h1, h2, g0, g1, g2, odmg))  # fmt: skip


_wall_contact_py = _wall_contact
_wall_contact = inlined(_wall_contact)


@jit
def sphere_block(lo, hi, bodies, spheres, pairs, walls, mats, dt, xi, model, law):
    """Totals for spheres lo .. hi-1 with wall law ``model``, ``law`` (dem.contact.law);
    returns (largest wall overlap / R, slip work, viscous work, work done by the walls,
    plastic work) of their wall contacts [-, J, J, J, J]."""
    bpos = bodies.pos
    bvel = bodies.vel
    bomega = bodies.omega
    bmass = bodies.mass
    sbody = spheres.body
    radius = spheres.radius
    smat = spheres.mat
    pos = spheres.pos
    sforce = spheres.force
    storque = spheres.torque
    start = pairs.start
    tstart = pairs.tstart
    tpair = pairs.tpair
    pforce = pairs.force
    ppoint = pairs.point
    wpos = walls.pos
    wvel = walls.vel
    wnormal = walls.normal
    wu = walls.u
    whalf = walls.half
    wmat = walls.mat
    wactive = walls.active
    hist = walls.hist
    wsf = walls.sphere_force
    wnear = walls.near
    wdmg = walls.damage
    splastic = spheres.plastic
    nw = wactive.shape[0]
    damaging = HERTZIAN and model != LINEAR and model != SCALED
    law_t = law_tuple(law)  # no reference-count round trip per wall contact (dem.contact.law.law_tuple)
    worst = 0.0
    slip = 0.0
    visc = 0.0
    wall_work = 0.0
    plastic = 0.0
    for s_ in range(lo, hi):
        s = np.uint64(s_)  # unsigned: no wraparound code per access (docs/architecture.md)
        b = np.uint64(sbody[s])
        X0, X1, X2 = bpos[b, 0], bpos[b, 1], bpos[b, 2]
        f0, f1, f2, t0, t1, t2 = _gather_pairs(s, X0, X1, X2, start, tstart, tpair, pforce, ppoint)
        # walls
        r = radius[s]
        x0, x1, x2 = pos[s, 0], pos[s, 1], pos[s, 2]
        ms = smat[s]
        E_s = mats[ms, M_E]
        nu_s = mats[ms, M_NU]
        mu_s = mats[ms, M_MU]
        near = wnear[s]
        for w in range(nw if near != 0 else 0):
            if w < NEAR_BITS and not (near >> w) & 1:
                continue  # out of reach until walls.near is refreshed (dem.walls)
            if (
                wsf[s, w, 0] == 0.0
                and wsf[s, w, 1] == 0.0
                and wsf[s, w, 2] == 0.0
                and hist[s, w, 0] == 0.0
                and (not HERTZIAN or wdmg[s, w] == 0.0)
            ):
                # no history to drop, and out of touch (a withdrawn wall, or the centre a radius or
                # more from the wall's plane, where neither its face nor its rim can be reached):
                # _wall_contact would change nothing, and passing it its arrays costs more than
                # this test (most near walls are not touched)
                d = ((x0 - wpos[w, 0]) * wnormal[w, 0] + (x1 - wpos[w, 1]) * wnormal[w, 1]
                     + (x2 - wpos[w, 2]) * wnormal[w, 2])  # fmt: skip
                if wactive[w] == 0 or not abs(d) < r:
                    continue
            mw = wmat[w]
            touch, g0, g1, g2, a0, a1, a2, ratio, w_slip, w_visc, w_work, w_plastic, new = _wall_contact(
                w, r, x0, x1, x2, X0, X1, X2, (E_s, nu_s, mu_s),
                (wactive[w], wpos[w, 0], wpos[w, 1], wpos[w, 2], wnormal[w, 0], wnormal[w, 1], wnormal[w, 2],
                 wu[w, 0], wu[w, 1], wu[w, 2], whalf[w, 0], whalf[w, 1], wvel[w, 0], wvel[w, 1], wvel[w, 2]),
                (mats[mw, M_E], mats[mw, M_NU], mats[mw, M_MU]),
                (bvel[b, 0], bvel[b, 1], bvel[b, 2], bomega[b, 0], bomega[b, 1], bomega[b, 2], bmass[b]),
                (hist[s, w, 0], hist[s, w, 1], hist[s, w, 2], wsf[s, w, 0], wsf[s, w, 1], wsf[s, w, 2], wdmg[s, w]),
                dt, xi, model, law_t,
            )  # fmt: skip
            for k in range(3):
                hist[s, w, k] = new[k]
                wsf[s, w, k] = new[3 + k]
            if damaging:
                wdmg[s, w] = new[6]
            slip += w_slip
            if not touch:
                continue
            visc += w_visc
            wall_work += w_work
            plastic += w_plastic
            if w_plastic != 0.0:
                splastic[s] += w_plastic
            f0, f1, f2, t0, t1, t2 = _add_force_and_moment(f0, f1, f2, t0, t1, t2, g0, g1, g2, a0, a1, a2)
            if ratio > worst:
                worst = ratio
        sforce[s, 0] = f0
        sforce[s, 1] = f1
        sforce[s, 2] = f2
        storque[s, 0] = t0
        storque[s, 1] = t1
        storque[s, 2] = t2
    return worst, slip, visc, wall_work, plastic


def _sphere_forces(bodies, spheres, pairs, walls, mats, params, laws):
    """Fill spheres.force / spheres.torque (torque about the owning body's centre).

    Sphere-wall geometry: d = (x - p) . n_w, overlap = R - d for |d| < R with the centre's
    projection inside the wall's rectangle; contact normal (sphere -> wall) is -n_w,
    contact point x - n_w (R - overlap/2); both radii in kn, ks are R (docs/model.md sec. 3).
    The law is row FAMILY_WALL of ``laws`` (Scene.laws). Adds the wall contacts'
    dissipation and the walls' work to the ledger (block order). Returns the largest wall
    overlap / R.
    """
    dt = params[P_DT]
    xi = params[P_XI]
    law = laws[FAMILY_WALL]
    model = int(law[L_MODEL])
    hertzian = _hertzian(model)
    ns = spheres.radius.shape[0]
    nblocks = (ns + BLOCK - 1) // BLOCK
    worst = 0.0
    work = np.zeros((nblocks, 4))
    for q in prange(nblocks):
        c = folded(q, nblocks)
        lo = c * BLOCK
        hi = min(ns, lo + BLOCK)
        if HERTZIAN_CHAIN and hertzian:
            w, work[c, 0], work[c, 1], work[c, 2], work[c, 3] = sphere_block(
                lo, hi, bodies, spheres, pairs, walls, mats, dt, xi, model, law
            )
        else:
            w, work[c, 0], work[c, 1], work[c, 2], work[c, 3] = sphere_block_linear(
                lo, hi, bodies, spheres, pairs, walls, mats, dt, xi, model, law
            )
        worst = max(worst, w)
    for c in range(nblocks):
        params[P_E_SLIP] += work[c, 0]
        params[P_E_VISC] += work[c, 1]
        params[P_E_WALLS] += work[c, 2]
        params[P_E_PLASTIC] += work[c, 3]
    return worst


_wall_contact_linear = inlined(
    specialised(_wall_contact_py, "_linear", HERTZIAN=False, respond=respond_linear,
                released_energy=released_energy_linear, contact_share=contact_share_linear)
)  # fmt: skip
sphere_block_linear = jit(specialised(sphere_block.py_func, "_linear", _wall_contact=_wall_contact_linear))
sphere_forces, sphere_forces_serial = dual(_sphere_forces)
sphere_forces_linear, sphere_forces_linear_serial = dual(
    specialised(_sphere_forces, "_linear_chain", HERTZIAN_CHAIN=False)
)


def sphere_kernels(laws):
    """(parallel, serial) sphere total kernels for Scene.laws (the linear chain when it may)."""
    if is_linear(laws, FAMILY_WALL):
        return sphere_forces_linear, sphere_forces_linear_serial
    return sphere_forces, sphere_forces_serial
