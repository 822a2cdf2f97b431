"""Step loops: many steps per call, stopping early for a rebuild or an instability.

A scene calls the loop for what it contains; this one is the ballast scene (spheres,
clumps, walls). Other loops (sleeper only, coupled) reuse the same stage kernels.
"""

import numpy as np

from ._jit import BLOCK, dual, folded, jit, loop_twins, prange, specialised
from .contact.law import _hertzian
from .contact.pairs import pair_forces, pair_forces_linear, pair_forces_linear_serial, pair_forces_serial
from .contact.sphere_totals import sphere_block, sphere_block_linear
from .integrate_batched import integrate_block_batched
from .state import (
    FAMILY_WALL,
    L_MODEL,
    NONFINITE,
    OK,
    OVERLAP,
    P_DAMPING,
    P_DT,
    P_E_DAMP,
    P_E_PLASTIC,
    P_E_SLIP,
    P_E_VISC,
    P_E_WALLS,
    P_GX,
    P_GY,
    P_GZ,
    P_MAX_OVERLAP,
    P_SKIN,
    P_V_LIMIT,
    P_XI,
    REBUILD,
    SPEED,
)  # fmt: skip
from .walls import move_walls, move_walls_checked, sum_wall_forces


@jit
def check_step(worst_overlap, disp2, speed, bad, params):
    """Status after a step: instabilities first, then whether the Verlet list expired."""
    if bad:
        return NONFINITE
    if worst_overlap > params[P_MAX_OVERLAP]:
        return OVERLAP
    if speed > params[P_V_LIMIT]:
        return SPEED
    half = 0.5 * params[P_SKIN]
    if disp2 > half * half:
        return REBUILD
    return OK


@jit
def _no_rows(extra, first_sphere, nblocks, block):
    return np.zeros(nblocks + 1, np.int64)


@jit
def _add_nothing(r0, r1, extra, bodies, spheres, laws):
    pass


# what other forces the fused stage adds to a block's spheres after their totals: none in the
# ballast scene; the coupled scene's twin (dem.advance_sleeper) adds the sleeper's reactions
extra_rows = _no_rows
add_extra = _add_nothing
# False in the twins compiled for scenes whose wall law has no damage (see
# dem.contact.pairs.HERTZIAN_CHAIN): the Hertzian sphere block is then never typed
HERTZIAN_CHAIN = True


def _totals_and_bodies(bodies, spheres, pairs, walls, mats, params, laws, extra):
    """Sphere totals (dem.contact.sphere_totals) and integration (dem.integrate) fused per
    block of bodies: a block's sphere forces are summed, then its bodies moved while those
    forces are still in cache, in one parallel region instead of two. Every body's arithmetic
    is that of the two stages run one after the other (a sphere's wall contacts read only its
    own body, which no other block moves). The ledger is summed in block order. ``extra``:
    forces computed earlier in the step that a block adds to its spheres after their totals
    (``add_extra`` rows ``extra_rows``; None in the ballast scene). Returns (largest wall
    overlap / R, max displacement^2 since the last rebuild, max speed, any non-finite)."""
    dt = params[P_DT]
    xi = params[P_XI]
    lam = params[P_DAMPING]
    g0, g1, g2 = params[P_GX], params[P_GY], params[P_GZ]
    law = laws[FAMILY_WALL]
    model = int(law[L_MODEL])
    hertzian = _hertzian(model)
    first = bodies.first_sphere
    nb = bodies.mass.shape[0]
    nblocks = (nb + BLOCK - 1) // BLOCK
    worst = 0.0
    disp2_max = 0.0
    speed_max = 0.0
    bad = 0
    work = np.zeros((nblocks, 5))
    rows = extra_rows(extra, first, nblocks, BLOCK)
    for q in prange(nblocks):
        c = folded(q, nblocks)
        lo = c * BLOCK
        hi = min(nb, lo + BLOCK)
        if HERTZIAN_CHAIN and hertzian:
            w, work[c, 0], work[c, 1], work[c, 2], work[c, 4] = sphere_block(
                first[lo], first[hi], bodies, spheres, pairs, walls, mats, dt, xi, model, law
            )
        else:
            w, work[c, 0], work[c, 1], work[c, 2], work[c, 4] = sphere_block_linear(
                first[lo], first[hi], bodies, spheres, pairs, walls, mats, dt, xi, model, law
            )
        if rows[c + 1] > rows[c]:
            add_extra(rows[c], rows[c + 1], extra, bodies, spheres, laws)
        d2, sp, nf, work[c, 3] = integrate_block_batched(lo, hi, bodies, spheres, dt, lam, g0, g1, g2)
        worst = max(worst, w)
        disp2_max = max(disp2_max, d2)
        speed_max = max(speed_max, sp)
        bad = max(bad, nf)
    for c in range(nblocks):
        params[P_E_SLIP] += work[c, 0]
        params[P_E_VISC] += work[c, 1]
        params[P_E_WALLS] += work[c, 2]
        params[P_E_DAMP] += work[c, 3]
        params[P_E_PLASTIC] += work[c, 4]
    return worst, disp2_max, speed_max, bad


totals_and_bodies, totals_and_bodies_serial = dual(_totals_and_bodies)
totals_and_bodies_linear, totals_and_bodies_linear_serial = dual(
    specialised(_totals_and_bodies, "_linear_chain", HERTZIAN_CHAIN=False)
)


@jit
def advance_ballast(bodies, spheres, pairs, walls, mats, params, laws, clock, step, max_steps, t_end, parallel):
    """Up to ``max_steps`` steps or until t_end; returns (status, steps done, worst overlap).

    laws: Scene.laws, the contact law of each pair family (dem.contact.law).
    clock: (1,) [s] time, step: (1,) int64 step counter, both advanced in place.
    parallel: run the parallel stage kernels (else their serial twins; same results).
    """
    dt = params[P_DT]
    n = 0
    status = OK
    worst = 0.0
    while n < max_steps and clock[0] < t_end - 0.5 * dt:
        move_walls_checked(spheres, walls, clock[0], params[P_SKIN])
        if parallel:
            ov = pair_forces(bodies, spheres, pairs, mats, params, laws)
            ov_w, disp2, speed, bad = totals_and_bodies(bodies, spheres, pairs, walls, mats, params, laws, None)
        else:
            ov = pair_forces_serial(bodies, spheres, pairs, mats, params, laws)
            ov_w, disp2, speed, bad = totals_and_bodies_serial(bodies, spheres, pairs, walls, mats, params, laws, None)
        ov = max(ov, ov_w)
        clock[0] += dt
        step[0] += 1
        n += 1
        worst = max(worst, ov)
        status = check_step(ov, disp2, speed, bad, params)
        if status != OK:
            break
    move_walls(walls, clock[0])
    sum_wall_forces(walls)
    return status, n, worst


# the step loop of a run that never uses the parallel kernels (one thread, or a small scene):
# numba compiles every callee of a loop, both branches of ``if parallel`` included, so with
# ``advance_ballast`` alone such a run would compile the parallel kernels too
advance_ballast_serial = jit(
    specialised(
        advance_ballast.py_func, "_serial_only",
        pair_forces=pair_forces_serial, totals_and_bodies=totals_and_bodies_serial,
    )
)  # fmt: skip


# the step loops of a scene whose pair and wall laws have no damage (dem.contact.law.is_linear,
# chosen in Python): no Hertzian block is compiled or loaded for them (docs/benchmarks.md)
advance_ballast_linear, advance_ballast_serial_linear = loop_twins(
    advance_ballast.py_func, "_linear_chain",
    parallel={"pair_forces": pair_forces_linear, "totals_and_bodies": totals_and_bodies_linear},
    serial={"pair_forces_serial": pair_forces_linear_serial,
            "totals_and_bodies_serial": totals_and_bodies_linear_serial},
)  # fmt: skip
