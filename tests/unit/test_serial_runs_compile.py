"""A run that never goes parallel (a small scene, or one thread) compiles no parallel kernel:
its step loops are twins that do not reference them (dem.advance.advance_ballast_serial,
dem.advance_sleeper.coupled_steps_serial), so a cold start compiles only what it runs
(measured on the small preset's bed, placement and load: 78 -> 60 s of compiling)."""

import os
import subprocess
import sys

PROBE = """
import numpy as np
from sleeperstudy.dem.contact import pairs, sleeper, sphere_totals
from sleeperstudy.dem import advance, advance_sleeper, integrate
from sleeperstudy.scene import energy, engine
from sleeperstudy.sleeper.mesh import prism_mesh
from sleeperstudy.sleeper.model import add_sleeper, railhead_loads, run_coupled
from sleeperstudy.tools.demo import drop_scene

ballast = drop_scene(40, seed=2, box=(0.3, 0.3, 0.4))
engine.run(ballast, steps=50)
energy.snapshot_fresh(ballast)
scene = drop_scene(40, seed=3, box=(2.9, 0.4, 0.4))
engine.run(scene, steps=200)
model = add_sleeper(scene, prism_mesh(), offset=(0.0, 0.0, 0.2))
railhead_loads(model, -0.75, 0.75, [1, 0.0, 500.0, 0.0, 0.02])
run_coupled(scene, model, steps=50)
serial = [advance.advance_ballast_serial, advance_sleeper.coupled_steps_serial, pairs.pair_forces_serial]
parallel = [advance.advance_ballast, advance_sleeper.coupled_steps, pairs.pair_forces, sphere_totals.sphere_forces,
            advance.totals_and_bodies, sleeper.sleeper_contact_forces, integrate.integrate_bodies]
print(all(len(k.signatures) > 0 for k in serial), sum(len(k.signatures) for k in parallel))
"""


def test_a_run_that_never_goes_parallel_compiles_no_parallel_kernel(tmp_path):
    # a fresh interpreter and a fresh numba cache: a kernel loaded from the cache brings its
    # callees' machine code along, and those never register a signature
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["True", "0"]
