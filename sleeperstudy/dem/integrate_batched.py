"""dem.integrate.integrate_block in three passes, so that the rotation (the torque's damping,
the free-rotor splitting, the renormalisation, the new spin: about twenty divisions per body
on one dependency chain) runs as SIMD code over batches of bodies (docs/benchmarks.md):

1. per body (scalar): the force and torque totals, the translation, and the rotation's
   inputs copied into a column of a struct-of-arrays scratch;
2. per batch of CHUNK rotating bodies (vectorised by LLVM): the rotation, written back;
3. per body (scalar): the damping ledger in the one-pass order, the speed and finiteness
   checks, the spheres placed.

Every body goes through the same floating-point operations in the same order as in the
one-pass block, which stays as the reference (tests/unit/test_integrate_batched.py checks
them bit for bit)."""

import math

import numpy as np

from ._jit import inlined, jit
from .quaternion import rotate4
from .rotor import rotor_step, sign
from .state import DRIVEN

# scratch rows: inputs (torque, old spin, orientation, body-frame angular momentum, principal
# moments) then results (orientation, angular momentum, spin, the damping torque's power)
(R_T0, R_T1, R_T2, R_W0, R_W1, R_W2, R_Q0, R_Q1, R_Q2, R_Q3, R_L0, R_L1, R_L2, R_I0, R_I1, R_I2) = range(16)
N_IN = 16
(S_Q0, S_Q1, S_Q2, S_Q3, S_L0, S_L1, S_L2, S_W0, S_W1, S_W2, S_PD) = range(N_IN, N_IN + 11)
N_ROWS = N_IN + 11
# bodies per batch: a compile-time row stride, so LLVM needs no run-time alias checks
# (dem.contact.pairs_batched)
CHUNK = 64

_sign = inlined(sign.py_func)
_rotate4 = inlined(rotate4.py_func)
_rotor = inlined(rotor_step.py_func)


@jit
def _rotor_pass(n, buf, dt, lam):
    """The rotation of the n <= CHUNK bodies in ``buf``: dem.integrate.integrate_block's
    rotation branch, operation for operation."""
    for k in range(n):
        T0 = buf[R_T0 * CHUNK + k]
        T1 = buf[R_T1 * CHUNK + k]
        T2 = buf[R_T2 * CHUNK + k]
        w_old0 = buf[R_W0 * CHUNK + k]
        w_old1 = buf[R_W1 * CHUNK + k]
        w_old2 = buf[R_W2 * CHUNK + k]
        q0 = buf[R_Q0 * CHUNK + k]
        q1 = buf[R_Q1 * CHUNK + k]
        q2 = buf[R_Q2 * CHUNK + k]
        q3 = buf[R_Q3 * CHUNK + k]
        I0 = buf[R_I0 * CHUNK + k]
        I1 = buf[R_I1 * CHUNK + k]
        I2 = buf[R_I2 * CHUNK + k]
        dT0 = dT1 = dT2 = 0.0
        if lam > 0.0:
            dT0, dT1, dT2 = T0, T1, T2
            T0 *= 1.0 - lam * _sign(T0 * w_old0)
            T1 *= 1.0 - lam * _sign(T1 * w_old1)
            T2 *= 1.0 - lam * _sign(T2 * w_old2)
            dT0, dT1, dT2 = T0 - dT0, T1 - dT1, T2 - dT2
        tb0, tb1, tb2 = _rotate4(q0, -q1, -q2, -q3, T0, T1, T2)
        L0 = buf[R_L0 * CHUNK + k] + tb0 * dt
        L1 = buf[R_L1 * CHUNK + k] + tb1 * dt
        L2 = buf[R_L2 * CHUNK + k] + tb2 * dt
        h = 0.5 * dt
        q0, q1, q2, q3, L0, L1, L2 = _rotor(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 0, h)
        q0, q1, q2, q3, L0, L1, L2 = _rotor(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 1, h)
        q0, q1, q2, q3, L0, L1, L2 = _rotor(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 2, dt)
        q0, q1, q2, q3, L0, L1, L2 = _rotor(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 1, h)
        q0, q1, q2, q3, L0, L1, L2 = _rotor(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 0, h)
        nq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        q0 /= nq
        q1 /= nq
        q2 /= nq
        q3 /= nq
        w0, w1, w2 = _rotate4(q0, q1, q2, q3, L0 / I0, L1 / I1, L2 / I2)
        buf[S_Q0 * CHUNK + k] = q0
        buf[S_Q1 * CHUNK + k] = q1
        buf[S_Q2 * CHUNK + k] = q2
        buf[S_Q3 * CHUNK + k] = q3
        buf[S_L0 * CHUNK + k] = L0
        buf[S_L1 * CHUNK + k] = L1
        buf[S_L2 * CHUNK + k] = L2
        buf[S_W0 * CHUNK + k] = w0
        buf[S_W1 * CHUNK + k] = w1
        buf[S_W2 * CHUNK + k] = w2
        buf[S_PD * CHUNK + k] = dT0 * (w_old0 + w0) + dT1 * (w_old1 + w1) + dT2 * (w_old2 + w2)


@jit
def _rotate_batch(n, buf, slot, lo, quat, angmom, omega, power, dt, lam):
    """Rotate the n bodies slot[0 .. n-1] gathered in ``buf`` and write them back; the damping
    torque's power of body b into power[b - lo]."""
    _rotor_pass(n, buf, dt, lam)
    for k in range(n):
        b = np.uint64(slot[k])
        for c in range(4):
            quat[b, c] = buf[(S_Q0 + c) * CHUNK + k]
        for c in range(3):
            angmom[b, c] = buf[(S_L0 + c) * CHUNK + k]
            omega[b, c] = buf[(S_W0 + c) * CHUNK + k]
        power[b - lo] = buf[S_PD * CHUNK + k]


@jit
def integrate_block_batched(lo, hi, bodies, spheres, dt, lam, g0, g1, g2):
    """dem.integrate.integrate_block (same arguments and results), the rotation batched."""
    pos = bodies.pos
    vel = bodies.vel
    quat = bodies.quat
    angmom = bodies.angmom
    omega = bodies.omega
    mass = bodies.mass
    inertia = bodies.inertia
    blocked = bodies.blocked
    fext = bodies.fext
    text = bodies.text
    first = bodies.first_sphere
    sforce = spheres.force
    storque = spheres.torque
    offset = spheres.offset
    spos = spheres.pos
    ref = spheres.ref_pos
    nb = hi - lo
    # the ledger terms of each body in the one-pass order: its three translational damping
    # terms (where applied), then its rotation's
    trans = np.empty(3 * nb)
    applied = np.zeros(3 * nb, np.bool_)
    power = np.empty(nb)
    buf = np.empty(N_ROWS * CHUNK)
    slot = np.empty(CHUNK, np.int64)
    n = 0
    # 1. totals and translation; the rotation's inputs gathered
    for b_ in range(lo, hi):
        b = np.uint64(b_)  # unsigned: no wraparound code per access; offsets from lo use b_
        tb = np.uint64(3 * (b_ - lo))
        m = mass[b]
        F0 = fext[b, 0] + m * g0
        F1 = fext[b, 1] + m * g1
        F2 = fext[b, 2] + m * g2
        T0 = text[b, 0]
        T1 = text[b, 1]
        T2 = text[b, 2]
        for s_ in range(first[b], first[b + np.uint64(1)]):
            s = np.uint64(s_)  # unsigned: no wraparound code per access (dem.contact.pairs_batched)
            F0 += sforce[s, 0]
            F1 += sforce[s, 1]
            F2 += sforce[s, 2]
            T0 += storque[s, 0]
            T1 += storque[s, 1]
            T2 += storque[s, 2]
        mask = blocked[b]
        for k in range(3):
            if mask & (1 << k):
                if mask & DRIVEN:  # prescribed velocity (dem.state.DRIVEN)
                    pos[b, k] += vel[b, k] * dt
                continue
            a = (F0 if k == 0 else (F1 if k == 1 else F2)) / m
            v = vel[b, k]
            if lam > 0.0:
                a_free = a
                a *= 1.0 - lam * sign(a * (v + 0.5 * dt * a))
                trans[tb + np.uint64(k)] = m * (a - a_free) * (v + 0.5 * a * dt) * dt
                applied[tb + np.uint64(k)] = True
                v += a * dt
            else:
                v += a * dt
            vel[b, k] = v
            pos[b, k] += v * dt
        if mask & 8:
            continue
        slot[n] = b
        buf[R_T0 * CHUNK + n] = T0
        buf[R_T1 * CHUNK + n] = T1
        buf[R_T2 * CHUNK + n] = T2
        for c in range(3):
            buf[(R_W0 + c) * CHUNK + n] = omega[b, c]
            buf[(R_L0 + c) * CHUNK + n] = angmom[b, c]
            buf[(R_I0 + c) * CHUNK + n] = inertia[b, c]
        for c in range(4):
            buf[(R_Q0 + c) * CHUNK + n] = quat[b, c]
        n += 1
        # 2. the rotation, a batch at a time
        if n == CHUNK:
            _rotate_batch(n, buf, slot, lo, quat, angmom, omega, power, dt, lam)
            n = 0
    _rotate_batch(n, buf, slot, lo, quat, angmom, omega, power, dt, lam)
    # 3. ledger, checks, spheres
    disp2_max = 0.0
    speed_max = 0.0
    bad = 0
    damp = 0.0
    for b_ in range(lo, hi):
        b = np.uint64(b_)
        tb = np.uint64(3 * (b_ - lo))
        for k in range(3):
            if applied[tb + np.uint64(k)]:
                damp -= trans[tb + np.uint64(k)]
        if not (blocked[b] & 8):
            damp -= 0.5 * power[np.uint64(b_ - lo)] * dt
        vx, vy, vz = vel[b, 0], vel[b, 1], vel[b, 2]
        sp = math.sqrt(vx * vx + vy * vy + vz * vz)
        if not math.isfinite(sp + pos[b, 0] + pos[b, 1] + pos[b, 2]):
            bad = 1
        if sp > speed_max:
            speed_max = sp
        X0, X1, X2 = pos[b, 0], pos[b, 1], pos[b, 2]
        q0, q1, q2, q3 = quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3]
        for s_ in range(first[b], first[b + np.uint64(1)]):
            s = np.uint64(s_)
            o0, o1, o2 = rotate4(q0, q1, q2, q3, offset[s, 0], offset[s, 1], offset[s, 2])
            y0 = X0 + o0
            y1 = X1 + o1
            y2 = X2 + o2
            spos[s, 0] = y0
            spos[s, 1] = y1
            spos[s, 2] = y2
            e0 = y0 - ref[s, 0]
            e1 = y1 - ref[s, 1]
            e2 = y2 - ref[s, 2]
            d2 = e0 * e0 + e1 * e1 + e2 * e2
            if d2 > disp2_max:
                disp2_max = d2
    return disp2_max, speed_max, bad, damp
