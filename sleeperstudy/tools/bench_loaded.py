"""The bench under load: the thesis sleeper pressed into the bench bed, its load rising while
the steps are timed, so contacts open, close and slide as in a load cycle."""

from __future__ import annotations

import copy
import time

import numpy as np

from ..dem._jit import set_threads
from ..dem.links import load_signal
from ..dem.state import P_DT, ramp_signal
from ..scene.edit import remove_bodies
from ..scene.engine import Scene
from ..sleeper.mesh import THESIS, SleeperMesh, prism_mesh
from ..sleeper.model import SleeperModel, add_sleeper, railhead_loads, run_coupled

RAIL_X = 0.75  # [m] railhead positions +-x of the thesis sleeper


def seat_level(bed: Scene, mesh: SleeperMesh, percentile: float = 80.0) -> float:
    """Level the bed under the sleeper's footprint: drop the clumps sticking up above the
    ``percentile`` of the sphere tops there, so the sleeper rests on many stones at once (as
    after a placement) instead of on the few highest ones. Returns the level [m]."""
    sp = bed.spheres
    lo, hi = mesh.bounds()
    foot = (np.abs(sp.pos[:, 0]) < hi[0] + 0.03) & (np.abs(sp.pos[:, 1]) < hi[1] + 0.03)
    tops = sp.pos[:, 2] + sp.radius
    level = float(np.percentile(tops[foot & (tops > tops.max() - 0.08)], percentile))
    high = np.zeros(bed.bodies.mass.size, bool)
    high[sp.body[foot & (tops > level)]] = True
    remove_bodies(bed, high)
    return level


def seated_sleeper(bed: Scene, f_seat: float = 5000.0, settle: float = 0.012) -> tuple[Scene, SleeperModel]:
    """A copy of ``bed`` with the thesis sleeper seated on it under ``f_seat`` [N] per railhead."""
    scene = copy.deepcopy(bed)
    mesh = prism_mesh()
    level = seat_level(scene, mesh)
    model = add_sleeper(scene, mesh, offset=(0.0, 0.0, level + THESIS.node_radius + 0.5 * THESIS.height + 2e-4))
    t0 = scene.time
    railhead_loads(model, -RAIL_X, RAIL_X, ramp_signal(0.0, f_seat, t0, t0 + 0.5 * settle))
    run_coupled(scene, model, duration=settle, chunk=1000)
    return scene, model


def time_loaded(scene: Scene, model: SleeperModel, steps: int, thread_counts, f_total: float = 40e3) -> list[dict]:
    """Sphere-steps per second of ``steps`` coupled steps while the load per railhead rises from
    its seating value to ``f_total`` / 2, on each thread count (from the same state)."""
    ns = int(scene.spheres.radius.size)
    runs = []
    for n in thread_counts:
        set_threads(n)
        sc, mo = copy.deepcopy(scene), copy.deepcopy(model)
        run_coupled(sc, mo, steps=20)  # warm-up
        t0 = sc.time
        f_seat = float(load_signal(t0, mo.loads.signal))
        railhead_loads(mo, -RAIL_X, RAIL_X, ramp_signal(f_seat, 0.5 * f_total, t0, t0 + steps * sc.params[P_DT]))
        contacts0 = mo.contact_count
        r0 = int(sc.rebuilds[0])
        t = time.perf_counter()
        run_coupled(sc, mo, steps=steps, chunk=steps)
        wall = time.perf_counter() - t
        nreb = int(sc.rebuilds[0]) - r0
        runs.append(
            dict(
                threads=n,
                sphere_steps_per_s=steps * ns / wall,
                sphere_steps_per_s_per_thread=steps * ns / wall / n,
                ns_per_sphere_step=1e9 * wall / (steps * ns),
                us_per_step=1e6 * wall / steps,
                rebuilds_per_1000_steps=1000.0 * nreb / steps,
                sleeper_contacts=(contacts0, mo.contact_count),
                sleeper_force_z=float(mo.contacts.cforce[:, 2].sum()),
            )
        )
    set_threads(None)
    return runs
