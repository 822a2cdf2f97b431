"""Step loops: many steps per call, stopping early for a rebuild or an instability.

A scene calls the loop for what it contains; this one is the ballast scene (spheres,
clumps, walls). Other loops (sleeper only, coupled) reuse the same stage kernels.
"""

from ._jit import jit
from .contact.pairs import pair_forces, pair_forces_serial
from .contact.sphere_totals import sphere_forces, sphere_forces_serial
from .integrate import integrate_bodies, integrate_bodies_serial
from .state import NONFINITE, OK, OVERLAP, P_DT, P_MAX_OVERLAP, P_SKIN, P_V_LIMIT, REBUILD, SPEED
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
            ov = max(ov, sphere_forces(bodies, spheres, pairs, walls, mats, params, laws))
            disp2, speed, bad = integrate_bodies(bodies, spheres, params)
        else:
            ov = pair_forces_serial(bodies, spheres, pairs, mats, params, laws)
            ov = max(ov, sphere_forces_serial(bodies, spheres, pairs, walls, mats, params, laws))
            disp2, speed, bad = integrate_bodies_serial(bodies, spheres, params)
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
