"""The link law in passes, so that it runs as SIMD code over batches of links
(docs/benchmarks.md, "Batched kernels"; the one-pass law is dem.links.link_range).

1. once per step loop: the links' constants (stiffnesses, lengths, limits, creation frames)
   into a struct-of-arrays table, CHUNK links per block of rows (:func:`link_constants`);
2. per step and batch of CHUNK links: the nodes' positions and orientations copied into the
   columns of a scratch (scalar), the law over the columns (vectorised by LLVM: inlined
   callees, no branch that cannot become a select), the results written back (scalar).

The SIMD pass assumes the common case: a cohesive link that neither breaks nor loses its
cohesion, and whose relative rotation is small enough for the series of
dem.links.rotation_vector. A link outside it is flagged and recomputed by the one-pass law,
so every link goes through the same floating-point operations in the same order as in
dem.links.link_range, and the results are bit-identical to it (tests/unit/test_links_batched.py).
"""

import math

import numpy as np

from ._jit import inlined, jit
from .links import COHESIVE, link_moments, link_range, relative_rotation, shear_force
from .quaternion import rotate4

_rotate4 = inlined(rotate4.py_func)

# links per batch: the row stride of both tables, a compile-time constant, so that LLVM sees
# the distance between any two rows and needs no run-time alias check between them
CHUNK = 64

# constant rows: stiffnesses and rest length, the two limits, the creation directions in the
# nodes' frames, the conjugate of the creation's relative orientation
(C_KN, C_L0, C_KS, C_KR, C_KTW, C_FN_MAX, C_FS_MAX, C_EI0, C_EI1, C_EI2, C_EJ0, C_EJ1, C_EJ2,
 C_PW, C_PX, C_PY, C_PZ) = range(17)  # fmt: skip
N_CONST = 17
# scratch inputs: separation of the nodes, both orientations, the link's state
(I_DX0, I_DX1, I_DX2, I_W1, I_X1, I_Y1, I_Z1, I_W2, I_X2, I_Y2, I_Z2, I_STATE) = range(12)
N_IN = 12
# scratch results: normal force, force on i, torques on i and j, and 1 where the one-pass law
# must redo the link
(O_FN, O_F0, O_F1, O_F2, O_TI0, O_TI1, O_TI2, O_TJ0, O_TJ1, O_TJ2, O_SLOW) = range(11)
N_OUT = 11
# below this squared sine of the half angle dem.links.rotation_vector uses its series
SERIES_S2 = 2.5e-3


@jit
def link_constants(links):
    """The constant rows of every link, batch after batch (links.bi.size rounded up to CHUNK
    columns; the padding repeats the last link, as the gathered columns do)."""
    nl = links.bi.shape[0]
    nb = (nl + CHUNK - 1) // CHUNK
    cst = np.zeros(nb * N_CONST * CHUNK)
    for c in range(nb * CHUNK):
        l = min(c, nl - 1)
        base = (c // CHUNK) * N_CONST * CHUNK + c % CHUNK
        cst[base + C_KN * CHUNK] = links.kn[l]
        cst[base + C_L0 * CHUNK] = links.L0[l]
        cst[base + C_KS * CHUNK] = links.ks[l]
        cst[base + C_KR * CHUNK] = links.kr[l]
        cst[base + C_KTW * CHUNK] = links.ktw[l]
        cst[base + C_FN_MAX * CHUNK] = links.fn_max[l]
        cst[base + C_FS_MAX * CHUNK] = links.fs_max[l]
        for k in range(3):
            cst[base + (C_EI0 + k) * CHUNK] = links.e_i[l, k]
            cst[base + (C_EJ0 + k) * CHUNK] = links.e_j[l, k]
        # negated once here instead of every step: negation is exact
        cst[base + C_PW * CHUNK] = links.q0[l, 0]
        cst[base + C_PX * CHUNK] = -links.q0[l, 1]
        cst[base + C_PY * CHUNK] = -links.q0[l, 2]
        cst[base + C_PZ * CHUNK] = -links.q0[l, 3]
    return cst


@inlined
def _gather(l0, nl, b_pos, b_quat, l_bi, l_bj, l_state, buf):
    """Node separations and orientations of links l0 .. l0+CHUNK-1 into the columns of
    ``buf``; past the last link (nl - 1) its columns repeat that link."""
    for k in range(CHUNK):
        # unsigned: no wraparound code per access (docs/architecture.md, "Unsigned indices")
        l = np.uint64(min(l0 + k, nl - 1))
        b1 = np.uint64(l_bi[l])
        b2 = np.uint64(l_bj[l])
        buf[I_DX0 * CHUNK + k] = b_pos[b2, 0] - b_pos[b1, 0]
        buf[I_DX1 * CHUNK + k] = b_pos[b2, 1] - b_pos[b1, 1]
        buf[I_DX2 * CHUNK + k] = b_pos[b2, 2] - b_pos[b1, 2]
        for c in range(4):
            buf[(I_W1 + c) * CHUNK + k] = b_quat[b1, c]
            buf[(I_W2 + c) * CHUNK + k] = b_quat[b2, c]
        buf[I_STATE * CHUNK + k] = l_state[l]


@inlined
def _law_pass(cst, base, buf):
    """The cohesive law of the CHUNK gathered links (constants at ``cst[base:]``), operation
    for operation as in dem.links.link_range; O_SLOW is 1 where that law takes another branch.
    A fixed trip count: LLVM's code for a run-time count took twice as long."""
    for k in range(CHUNK):
        dx0 = buf[I_DX0 * CHUNK + k]
        dx1 = buf[I_DX1 * CHUNK + k]
        dx2 = buf[I_DX2 * CHUNK + k]
        L = math.sqrt(dx0 * dx0 + dx1 * dx1 + dx2 * dx2)
        inv_L = 1.0 / L
        n0, n1, n2 = dx0 * inv_L, dx1 * inv_L, dx2 * inv_L
        f_n = cst[base + C_KN * CHUNK + k] * (L - cst[base + C_L0 * CHUNK + k])
        w1, x1, y1, z1 = buf[I_W1 * CHUNK + k], buf[I_X1 * CHUNK + k], buf[I_Y1 * CHUNK + k], buf[I_Z1 * CHUNK + k]
        w2, x2, y2, z2 = buf[I_W2 * CHUNK + k], buf[I_X2 * CHUNK + k], buf[I_Y2 * CHUNK + k], buf[I_Z2 * CHUNK + k]
        a0, a1, a2 = _rotate4(
            w1, x1, y1, z1, cst[base + C_EI0 * CHUNK + k], cst[base + C_EI1 * CHUNK + k], cst[base + C_EI2 * CHUNK + k]
        )
        c0, c1, c2 = _rotate4(
            w2, x2, y2, z2, cst[base + C_EJ0 * CHUNK + k], cst[base + C_EJ1 * CHUNK + k], cst[base + C_EJ2 * CHUNK + k]
        )
        fs0, fs1, fs2 = shear_force(a0, a1, a2, c0, c1, c2, n0, n1, n2, cst[base + C_KS * CHUNK + k], L)
        dw, dxq, dyq, dzq = relative_rotation(
            w1, x1, y1, z1, w2, x2, y2, z2, cst[base + C_PW * CHUNK + k], cst[base + C_PX * CHUNK + k],
            cst[base + C_PY * CHUNK + k], cst[base + C_PZ * CHUNK + k],
        )  # fmt: skip
        # dem.links.rotation_vector's series branch; its sign flip as a select (exact)
        flip = dw < 0.0
        dxq = -dxq if flip else dxq
        dyq = -dyq if flip else dyq
        dzq = -dzq if flip else dzq
        s2 = dxq * dxq + dyq * dyq + dzq * dzq
        f = 2.0 + s2 * (1.0 / 3.0 + s2 * (3.0 / 20.0 + s2 * (5.0 / 56.0 + s2 * (35.0 / 576.0))))
        p0, p1, p2 = f * dxq, f * dyq, f * dzq
        mb0, mb1, mb2, ms0, ms1, ms2 = link_moments(
            p0, p1, p2, n0, n1, n2, cst[base + C_KR * CHUNK + k], cst[base + C_KTW * CHUNK + k], fs0, fs1, fs2, L
        )
        fs_max = cst[base + C_FS_MAX * CHUNK + k]
        slow = (
            (buf[I_STATE * CHUNK + k] != COHESIVE)
            | (f_n > cst[base + C_FN_MAX * CHUNK + k])
            | (fs0 * fs0 + fs1 * fs1 + fs2 * fs2 > fs_max * fs_max)
            | (s2 >= SERIES_S2)
        )
        buf[(N_IN + O_SLOW) * CHUNK + k] = np.float64(slow)
        buf[(N_IN + O_FN) * CHUNK + k] = f_n
        buf[(N_IN + O_F0) * CHUNK + k] = f_n * n0 + fs0
        buf[(N_IN + O_F1) * CHUNK + k] = f_n * n1 + fs1
        buf[(N_IN + O_F2) * CHUNK + k] = f_n * n2 + fs2
        buf[(N_IN + O_TI0) * CHUNK + k] = mb0 + ms0
        buf[(N_IN + O_TI1) * CHUNK + k] = mb1 + ms1
        buf[(N_IN + O_TI2) * CHUNK + k] = mb2 + ms2
        buf[(N_IN + O_TJ0) * CHUNK + k] = -mb0 + ms0
        buf[(N_IN + O_TJ1) * CHUNK + k] = -mb1 + ms1
        buf[(N_IN + O_TJ2) * CHUNK + k] = -mb2 + ms2


@inlined
def _scatter(l0, m, buf, l_f_n, l_force, l_torque_i, l_torque_j):
    """Results of links l0 .. l0+m-1 into the link records, except the flagged ones; returns
    how many are flagged."""
    slow = 0
    for k in range(m):
        if buf[(N_IN + O_SLOW) * CHUNK + k] != 0.0:
            slow += 1
            continue
        l = np.uint64(l0 + k)
        l_f_n[l] = buf[(N_IN + O_FN) * CHUNK + k]
        for c in range(3):
            l_force[l, c] = buf[(N_IN + O_F0 + c) * CHUNK + k]
            l_torque_i[l, c] = buf[(N_IN + O_TI0 + c) * CHUNK + k]
            l_torque_j[l, c] = buf[(N_IN + O_TJ0 + c) * CHUNK + k]
    return slow


@jit
def link_range_batched(bodies, links, cst):
    """dem.links.link_range over every link (``cst`` from :func:`link_constants`), same
    results; returns how many links changed state."""
    b_pos = bodies.pos
    b_quat = bodies.quat
    l_bi = links.bi
    l_bj = links.bj
    l_state = links.state
    l_f_n = links.f_n
    l_force = links.force
    l_torque_i = links.torque_i
    l_torque_j = links.torque_j
    nl = l_bi.shape[0]
    buf = np.empty((N_IN + N_OUT) * CHUNK)
    changed = 0
    for l0 in range(0, nl, CHUNK):
        m = min(CHUNK, nl - l0)
        _gather(l0, nl, b_pos, b_quat, l_bi, l_bj, l_state, buf)
        _law_pass(cst, (l0 // CHUNK) * N_CONST * CHUNK, buf)
        if _scatter(l0, m, buf, l_f_n, l_force, l_torque_i, l_torque_j):
            for k in range(m):  # the rare links outside the common case, by the one-pass law
                if buf[(N_IN + O_SLOW) * CHUNK + k] != 0.0:
                    changed += link_range(l0 + k, l0 + k + 1, bodies, links)
    return changed
