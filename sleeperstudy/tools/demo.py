"""The small drop-into-a-box scene: the embedded default main job of the DEM core."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..dem.state import WALL_FLOOR
from ..io import schema as S
from ..io.checkpoint import save_checkpoint
from ..io.timeseries import append_rows, write_summary
from ..scene import engine
from ..scene.assemble import box_walls, clumps_from_template, make_walls
from ..scene.clump import thesis_template
from ..scene.rainfall import rain_clumps

STEEL = (200e9, 0.28, 0.2, 7834.0)


def drop_scene(n_clumps=200, seed=0, box=(0.6, 0.4, 0.6), E=30e9, mu=0.45, scale=1.0, safety=0.7, damping=0.2):
    """``n_clumps`` thesis clumps (times ``scale``) rained into the lower part of an open box."""
    rng = np.random.default_rng(seed)
    tpl = thesis_template(scale=scale)
    solid = n_clumps * float((4 / 3 * np.pi * tpl.radii**3).sum())
    height = max(2.5 * tpl.extent, solid / (0.2 * box[0] * box[1]))
    lo = (-box[0] / 2, -box[1] / 2, 0.0)
    hi = (box[0] / 2, box[1] / 2, height)
    centres, quats = rain_clumps(tpl, n_clumps, lo, hi, rng)
    bodies, spheres = clumps_from_template(tpl, centres, quats, mat=0)
    mats = np.array([[E, 0.2, mu, 2660.0], STEEL])
    walls = make_walls(box_walls(box[0], box[1], max(box[2], height + 0.1), mat=1), spheres.radius.size)
    params = engine.make_params(damping=damping, skin=0.1 * float(tpl.radii.min()))
    return engine.new_scene(bodies, spheres, walls, mats, params, safety=safety)


def run_demo(out: Path, clumps: int = 300, duration: float = 0.5, seed: int = 0) -> dict:
    """Run the drop, append diagnostics every 2 ms, write a final checkpoint; return figures."""
    out = Path(out)
    if out.exists():
        out.unlink()
    scene = drop_scene(clumps, seed=seed)
    t0 = time.time()
    sample_every = 0.002
    next_t = [0.0]

    def record(sc):
        if sc.time + 1e-12 >= next_t[0]:
            d = engine.diagnose(sc)
            append_rows(
                out,
                S.SERIES,
                dict(
                    time=d.time,
                    kinetic_energy=d.kinetic,
                    contacts=d.contacts_sphere + d.contacts_wall,
                    floor_force=sc.walls.force[WALL_FLOOR, 2],
                    dt=d.dt,
                ),
            )
            next_t[0] = sc.time + sample_every
        return False

    record(scene)
    steps = engine.run(scene, duration=duration, chunk=200, on_chunk=record)
    wall = time.time() - t0
    weight = float(scene.bodies.mass.sum() * 9.81)
    save_checkpoint(
        out.with_suffix(".checkpoint.h5"), scene, json.dumps({"demo": {"clumps": clumps, "seed": seed}}), "demo", "end"
    )
    d = engine.diagnose(scene)
    res = dict(
        file=str(out),
        clumps=clumps,
        spheres=int(scene.spheres.radius.size),
        steps=int(steps),
        simulated_time=scene.time,
        wall_time=wall,
        sphere_steps_per_s=steps * scene.spheres.radius.size / wall,
        kinetic_energy=d.kinetic,
        contacts=d.contacts_sphere + d.contacts_wall,
        floor_force_ratio=float(-scene.walls.force[WALL_FLOOR, 2] / weight),
        dt=d.dt,
    )
    write_summary(out, res)
    return res
