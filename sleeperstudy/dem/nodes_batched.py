"""dem.advance_sleeper.integrate_nodes with the rotation as SIMD code over batches of nodes
(the cantilever's and the calibration's step; docs/benchmarks.md, "Elastic sleeper").

1. per node (scalar): the translation and the checks, the rotation's inputs copied into a
   column of a struct-of-arrays scratch;
2. per batch of CHUNK rotating nodes (vectorised by LLVM): the torque's damping, the kick, the
   turn by the series of cos h and sin(h)/h, the renormalisation and the body-frame angular
   momentum (four divisions and a square root per node on one dependency chain);
3. the results written back; a node whose half angle is past the series' range is turned by
   the one-pass code instead (sine and cosine: no SIMD form without a call).

Every node goes through the same floating-point operations in the same order as in
integrate_nodes, which stays as the reference (tests/unit/test_nodes_batched.py checks them
bit for bit).
"""

import math

import numpy as np

from ._jit import inlined, jit
from .rotor import sign
from .state import DRIVEN, P_DAMPING, P_DT, P_GX, P_GY, P_GZ

# scratch rows: inputs (old spin, torque, moment of inertia, orientation), then results
# (orientation, spin, body-frame angular momentum, 1 where the one-pass code must redo it)
(R_W0, R_W1, R_W2, R_T0, R_T1, R_T2, R_I, R_Q0, R_Q1, R_Q2, R_Q3) = range(11)
N_IN = 11
(S_Q0, S_Q1, S_Q2, S_Q3, S_W0, S_W1, S_W2, S_L0, S_L1, S_L2, S_SLOW) = range(N_IN, N_IN + 11)
N_ROWS = N_IN + 11
# nodes per batch: a compile-time row stride, so LLVM needs no run-time alias checks
CHUNK = 64
# the half angle squared below which integrate_nodes turns by the series
SERIES_H2 = 1e-6

_sign = inlined(sign.py_func)


@inlined
def move_node(b, mask, m, b_fext, b_pos, b_vel, dt, lam, g0, g1, g2):
    """The translation of node b (leapfrog and local damping per component, as dem.integrate);
    returns (its speed squared, 1 if its velocity and position are finite)."""
    for k in range(3):
        if mask & (1 << k):
            if mask & DRIVEN:  # prescribed velocity (dem.state.DRIVEN)
                b_pos[b, k] += b_vel[b, k] * dt
            continue
        gk = g0 if k == 0 else (g1 if k == 1 else g2)
        a = (b_fext[b, k] + m * gk) / m
        v = b_vel[b, k]
        if lam > 0.0:
            a *= 1.0 - lam * _sign(a * (v + 0.5 * dt * a))
        v += a * dt
        b_vel[b, k] = v
        b_pos[b, k] += v * dt
    vx, vy, vz = b_vel[b, 0], b_vel[b, 1], b_vel[b, 2]
    sp2 = vx * vx + vy * vy + vz * vz
    return sp2, int(math.isfinite(sp2 + b_pos[b, 0] + b_pos[b, 1] + b_pos[b, 2]))


@inlined
def turn_node(b, b_omega, b_text, b_quat, b_angmom, inertia, dt, lam):
    """The rotation of node b, one pass: the reference integrate_nodes' code, also the
    batched block's fallback beyond the series."""
    L0 = inertia * b_omega[b, 0]
    L1 = inertia * b_omega[b, 1]
    L2 = inertia * b_omega[b, 2]
    T0, T1, T2 = b_text[b, 0], b_text[b, 1], b_text[b, 2]
    if lam > 0.0:
        T0 *= 1.0 - lam * _sign(T0 * b_omega[b, 0])
        T1 *= 1.0 - lam * _sign(T1 * b_omega[b, 1])
        T2 *= 1.0 - lam * _sign(T2 * b_omega[b, 2])
    L0 += T0 * dt
    L1 += T1 * dt
    L2 += T2 * dt
    inv_i = 1.0 / inertia
    w0, w1, w2 = L0 * inv_i, L1 * inv_i, L2 * inv_i
    qw, qx, qy, qz = b_quat[b, 0], b_quat[b, 1], b_quat[b, 2], b_quat[b, 3]
    h2 = 0.25 * dt * dt * (w0 * w0 + w1 * w1 + w2 * w2)  # (half angle)^2
    if h2 > 0.0:
        if h2 < SERIES_H2:
            # cos h and sin(h)/h by their series: exact to round-off for h < 1e-3
            cw = 1.0 - h2 * (0.5 - h2 / 24.0)
            sh = 0.5 * dt * (1.0 - h2 * (1.0 / 6.0 - h2 / 120.0))
        else:
            half = math.sqrt(h2)
            cw = math.cos(half)
            sh = 0.5 * dt * math.sin(half) / half
        cx, cy, cz = sh * w0, sh * w1, sh * w2
        # q <- dq q (turn about the world axis omega)
        nw = cw * qw - cx * qx - cy * qy - cz * qz
        nx = cw * qx + cx * qw + cy * qz - cz * qy
        ny = cw * qy - cx * qz + cy * qw + cz * qx
        nz = cw * qz + cx * qy - cy * qx + cz * qw
        nq = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        inv = 1.0 / nq
        qw, qx, qy, qz = nw * inv, nx * inv, ny * inv, nz * inv
        b_quat[b, 0] = qw
        b_quat[b, 1] = qx
        b_quat[b, 2] = qy
        b_quat[b, 3] = qz
    b_omega[b, 0] = w0
    b_omega[b, 1] = w1
    b_omega[b, 2] = w2
    # body-frame L = q^* L q
    t0 = 2.0 * (-qy * L2 + qz * L1)
    t1 = 2.0 * (-qz * L0 + qx * L2)
    t2 = 2.0 * (-qx * L1 + qy * L0)
    b_angmom[b, 0] = L0 + qw * t0 + (-qy * t2 + qz * t1)
    b_angmom[b, 1] = L1 + qw * t1 + (-qz * t0 + qx * t2)
    b_angmom[b, 2] = L2 + qw * t2 + (-qx * t1 + qy * t0)


@jit
def _turn_pass(buf, dt, lam):
    """turn_node's series branch over all CHUNK columns of ``buf`` (a fixed trip count; the
    columns past the batch hold copies), its branches as selects."""
    for k in range(CHUNK):
        wo0 = buf[R_W0 * CHUNK + k]
        wo1 = buf[R_W1 * CHUNK + k]
        wo2 = buf[R_W2 * CHUNK + k]
        inertia = buf[R_I * CHUNK + k]
        L0 = inertia * wo0
        L1 = inertia * wo1
        L2 = inertia * wo2
        T0 = buf[R_T0 * CHUNK + k]
        T1 = buf[R_T1 * CHUNK + k]
        T2 = buf[R_T2 * CHUNK + k]
        if lam > 0.0:  # the same for every column: hoisted out of the loop
            T0 *= 1.0 - lam * _sign(T0 * wo0)
            T1 *= 1.0 - lam * _sign(T1 * wo1)
            T2 *= 1.0 - lam * _sign(T2 * wo2)
        L0 += T0 * dt
        L1 += T1 * dt
        L2 += T2 * dt
        inv_i = 1.0 / inertia
        w0, w1, w2 = L0 * inv_i, L1 * inv_i, L2 * inv_i
        qw = buf[R_Q0 * CHUNK + k]
        qx = buf[R_Q1 * CHUNK + k]
        qy = buf[R_Q2 * CHUNK + k]
        qz = buf[R_Q3 * CHUNK + k]
        h2 = 0.25 * dt * dt * (w0 * w0 + w1 * w1 + w2 * w2)
        cw = 1.0 - h2 * (0.5 - h2 / 24.0)
        sh = 0.5 * dt * (1.0 - h2 * (1.0 / 6.0 - h2 / 120.0))
        cx, cy, cz = sh * w0, sh * w1, sh * w2
        nw = cw * qw - cx * qx - cy * qy - cz * qz
        nx = cw * qx + cx * qw + cy * qz - cz * qy
        ny = cw * qy - cx * qz + cy * qw + cz * qx
        nz = cw * qz + cx * qy - cy * qx + cz * qw
        nq = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        inv = 1.0 / nq
        turned = h2 > 0.0  # no spin: the orientation stays as it is, unnormalised
        qw = nw * inv if turned else qw
        qx = nx * inv if turned else qx
        qy = ny * inv if turned else qy
        qz = nz * inv if turned else qz
        t0 = 2.0 * (-qy * L2 + qz * L1)
        t1 = 2.0 * (-qz * L0 + qx * L2)
        t2 = 2.0 * (-qx * L1 + qy * L0)
        buf[S_Q0 * CHUNK + k] = qw
        buf[S_Q1 * CHUNK + k] = qx
        buf[S_Q2 * CHUNK + k] = qy
        buf[S_Q3 * CHUNK + k] = qz
        buf[S_W0 * CHUNK + k] = w0
        buf[S_W1 * CHUNK + k] = w1
        buf[S_W2 * CHUNK + k] = w2
        buf[S_L0 * CHUNK + k] = L0 + qw * t0 + (-qy * t2 + qz * t1)
        buf[S_L1 * CHUNK + k] = L1 + qw * t1 + (-qz * t0 + qx * t2)
        buf[S_L2 * CHUNK + k] = L2 + qw * t2 + (-qx * t1 + qy * t0)
        buf[S_SLOW * CHUNK + k] = np.float64(h2 >= SERIES_H2)


@inlined
def _turn_batch(n, buf, slot, b_omega, b_text, b_quat, b_angmom, b_inertia, dt, lam):
    """Turn the n nodes slot[0 .. n-1] gathered in ``buf`` and write them back."""
    for k in range(n, CHUNK):  # the columns past the batch repeat its first node
        for r in range(N_IN):
            buf[r * CHUNK + k] = buf[r * CHUNK]
    _turn_pass(buf, dt, lam)
    for k in range(n):
        b = np.uint64(slot[k])  # unsigned: no wraparound code per access (docs/architecture.md)
        if buf[S_SLOW * CHUNK + k] != 0.0:
            turn_node(b, b_omega, b_text, b_quat, b_angmom, b_inertia[b, 0], dt, lam)
            continue
        for c in range(4):
            b_quat[b, c] = buf[(S_Q0 + c) * CHUNK + k]
        for c in range(3):
            b_omega[b, c] = buf[(S_W0 + c) * CHUNK + k]
            b_angmom[b, c] = buf[(S_L0 + c) * CHUNK + k]


@jit
def integrate_nodes_batched(bodies, params):
    """dem.advance_sleeper.integrate_nodes (same arguments, results and state), the rotation
    batched. Returns (max speed, any non-finite)."""
    # unpack once: array fields read through a namedtuple inside a loop are reloaded every time
    b_angmom = bodies.angmom
    b_blocked = bodies.blocked
    b_fext = bodies.fext
    b_inertia = bodies.inertia
    b_mass = bodies.mass
    b_omega = bodies.omega
    b_pos = bodies.pos
    b_quat = bodies.quat
    b_text = bodies.text
    b_vel = bodies.vel
    dt = params[P_DT]
    lam = params[P_DAMPING]
    g0, g1, g2 = params[P_GX], params[P_GY], params[P_GZ]
    speed_max = 0.0
    bad = 0
    buf = np.empty(N_ROWS * CHUNK)
    slot = np.empty(CHUNK, np.int64)
    n = 0
    for b_ in range(b_mass.shape[0]):
        b = np.uint64(b_)
        mask = b_blocked[b]
        # the checks read only what the translation wrote: done before the node turns
        sp2, finite = move_node(b, mask, b_mass[b], b_fext, b_pos, b_vel, dt, lam, g0, g1, g2)
        bad |= 1 - finite
        speed_max = max(speed_max, sp2)
        if mask & 8:
            continue
        slot[n] = b_
        for c in range(3):
            buf[(R_W0 + c) * CHUNK + n] = b_omega[b, c]
            buf[(R_T0 + c) * CHUNK + n] = b_text[b, c]
        buf[R_I * CHUNK + n] = b_inertia[b, 0]
        for c in range(4):
            buf[(R_Q0 + c) * CHUNK + n] = b_quat[b, c]
        n += 1
        if n == CHUNK:
            _turn_batch(n, buf, slot, b_omega, b_text, b_quat, b_angmom, b_inertia, dt, lam)
            n = 0
    if n > 0:
        _turn_batch(n, buf, slot, b_omega, b_text, b_quat, b_angmom, b_inertia, dt, lam)
    return math.sqrt(speed_max), bad
