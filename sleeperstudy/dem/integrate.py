"""Leapfrog for translation, symplectic free-rotor splitting for rotation, local damping.

Rotation (Dullweber, Reich & Leimkuhler 1997, "NO_SQUISH"-style splitting): the torque
kicks the body-frame angular momentum L_b, then the free rotor is advanced by the sequence
of exact principal-axis rotations x(h/2) y(h/2) z(h) y(h/2) x(h/2). The splitting is
symplectic and time-reversible: |L| is kept exactly and the rotational energy to O(dt^2)
without drift, so an undamped aspherical clump keeps its energy; spheres and sleeper nodes
(isotropic inertia) reduce to exact plain spin.
"""

import math

import numpy as np

from ._jit import BLOCK, auto, dual, jit, prange
from .integrate_batched import integrate_block_batched
from .quaternion import rotate, rotate4
from .rotor import rotor_step, sign
from .state import DRIVEN, P_DAMPING, P_DT, P_E_DAMP, P_GX, P_GY, P_GZ


@jit
def integrate_block(lo, hi, bodies, spheres, dt, lam, g0, g1, g2):
    """Bodies lo .. hi-1; returns (their spheres' max displacement^2, max speed, non-finite,
    energy removed by local damping this step [J]).

    Fused on purpose (translation, damping, rotation and sphere placement of a body in one pass
    over its data, no temporaries): one kernel per block of bodies.
    """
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
    disp2_max = 0.0
    speed_max = 0.0
    bad = 0
    damp = 0.0
    for b in range(lo, hi):
        m = mass[b]
        F0 = fext[b, 0] + m * g0
        F1 = fext[b, 1] + m * g1
        F2 = fext[b, 2] + m * g2
        T0 = text[b, 0]
        T1 = text[b, 1]
        T2 = text[b, 2]
        for s in range(first[b], first[b + 1]):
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
                # the damping force times the mean of the old and new half-step velocities
                # is exactly its share of the leapfrog kinetic-energy change
                damp -= m * (a - a_free) * (v + 0.5 * a * dt) * dt
                v += a * dt
            else:
                v += a * dt
            vel[b, k] = v
            pos[b, k] += v * dt
        q0, q1, q2, q3 = quat[b, 0], quat[b, 1], quat[b, 2], quat[b, 3]
        if not (mask & 8):
            dT0 = dT1 = dT2 = 0.0
            if lam > 0.0:
                dT0, dT1, dT2 = T0, T1, T2
                T0 *= 1.0 - lam * sign(T0 * omega[b, 0])
                T1 *= 1.0 - lam * sign(T1 * omega[b, 1])
                T2 *= 1.0 - lam * sign(T2 * omega[b, 2])
                dT0, dT1, dT2 = T0 - dT0, T1 - dT1, T2 - dT2
            I0, I1, I2 = inertia[b, 0], inertia[b, 1], inertia[b, 2]
            tb0, tb1, tb2 = rotate4(q0, -q1, -q2, -q3, T0, T1, T2)
            L0 = angmom[b, 0] + tb0 * dt
            L1 = angmom[b, 1] + tb1 * dt
            L2 = angmom[b, 2] + tb2 * dt
            h = 0.5 * dt
            q0, q1, q2, q3, L0, L1, L2 = rotor_step(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 0, h)
            q0, q1, q2, q3, L0, L1, L2 = rotor_step(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 1, h)
            q0, q1, q2, q3, L0, L1, L2 = rotor_step(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 2, dt)
            q0, q1, q2, q3, L0, L1, L2 = rotor_step(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 1, h)
            q0, q1, q2, q3, L0, L1, L2 = rotor_step(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, 0, h)
            nq = math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
            q0 /= nq
            q1 /= nq
            q2 /= nq
            q3 /= nq
            quat[b, 0] = q0
            quat[b, 1] = q1
            quat[b, 2] = q2
            quat[b, 3] = q3
            angmom[b, 0] = L0
            angmom[b, 1] = L1
            angmom[b, 2] = L2
            w_old0, w_old1, w_old2 = omega[b, 0], omega[b, 1], omega[b, 2]
            omega[b, 0], omega[b, 1], omega[b, 2] = rotate4(q0, q1, q2, q3, L0 / I0, L1 / I1, L2 / I2)
            p_d = dT0 * (w_old0 + omega[b, 0]) + dT1 * (w_old1 + omega[b, 1]) + dT2 * (w_old2 + omega[b, 2])
            damp -= 0.5 * p_d * dt
        vx, vy, vz = vel[b, 0], vel[b, 1], vel[b, 2]
        sp = math.sqrt(vx * vx + vy * vy + vz * vz)
        if not math.isfinite(sp + pos[b, 0] + pos[b, 1] + pos[b, 2]):
            bad = 1
        if sp > speed_max:
            speed_max = sp
        X0, X1, X2 = pos[b, 0], pos[b, 1], pos[b, 2]
        for s in range(first[b], first[b + 1]):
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


def _integrate_bodies(bodies, spheres, params):
    """Advance every body one step; slave its spheres; return (max displacement^2 since
    the last rebuild, max speed, any non-finite).

    Local damping (Cundall; Yade NewtonIntegrator): per component
    a_k <- a_k (1 - lambda sign(a_k (v_k + a_k dt / 2))), gravity included; for rotation
    T_k <- T_k (1 - lambda sign(T_k omega_k)). The work of the damping forces over each
    step's displacement (and of the damping torques over omega dt) goes to the ledger,
    params[P_E_DAMP].
    """
    dt = params[P_DT]
    lam = params[P_DAMPING]
    g0, g1, g2 = params[P_GX], params[P_GY], params[P_GZ]
    nb = bodies.mass.shape[0]
    nblocks = (nb + BLOCK - 1) // BLOCK
    disp2_max = 0.0
    speed_max = 0.0
    bad = 0
    damp = np.zeros(nblocks)
    for c in prange(nblocks):
        lo = c * BLOCK
        d2, sp, nf, damp[c] = integrate_block_batched(lo, min(nb, lo + BLOCK), bodies, spheres, dt, lam, g0, g1, g2)
        disp2_max = max(disp2_max, d2)
        speed_max = max(speed_max, sp)
        bad = max(bad, nf)
    for c in range(nblocks):
        params[P_E_DAMP] += damp[c]
    return disp2_max, speed_max, bad


integrate_bodies, integrate_bodies_serial = dual(_integrate_bodies)


@auto
def place_spheres(bodies, spheres):
    """x_s = X_b + R(q_b) offset_s for every sphere (after building or loading a state)."""
    pos = spheres.pos
    for s in prange(spheres.radius.shape[0]):
        b = spheres.body[s]
        o0, o1, o2 = rotate(bodies.quat[b], spheres.offset[s, 0], spheres.offset[s, 1], spheres.offset[s, 2])
        pos[s, 0] = bodies.pos[b, 0] + o0
        pos[s, 1] = bodies.pos[b, 1] + o1
        pos[s, 2] = bodies.pos[b, 2] + o2


@auto
def update_omega(bodies):
    """omega = R (L_b / I) after building or loading a state."""
    omega = bodies.omega
    for b in prange(bodies.mass.shape[0]):
        L = bodies.angmom[b]
        I = bodies.inertia[b]
        w = rotate(bodies.quat[b], L[0] / I[0], L[1] / I[1], L[2] / I[2])
        omega[b, 0] = w[0]
        omega[b, 1] = w[1]
        omega[b, 2] = w[2]
