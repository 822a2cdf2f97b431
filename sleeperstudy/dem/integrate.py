"""Leapfrog for translation, symplectic free-rotor splitting for rotation, local damping.

Rotation (Dullweber, Reich & Leimkuhler 1997, "NO_SQUISH"-style splitting): the torque
kicks the body-frame angular momentum L_b, then the free rotor is advanced by the sequence
of exact principal-axis rotations x(h/2) y(h/2) z(h) y(h/2) x(h/2). Each sub-rotation
preserves |L| and the rotational energy exactly, so an undamped aspherical clump keeps its
energy; spheres and sleeper nodes (isotropic inertia) reduce to plain spin.
"""

import math

from ._jit import auto, dual, jit, prange
from .quaternion import rotate, rotate_inverse, turn_about_body_axis
from .state import P_DAMPING, P_DT, P_GX, P_GY, P_GZ


@jit
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@jit
def _free_rotor_axis(q, L, inertia, axis, h):
    """Exact rotation about principal axis ``axis`` for time h (in place on q and L)."""
    phi = h * L[axis] / inertia[axis]
    if phi == 0.0:
        return
    turn_about_body_axis(q, axis, phi)
    c = math.cos(phi)
    s = math.sin(phi)
    a = (axis + 1) % 3
    b = (axis + 2) % 3
    la = L[a]
    lb = L[b]
    # a world-fixed L appears turned by -phi in the body frame
    L[a] = c * la + s * lb
    L[b] = -s * la + c * lb


@jit
def _integrate_body(b, bodies, spheres, dt, lam, g0, g1, g2):
    """One step of body b; returns (its spheres' max displacement^2, speed, non-finite)."""
    m = bodies.mass[b]
    F0 = bodies.fext[b, 0] + m * g0
    F1 = bodies.fext[b, 1] + m * g1
    F2 = bodies.fext[b, 2] + m * g2
    T0 = bodies.text[b, 0]
    T1 = bodies.text[b, 1]
    T2 = bodies.text[b, 2]
    for s in range(bodies.first_sphere[b], bodies.first_sphere[b + 1]):
        F0 += spheres.force[s, 0]
        F1 += spheres.force[s, 1]
        F2 += spheres.force[s, 2]
        T0 += spheres.torque[s, 0]
        T1 += spheres.torque[s, 1]
        T2 += spheres.torque[s, 2]
    mask = bodies.blocked[b]
    F = (F0, F1, F2)
    for k in range(3):
        if mask & (1 << k):
            continue
        a = F[k] / m
        v = bodies.vel[b, k]
        if lam > 0.0:
            a *= 1.0 - lam * _sign(a * (v + 0.5 * dt * a))
        v += a * dt
        bodies.vel[b, k] = v
        bodies.pos[b, k] += v * dt
    q = bodies.quat[b]
    if not (mask & 8):
        w = bodies.omega[b]
        if lam > 0.0:
            T0 *= 1.0 - lam * _sign(T0 * w[0])
            T1 *= 1.0 - lam * _sign(T1 * w[1])
            T2 *= 1.0 - lam * _sign(T2 * w[2])
        L = bodies.angmom[b]
        I = bodies.inertia[b]
        tb0, tb1, tb2 = rotate_inverse(q, T0, T1, T2)
        L[0] += tb0 * dt
        L[1] += tb1 * dt
        L[2] += tb2 * dt
        _free_rotor_axis(q, L, I, 0, 0.5 * dt)
        _free_rotor_axis(q, L, I, 1, 0.5 * dt)
        _free_rotor_axis(q, L, I, 2, dt)
        _free_rotor_axis(q, L, I, 1, 0.5 * dt)
        _free_rotor_axis(q, L, I, 0, 0.5 * dt)
        nq = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
        q[0] /= nq
        q[1] /= nq
        q[2] /= nq
        q[3] /= nq
        w[0], w[1], w[2] = rotate(q, L[0] / I[0], L[1] / I[1], L[2] / I[2])
    vx, vy, vz = bodies.vel[b, 0], bodies.vel[b, 1], bodies.vel[b, 2]
    sp = math.sqrt(vx * vx + vy * vy + vz * vz)
    finite = math.isfinite(sp + bodies.pos[b, 0] + bodies.pos[b, 1] + bodies.pos[b, 2])
    body_disp2 = 0.0
    for s in range(bodies.first_sphere[b], bodies.first_sphere[b + 1]):
        o0, o1, o2 = rotate(q, spheres.offset[s, 0], spheres.offset[s, 1], spheres.offset[s, 2])
        y0 = bodies.pos[b, 0] + o0
        y1 = bodies.pos[b, 1] + o1
        y2 = bodies.pos[b, 2] + o2
        spheres.pos[s, 0] = y0
        spheres.pos[s, 1] = y1
        spheres.pos[s, 2] = y2
        e0 = y0 - spheres.ref_pos[s, 0]
        e1 = y1 - spheres.ref_pos[s, 1]
        e2 = y2 - spheres.ref_pos[s, 2]
        body_disp2 = max(body_disp2, e0 * e0 + e1 * e1 + e2 * e2)
    return body_disp2, sp, 0 if finite else 1


def _integrate_bodies(bodies, spheres, params):
    """Advance every body one step; slave its spheres; return (max displacement^2 since
    the last rebuild, max speed, any non-finite).

    Local damping (Cundall; Yade NewtonIntegrator): per component
    a_k <- a_k (1 - lambda sign(a_k (v_k + a_k dt / 2))), gravity included; for rotation
    T_k <- T_k (1 - lambda sign(T_k omega_k)).
    """
    dt = params[P_DT]
    lam = params[P_DAMPING]
    g0, g1, g2 = params[P_GX], params[P_GY], params[P_GZ]
    disp2_max = 0.0
    speed_max = 0.0
    bad = 0
    for b in prange(bodies.mass.shape[0]):
        d2, sp, nf = _integrate_body(b, bodies, spheres, dt, lam, g0, g1, g2)
        disp2_max = max(disp2_max, d2)
        speed_max = max(speed_max, sp)
        bad = max(bad, nf)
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
