"""Step loops with a PFM sleeper: links only (cantilever, calibration) and coupled to ballast.

Each step, in order: walls move, ballast pair and sphere/wall forces (coupled loop only),
link forces, sphere-vs-sleeper contacts (coupled only; they add to ``spheres.force/torque``
and leave the node reactions in ``cforce/ctorque``), node gather (``fext/text`` of every node =
links + contact reactions + prescribed load), then the shared integrator and ``check_step``.
"""

import math

from ._jit import jit
from .advance import check_step
from .integrate import integrate_bodies
from .pair_forces import pair_forces
from .pfm_contacts import node_displacement2, sleeper_contacts
from .pfm_links import BLOCK, _gather_block, _link_block, gather_nodes, load_signal
from .sphere_forces import sphere_forces
from .state import OK, P_DAMPING, P_DT, P_GX, P_GY, P_GZ, REBUILD
from .walls import move_walls, sum_wall_forces


@jit
def _sign(x):
    return 1.0 if x > 0.0 else (-1.0 if x < 0.0 else 0.0)


@jit
def integrate_nodes(bodies, params):
    """One step of sphere-less bodies with isotropic inertia (sleeper nodes), serial.

    Translation and local damping exactly as dem.integrate (leapfrog, per component
    a_k <- a_k (1 - lambda sign(a_k (v_k + a_k dt / 2)))). Rotation: for an isotropic body the
    free rotor is a uniform rotation about the fixed world L, so after the torque kick
    L <- L + T dt the orientation turns by |omega| dt about omega = L / I (exact; PHYSICS.md
    sec. 6 "spherical update for nodes"). Body-frame angmom is kept consistent with
    dem.integrate, so a state can move between the two integrators.
    Returns (max speed, any non-finite).
    """
    dt = params[P_DT]
    lam = params[P_DAMPING]
    g = (params[P_GX], params[P_GY], params[P_GZ])
    speed_max = 0.0
    bad = 0
    for b in range(bodies.mass.shape[0]):
        m = bodies.mass[b]
        mask = bodies.blocked[b]
        for k in range(3):
            if mask & (1 << k):
                continue
            a = (bodies.fext[b, k] + m * g[k]) / m
            v = bodies.vel[b, k]
            if lam > 0.0:
                a *= 1.0 - lam * _sign(a * (v + 0.5 * dt * a))
            v += a * dt
            bodies.vel[b, k] = v
            bodies.pos[b, k] += v * dt
        if not (mask & 8):
            inertia = bodies.inertia[b, 0]
            L0 = inertia * bodies.omega[b, 0]
            L1 = inertia * bodies.omega[b, 1]
            L2 = inertia * bodies.omega[b, 2]
            T0, T1, T2 = bodies.text[b, 0], bodies.text[b, 1], bodies.text[b, 2]
            if lam > 0.0:
                T0 *= 1.0 - lam * _sign(T0 * bodies.omega[b, 0])
                T1 *= 1.0 - lam * _sign(T1 * bodies.omega[b, 1])
                T2 *= 1.0 - lam * _sign(T2 * bodies.omega[b, 2])
            L0 += T0 * dt
            L1 += T1 * dt
            L2 += T2 * dt
            w0, w1, w2 = L0 / inertia, L1 / inertia, L2 / inertia
            wn = math.sqrt(w0 * w0 + w1 * w1 + w2 * w2)
            qw, qx, qy, qz = bodies.quat[b, 0], bodies.quat[b, 1], bodies.quat[b, 2], bodies.quat[b, 3]
            if wn > 0.0:
                half = 0.5 * wn * dt
                sh = math.sin(half) / wn
                cw, cx, cy, cz = math.cos(half), sh * w0, sh * w1, sh * w2
                # q <- dq q (turn about the world axis omega)
                nw = cw * qw - cx * qx - cy * qy - cz * qz
                nx = cw * qx + cx * qw + cy * qz - cz * qy
                ny = cw * qy - cx * qz + cy * qw + cz * qx
                nz = cw * qz + cx * qy - cy * qx + cz * qw
                nq = math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
                qw, qx, qy, qz = nw / nq, nx / nq, ny / nq, nz / nq
                bodies.quat[b, 0] = qw
                bodies.quat[b, 1] = qx
                bodies.quat[b, 2] = qy
                bodies.quat[b, 3] = qz
            bodies.omega[b, 0] = w0
            bodies.omega[b, 1] = w1
            bodies.omega[b, 2] = w2
            # body-frame L = q^* L q
            t0 = 2.0 * (-qy * L2 + qz * L1)
            t1 = 2.0 * (-qz * L0 + qx * L2)
            t2 = 2.0 * (-qx * L1 + qy * L0)
            bodies.angmom[b, 0] = L0 + qw * t0 + (-qy * t2 + qz * t1)
            bodies.angmom[b, 1] = L1 + qw * t1 + (-qz * t0 + qx * t2)
            bodies.angmom[b, 2] = L2 + qw * t2 + (-qx * t1 + qy * t0)
        vx, vy, vz = bodies.vel[b, 0], bodies.vel[b, 1], bodies.vel[b, 2]
        sp = math.sqrt(vx * vx + vy * vy + vz * vz)
        if not math.isfinite(sp + bodies.pos[b, 0] + bodies.pos[b, 1] + bodies.pos[b, 2]):
            bad = 1
        speed_max = max(speed_max, sp)
    return speed_max, bad


@jit
def advance_sleeper_only(bodies, links, loads, cforce, ctorque, params, clock, step, max_steps, t_end):
    """Nodes and links only, serial (the whole step is tens of microseconds: a parallel region
    would cost more than it saves). ``bodies`` must hold only sleeper nodes (isotropic, no
    spheres); cforce/ctorque (nn, 3) are constant extra node loads (zeros normally).

    Returns (status, steps done, link state changes).
    """
    dt = params[P_DT]
    n = 0
    status = OK
    changed = 0
    nbl = (links.bi.shape[0] + BLOCK - 1) // BLOCK
    nbn = (links.node_body.shape[0] + BLOCK - 1) // BLOCK
    fext = bodies.fext
    text = bodies.text
    while n < max_steps and clock[0] < t_end - 0.5 * dt:
        for c in range(nbl):
            changed += _link_block(c, bodies, links)
        for c in range(nbn):
            _gather_block(c, links, fext, text, cforce, ctorque)
        F = load_signal(clock[0], loads.signal)
        for q in range(loads.node.shape[0]):
            b = links.node_body[loads.node[q]]
            s = F * loads.factor[loads.group[q]]
            for k in range(3):
                fext[b, k] += s * loads.share[q, k]
        speed, bad = integrate_nodes(bodies, params)
        clock[0] += dt
        step[0] += 1
        n += 1
        status = check_step(0.0, 0.0, speed, bad, params)
        if status != OK:
            break
    return status, n, changed


@jit
def advance_coupled(bodies, spheres, pairs, walls, mats, params, links, loads, sc, clock, step, max_steps, t_end):
    """Ballast + sleeper. ``sc`` is the SleeperContacts record (pfm_contacts).

    Returns (status, steps done, worst overlap ratio, link state changes). REBUILD is returned
    when a sphere or a sleeper node moved more than skin/2 since the last rebuild (then the
    Verlet list and the sleeper candidate list must both be rebuilt).
    """
    dt = params[P_DT]
    n = 0
    status = OK
    worst = 0.0
    changed = 0
    while n < max_steps and clock[0] < t_end - 0.5 * dt:
        move_walls(walls, clock[0])
        ov = pair_forces(bodies, spheres, pairs, mats, params)
        ov = max(ov, sphere_forces(bodies, spheres, pairs, walls, mats, params))
        changed += link_forces(bodies, links)
        ov = max(ov, sleeper_contacts(bodies, spheres, mats, params, sc))
        gather_nodes(bodies, links, loads, clock[0], sc.cforce, sc.ctorque)
        disp2, speed, bad = integrate_bodies(bodies, spheres, params)
        clock[0] += dt
        step[0] += 1
        n += 1
        worst = max(worst, ov)
        status = check_step(ov, disp2, speed, bad, params)
        if status == OK and node_displacement2(bodies, sc) > 0.25 * sc.skin[0] * sc.skin[0]:
            status = REBUILD
        if status != OK:
            break
    move_walls(walls, clock[0])
    sum_wall_forces(walls)
    return status, n, worst, changed
