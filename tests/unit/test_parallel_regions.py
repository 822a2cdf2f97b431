"""A small scene runs no parallel region (issue 19): its step kernels are the serial twins.

A parallel region hands work to numba's worker threads (and OpenMP workers spin after one), so
the CPU time the worker threads spend while a small scene runs tells whether it entered any.
The same measurement on the same scene with the parallel kernels forced on is the control.
Linux only (per-thread CPU times from /proc).
"""

import os
import sys
import threading
import time

import numba
import numpy as np
import pytest

from sleeperstudy.dem.integrate import place_spheres
from sleeperstudy.scene import engine
from sleeperstudy.scene.assemble import box_walls, make_bodies, make_spheres, make_walls
from sleeperstudy.sleeper.mesh import prism_mesh
from sleeperstudy.sleeper.model import add_sleeper, railhead_loads, run_coupled
from sleeperstudy.tools.demo import drop_scene

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux") or numba.config.NUMBA_NUM_THREADS < 2,
    reason="per-thread CPU time from /proc and two numba threads needed",
)


def _worker_cpu_ticks() -> int:
    """CPU clock ticks used so far by every thread of this process but the calling one."""
    me = threading.get_native_id()
    total = 0
    for tid in os.listdir("/proc/self/task"):
        if int(tid) == me:
            continue
        try:
            with open(f"/proc/self/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
        except FileNotFoundError:
            continue  # the thread ended meanwhile
        total += int(fields[11]) + int(fields[12])  # utime + stime
    return total


def _sleeper_scene():
    """One layer of 0.02 m spheres on a floor under the thesis sleeper, loaded 2 x 5 kN."""
    r = 0.02
    xs = np.arange(-1.36, 1.36 + 1e-9, 2 * r)
    ys = np.arange(-0.16, 0.16 + 1e-9, 2 * r)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    centres = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, r)])
    n = len(centres)
    bodies = make_bodies(centres, np.full(n, 0.1), np.full((n, 3), 0.4 * 0.1 * r**2), first_sphere=np.arange(n + 1))
    spheres = make_spheres(np.arange(n), np.zeros((n, 3)), np.full(n, r), np.zeros(n, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0], [200e9, 0.28, 0.2, 7834.0]])
    walls = make_walls(box_walls(3.0, 0.6, 0.4, mat=1)[:1], n)
    scene = engine.new_scene(bodies, spheres, walls, mats, engine.make_params())
    model = add_sleeper(scene, prism_mesh(), offset=(0.0, 0.0, 2 * r + 0.086))
    railhead_loads(model, -0.75, 0.75, [1, 0.0, 5000.0, 0.0, 0.02])
    return scene, model


def _worker_ticks_while(run) -> int:
    numba.set_num_threads(2)
    try:
        time.sleep(0.3)  # OpenMP workers stop spinning after an earlier region
        before = _worker_cpu_ticks()
        run()
        return _worker_cpu_ticks() - before
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def _small_runs():
    ballast = drop_scene(40, seed=2, box=(0.3, 0.3, 0.4))
    scene, model = _sleeper_scene()
    engine.run(ballast, steps=20)
    run_coupled(scene, model, steps=20)  # compiled and warm before the measurement
    place_spheres.parallel(ballast.bodies, ballast.spheres)  # the worker threads exist

    def run():
        for _ in range(3):
            engine.run(ballast, steps=1500, chunk=500)
            run_coupled(scene, model, steps=300, chunk=100)

    return run


def test_small_scenes_use_no_worker_thread_while_forced_parallel_ones_do(monkeypatch):
    run = _small_runs()
    assert _worker_ticks_while(run) <= 1  # one clock tick (10 ms) of slack for thread bookkeeping
    monkeypatch.setattr(engine, "PARALLEL_MIN_SPHERES", 0)  # the control: same scenes, parallel kernels
    # twice the work, and a low bar: under TBB with the other core busy the calling thread
    # steals most of the work (measured: 2 ticks for one run), idle it is tens of ticks
    assert _worker_ticks_while(lambda: (run(), run())) >= 3
