"""Small scenes shared by the tests (the validation cases' builders, sleeperstudy.verify.scenes,
and a sleeper on a tiny box)."""

import math

import numba
import numpy as np

from sleeperstudy.scene import energy, engine
from sleeperstudy.scene.assemble import box_walls, make_bodies, make_spheres, make_walls
from sleeperstudy.sleeper.mesh import prism_mesh
from sleeperstudy.sleeper.model import add_sleeper, run_coupled
from sleeperstudy.verify.scenes import floor, spheres_scene  # noqa: F401

GLASS = (1e8, 0.3, 0.5, 2500.0)  # soft: large stable steps keep tests fast


def box_with_sleeper(laws, r_s=0.02):
    """Two layers of spheres (5 x 3 on the floor of a walled box, 4 x 2 in their pockets,
    falling into them) and a short sleeper resting on the top layer."""
    g = 2.02 * r_s
    X, Y = np.meshgrid(np.arange(-2, 3) * g, np.arange(-1, 2) * g, indexing="ij")
    bottom = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, r_s)])
    z_top = r_s + math.sqrt(4.0 - 2.0 * 1.01**2) * r_s + 1e-5
    X, Y = np.meshgrid((np.arange(-2, 2) + 0.5) * g, (np.arange(-1, 1) + 0.5) * g, indexing="ij")
    top = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, z_top)])
    centres = np.vstack([bottom, top])
    n = len(centres)
    mass = 0.09
    b = make_bodies(centres, np.full(n, mass), np.full((n, 3), 0.4 * mass * r_s**2), first_sphere=np.arange(n + 1))
    s = make_spheres(np.arange(n), np.zeros((n, 3)), np.full(n, r_s), np.zeros(n, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0], [200e9, 0.28, 0.2, 7834.0]])
    walls = make_walls(box_walls(0.24, 0.14, 0.2, mat=1), n)
    scene = engine.new_scene(b, s, walls, mats, engine.make_params(damping=0.2))
    scene.laws = laws
    mesh = prism_mesh(length=0.16, width=0.08, height=0.04, stations=4)
    model = add_sleeper(scene, mesh, block_y=False, offset=(0.0, 0.0, z_top + r_s + 0.006 + 0.02))
    return scene, model


def drop_balance(scene, model, settle_steps=500, steps=6000):
    """The energy balance of ``steps`` coupled steps after ``settle_steps`` (one thread, as
    the serial twins the small scenes run)."""
    numba.set_num_threads(1)
    try:
        run_coupled(scene, model, steps=settle_steps, chunk=500)
        start = energy.snapshot(scene, model)
        run_coupled(scene, model, steps=steps, chunk=500)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    delta = {}
    energy.accumulate(delta, start, energy.snapshot(scene, model))
    return energy.balance(delta)
