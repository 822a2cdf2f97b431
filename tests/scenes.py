"""Small scenes shared by the tests (built from the public builders)."""

import numpy as np

from sleeperstudy.scene import engine
from sleeperstudy.scene.assemble import make_bodies, make_spheres, make_walls

GLASS = (1e8, 0.3, 0.5, 2500.0)  # soft: large stable steps keep tests fast


def spheres_scene(pos, radius, mats, mat=None, walls=(), gravity=(0, 0, -9.81), damping=0.0, xi=0.0,
                  dt_fixed=0.0, safety=0.7, skin=None):  # fmt: skip
    """Free single-sphere bodies at ``pos`` (n,3) with radii ``radius`` (n,)."""
    pos = np.asarray(pos, float).reshape(-1, 3)
    n = pos.shape[0]
    radius = np.broadcast_to(np.asarray(radius, float), (n,)).copy()
    mats = np.asarray(mats, float).reshape(-1, 4)
    mat = np.zeros(n, np.int64) if mat is None else np.asarray(mat, np.int64)
    rho = mats[mat, 3]
    mass = rho * 4.0 / 3.0 * np.pi * radius**3
    inertia = np.repeat((0.4 * mass * radius**2)[:, None], 3, axis=1)
    bodies = make_bodies(pos, mass, inertia, first_sphere=np.arange(n + 1))
    spheres = make_spheres(np.arange(n), np.zeros((n, 3)), radius, mat)
    w = make_walls(list(walls), n) if walls else make_walls([], n)
    params = engine.make_params(damping=damping, xi=xi, gravity=gravity,
                                skin=0.1 * radius.min() if skin is None else skin)  # fmt: skip
    return engine.new_scene(bodies, spheres, w, mats, params, safety=safety, dt_fixed=dt_fixed)


def floor(mat=1, half=10.0, normal=(0, 0, 1), point=(0, 0, 0), u=(1, 0, 0)):
    return dict(point=point, normal=normal, u=u, half=(half, half), mat=mat)
