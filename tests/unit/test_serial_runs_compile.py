"""A run that never goes parallel (a small scene, or one thread) compiles no parallel kernel:
its step loops are twins that do not reference them (dem.advance.advance_ballast_serial,
dem.advance_sleeper.coupled_steps_serial), so a cold start compiles only what it runs
(measured on the small preset's bed, placement and load: 78 -> 60 s of compiling). A run whose
laws have no damage compiles none of the Hertzian laws' traversals either: its loops are the
linear twins (dem.contact.law.is_linear; the tiny chain on one thread: docs/benchmarks.md)."""

import os
import subprocess
import sys

PROBE = """
import numpy as np
from sleeperstudy.dem.contact import layer, pairs, sleeper, sleeper_twins, sphere_totals
from sleeperstudy.dem import advance, advance_sleeper, integrate, timestep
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
serial = [advance.advance_ballast_serial_linear, advance_sleeper.coupled_steps_serial_linear,
          pairs.pair_forces_linear_serial, timestep.body_stiffness_linear.serial]
parallel = [advance.advance_ballast, advance_sleeper.coupled_steps, pairs.pair_forces, sphere_totals.sphere_forces,
            advance.totals_and_bodies, sleeper.sleeper_contact_forces, integrate.integrate_bodies,
            advance.advance_ballast_linear, advance_sleeper.coupled_steps_linear, pairs.pair_forces_linear,
            advance.totals_and_bodies_linear, sleeper_twins.sleeper_contact_forces_linear]
hertzian = [advance.advance_ballast_serial, advance_sleeper.coupled_steps_serial, pairs._pair_block,
            sphere_totals.sphere_block, sleeper._contact_forces, layer.contact_share, layer.normal_force,
            timestep.body_stiffness.serial]
print(all(len(k.signatures) > 0 for k in serial), sum(len(k.signatures) for k in parallel),
      [k.py_func.__name__ for k in hertzian if k.signatures])
"""


def test_a_linear_run_that_never_goes_parallel_compiles_no_parallel_and_no_hertzian_kernel(tmp_path):
    # a fresh interpreter and a fresh numba cache: a kernel loaded from the cache brings its
    # callees' machine code along, and those never register a signature
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.split() == ["True", "0", "[]"]
