"""Step loops with a PFM sleeper: links only (cantilever, calibration) and coupled to ballast.

Each step, in order: walls move, ballast pair forces (coupled loop only), sphere-vs-sleeper
contacts (coupled only; they leave the node reactions in ``cforce/ctorque`` and their forces on
the spheres for later), link forces and node gather (``fext/text`` of every node = links +
contact reactions + prescribed load), then the ballast's fused sphere totals and integration
(the coupled twin adds the sleeper's forces to each sphere after its totals), and
``check_step``.
"""

import math

from . import advance
from ._jit import dual, jit, loop_twins, specialised
from .advance import check_step
from .contact.law import _hertzian, is_linear
from .contact.pairs import pair_forces, pair_forces_linear, pair_forces_linear_serial, pair_forces_serial
from .contact.sleeper import (
    add_reactions,
    node_displacement2,
    parallel_pays,
    reaction_rows,
    sleeper_contact_forces,
    sleeper_contact_forces_serial,
)
from .contact.sleeper_twins import sleeper_contact_forces_linear, sleeper_contact_forces_linear_serial
from .integrate import sign
from .links import gather_range, load_signal
from .links_batched import link_constants, link_range_batched
from .load_table import add_table_loads, table_load_power
from .state import (
    DRIVEN,
    FAMILY_PAIR,
    FAMILY_SLEEPER,
    FAMILY_WALL,
    L_MODEL,
    OK,
    P_DAMPING,
    P_DT,
    P_E_LOADS,
    P_GX,
    P_GY,
    P_GZ,
    P_SKIN,
    REBUILD,
    SIG_MODE,
    SIG_TABLE,
)
from .walls import move_walls, move_walls_checked, sum_wall_forces


@jit
def integrate_nodes(bodies, params):
    """One step of sphere-less bodies with isotropic inertia (sleeper nodes), serial.

    Translation and local damping exactly as dem.integrate (leapfrog, per component
    a_k <- a_k (1 - lambda sign(a_k (v_k + a_k dt / 2)))). Rotation: for an isotropic body the
    free rotor is a uniform rotation about the fixed world L, so after the torque kick
    L <- L + T dt the orientation turns by |omega| dt about omega = L / I (exact; docs/model.md
    sec. 6 (\"Integration\")). Body-frame angmom is kept consistent with
    dem.integrate, so a state can move between the two integrators.
    Returns (max speed, any non-finite).

    Fused on purpose: one pass over the nodes per step.
    """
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
    for b in range(bodies.mass.shape[0]):
        m = b_mass[b]
        mask = b_blocked[b]
        for k in range(3):
            if mask & (1 << k):
                if mask & DRIVEN:  # prescribed velocity (dem.state.DRIVEN)
                    b_pos[b, k] += b_vel[b, k] * dt
                continue
            gk = g0 if k == 0 else (g1 if k == 1 else g2)
            a = (b_fext[b, k] + m * gk) / m
            v = b_vel[b, k]
            if lam > 0.0:
                a *= 1.0 - lam * sign(a * (v + 0.5 * dt * a))
            v += a * dt
            b_vel[b, k] = v
            b_pos[b, k] += v * dt
        if not (mask & 8):
            inertia = b_inertia[b, 0]
            L0 = inertia * b_omega[b, 0]
            L1 = inertia * b_omega[b, 1]
            L2 = inertia * b_omega[b, 2]
            T0, T1, T2 = b_text[b, 0], b_text[b, 1], b_text[b, 2]
            if lam > 0.0:
                T0 *= 1.0 - lam * sign(T0 * b_omega[b, 0])
                T1 *= 1.0 - lam * sign(T1 * b_omega[b, 1])
                T2 *= 1.0 - lam * sign(T2 * b_omega[b, 2])
            L0 += T0 * dt
            L1 += T1 * dt
            L2 += T2 * dt
            inv_i = 1.0 / inertia
            w0, w1, w2 = L0 * inv_i, L1 * inv_i, L2 * inv_i
            qw, qx, qy, qz = b_quat[b, 0], b_quat[b, 1], b_quat[b, 2], b_quat[b, 3]
            h2 = 0.25 * dt * dt * (w0 * w0 + w1 * w1 + w2 * w2)  # (half angle)^2
            if h2 > 0.0:
                if h2 < 1e-6:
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
        vx, vy, vz = b_vel[b, 0], b_vel[b, 1], b_vel[b, 2]
        sp2 = vx * vx + vy * vy + vz * vz
        if not math.isfinite(sp2 + b_pos[b, 0] + b_pos[b, 1] + b_pos[b, 2]):
            bad = 1
        speed_max = max(speed_max, sp2)
    return math.sqrt(speed_max), bad


@jit
def sleeper_internal(bodies, links, loads, t, cforce, ctorque, link_cst):
    """Link forces, then every node's fext/text = links + (cforce, ctorque) + prescribed load.
    ``link_cst``: the links' constants, dem.links_batched.link_constants(links).

    Serial: 366 links and 124 nodes take microseconds, less than waking a thread team.
    Returns the number of links that changed state (broke or lost cohesion).
    """
    changed = link_range_batched(bodies, links, link_cst)
    fext = bodies.fext
    text = bodies.text
    gather_range(0, links.node_body.shape[0], links, fext, text, cforce, ctorque)
    if int(loads.signal[SIG_MODE]) == SIG_TABLE:  # a branch of its own: the scalar modes stay as they were
        add_table_loads(bodies, links, loads, t)
        return changed
    F = load_signal(t, loads.signal)
    for q in range(loads.node.shape[0]):
        b = links.node_body[loads.node[q]]
        s = F * loads.factor[loads.group[q]]
        for k in range(3):
            fext[b, k] += s * loads.share[q, k]
    return changed


@jit
def load_power(bodies, links, loads, t):
    """Power of the prescribed railhead loads at time t with the current node velocities [W]."""
    if int(loads.signal[SIG_MODE]) == SIG_TABLE:
        return table_load_power(bodies, links, loads, t)
    F = load_signal(t, loads.signal)
    p = 0.0
    for q in range(loads.node.shape[0]):
        b = links.node_body[loads.node[q]]
        s = F * loads.factor[loads.group[q]]
        for k in range(3):
            p += s * loads.share[q, k] * bodies.vel[b, k]
    return p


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
    link_cst = link_constants(links)
    while n < max_steps and clock[0] < t_end - 0.5 * dt:
        changed += sleeper_internal(bodies, links, loads, clock[0], cforce, ctorque, link_cst)
        speed, bad = integrate_nodes(bodies, params)
        clock[0] += dt
        step[0] += 1
        n += 1
        status = check_step(0.0, 0.0, speed, bad, params)
        if status != OK:
            break
    return status, n, changed


@jit
def _add_sleeper_reactions(r0, r1, sc, bodies, spheres, laws):
    """dem.advance's ``add_extra`` for the coupled step: the sleeper's forces on the spheres of
    candidate rows r0 .. r1-1 (dem.contact.sleeper.add_reactions)."""
    plastic = _hertzian(int(laws[FAMILY_SLEEPER, L_MODEL]))
    add_reactions(r0, r1, sc.cand_sphere, sc.c_count, sc.c_force, sc.c_point, sc.c_plastic, plastic, spheres.body,
                  bodies.pos, spheres.force, spheres.torque, spheres.plastic)  # fmt: skip


# the ballast's fused totals and integration, adding the sleeper's reactions (computed earlier in
# the step) to each block's spheres after their totals: the same sums as the stages in sequence
coupled_totals_and_bodies, coupled_totals_and_bodies_serial = dual(
    specialised(advance._totals_and_bodies, "_coupled", extra_rows=reaction_rows, add_extra=_add_sleeper_reactions)
)
coupled_totals_and_bodies_linear, coupled_totals_and_bodies_linear_serial = dual(
    specialised(advance._totals_and_bodies, "_coupled_linear_chain", extra_rows=reaction_rows,
                add_extra=_add_sleeper_reactions, HERTZIAN_CHAIN=False)
)  # fmt: skip


@jit
def coupled_steps(bodies, spheres, pairs, walls, mats, params, laws, links, loads, sc, clock, step, max_steps, t_end,
                  parallel):  # fmt: skip
    """Ballast + sleeper. ``sc`` is the SleeperContacts record (dem.contact.sleeper), ``laws``
    the contact law of each pair family (Scene.laws, dem.contact.law).

    parallel: run the parallel stage kernels (else their serial twins; same results).
    Returns (status, steps done, worst overlap ratio, link state changes). REBUILD is returned
    when a sphere or a sleeper node moved more than skin/2 since the last rebuild (then the
    Verlet list and the sleeper candidate list must both be rebuilt).
    """
    dt = params[P_DT]
    n = 0
    status = OK
    worst = 0.0
    changed = 0
    link_cst = link_constants(links)
    while n < max_steps and clock[0] < t_end - 0.5 * dt:
        move_walls_checked(spheres, walls, clock[0], params[P_SKIN])
        if parallel:
            ov = pair_forces(bodies, spheres, pairs, mats, params, laws)
        else:
            ov = pair_forces_serial(bodies, spheres, pairs, mats, params, laws)
        # the sleeper's contacts before the sphere totals, their forces on the spheres deferred
        # to the fused stage (added there after each sphere's totals, as if in sequence)
        if parallel and parallel_pays(sc):
            ov = max(ov, sleeper_contact_forces(bodies, spheres, mats, params, sc, laws, True))
        else:
            ov = max(ov, sleeper_contact_forces_serial(bodies, spheres, mats, params, sc, laws, True))
        changed += sleeper_internal(bodies, links, loads, clock[0], sc.cforce, sc.ctorque, link_cst)
        if parallel:
            ov_w, disp2, speed, bad = coupled_totals_and_bodies(bodies, spheres, pairs, walls, mats, params, laws, sc)
        else:
            ov_w, disp2, speed, bad = coupled_totals_and_bodies_serial(bodies, spheres, pairs, walls, mats, params,
                                                                       laws, sc)  # fmt: skip
        ov = max(ov, ov_w)
        # the loads of this step over the displacement v_new dt (the ledger's load work)
        params[P_E_LOADS] += load_power(bodies, links, loads, clock[0]) * dt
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


# the coupled loop of a run that never uses the parallel kernels, with no reference to them
# (as dem.advance.advance_ballast_serial: numba would compile them for the dead branch)
coupled_steps_serial = jit(
    specialised(
        coupled_steps.py_func, "_serial_only", pair_forces=pair_forces_serial,
        sleeper_contact_forces=sleeper_contact_forces_serial,
        coupled_totals_and_bodies=coupled_totals_and_bodies_serial,
    )
)  # fmt: skip


# the coupled loops of a scene none of whose laws (pairs, walls, sleeper) has damage, chosen in
# Python: the Hertzian laws' code is never compiled or loaded for them (dem.contact.law.is_linear)
coupled_steps_linear, coupled_steps_serial_linear = loop_twins(
    coupled_steps.py_func, "_linear_chain",
    parallel={"pair_forces": pair_forces_linear, "sleeper_contact_forces": sleeper_contact_forces_linear,
              "coupled_totals_and_bodies": coupled_totals_and_bodies_linear},
    serial={"pair_forces_serial": pair_forces_linear_serial,
            "sleeper_contact_forces_serial": sleeper_contact_forces_linear_serial,
            "coupled_totals_and_bodies_serial": coupled_totals_and_bodies_linear_serial},
)  # fmt: skip


def coupled_loop(laws, parallel):
    """The coupled step loop for Scene.laws: the serial-only twin compiles no parallel kernel,
    the linear ones (no law with damage in any family) no Hertzian law; the same results."""
    if is_linear(laws, FAMILY_PAIR, FAMILY_WALL, FAMILY_SLEEPER):
        return coupled_steps_linear if parallel else coupled_steps_serial_linear
    return coupled_steps if parallel else coupled_steps_serial


def advance_coupled(bodies, spheres, pairs, walls, mats, params, laws, links, loads, sc, clock, step, max_steps,
                    t_end, parallel):  # fmt: skip
    """:func:`coupled_steps` (or the twin :func:`coupled_loop` picks) called from Python;
    ``laws`` is Scene.laws (the law of each pair family)."""
    return coupled_loop(laws, parallel)(bodies, spheres, pairs, walls, mats, params, laws, links, loads, sc, clock,
                                        step, max_steps, t_end, parallel)  # fmt: skip
