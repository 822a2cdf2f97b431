"""``sleeperstudy bench``: sphere-steps per second on a dense settled bed of thesis clumps."""

from __future__ import annotations

import copy
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from ..dem._jit import set_threads, threading_info
from ..dem.state import M_E, M_MU
from ..io.checkpoint import load_checkpoint, save_checkpoint
from ..scene import engine
from ..scene.edit import spatial_sort
from .demo import drop_scene

BENCH_E = 30e9
BENCH_MU = 0.45


def build_bench_bed(clumps: int, seed: int = 0) -> engine.Scene:
    """Rain ``clumps`` thesis clumps into the 3.5 x 1.0 m box, settle them soft (0.3 GPa,
    mu 0.01), then switch to kieselkalk (30 GPa, mu 0.45) and relax: a dense resting bed."""
    scene = drop_scene(clumps, seed=seed, box=(3.5, 1.0, 1.5), E=0.3e9, mu=0.01)
    engine.run(scene, duration=0.6, chunk=2000)
    scene.mats[0, M_E] = BENCH_E
    scene.mats[0, M_MU] = BENCH_MU
    engine.refresh_dt(scene)
    engine.run(scene, duration=0.05, chunk=2000)
    return scene


def _compile_times() -> tuple[float, float]:
    """Wall time of a tiny run in a fresh process with an empty numba cache, then again cached."""
    code = (
        "import time;t=time.time();from sleeperstudy.tools.demo import drop_scene;"
        "from sleeperstudy.scene import engine;s=drop_scene(20);engine.run(s,steps=20);"
        "from sleeperstudy.scene import engine as e;e.diagnose(s);print(time.time()-t)"
    )
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        out = []
        for _ in range(2):
            r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
            out.append(float(r.stdout.strip().splitlines()[-1]))
    return out[0], out[1]


def run_bench(clumps=9000, steps=2000, thread_counts=(1, 2), bed=None, cache=None, compile_time=True) -> dict:
    res: dict = {"machine": f"{os.cpu_count()} cores", "clumps_requested": clumps}
    if compile_time:
        res["compile_first_s"], res["compile_cached_s"] = _compile_times()
    t0 = time.time()
    if bed is not None:
        base, _ = load_checkpoint(bed)
    elif cache is not None and Path(cache).exists():
        base, meta = load_checkpoint(cache)
        if json.loads(meta["config_json"]).get("clumps") != clumps:
            base = None
    else:
        base = None
    if base is None:
        base = build_bench_bed(clumps)
        if cache is not None:
            save_checkpoint(cache, base, json.dumps({"clumps": clumps}), "bench", "bed")
    res["bed_build_s"] = time.time() - t0
    spatial_sort(base)
    d = engine.diagnose(base)
    ns = int(base.spheres.radius.size)
    res.update(spheres=ns, contacts=d.contacts_sphere + d.contacts_wall, dt=d.dt,
               bed_height=float(base.spheres.pos[:, 2].max()), kinetic_energy=d.kinetic)  # fmt: skip
    runs = []
    for n in thread_counts:
        set_threads(n)
        scene = copy.deepcopy(base)
        engine.run(scene, steps=50)  # warm-up: touch memory, first rebuild
        r0 = int(scene.rebuilds[0])
        t = time.perf_counter()
        engine.run(scene, steps=steps, chunk=steps)
        wall = time.perf_counter() - t
        nreb = int(scene.rebuilds[0]) - r0
        runs.append(
            dict(
                threads=n,
                sphere_steps_per_s=steps * ns / wall,
                us_per_step=1e6 * wall / steps,
                steps_per_rebuild=steps / max(nreb, 1),
                rebuilds=nreb,
            )
        )
    res["runs"] = runs
    if len(runs) >= 2:
        res["speedup"] = runs[-1]["sphere_steps_per_s"] / runs[0]["sphere_steps_per_s"]
    res["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    res["numpy"] = np.__version__
    res.update(threading_info())
    return res
