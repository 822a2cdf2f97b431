"""Per-kernel cost of the ballast step (docs/benchmarks.md, the `kprof` figures).

Times the pair block, the sphere totals and the integration one after another on a bench bed
(each stage kernel called alone, so their sum is not the step: the step fuses the totals with
the integration), the totals again without the walls (every near-wall list emptied), then the
engine's own step loop on a fresh copy. Prints one JSON line: ns per sphere and step of each
kernel, of the whole step, the step rate, listed pairs and contacts per sphere.

Usage: ``python benchmarks/kernel_profile.py BED.h5 [THREADS] [STEPS]`` (defaults 1, 300). Run
it as a script, not with ``python -c``: ``-c`` puts the current directory ahead of PYTHONPATH, so
an A/B of two trees would time one of them twice.
"""

from __future__ import annotations

import copy
import json
import sys
import time

import numba

from sleeperstudy.dem.contact.pairs import pair_forces, pair_forces_serial
from sleeperstudy.dem.contact.sphere_totals import sphere_forces, sphere_forces_serial
from sleeperstudy.dem.integrate import integrate_bodies, integrate_bodies_serial
from sleeperstudy.dem.walls import move_walls
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.scene import engine
from sleeperstudy.scene.edit import spatial_sort

WARM_STEPS = 20  # steps left out of the per-kernel sums (first touches of memory)


def profile(path: str, threads: int = 1, steps: int = 300) -> dict:
    numba.set_num_threads(threads)
    parallel = threads > 1
    base, _ = load_checkpoint(path)
    spatial_sort(base)
    scene = copy.deepcopy(base)
    engine.run(scene, steps=50)
    ns = scene.spheres.radius.size
    pairs_k = pair_forces if parallel else pair_forces_serial
    totals_k = sphere_forces if parallel else sphere_forces_serial
    integrate_k = integrate_bodies if parallel else integrate_bodies_serial
    spent = {"pairs": 0.0, "totals": 0.0, "integrate": 0.0}
    b, sp, w, m, p, laws = scene.bodies, scene.spheres, scene.walls, scene.mats, scene.params, scene.laws
    for k in range(steps):
        move_walls(w, scene.clock[0])
        t0 = time.perf_counter()
        pairs_k(b, sp, scene.pairs, m, p, laws)
        t1 = time.perf_counter()
        totals_k(b, sp, scene.pairs, w, m, p, laws)
        t2 = time.perf_counter()
        integrate_k(b, sp, p)
        t3 = time.perf_counter()
        scene.clock[0] += p[0]
        if k >= WARM_STEPS:
            spent["pairs"] += t1 - t0
            spent["totals"] += t2 - t1
            spent["integrate"] += t3 - t2
    counted = steps - WARM_STEPS
    out = {k: 1e9 * v / counted / ns for k, v in spent.items()}
    # the walls' share of the totals: the same totals with every sphere's near-wall list empty
    bare = copy.deepcopy(scene)
    bare.walls.near[:] = 0
    t0 = time.perf_counter()
    for _ in range(counted):
        totals_k(bare.bodies, bare.spheres, bare.pairs, bare.walls, bare.mats, bare.params, bare.laws)
    out["totals_without_walls"] = 1e9 * (time.perf_counter() - t0) / counted / ns
    whole = copy.deepcopy(base)
    engine.run(whole, steps=50)
    t0 = time.perf_counter()
    engine.run(whole, steps=steps, chunk=steps)
    wall = time.perf_counter() - t0
    out["step_total"] = 1e9 * wall / steps / ns
    out["sphere_steps_per_s"] = steps * ns / wall
    listed = int(scene.pairs.start[-1])
    out["listed_pairs_per_sphere"] = listed / ns
    out["contacts_per_sphere"] = float((scene.pairs.overlap[:listed] > 0).sum()) / ns
    return {k: round(v, 2) for k, v in out.items()}


if __name__ == "__main__":
    args = sys.argv[1:]
    if not args:
        sys.exit("usage: python benchmarks/kernel_profile.py BED.h5 [THREADS] [STEPS]")
    print(json.dumps(profile(args[0], *(int(a) for a in args[1:3]))))
