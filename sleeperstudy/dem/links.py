"""Cohesive 6-DOF beam links between sleeper nodes (docs/model.md sec. 4; Bourrier et al. 2013).

Stiffnesses are fixed at creation from the initial length L0 (node radius R):
``kn = E pi R^2 / L0``, ``ks = 12 E I / L0^3``, ``kr = E I / L0``, ``ktw = G J / L0`` with
``I = pi R^4 / 4``, ``J = 2 I``, ``G = E / (2 (1 + nu))``.

Forces, all in total form (no drift from accumulated increments), for link (i, j) with current
length L and unit vector n = (x_j - x_i) / L:

- normal: ``f_n = kn (L - L0)`` (tension > 0), on i ``+f_n n``;
- shear: every node carries the link direction it had at creation in its own body frame
  (``e_i``, ``e_j``); rotated by the node's current orientation these give d_i, d_j. With
  m = (d_i + d_j) / 2, the shear displacement of j relative to i is
  ``u_s = -L (m - (m . n) n)``, which linearises to ``delta_t - (L/2)(theta_i + theta_j) x n``
  (the relative transverse displacement corrected by the node rotations); on i ``+ks u_s``,
  applied at the midpoint, so both nodes get the torque ``(L/2) n x (ks u_s)``;
- bending and twist: the relative rotation beyond the creation pose, in the world frame
  ``dq = q_j (q_i0^* q_j0)^* q_i^*``, as a rotation vector phi, split into twist ``(phi . n) n`` and bending; on i
  ``+kr phi_b + ktw phi_t``, on j the opposite.

Linearised, this is exactly the Euler-Bernoulli frame element (e.g. Przemieniecki 1968,
"Theory of Matrix Structural Analysis", ch. 5): (12, 6 L, 4 L^2, 2 L^2) EI / L^3.
Yade (Law2_ScGridCoGeom_CohFrictPhys_CundallStrack) additionally scales the shear increment by
2R/L ("ratcheting" correction), about 7x softer in shear for the thesis mesh; not done here.

Cohesion (Yade CohFrictMat): limits are stresses on the link cross-section pi R^2. A tensile
normal force above ``coh_n pi R^2`` breaks the link (state 2: no interaction). A shear force
above ``coh_s pi R^2`` removes the cohesion (state 1: the link then only resists compression,
with no shear, bending or twist). The thesis uses 1e99 Pa for both (unbreakable).
"""

import math
from collections import namedtuple

import numpy as np

from ._jit import inlined, jit
from .quaternion import rotate4
from .state import (
    N_SIGNAL,
    N_TABLE_COMPONENTS,
    SIG_CONSTANT,
    SIG_FMAX,
    SIG_FMIN,
    SIG_FREQ,
    SIG_FROM,
    SIG_MODE,
    SIG_RAMP,
    SIG_T0,
    SIG_T_END,
    SIG_T_START,
    SIG_TABLE,
    SIG_TO,
    SIG_VALUE,
)

Links = namedtuple(
    "Links",
    [
        "bi",  # (nl,) int64 body of node i
        "bj",  # (nl,) int64 body of node j
        "L0",  # (nl,) [m] length at creation
        "kn",  # (nl,) [N/m]
        "ks",  # (nl,) [N/m]
        "kr",  # (nl,) [N m/rad]
        "ktw",  # (nl,) [N m/rad]
        "e_i",  # (nl, 3) unit link direction in i's body frame at creation
        "e_j",  # (nl, 3) unit link direction in j's body frame at creation
        "q0",  # (nl, 4) relative orientation q_i^* q_j at creation
        "fn_max",  # (nl,) [N] tensile limit (coh_n pi R^2)
        "fs_max",  # (nl,) [N] shear limit (coh_s pi R^2)
        "state",  # (nl,) int64: 0 cohesive, 1 cohesion lost (compression only), 2 broken
        "force",  # (nl, 3) [N] force on node i (j gets minus)
        "torque_i",  # (nl, 3) [N m] torque on node i
        "torque_j",  # (nl, 3) [N m] torque on node j
        "f_n",  # (nl,) [N] normal force, tension > 0
        "node_start",  # (nn + 1,) int64 CSR: links at each node, in increasing link index
        "node_link",  # (2 nl,) int64
        "node_side",  # (2 nl,) int64 0 if the node is the link's i, 1 if j
        "node_body",  # (nn,) int64 body index of each node
    ],
)

COHESIVE = 0
COHESION_LOST = 1
BROKEN = 2


def make_links(node_pos, node_quat, node_body, pairs, E, nu, R, coh_n=1e99, coh_s=1e99) -> Links:
    """Links for node pairs (nl, 2) (node indices), stiffnesses and frames from the current pose.

    node_pos (nn, 3) [m], node_quat (nn, 4), node_body (nn,) body index of each node.
    """
    pairs = np.ascontiguousarray(pairs, np.int64).reshape(-1, 2)
    nn = node_pos.shape[0]
    nl = pairs.shape[0]
    a, b = pairs[:, 0], pairs[:, 1]
    d = node_pos[b] - node_pos[a]
    L0 = np.linalg.norm(d, axis=1)
    if (L0 <= 0).any():
        raise ValueError(f"zero-length links {np.flatnonzero(L0 <= 0)[:10].tolist()}")
    n = d / L0[:, None]
    I = np.pi * ((R * R) * (R * R)) / 4.0  # not numpy power: its loop depends on the CPU
    G = E / (2.0 * (1.0 + nu))
    e_i = np.array([_rot_inv_np(node_quat[i], v) for i, v in zip(a, n)]).reshape(nl, 3)
    e_j = np.array([_rot_inv_np(node_quat[j], v) for j, v in zip(b, n)]).reshape(nl, 3)
    q0 = np.array([_qmul_np(_qconj_np(node_quat[i]), node_quat[j]) for i, j in zip(a, b)]).reshape(nl, 4)
    counts = np.bincount(pairs.ravel(), minlength=nn)
    start = np.zeros(nn + 1, np.int64)
    np.cumsum(counts, out=start[1:])
    key = np.concatenate([a, b])
    lk = np.concatenate([np.arange(nl), np.arange(nl)])
    side = np.concatenate([np.zeros(nl, np.int64), np.ones(nl, np.int64)])
    order = np.lexsort((lk, key))
    area = np.pi * R**2
    return Links(
        bi=np.ascontiguousarray(node_body[a], np.int64),
        bj=np.ascontiguousarray(node_body[b], np.int64),
        L0=L0,
        kn=E * area / L0,
        ks=12.0 * E * I / (L0 * L0 * L0),  # not numpy power: its loop depends on the CPU
        kr=E * I / L0,
        ktw=G * 2.0 * I / L0,
        e_i=e_i,
        e_j=e_j,
        q0=q0,
        fn_max=np.full(nl, coh_n * area),
        fs_max=np.full(nl, coh_s * area),
        state=np.zeros(nl, np.int64),
        force=np.zeros((nl, 3)),
        torque_i=np.zeros((nl, 3)),
        torque_j=np.zeros((nl, 3)),
        f_n=np.zeros(nl),
        node_start=start,
        node_link=np.ascontiguousarray(lk[order]),
        node_side=np.ascontiguousarray(side[order]),
        node_body=np.ascontiguousarray(node_body, np.int64),
    )


def _qconj_np(q):
    return np.array([q[0], -q[1], -q[2], -q[3]])


def _qmul_np(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def _rot_inv_np(q, v):
    w, x, y, z = q
    R = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    return (R * np.asarray(v, float)[:, None]).sum(axis=0)  # R.T @ v without BLAS: any CPU, same bits


@jit
def rotation_vector(w, x, y, z):
    """Rotation vector (axis * angle, angle in [0, pi]) of the unit quaternion (w, x, y, z).

    phi = v 2 asin(s) / s (s = |v|, w >= 0); below s = 0.05 (2.9 degrees, every link in
    practice) by the series 2 asin(s)/s = 2 (1 + s^2/6 + 3 s^4/40 + 5 s^6/112 + 35 s^8/1152),
    truncation < 3e-15, with no square root or division; above by 2 atan2(s, w) / s.
    """
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    s2 = x * x + y * y + z * z
    if s2 < 2.5e-3:
        f = 2.0 + s2 * (1.0 / 3.0 + s2 * (3.0 / 20.0 + s2 * (5.0 / 56.0 + s2 * (35.0 / 576.0))))
    else:
        sn = math.sqrt(s2)
        f = 2.0 * math.atan2(sn, w) / sn
    return f * x, f * y, f * z


@inlined
def shear_force(a0, a1, a2, c0, c1, c2, n0, n1, n2, ks, L):
    """Shear force on i, -ks L (m - (m.n) n), m the mean of the directions the nodes carry
    (a, c: e_i and e_j turned by the nodes' orientations)."""
    m0 = 0.5 * (a0 + c0)
    m1 = 0.5 * (a1 + c1)
    m2 = 0.5 * (a2 + c2)
    mn = m0 * n0 + m1 * n1 + m2 * n2
    return -ks * L * (m0 - mn * n0), -ks * L * (m1 - mn * n1), -ks * L * (m2 - mn * n2)


@inlined
def relative_rotation(w1, x1, y1, z1, w2, x2, y2, z2, pw, px, py, pz):
    """The relative rotation beyond the creation pose in the world frame, q2 p q1^* with
    p = q0^* (D = R_j R_rel0^T R_i^T)."""
    rw = w2 * pw - x2 * px - y2 * py - z2 * pz
    rx = w2 * px + x2 * pw + y2 * pz - z2 * py
    ry = w2 * py - x2 * pz + y2 * pw + z2 * px
    rz = w2 * pz + x2 * py - y2 * px + z2 * pw
    return (
        rw * w1 + rx * x1 + ry * y1 + rz * z1,
        -rw * x1 + rx * w1 - ry * z1 + rz * y1,
        -rw * y1 + rx * z1 + ry * w1 - rz * x1,
        -rw * z1 - rx * y1 + ry * x1 + rz * w1,
    )


@inlined
def link_moments(p0, p1, p2, n0, n1, n2, kr, ktw, fs0, fs1, fs2, L):
    """Bending and twist moment on i (kr phi_b + ktw phi_t of the rotation vector phi) and the
    shear force's moment about the link's midpoint, (L/2) n x fs."""
    pt = p0 * n0 + p1 * n1 + p2 * n2
    h = 0.5 * L
    return (
        kr * (p0 - pt * n0) + ktw * pt * n0,
        kr * (p1 - pt * n1) + ktw * pt * n1,
        kr * (p2 - pt * n2) + ktw * pt * n2,
        h * (n1 * fs2 - n2 * fs1),
        h * (n2 * fs0 - n0 * fs2),
        h * (n0 * fs1 - n1 * fs0),
    )


@jit
def link_range(lo, hi, bodies, links):
    """Forces of links lo .. hi-1 (per-link storage); returns how many changed state.

    Fused on purpose: the relative motion, the four beam springs, breakage and the node forces
    of a link in one pass, with the record unpacked once.
    """
    # unpack once: array fields read through a namedtuple inside a loop are reloaded every time
    b_pos = bodies.pos
    b_quat = bodies.quat
    l_L0 = links.L0
    l_bi = links.bi
    l_bj = links.bj
    l_e_i = links.e_i
    l_e_j = links.e_j
    l_f_n = links.f_n
    l_fn_max = links.fn_max
    l_force = links.force
    l_fs_max = links.fs_max
    l_kn = links.kn
    l_kr = links.kr
    l_ks = links.ks
    l_ktw = links.ktw
    l_q0 = links.q0
    l_state = links.state
    l_torque_i = links.torque_i
    l_torque_j = links.torque_j
    changed = 0
    for l in range(lo, hi):
        st = l_state[l]
        if st == BROKEN:
            continue
        b1 = l_bi[l]
        b2 = l_bj[l]
        dx0 = b_pos[b2, 0] - b_pos[b1, 0]
        dx1 = b_pos[b2, 1] - b_pos[b1, 1]
        dx2 = b_pos[b2, 2] - b_pos[b1, 2]
        L = math.sqrt(dx0 * dx0 + dx1 * dx1 + dx2 * dx2)
        inv_L = 1.0 / L
        n0, n1, n2 = dx0 * inv_L, dx1 * inv_L, dx2 * inv_L
        f_n = l_kn[l] * (L - l_L0[l])
        if st == COHESIVE and f_n > l_fn_max[l]:
            l_state[l] = BROKEN
            l_f_n[l] = 0.0
            for k in range(3):
                l_force[l, k] = 0.0
                l_torque_i[l, k] = 0.0
                l_torque_j[l, k] = 0.0
            changed += 1
            continue
        w1, x1, y1, z1 = b_quat[b1, 0], b_quat[b1, 1], b_quat[b1, 2], b_quat[b1, 3]
        w2, x2, y2, z2 = b_quat[b2, 0], b_quat[b2, 1], b_quat[b2, 2], b_quat[b2, 3]
        # shear: u_s = -L (m - (m.n) n), m = mean of the directions the nodes carry
        a0, a1, a2 = rotate4(w1, x1, y1, z1, l_e_i[l, 0], l_e_i[l, 1], l_e_i[l, 2])
        c0, c1, c2 = rotate4(w2, x2, y2, z2, l_e_j[l, 0], l_e_j[l, 1], l_e_j[l, 2])
        fs0, fs1, fs2 = shear_force(a0, a1, a2, c0, c1, c2, n0, n1, n2, l_ks[l], L)
        if st == COHESIVE and fs0 * fs0 + fs1 * fs1 + fs2 * fs2 > l_fs_max[l] * l_fs_max[l]:
            l_state[l] = COHESION_LOST
            st = COHESION_LOST
            changed += 1
        if st == COHESION_LOST:
            f_n = min(f_n, 0.0)
            l_f_n[l] = f_n
            l_force[l, 0] = f_n * n0
            l_force[l, 1] = f_n * n1
            l_force[l, 2] = f_n * n2
            for k in range(3):
                l_torque_i[l, k] = 0.0
                l_torque_j[l, k] = 0.0
            continue
        # relative rotation in the world frame: D = R_j R_rel0^T R_i^T, q = q2 q0^* q1^*
        pw, px, py, pz = l_q0[l, 0], -l_q0[l, 1], -l_q0[l, 2], -l_q0[l, 3]
        dw, dxq, dyq, dzq = relative_rotation(w1, x1, y1, z1, w2, x2, y2, z2, pw, px, py, pz)
        p0, p1, p2 = rotation_vector(dw, dxq, dyq, dzq)
        mb0, mb1, mb2, ms0, ms1, ms2 = link_moments(p0, p1, p2, n0, n1, n2, l_kr[l], l_ktw[l], fs0, fs1, fs2, L)
        l_f_n[l] = f_n
        l_force[l, 0] = f_n * n0 + fs0
        l_force[l, 1] = f_n * n1 + fs1
        l_force[l, 2] = f_n * n2 + fs2
        l_torque_i[l, 0] = mb0 + ms0
        l_torque_i[l, 1] = mb1 + ms1
        l_torque_i[l, 2] = mb2 + ms2
        l_torque_j[l, 0] = -mb0 + ms0
        l_torque_j[l, 1] = -mb1 + ms1
        l_torque_j[l, 2] = -mb2 + ms2
    return changed


@jit
def load_signal(t, sig):
    """Scalar load F(t) [N] of a signal record sig (N_SIGNAL,), slots named in dem.state.

    mode sig[SIG_MODE]: SIG_CONSTANT sig[SIG_VALUE]; SIG_RAMP linear from sig[SIG_FROM] at
    t = sig[SIG_T_START] to sig[SIG_TO] at t = sig[SIG_T_END], then held; SIG_CYCLIC
    ``F_min + F_a (1 - cos(2 pi f (t - t0)))`` with F_min = sig[SIG_FMIN], F_max = sig[SIG_FMAX],
    f = sig[SIG_FREQ], t0 = sig[SIG_T0] (docs/model.md sec. 7), F_min before t0. SIG_TABLE has no
    scalar value (its forces are per railhead: dem.load_table.group_force): NaN, so a caller
    that forgets the table fails loudly.
    """
    mode = int(sig[SIG_MODE])
    if mode == SIG_CONSTANT:
        return sig[SIG_VALUE]
    if mode == SIG_RAMP:
        if t <= sig[SIG_T_START]:
            return sig[SIG_FROM]
        if t >= sig[SIG_T_END]:
            return sig[SIG_TO]
        span = sig[SIG_T_END] - sig[SIG_T_START]
        return sig[SIG_FROM] + (sig[SIG_TO] - sig[SIG_FROM]) * (t - sig[SIG_T_START]) / span
    if mode == SIG_TABLE:
        return math.nan
    if t <= sig[SIG_T0]:
        return sig[SIG_FMIN]
    fa = 0.5 * (sig[SIG_FMAX] - sig[SIG_FMIN])
    return sig[SIG_FMIN] + fa * (1.0 - math.cos(2.0 * math.pi * sig[SIG_FREQ] * (t - sig[SIG_T0])))


@jit
def gather_range(lo, hi, links, fext, text, cforce, ctorque):
    """Nodes lo .. hi-1: sum of their links (CSR order) + contact reactions."""
    # unpack once: array fields read through a namedtuple inside a loop are reloaded every time
    l_force = links.force
    l_node_body = links.node_body
    l_node_link = links.node_link
    l_node_side = links.node_side
    l_node_start = links.node_start
    l_torque_i = links.torque_i
    l_torque_j = links.torque_j
    for k_ in range(lo, hi):
        k = np.uint64(k_)  # unsigned: no wraparound code per access (docs/architecture.md)
        b = np.uint64(l_node_body[k])
        f0 = cforce[k, 0]
        f1 = cforce[k, 1]
        f2 = cforce[k, 2]
        t0 = ctorque[k, 0]
        t1 = ctorque[k, 1]
        t2 = ctorque[k, 2]
        for q_ in range(l_node_start[k], l_node_start[k + np.uint64(1)]):
            q = np.uint64(q_)
            l = np.uint64(l_node_link[q])
            if l_node_side[q] == 0:
                f0 += l_force[l, 0]
                f1 += l_force[l, 1]
                f2 += l_force[l, 2]
                t0 += l_torque_i[l, 0]
                t1 += l_torque_i[l, 1]
                t2 += l_torque_i[l, 2]
            else:
                f0 -= l_force[l, 0]
                f1 -= l_force[l, 1]
                f2 -= l_force[l, 2]
                t0 += l_torque_j[l, 0]
                t1 += l_torque_j[l, 1]
                t2 += l_torque_j[l, 2]
        fext[b, 0] = f0
        fext[b, 1] = f1
        fext[b, 2] = f2
        text[b, 0] = t0
        text[b, 1] = t1
        text[b, 2] = t2


Loads = namedtuple(
    "Loads",
    [
        "node",  # (nk,) int64 loaded node (node index, not body index)
        "share",  # (nk, 3) [-] force on the node per unit signal (e.g. (0, 0, -1/4))
        "group",  # (nk,) int64 group of each entry (e.g. 0 left, 1 right railhead)
        "factor",  # (ng,) [-] signal factor of each group
        "signal",  # (N_SIGNAL,) signal record, see load_signal
        # SIG_TABLE only (dem.load_table), else empty: sample times in the table's own clock
        "table_time",  # (nt,) [s] strictly increasing
        "table_force",  # (nt, ng, N_TABLE_COMPONENTS) [N] per group: vertical, lateral (TAB_*)
    ],
)


def empty_table(groups: int = 1) -> tuple[np.ndarray, np.ndarray]:
    """(table_time, table_force) of a signal that is not tabulated."""
    return np.zeros(0), np.zeros((0, groups, N_TABLE_COMPONENTS))


def no_loads() -> Loads:
    return Loads(np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0, np.int64), np.ones(1), np.zeros(N_SIGNAL),
                 *empty_table())  # fmt: skip
