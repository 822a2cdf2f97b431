"""Ballast spheres against the PFM sleeper surface (docs/model.md sec. 3-4).

The surface is the Minkowski sum of the skeleton (PFacet triangles, their edges and nodes)
with the node radius R. A sphere (centre c, radius r) overlaps it by ``R + r - d`` where d is
its distance to the skeleton. Per sphere and step:

1. every candidate facet gives its closest point to c (Ericson 2005, "Real-Time Collision
   Detection", sec. 5.1.5) and the feature it lies on: the facet's interior, one of its edges
   (a link) or one of its corners (a node); overlapping ones are kept;
2. a feature is kept only if it is a local minimum of the distance over the whole mesh: every
   facet containing that edge or node must report the same feature (the distance is convex on
   a triangle, so a facet reporting another point proves the feature is not a minimum). On a
   flat or convex region this leaves exactly the global closest point: the same force on a
   face, a shared edge or a shared vertex, and free or convex edges (where no facet interior
   is closest) are never missed;
3. local minima whose normals are within ``theta_merge`` of a deeper one are one contact (the
   deeper wins): a sphere over a gently concave fold projects into two faces but touches one
   surface, so it gets one force, continuous across the fold. Minima with more different
   normals (a sphere in a sharp concave corner) are separate contacts, up to MAXC;
4. the contact law (dem.contact.law, family FAMILY_SLEEPER) gives the force; the shear
   spring is stored per (sphere, slot), not per element, and a new contact takes over the
   slot whose last normal is closest to its own, so the history moves with the sphere
   across faces, edges and nodes;
5. the reaction is shared by the nodes of the current feature: barycentric weights on a face,
   (1 - t, t) on an edge, 1 on a node; the moment of the force about the skeleton point
   (lever from the skeleton point to the contact point) is shared as node torques with the
   same weights, so the node forces sum to the reaction and the moments balance.

Steps 1-3 are pure geometry (dem.contact.sleeper_features); 4 and 5 are ``_match_slots``
and ``_contact_forces`` here.

Contact stiffness radii (option ``contact_radius``): ``virtual_sphere`` (R_s and the node
radius, the thesis) or ``wall_like`` (R_s for both). Ties are broken by feature key, node sums
run in candidate (sphere index) order: results do not depend on facet order or thread count.
"""

from collections import namedtuple

import numpy as np

from .._jit import dual, jit, prange

# external parameter record columns and contact-radius modes: named in dem.state
from ..state import (  # noqa: E402, F401
    FAMILY_SLEEPER,
    L_MODEL,
    M_E,
    M_MU,
    M_NU,
    N_FAMILIES,
    N_LAW,
    P_DT,
    P_E_PLASTIC,
    P_E_SLIP,
    P_E_VISC,
    P_XI,
    VIRTUAL_SPHERE,
    WALL_LIKE,
    X_COS_MERGE,
    X_E,
    X_MODE,
    X_MU,
    X_NU,
    X_RADIUS,
)
from .law import LINEAR, SCALED, released_energy, respond
from .layer import contact_share, layer_stiffness, step_stiffness
from .sleeper_features import MAXC, MAXF, closest_features, local_minima, merge_minima  # noqa: F401  (MAXF: sleeper.model)

SleeperContacts = namedtuple(
    "SleeperContacts",
    [
        "node_body",  # (nn,) int64 body of each node
        "facets",  # (nf, 3) int64 node ids
        "facet_links",  # (nf, 3) int64 link of edge k = (v_k, v_k+1)
        "links",  # (nl, 2) int64 node ids of each link
        "ext",  # (6,) E [Pa], nu, mu, mode (0 virtual sphere, 1 wall-like), R [m], cos(theta_merge)
        "skin",  # (1,) [m] candidate skin (set at rebuild)
        "ref_node_pos",  # (nn, 3) [m] node positions at the last candidate rebuild
        "n_cand",  # (1,) int64 candidate spheres
        "cand_sphere",  # (cap,) int64 candidate spheres, increasing index
        "cand_start",  # (cap + 1,) int64 CSR into cand_facet
        "cand_facet",  # (fcap,) int64
        "hist",  # (ns, MAXC, 3) [N] shear spring of each (sphere, slot)
        "hnormal",  # (ns, MAXC, 3) last normal of each slot (sphere -> sleeper)
        "hactive",  # (ns, MAXC) int64 1 if the slot holds a contact
        "hdamage",  # (ns, MAXC) [m] contact radius growth R - R0 of each slot (CDM)
        "hoverlap",  # (ns, MAXC) [m] overlap of each slot's contact at its last evaluation (with a
        # pad: the contact's share, dem.contact.layer)
        "c_nodes",  # (cap, MAXC, 3) int64 nodes sharing each contact (-1 unused)
        "c_w",  # (cap, MAXC, 3) [-] their weights
        "c_force",  # (cap, MAXC, 3) [N] force on the sleeper
        "c_torque",  # (cap, MAXC, 3) [N m] lever moment about the skeleton point, on the sleeper
        "c_point",  # (cap, MAXC, 3) [m] contact point
        "c_normal",  # (cap, MAXC, 3) sphere -> sleeper
        "c_overlap",  # (cap, MAXC) [m] > 0 in contact, 0 for an empty slot
        "c_kn",  # (cap, MAXC) [N/m] normal stiffness
        "c_key",  # (cap, MAXC) int64 feature key (type + 4 id)
        "c_sphere",  # (cap,) int64 sphere of each row at the last evaluation
        "c_count",  # (cap,) int64 contacts of each row this step (rows 0 .. c_count - 1 of c_*)
        "c_plastic",  # (cap, MAXC) [J] plastic work of each contact this step (Hertzian laws)
        "n_eval",  # (1,) int64 rows filled at the last evaluation (candidates may change after)
        "s_key",  # (cap, MAXF) int64 scratch: feature of each overlapping facet
        "s_facet",  # (cap, MAXF) int64 scratch
        "s_d",  # (cap, MAXF) scratch distances
        "s_p",  # (cap, MAXF, 3) scratch skeleton points
        "s_w",  # (cap, MAXF, 3) scratch weights
        "s_nodes",  # (cap, MAXF, 3) int64 scratch nodes
        "s_keep",  # (cap, MAXF) int64 scratch
        "cforce",  # (nn, 3) [N] ballast force on each node this step
        "ctorque",  # (nn, 3) [N m] ballast torque on each node this step
        "count",  # (1,) int64 contacts this step
        "overflow",  # (1,) int64 > 0 if a sphere had more than MAXF overlapping facets
    ],
)


@jit
def _match_slots(lo, hi, cand_sphere, s_radius, s_mat, mats, R, E_x, nu_x, wall_like, cos_merge, model, law, hactive,
                 hnormal, hist, hoverlap, hdamage, c_normal, nsel_of, slot_of, released, has_released):  # fmt: skip
    """Step 4, for candidates lo .. hi-1 (sphere s each): give each selected contact the free
    old slot with the closest normal (slot_of[ci - lo, k]), drop the springs of slots whose
    contact ended (their energy into released[ci - lo, q], flagged in has_released, for
    :func:`_contact_forces` to add to the slip work in the one-pass order), then give new
    contacts free slots."""
    taken = np.zeros(MAXC, np.int64)
    for ci in range(lo, hi):
        s = cand_sphere[ci]
        r = s_radius[s]
        ms = s_mat[s]
        E_s = mats[ms, M_E]
        nu_s = mats[ms, M_NU]
        r_x = r if wall_like else R  # the sleeper's radius in the stiffness
        nsel = nsel_of[ci - lo]
        slots = slot_of[ci - lo]
        taken[:] = 0
        slots[:] = -1
        has_released[ci - lo, :] = False
        for k in range(nsel):
            best = -1
            best_c = cos_merge
            for q in range(MAXC):
                if hactive[s, q] == 0 or taken[q]:
                    continue
                c = (
                    c_normal[ci, k, 0] * hnormal[s, q, 0]
                    + c_normal[ci, k, 1] * hnormal[s, q, 1]
                    + c_normal[ci, k, 2] * hnormal[s, q, 2]
                )
                if c > best_c:
                    best_c = c
                    best = q
            if best >= 0:
                taken[best] = 1
                slots[k] = best
        for q in range(MAXC):
            if not taken[q]:
                # a slot whose contact ended drops its shear spring: the energy is dissipated
                h2 = hist[s, q, 0] ** 2 + hist[s, q, 1] ** 2 + hist[s, q, 2] ** 2
                if h2 > 0.0:
                    released[ci - lo, q] = released_energy(
                        model, law, E_s, r, nu_s, E_x, r_x, nu_x, hoverlap[s, q], hdamage[s, q], 0.0, h2
                    )
                    has_released[ci - lo, q] = True
                hactive[s, q] = 0
                hist[s, q, 0] = 0.0
                hist[s, q, 1] = 0.0
                hist[s, q, 2] = 0.0
                hdamage[s, q] = 0.0  # separated: the damage is forgotten
                hoverlap[s, q] = 0.0
        for k in range(nsel):
            if slots[k] < 0:
                for q in range(MAXC):
                    if not taken[q]:
                        taken[q] = 1
                        slots[k] = q
                        break


@jit
def _contact_forces(lo, hi, cand_sphere, s_pos, s_radius, s_mat, mats, R, E_x, nu_x, mu_x, wall_like, dt, xi, model,
                    law, b_pos, b_vel, b_omega, b_mass, s_body, s_force, s_torque, s_plastic, node_body, s_d, s_p,
                    s_nodes, s_w, s_key, hist, hdamage, hoverlap, hactive, hnormal, c_normal, c_nodes, c_w, c_force,
                    c_torque, c_point, c_overlap, c_kn, c_key, c_sphere, c_count, c_plastic, nsel_of, sel_of,
                    slot_of, released, has_released, deferred):  # fmt: skip
    """Step 5, for candidates lo .. hi-1 (sphere s each): the law's force for each selected
    contact in its slot, added to the sphere; the reaction, its moment about the skeleton
    point, the nodes and weights that share them, the point, overlap and kn go to the c_* rows.
    Returns (largest overlap / r, slip work incl. the springs released in step 4, viscous
    work, plastic work), each summed candidate by candidate as one pass of steps 4 and 5 would.
    The forces on the spheres are added at the end (:func:`add_reactions`), or with
    ``deferred`` left to the coupled step, which adds them after the sphere totals.
    With an under-sleeper pad (law[L_LAYER] > 0) the law runs at the contact's share of the
    overlap (dem.contact.layer) and kn is the series stiffness; the force, and so the node
    shares, are the law's; the largest overlap / r is that of the contact's share.

    Fused on purpose: each contact's force, reaction and node shares in one pass, as the slot's
    data is in cache.
    """
    worst = 0.0
    slip = 0.0
    visc = 0.0
    plastic = 0.0
    damaging = model != LINEAR and model != SCALED
    for ci in range(lo, hi):
        s = cand_sphere[ci]
        c_sphere[ci] = s
        r = s_radius[s]
        x0, x1, x2 = s_pos[s, 0], s_pos[s, 1], s_pos[s, 2]
        ms = s_mat[s]
        E_s = mats[ms, M_E]
        nu_s = mats[ms, M_NU]
        mu_s = mats[ms, M_MU]
        r_x = r if wall_like else R  # the sleeper's radius in the stiffness
        nsel = nsel_of[ci - lo]
        for q in range(MAXC):
            if has_released[ci - lo, q]:
                slip += released[ci - lo, q]
        b = s_body[s]
        X0, X1, X2 = b_pos[b, 0], b_pos[b, 1], b_pos[b, 2]
        m_eff = b_mass[b]
        k_pad = layer_stiffness(law, r)
        c_count[ci] = nsel
        for k in range(nsel):
            a = sel_of[ci - lo, k]
            q = slot_of[ci - lo, k]
            n0, n1, n2 = c_normal[ci, k, 0], c_normal[ci, k, 1], c_normal[ci, k, 2]
            overlap = R + r - s_d[ci, a]
            lever = r - 0.5 * overlap
            c0 = x0 + lever * n0
            c1 = x1 + lever * n1
            c2 = x2 + lever * n2
            sp0, sp1, sp2 = s_p[ci, a, 0], s_p[ci, a, 1], s_p[ci, a, 2]
            # velocity of the sleeper at c: interpolated node motion + mean spin about the lever
            v0 = 0.0
            v1 = 0.0
            v2 = 0.0
            w0 = 0.0
            w1 = 0.0
            w2 = 0.0
            for e in range(3):
                nd = s_nodes[ci, a, e]
                c_nodes[ci, k, e] = nd
                wt = s_w[ci, a, e]
                c_w[ci, k, e] = wt
                if nd >= 0:
                    bn = node_body[nd]
                    v0 += wt * b_vel[bn, 0]
                    v1 += wt * b_vel[bn, 1]
                    v2 += wt * b_vel[bn, 2]
                    w0 += wt * b_omega[bn, 0]
                    w1 += wt * b_omega[bn, 1]
                    w2 += wt * b_omega[bn, 2]
            l0, l1, l2 = c0 - sp0, c1 - sp1, c2 - sp2
            v0 += w1 * l2 - w2 * l1
            v1 += w2 * l0 - w0 * l2
            v2 += w0 * l1 - w1 * l0
            a0, a1, a2 = c0 - X0, c1 - X1, c2 - X2
            ws0, ws1, ws2 = b_omega[b, 0], b_omega[b, 1], b_omega[b, 2]
            dv0 = b_vel[b, 0] + ws1 * a2 - ws2 * a1 - v0
            dv1 = b_vel[b, 1] + ws2 * a0 - ws0 * a2 - v1
            dv2 = b_vel[b, 2] + ws0 * a1 - ws1 * a0 - v2
            spin_n = 0.5 * ((ws0 + w0) * n0 + (ws1 + w1) * n1 + (ws2 + w2) * n2)
            u = overlap
            if k_pad > 0.0:
                u = contact_share(model, law, E_s, r, nu_s, E_x, r_x, nu_x, overlap, hdamage[s, q], k_pad)
            g0, g1, g2, f_n, h0, h1, h2, w_slip, w_visc, kn, dmg, w_plastic = respond(
                model, law, E_s, r, nu_s, mu_s, E_x, r_x, nu_x, mu_x, m_eff, xi,
                hist[s, q, 0], hist[s, q, 1], hist[s, q, 2], n0, n1, n2, dv0, dv1, dv2, spin_n, u, dt,
                hdamage[s, q],
            )  # fmt: skip
            if k_pad > 0.0:
                kn = step_stiffness(model, law, E_s, r, nu_s, E_x, r_x, nu_x, u, dmg, kn, k_pad)
            hist[s, q, 0] = h0
            hist[s, q, 1] = h1
            hist[s, q, 2] = h2
            if damaging:
                hdamage[s, q] = dmg
                hoverlap[s, q] = u
                plastic += w_plastic
            c_plastic[ci, k] = w_plastic if damaging else 0.0
            slip += w_slip
            visc += w_visc
            hactive[s, q] = 1
            hnormal[s, q, 0] = n0
            hnormal[s, q, 1] = n1
            hnormal[s, q, 2] = n2
            c_force[ci, k, 0] = -g0
            c_force[ci, k, 1] = -g1
            c_force[ci, k, 2] = -g2
            c_torque[ci, k, 0] = -(l1 * g2 - l2 * g1)
            c_torque[ci, k, 1] = -(l2 * g0 - l0 * g2)
            c_torque[ci, k, 2] = -(l0 * g1 - l1 * g0)
            c_point[ci, k, 0] = c0
            c_point[ci, k, 1] = c1
            c_point[ci, k, 2] = c2
            c_overlap[ci, k] = overlap
            c_kn[ci, k] = kn
            c_key[ci, k] = s_key[ci, a]
            ratio = u / r  # the stability guard watches the contact, not the pad's compression
            if ratio > worst:
                worst = ratio
    if not deferred:
        add_reactions(lo, hi, cand_sphere, c_count, c_force, c_point, c_plastic, damaging, s_body, b_pos, s_force,
                      s_torque, s_plastic)  # fmt: skip
    return worst, slip, visc, plastic


@jit
def _candidate_block(blk, bodies, spheres, mats, sc, dt, xi, block, model, law, deferred):
    """Contacts of candidates blk*block .. with law ``model``, ``law`` (dem.contact.law),
    one step at a time over the block's candidates; returns (their largest overlap / r,
    slip, viscous and plastic work) [-, J, J, J]."""
    R = sc.ext[X_RADIUS]
    E_x = sc.ext[X_E]
    nu_x = sc.ext[X_NU]
    mu_x = sc.ext[X_MU]
    wall_like = sc.ext[X_MODE] == WALL_LIKE
    cos_merge = sc.ext[X_COS_MERGE]
    lo = blk * block
    hi = min((blk + 1) * block, sc.n_cand[0])
    n = hi - lo
    m_of = np.empty(n, np.int64)
    nsel_of = np.empty(n, np.int64)
    sel_of = np.empty((n, MAXC), np.int64)
    slot_of = np.full((n, MAXC), -1, np.int64)
    released = np.zeros((n, MAXC))
    has_released = np.zeros((n, MAXC), np.bool_)
    s_pos = spheres.pos
    s_radius = spheres.radius
    closest_features(lo, hi, sc.cand_sphere, s_pos, s_radius, R, sc.cand_start, sc.cand_facet, sc.facets, sc.node_body,
                     sc.facet_links, sc.links, bodies.pos, sc.overflow, sc.s_key, sc.s_facet, sc.s_d, sc.s_p, sc.s_w,
                     sc.s_nodes, m_of)  # fmt: skip
    local_minima(lo, hi, m_of, sc.s_key, sc.s_facet, sc.s_keep, sc.facet_links, sc.facets)
    merge_minima(lo, hi, m_of, sc.cand_sphere, s_pos, R, cos_merge, bodies.pos, sc.node_body, sc.facets, sc.s_keep,
                 sc.s_d, sc.s_key, sc.s_p, sc.s_facet, sc.c_overlap, sc.c_nodes, sc.c_normal, sel_of,
                 nsel_of)  # fmt: skip
    _match_slots(lo, hi, sc.cand_sphere, s_radius, spheres.mat, mats, R, E_x, nu_x, wall_like, cos_merge, model, law,
                 sc.hactive, sc.hnormal, sc.hist, sc.hoverlap, sc.hdamage, sc.c_normal, nsel_of, slot_of, released,
                 has_released)  # fmt: skip
    return _contact_forces(
        lo, hi, sc.cand_sphere, s_pos, s_radius, spheres.mat, mats, R, E_x, nu_x, mu_x, wall_like, dt, xi, model, law,
        bodies.pos, bodies.vel, bodies.omega, bodies.mass, spheres.body, spheres.force, spheres.torque,
        spheres.plastic, sc.node_body, sc.s_d, sc.s_p, sc.s_nodes, sc.s_w, sc.s_key, sc.hist, sc.hdamage, sc.hoverlap,
        sc.hactive, sc.hnormal, sc.c_normal, sc.c_nodes, sc.c_w, sc.c_force, sc.c_torque, sc.c_point, sc.c_overlap,
        sc.c_kn, sc.c_key, sc.c_sphere, sc.c_count, sc.c_plastic, nsel_of, sel_of, slot_of, released, has_released,
        deferred,
    )  # fmt: skip


CAND_BLOCK = 16
# a resting sleeper has tens of candidates: waking a thread team costs more than them
SERIAL_CANDIDATES = 256


@jit
def parallel_pays(sc):
    """Whether this step's candidates are enough for the parallel twin (same results either way)."""
    return sc.n_cand[0] > SERIAL_CANDIDATES


@jit
def _scatter(sc):
    """Node reactions in candidate order (deterministic); returns the contact count."""
    cforce = sc.cforce
    ctorque = sc.ctorque
    cforce[:] = 0.0
    ctorque[:] = 0.0
    count = 0
    sc.n_eval[0] = sc.n_cand[0]
    for ci in range(sc.n_cand[0]):
        for k in range(MAXC):
            if sc.c_overlap[ci, k] <= 0.0:
                continue
            count += 1
            for e in range(3):
                nd = sc.c_nodes[ci, k, e]
                if nd < 0:
                    continue
                wt = sc.c_w[ci, k, e]
                for j in range(3):
                    cforce[nd, j] += wt * sc.c_force[ci, k, j]
                    ctorque[nd, j] += wt * sc.c_torque[ci, k, j]
    sc.count[0] = count
    return count


def _sleeper_contact_forces(bodies, spheres, mats, params, sc, laws, deferred):
    """All sphere-sleeper contacts of this step with the law of row FAMILY_SLEEPER of
    ``laws`` (Scene.laws); adds to spheres.force/torque/plastic (call after sphere_forces), or
    with ``deferred`` leaves that to :func:`add_reactions`; fills sc.cforce/ctorque/count, adds
    the contacts' dissipation to the ledger (block order).
    Returns the largest overlap / r. Callers pick the parallel twin only for more than
    SERIAL_CANDIDATES candidates (:func:`parallel_pays`)."""
    dt = params[P_DT]
    xi = params[P_XI]
    law = laws[FAMILY_SLEEPER]
    model = int(law[L_MODEL])
    nblk = (sc.n_cand[0] + CAND_BLOCK - 1) // CAND_BLOCK
    worst = 0.0
    work = np.zeros((nblk, 3))
    for blk in prange(nblk):
        w, work[blk, 0], work[blk, 1], work[blk, 2] = _candidate_block(
            blk, bodies, spheres, mats, sc, dt, xi, CAND_BLOCK, model, law, deferred
        )
        worst = max(worst, w)
    for blk in range(nblk):
        params[P_E_SLIP] += work[blk, 0]
        params[P_E_VISC] += work[blk, 1]
        params[P_E_PLASTIC] += work[blk, 2]
    _scatter(sc)
    return worst


sleeper_contact_forces, sleeper_contact_forces_serial = dual(_sleeper_contact_forces)


@jit
def reaction_rows(sc, first_sphere, nblocks, block):
    """Row range of the candidates in each block of ``block`` bodies: block c's spheres
    first_sphere[c * block] .. have rows out[c] .. out[c + 1] - 1 (candidates are in increasing
    sphere order)."""
    n = sc.n_cand[0]
    nb = first_sphere.shape[0] - 1
    out = np.empty(nblocks + 1, np.int64)
    for c in range(nblocks + 1):
        out[c] = np.searchsorted(sc.cand_sphere[:n], first_sphere[min(nb, c * block)])
    return out


@jit
def add_reactions(r0, r1, cand_sphere, c_count, c_force, c_point, c_plastic, plastic, s_body, b_pos, s_force, s_torque,
                  s_plastic):  # fmt: skip
    """The sleeper's forces on the spheres of candidate rows r0 .. r1-1, after their totals:
    what :func:`_contact_forces` adds when not deferred, operation for operation (the force is
    minus the sleeper's, its lever the contact point less the body's centre); ``plastic``:
    the sleeper's law is Hertzian."""
    for ci in range(r0, r1):
        s = cand_sphere[ci]
        b = s_body[s]
        X0, X1, X2 = b_pos[b, 0], b_pos[b, 1], b_pos[b, 2]
        for k in range(c_count[ci]):
            g0, g1, g2 = -c_force[ci, k, 0], -c_force[ci, k, 1], -c_force[ci, k, 2]
            a0, a1, a2 = c_point[ci, k, 0] - X0, c_point[ci, k, 1] - X1, c_point[ci, k, 2] - X2
            if plastic:
                s_plastic[s] += c_plastic[ci, k]
            s_force[s, 0] += g0
            s_force[s, 1] += g1
            s_force[s, 2] += g2
            s_torque[s, 0] += a1 * g2 - a2 * g1
            s_torque[s, 1] += a2 * g0 - a0 * g2
            s_torque[s, 2] += a0 * g1 - a1 * g0


@jit
def node_displacement2(bodies, sc):
    """Largest squared node displacement since the last candidate rebuild."""
    d2 = 0.0
    for k in range(sc.node_body.shape[0]):
        b = sc.node_body[k]
        e0 = bodies.pos[b, 0] - sc.ref_node_pos[k, 0]
        e1 = bodies.pos[b, 1] - sc.ref_node_pos[k, 1]
        e2 = bodies.pos[b, 2] - sc.ref_node_pos[k, 2]
        d2 = max(d2, e0 * e0 + e1 * e1 + e2 * e2)
    return d2


@jit
def find_candidates(bodies, spheres, sc, skin, cand_sphere, cand_start, cand_facet):
    """Spheres within R + r + skin of a facet's bounding box, with those facets (CSR).

    Writes at most the capacity of the output arrays; returns (spheres, facet entries)
    needed, so the caller can grow the arrays and call again.
    """
    nn = sc.node_body.shape[0]
    nf = sc.facets.shape[0]
    R = sc.ext[X_RADIUS]
    pos = bodies.pos
    lo = np.empty((nf, 3))
    hi = np.empty((nf, 3))
    glo = np.full(3, np.inf)
    ghi = np.full(3, -np.inf)
    for f in range(nf):
        for j in range(3):
            a = pos[sc.node_body[sc.facets[f, 0]], j]
            b = pos[sc.node_body[sc.facets[f, 1]], j]
            c = pos[sc.node_body[sc.facets[f, 2]], j]
            lo[f, j] = min(a, min(b, c)) - R - skin
            hi[f, j] = max(a, max(b, c)) + R + skin
            glo[j] = min(glo[j], lo[f, j])
            ghi[j] = max(ghi[j], hi[f, j])
    for k in range(nn):
        for j in range(3):
            sc.ref_node_pos[k, j] = pos[sc.node_body[k], j]
    ns = spheres.radius.shape[0]
    cap = cand_sphere.shape[0]
    fcap = cand_facet.shape[0]
    n = 0
    nfe = 0
    for s in range(ns):
        r = spheres.radius[s]
        x0, x1, x2 = spheres.pos[s, 0], spheres.pos[s, 1], spheres.pos[s, 2]
        if (
            x0 < glo[0] - r
            or x0 > ghi[0] + r
            or x1 < glo[1] - r
            or x1 > ghi[1] + r
            or x2 < glo[2] - r
            or x2 > ghi[2] + r
        ):
            continue
        first = nfe
        for f in range(nf):
            if (
                x0 >= lo[f, 0] - r
                and x0 <= hi[f, 0] + r
                and x1 >= lo[f, 1] - r
                and x1 <= hi[f, 1] + r
                and x2 >= lo[f, 2] - r
                and x2 <= hi[f, 2] + r
            ):
                if nfe < fcap:
                    cand_facet[nfe] = f
                nfe += 1
        if nfe == first:
            continue
        if n < cap:
            cand_sphere[n] = s
            cand_start[n] = first
            cand_start[n + 1] = nfe
        n += 1
    return n, nfe


@jit
def clear_history(sc, keep):
    """Reset the slots of spheres that are no longer candidates (keep: (ns,) 0/1)."""
    for s in range(sc.hactive.shape[0]):
        if keep[s] == 0:
            for q in range(MAXC):
                if sc.hactive[s, q]:
                    sc.hactive[s, q] = 0
                    sc.hist[s, q, 0] = 0.0
                    sc.hist[s, q, 1] = 0.0
                    sc.hist[s, q, 2] = 0.0
                    sc.hdamage[s, q] = 0.0
                    sc.hoverlap[s, q] = 0.0


@jit
def contact_kext(bodies, spheres, sc, kext, node_kext):
    """Time-step stiffness: links (node_kext (nn, 2)) plus the current contacts.

    Node k of a contact gets w_k kn (and w_k kn R^2 rotational), the sphere's body kn and
    kn |c - X_b|^2; other bodies keep kext = 0 (the time step's floor covers new contacts).
    """
    kext[:] = 0.0
    R = sc.ext[X_RADIUS]
    for k in range(sc.node_body.shape[0]):
        kext[sc.node_body[k], 0] = node_kext[k, 0]
        kext[sc.node_body[k], 1] = node_kext[k, 1]
    for ci in range(sc.n_eval[0]):
        s = sc.c_sphere[ci]
        b = spheres.body[s]
        for k in range(MAXC):
            if sc.c_overlap[ci, k] <= 0.0:
                continue
            kn = sc.c_kn[ci, k]
            a0 = sc.c_point[ci, k, 0] - bodies.pos[b, 0]
            a1 = sc.c_point[ci, k, 1] - bodies.pos[b, 1]
            a2 = sc.c_point[ci, k, 2] - bodies.pos[b, 2]
            kext[b, 0] += kn
            kext[b, 1] += kn * (a0 * a0 + a1 * a1 + a2 * a2)
            for e in range(3):
                nd = sc.c_nodes[ci, k, e]
                if nd >= 0:
                    kext[sc.node_body[nd], 0] += sc.c_w[ci, k, e] * kn
                    kext[sc.node_body[nd], 1] += sc.c_w[ci, k, e] * kn * R * R
