"""Automatic time step from the stiffnesses present (docs/model.md sec. 6).

dt = safety * sqrt(2) * min_b min(sqrt(m_b / K_t,b), sqrt(I_min,b / K_r,b)),
K_t,b = sum of max(kn, ks) over the body's contacts (the linear law has kn >= ks; the
Hertzian laws give their tangent kn and ks at the contact's elastic overlap), K_r,b = sum of
the same |c - X_b|^2, plus ``kext`` (beam links, sleeper contacts) from other kernels.
sqrt(2): a body coupled to others has omega_max^2 <= 2 K / m (Gershgorin), and leapfrog is
stable for omega dt < 2. A body never counts less than one contact with the stiffest partner
present, so a falling cloud does not get an unbounded step.
"""

import math

import numpy as np

from ._jit import auto, jit, prange, specialised
from .contact.law import stiffness, stiffness_linear
from .contact.layer import contact_share, contact_share_linear, layer_stiffness, step_stiffness, step_stiffness_linear
from .state import FAMILY_PAIR, FAMILY_WALL, L_MODEL, M_E, M_NU, N_FAMILIES, WALL_FLOOR


@jit
def _owner_row(start, p):
    """Row i with start[i] <= p < start[i+1] (binary search)."""
    lo = 0
    hi = start.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if start[mid] <= p:
            lo = mid
        else:
            hi = mid
    return lo


@auto
def body_stiffness(bodies, spheres, pairs, walls, mats, laws, e_max, nu_max):
    """(nb, 2) translational and rotational stiffness of each body from current contacts,
    kn of each from its pair family's law (``laws`` = Scene.laws, dem.contact.law) at the
    contact's overlap; the floor takes the stiffest family."""
    nb = bodies.mass.shape[0]
    nw = walls.mode.shape[0]
    law_p = laws[FAMILY_PAIR]
    model_p = int(law_p[L_MODEL])
    law_w = laws[FAMILY_WALL]
    model_w = int(law_w[L_MODEL])
    K = np.zeros((nb, 2))
    for b in prange(nb):
        X0, X1, X2 = bodies.pos[b, 0], bodies.pos[b, 1], bodies.pos[b, 2]
        kt = bodies.kext[b, 0]
        kr = bodies.kext[b, 1]
        kt_floor = 0.0
        kr_floor = 0.0
        for s in range(bodies.first_sphere[b], bodies.first_sphere[b + 1]):
            r = spheres.radius[s]
            ms = spheres.mat[s]
            E_s = mats[ms, M_E]
            nu_s = mats[ms, M_NU]
            o0 = spheres.pos[s, 0] - X0
            o1 = spheres.pos[s, 1] - X1
            o2 = spheres.pos[s, 2] - X2
            arm = math.sqrt(o0 * o0 + o1 * o1 + o2 * o2) + r
            k1 = 0.0
            for fam in range(N_FAMILIES):
                kf, ksf = stiffness(int(laws[fam, L_MODEL]), laws[fam], E_s, r, nu_s, e_max, r, nu_max, 0.0, 0.0)
                k1 = max(k1, max(kf, ksf))
            kt_floor = max(kt_floor, k1)
            kr_floor = max(kr_floor, k1 * arm * arm)
            for side in range(2):
                lo = pairs.start[s] if side == 0 else pairs.tstart[s]
                hi = pairs.start[s + 1] if side == 0 else pairs.tstart[s + 1]
                for q in range(lo, hi):
                    p = q if side == 0 else pairs.tpair[q]
                    if pairs.overlap[p] <= 0.0:
                        continue
                    j = pairs.j[p]
                    other = j if side == 0 else _owner_row(pairs.start, p)
                    mo = spheres.mat[other]
                    kn, ks = stiffness(
                        model_p, law_p, E_s, r, nu_s, mats[mo, M_E], spheres.radius[other], mats[mo, M_NU],
                        pairs.overlap[p], pairs.damage[p],
                    )  # fmt: skip
                    kn = max(kn, ks)
                    a0 = pairs.point[p, 0] - X0
                    a1 = pairs.point[p, 1] - X1
                    a2 = pairs.point[p, 2] - X2
                    kt += kn
                    kr += kn * (a0 * a0 + a1 * a1 + a2 * a2)
            for w in range(nw):
                f0 = walls.sphere_force[s, w, 0]
                f1 = walls.sphere_force[s, w, 1]
                f2 = walls.sphere_force[s, w, 2]
                if f0 != 0.0 or f1 != 0.0 or f2 != 0.0:
                    mw = walls.mat[w]
                    d = (
                        (spheres.pos[s, 0] - walls.pos[w, 0]) * walls.normal[w, 0]
                        + (spheres.pos[s, 1] - walls.pos[w, 1]) * walls.normal[w, 1]
                        + (spheres.pos[s, 2] - walls.pos[w, 2]) * walls.normal[w, 2]
                    )
                    kn, ks = stiffness(
                        model_w, law_w, E_s, r, nu_s, mats[mw, M_E], r, mats[mw, M_NU], r - d, walls.damage[s, w]
                    )
                    kn = max(kn, ks)
                    k_mat = layer_stiffness(law_w, r) if w == WALL_FLOOR else 0.0
                    if k_mat > 0.0 and r - d > 0.0:  # the mat in series softens the floor contact
                        u = contact_share(model_w, law_w, E_s, r, nu_s, mats[mw, M_E], r, mats[mw, M_NU], r - d,
                                          walls.damage[s, w], k_mat)  # fmt: skip
                        kn = step_stiffness(model_w, law_w, E_s, r, nu_s, mats[mw, M_E], r, mats[mw, M_NU], u,
                                            walls.damage[s, w], kn, k_mat)  # fmt: skip
                    kt += kn
                    kr += kn * arm * arm
        K[b, 0] = max(kt, kt_floor)
        K[b, 1] = max(kr, kr_floor)
    return K


# for scenes none of whose laws has damage (dem.contact.law.is_linear, chosen in Python): the
# same stiffnesses without the Hertzian laws' code to compile
body_stiffness_linear = auto(
    specialised(body_stiffness.py_func, "_linear_chain", stiffness=stiffness_linear, contact_share=contact_share_linear,
                step_stiffness=step_stiffness_linear)
)  # fmt: skip


@auto
def critical_step(mass, inertia, K):
    """min over bodies of sqrt(m / K_t), sqrt(I_min / K_r) and the index of the limiting body."""
    nb = mass.shape[0]
    best = np.full(nb, np.inf)
    for b in prange(nb):
        t = np.inf
        if K[b, 0] > 0.0 and mass[b] > 0.0:
            t = math.sqrt(mass[b] / K[b, 0])
        if K[b, 1] > 0.0:
            i_min = min(inertia[b, 0], min(inertia[b, 1], inertia[b, 2]))
            t = min(t, math.sqrt(i_min / K[b, 1]))
        best[b] = t
    k = np.argmin(best) if nb > 0 else 0
    return (best[k] if nb > 0 else np.inf), k
