"""Tiny scenes of the validation cases (and of the physics tests, which import them).

Built only from the public builders (scene.assemble, scene.engine, sleeper.model), so a case
runs the same kernels as a box test.
"""

from __future__ import annotations

import math

import numpy as np

from ..dem.contact.sleeper_twins import sleeper_contacts
from ..dem.state import M_RHO, P_DT
from ..scene import engine
from ..scene.assemble import make_bodies, make_spheres, make_walls
from ..sleeper.mesh import from_triangles
from ..sleeper.model import CLAMPED, add_sleeper, rebuild_candidates


def spheres_scene(pos, radius, mats, mat=None, walls=(), gravity=(0, 0, -9.81), damping=0.0, xi=0.0,
                  dt_fixed=0.0, safety=0.7, skin=None):  # fmt: skip
    """Free single-sphere bodies at ``pos`` (n,3) [m] with radii ``radius`` (n,) [m];
    ``mats`` rows (E [Pa], nu, mu, rho [kg/m3]), sphere k of material ``mat[k]`` (default 0)."""
    pos = np.asarray(pos, float).reshape(-1, 3)
    n = pos.shape[0]
    radius = np.broadcast_to(np.asarray(radius, float), (n,)).copy()
    mats = np.asarray(mats, float).reshape(-1, 4)
    mat = np.zeros(n, np.int64) if mat is None else np.asarray(mat, np.int64)
    rho = mats[mat, M_RHO]
    mass = rho * 4.0 / 3.0 * np.pi * (radius * radius * radius)  # not numpy power: its loop depends on the CPU
    inertia = np.repeat((0.4 * mass * radius**2)[:, None], 3, axis=1)
    bodies = make_bodies(pos, mass, inertia, first_sphere=np.arange(n + 1))
    spheres = make_spheres(np.arange(n), np.zeros((n, 3)), radius, mat)
    w = make_walls(list(walls), n) if walls else make_walls([], n)
    params = engine.make_params(damping=damping, xi=xi, gravity=gravity,
                                skin=0.1 * radius.min() if skin is None else skin)  # fmt: skip
    return engine.new_scene(bodies, spheres, w, mats, params, safety=safety, dt_fixed=dt_fixed)


def floor(mat=1, half=10.0, normal=(0, 0, 1), point=(0, 0, 0), u=(1, 0, 0)) -> dict:
    """A fixed wall spec for :func:`spheres_scene` (default: the plane z = 0, facing up)."""
    return dict(point=point, normal=normal, u=u, half=(half, half), mat=mat)


def plate(nx=7, ny=5, a=0.05, fold_deg=0.0, fold_at=3, flip=False, radius=0.006):
    """Triangulated PFM plate in z = 0 (node radius ``radius`` [m]), grid spacing ``a`` [m],
    optionally folded along the grid line x = fold_at * a by fold_deg (> 0 concave seen from
    above +z, < 0 convex); triangle diagonals alternate unless ``flip``."""
    xs = np.arange(nx) * a
    ys = np.arange(ny) * a
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    Z = math.tan(math.radians(fold_deg)) * np.abs(X - fold_at * a)
    nodes = np.column_stack([X.ravel(), Y.ravel(), Z.ravel()])
    tris = []
    for i in range(nx - 1):
        for j in range(ny - 1):
            p, q, r, s = i * ny + j, (i + 1) * ny + j, (i + 1) * ny + j + 1, i * ny + j + 1
            if (i + j) % 2 == 0 or flip:
                tris += [(p, q, r), (p, r, s)]
            else:
                tris += [(p, q, s), (q, r, s)]
    return from_triangles(nodes, tris, radius=radius)


def clamped_sleeper_scene(mesh, centres, radius, sphere_mat, mass=0.1, inertia=1.6e-5, gravity=(0, 0, 0),
                          dt_fixed=0.0, **sleeper_kw):  # fmt: skip
    """Free spheres of ``radius`` [m] at ``centres`` (n,3) of material row ``sphere_mat`` (E, nu,
    mu, rho) next to the sleeper ``mesh`` with every node clamped (it cannot move);
    ``sleeper_kw`` go to sleeper.model.add_sleeper (external E_ext, nu_ext, mu_ext, ...).
    Returns (scene, sleeper model)."""
    centres = np.atleast_2d(np.asarray(centres, float))
    n = len(centres)
    b = make_bodies(centres, np.full(n, mass), np.full((n, 3), inertia), first_sphere=np.arange(n + 1))
    s = make_spheres(np.arange(n), np.zeros((n, 3)), np.full(n, radius), np.zeros(n, np.int64))
    params = engine.make_params(damping=0.0, gravity=gravity, skin=0.1 * radius)
    scene = engine.new_scene(b, s, make_walls([], n), np.array([sphere_mat], float), params, dt_fixed=dt_fixed)
    scene.params[P_DT] = dt_fixed if dt_fixed > 0.0 else 1e-5  # the step of a probe, before any run picks one
    model = add_sleeper(scene, mesh, block_y=False, **sleeper_kw)
    scene.bodies.blocked[model.node_body] = CLAMPED
    return scene, model


def probe_sleeper(scene, model, centres, vel=None, rebuild=True) -> np.ndarray:
    """(n, 3) [N] contact forces of the clamped sleeper on the spheres placed at ``centres``
    (velocities ``vel``): one call of the sleeper contact kernel of the engine's step."""
    n = len(centres)
    scene.bodies.pos[:n] = centres
    scene.spheres.pos[:] = centres
    scene.bodies.vel[:n] = 0.0 if vel is None else vel
    if rebuild:
        model.contacts = rebuild_candidates(scene.bodies, scene.spheres, model.contacts, 0.01)
    scene.spheres.force[:] = 0.0
    scene.spheres.torque[:] = 0.0
    sleeper_contacts(scene.bodies, scene.spheres, scene.mats, scene.params, scene.laws, model.contacts)
    return scene.spheres.force.copy()
