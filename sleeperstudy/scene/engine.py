"""The engine: runs step chunks of the kernels, rebuilds the neighbour list, picks dt.

Orchestration only: every loop over particles or contacts lives in a numba kernel.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numba
import numpy as np

from ..dem import diagnostics, neighbours, timestep
from ..dem._jit import AUTO_MIN_ITEMS
from ..dem.advance import advance_ballast, advance_ballast_linear, advance_ballast_serial, advance_ballast_serial_linear
from ..dem.contact.law import is_linear
from ..dem.integrate import place_spheres, update_omega
from ..dem.state import (
    DT_CRITICAL,
    DT_FIXED,
    DT_LIMITING_BODY,
    DT_SAFETY,
    FAMILY_PAIR,
    FAMILY_WALL,
    M_E,
    M_NU,
    N_FAMILIES,
    N_PARAMS,
    NONFINITE,
    OVERLAP,
    P_DAMPING,
    P_DT,
    P_GX,
    P_GY,
    P_GZ,
    P_MAX_OVERLAP,
    P_SKIN,
    P_V_LIMIT,
    P_XI,
    REBUILD,
    SPEED,
    Scene,
    empty_pairs,
)
from ..dem.walls import refresh_near_walls
from ..errors import SleeperstudyError


class InstabilityError(SleeperstudyError, RuntimeError):
    """The run became unstable; the message says where, when and what to change."""


class StabilityWarning(UserWarning):
    """A fixed time step above the estimated stable limit (the run may become unstable)."""


def make_params(damping=0.2, xi=0.0, gravity=(0.0, 0.0, -9.81), skin=0.002, max_overlap=0.3, v_limit=50.0):
    p = np.zeros(N_PARAMS)
    p[P_DAMPING] = damping
    p[P_XI] = xi
    p[P_GX], p[P_GY], p[P_GZ] = gravity
    p[P_SKIN] = skin
    p[P_MAX_OVERLAP] = max_overlap
    p[P_V_LIMIT] = v_limit
    return p


def new_scene(bodies, spheres, walls, mats, params, safety=0.7, dt_fixed=0.0) -> Scene:
    ns = spheres.radius.shape[0]
    scene = Scene(bodies, spheres, walls, empty_pairs(ns, max(16, 8 * ns)), np.asarray(mats, float), params)
    scene.dt_info[DT_SAFETY] = safety
    scene.dt_info[DT_FIXED] = dt_fixed
    place_spheres(bodies, spheres)
    update_omega(bodies)
    return scene


def rebuild(scene: Scene) -> None:
    """New Verlet list (growing capacity first if needed), history carried, dt refreshed."""
    sp = scene.spheres
    ns = sp.radius.shape[0]
    skin = scene.params[P_SKIN]
    if ns > 0:
        cell = 2.0 * float(sp.radius.max()) + skin
        lo, dims, cstart, items, cell = neighbours.build_grid(sp.pos, cell, max(64, 8 * ns))
        cdat = np.empty((ns, 4))
        cbody = np.empty(ns, sp.body.dtype)
        neighbours.cell_ordered(items, sp.pos, sp.radius, sp.body, cdat, cbody)
        grid = (lo, dims, cell, cstart, items, cdat, cbody)
        counts = np.zeros(ns, np.int64)
        rows = np.empty(ns * neighbours.ROW_WIDTH, np.int32)
        neighbours.scan_pairs(sp.pos, sp.radius, sp.body, skin, *grid, rows, counts)
        start = np.zeros(ns + 1, np.int64)
        np.cumsum(counts, out=start[1:])
        old = scene.pairs
        total = int(start[-1])
        cap = old.j.shape[0]
        new = empty_pairs(ns, int(total * 1.5) + 16 if total > cap else cap)
        new.start[:] = start
        if counts.max() <= neighbours.ROW_WIDTH:
            neighbours.gather_rows(start, rows, new.j)
        else:  # a sphere with more partners than a row holds: scan again into the list itself
            neighbours.fill_pairs(sp.pos, sp.radius, sp.body, skin, *grid, start, new.j)
        neighbours.carry_history(old, new)
        neighbours.build_transpose(new.start, new.j, new.tstart, new.tpair)
        scene.pairs = new
        sp.ref_pos[:] = sp.pos
        refresh_near_walls(sp, scene.walls, skin)
    scene.rebuilds[0] += 1
    refresh_dt(scene)


def refresh_dt(scene: Scene) -> None:
    """dt = safety sqrt(2) min sqrt(m/K) over bodies (dem.timestep), unless dt is fixed."""
    mats = scene.mats
    linear = is_linear(scene.laws, *range(N_FAMILIES))
    K = (timestep.body_stiffness_linear if linear else timestep.body_stiffness)(
        scene.bodies,
        scene.spheres,
        scene.pairs,
        scene.walls,
        mats,
        scene.laws,
        float(mats[:, M_E].max()),
        float(mats[:, M_NU].max()),
    )
    t_crit, limiting = timestep.critical_step(scene.bodies.mass, scene.bodies.inertia, K)
    scene.dt_info[DT_CRITICAL] = math.sqrt(2.0) * t_crit
    scene.dt_info[DT_LIMITING_BODY] = limiting
    fixed = scene.dt_info[DT_FIXED]
    scene.params[P_DT] = fixed if fixed > 0.0 else scene.dt_info[DT_SAFETY] * scene.dt_info[DT_CRITICAL]
    if not math.isfinite(scene.params[P_DT]) or scene.params[P_DT] <= 0.0:
        crit = scene.dt_info[DT_CRITICAL]
        raise InstabilityError(f"time step: no finite stable step (critical {crit:.3g} s); give a fixed dt")
    if 0.0 < fixed and fixed > scene.dt_info[DT_CRITICAL] and not scene.dt_warned:
        # checked before the steps that use it; once per scene object (rebuilds are frequent)
        scene.dt_warned = True
        warnings.warn(
            f"numerics.dt_fixed = {fixed:.3g} s exceeds the estimated stable limit {scene.dt_info[DT_CRITICAL]:.3g} s "
            f"({fixed / scene.dt_info[DT_CRITICAL]:.3g}x) at step {int(scene.step[0])}, t = {scene.time:.6g} s; "
            "the run may become unstable and is then stopped",
            StabilityWarning,
            stacklevel=2,
        )


def _instability_message(scene: Scene, status: int, worst: float) -> str:
    where = f"at step {int(scene.step[0])}, t = {scene.time:.6g} s, dt = {scene.params[P_DT]:.3g} s"
    crit = scene.dt_info[DT_CRITICAL]
    fixed = scene.dt_info[DT_FIXED]
    hint = f"(stable limit {crit:.3g} s, safety {scene.dt_info[DT_SAFETY]:.2g}"
    if fixed > 0:
        hint += f" not applied: numerics.dt_fixed = {fixed:.3g} s is {fixed / crit:.3g}x the limit)"
        advice = "lower numerics.dt_fixed or set it to 0 (automatic step)"
    else:
        hint += ")"
        advice = "lower the time-step safety factor or the stiffness"
    if status == NONFINITE:
        what = "non-finite position or velocity"
    elif status == OVERLAP:
        what = f"overlap {worst:.3g} x radius exceeds max_overlap {scene.params[P_MAX_OVERLAP]:.3g}"
    elif status == SPEED:
        what = f"a body moves faster than v_limit {scene.params[P_V_LIMIT]:.3g} m/s (kinetic energy blow-up)"
    else:
        what = f"status {status}"
    return f"unstable run {where}: {what} {hint}; {advice}"


# the stage kernels' parallel threshold is the one of every kernel called from Python
# (dem._jit.AUTO_MIN_ITEMS); a name here so that tests and studies can lower it
PARALLEL_MIN_SPHERES = AUTO_MIN_ITEMS


def use_parallel(scene: Scene) -> bool:
    """Parallel stage kernels only where they pay: several threads and a large system."""
    return numba.get_num_threads() > 1 and scene.spheres.radius.size >= PARALLEL_MIN_SPHERES


def ballast_loop(scene: Scene, parallel: bool):
    """The ballast step loop for ``scene``: the serial-only twin compiles no parallel kernel, the
    linear ones no Hertzian law (dem.contact.law.is_linear); every twin gives the same results."""
    if is_linear(scene.laws, FAMILY_PAIR, FAMILY_WALL):
        return advance_ballast_linear if parallel else advance_ballast_serial_linear
    return advance_ballast if parallel else advance_ballast_serial


def _advance_ballast(scene: Scene, n: int, t_end: float):
    parallel = use_parallel(scene)
    return ballast_loop(scene, parallel)(
        scene.bodies, scene.spheres, scene.pairs, scene.walls, scene.mats, scene.params, scene.laws,
        scene.clock, scene.step, n, t_end, parallel,
    )  # fmt: skip


def run(scene: Scene, duration: float | None = None, steps: int | None = None, chunk: int = 2000, on_chunk=None,
        advance=_advance_ballast, rebuild_fn=None, needs_rebuild=None):  # fmt: skip
    """Advance by ``duration`` [s] or ``steps``; ``on_chunk(scene)`` runs every ``chunk``
    steps and at the end, and may return True to stop early (rare decisions: reverse a
    plate, stop when settled). Chunks end at multiples of ``chunk`` in the absolute step
    count (and at rebuilds, which depend only on the state, without calling ``on_chunk``),
    so a run resumed from a checkpoint sees its controllers at exactly the same steps as an
    uninterrupted one. Returns the steps done.

    ``advance(scene, n, t_end) -> (status, n_done, worst)`` and ``rebuild_fn(scene)`` let a
    scene with more subsystems (the sleeper) reuse this loop.
    """
    rebuild_fn = rebuild if rebuild_fn is None else rebuild_fn
    if scene.rebuilds[0] == 0 or (needs_rebuild is not None and needs_rebuild()):
        rebuild_fn(scene)
    t_end = scene.time + duration if duration is not None else np.inf
    left = steps if steps is not None else np.iinfo(np.int64).max
    done = 0
    while left > 0 and scene.time < t_end - 0.5 * scene.params[P_DT]:
        status, n, worst = advance(scene, min(chunk - int(scene.step[0]) % chunk, left), t_end)
        done += n
        left -= n
        if worst > scene.peak_overlap[0]:
            scene.peak_overlap[0] = worst
        if status == REBUILD:
            rebuild_fn(scene)
        elif status != 0:
            raise InstabilityError(_instability_message(scene, status, worst))
        finished = left <= 0 or scene.time >= t_end - 0.5 * scene.params[P_DT]
        regular = int(scene.step[0]) % chunk == 0
        if on_chunk is not None and (regular or finished) and on_chunk(scene):
            break
    return done


@dataclass(frozen=True)
class Diagnostics:
    time: float
    step: int
    kinetic: float  # [J] translational + rotational
    kinetic_rot: float
    elastic: float  # [J] stored in contact springs
    potential: float  # [J] m g . x, gravity potential relative to the origin
    contacts_sphere: int
    contacts_wall: int
    dt: float
    max_speed: float

    def asdict(self) -> dict:
        return dict(self.__dict__)


def diagnose(scene: Scene) -> Diagnostics:
    b = scene.bodies
    et, er = diagnostics.kinetic_energy(b)
    ep, cp = diagnostics.pair_energy_and_count(scene.spheres, scene.pairs, scene.mats, scene.laws)
    ew, cw = diagnostics.wall_energy_and_count(scene.spheres, scene.walls, scene.mats, scene.laws)
    g = scene.params[[P_GX, P_GY, P_GZ]]
    # written out, not BLAS (whose kernel, and last bits, depend on the CPU)
    height = b.pos[:, 0] * g[0] + b.pos[:, 1] * g[1] + b.pos[:, 2] * g[2]
    pot = -float(np.sum(b.mass * height)) if b.mass.size else 0.0
    vmax = float(np.sqrt((b.vel**2).sum(axis=1)).max()) if b.mass.size else 0.0
    return Diagnostics(
        scene.time, int(scene.step[0]), et + er, er, ep + ew, pot, int(cp), int(cw), float(scene.params[P_DT]), vmax
    )
