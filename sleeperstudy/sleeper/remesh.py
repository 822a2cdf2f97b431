"""Swap a placed sleeper's mesh for another discretisation of the same prism, on the same
ballast: the mesh convergence check without the placement's chaos (``sleeperstudy
convergence --knob remesh``).

The new nodes take the old mesh's displacement, rotation, velocity and spin, interpolated
linearly in the reference x along each of the prism's four long edges; their links are new
(rest state = the undeformed prism), so the interpolated deformation is their strain. The
sleeper-ballast contacts are found afresh (their tangential springs start at zero); the
ballast is untouched.
"""

from __future__ import annotations

import numpy as np

from ..dem.contact.sleeper_twins import sleeper_contacts
from ..dem.integrate import update_omega
from ..dem.state import P_DT, Bodies
from ..scene import portable
from .mesh import SleeperMesh
from .model import SleeperModel, add_sleeper, rebuild_coupled, seat_loads


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    """(n, 4) unit quaternions (w, x, y, z) -> (n, 3) rotation vectors (shortest rotation)."""
    q = q * np.where(q[:, :1] < 0, -1.0, 1.0)
    s = np.linalg.norm(q[:, 1:], axis=1)
    angle = 2.0 * portable.arctan2(s, q[:, 0])  # the C library's: the same bits on every CPU
    scale = np.where(s > 1e-300, angle / np.where(s > 1e-300, s, 1.0), 2.0)
    return q[:, 1:] * scale[:, None]


def rotvec_to_quat(v: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(v, axis=1)
    half = 0.5 * angle
    k = np.where(angle > 1e-300, portable.sin(half) / np.where(angle > 1e-300, angle, 1.0), 0.5)
    return np.column_stack([portable.cos(half), v * k[:, None]])


def _edge_key(p: np.ndarray, centre: np.ndarray) -> np.ndarray:
    """Which long edge a reference node lies on: its (y, z) about the axis, rounded."""
    return np.round(p[:, 1:] - centre[1:], 9)


def interpolate_nodes(ref_old: np.ndarray, fields: dict[str, np.ndarray], ref_new: np.ndarray) -> dict:
    """Each field (n_old, 3), given at the old reference nodes, interpolated linearly in x
    along the long edge of each new reference node (constant beyond the old ends)."""
    centre = 0.5 * (ref_old.min(axis=0) + ref_old.max(axis=0))
    k_old, k_new = _edge_key(ref_old, centre), _edge_key(ref_new, centre)
    out = {name: np.zeros((ref_new.shape[0], 3)) for name in fields}
    for key in np.unique(k_new, axis=0):
        on_old = np.flatnonzero((k_old == key).all(axis=1))
        on_new = np.flatnonzero((k_new == key).all(axis=1))
        if on_old.size < 2:
            raise ValueError(f"remesh: the old mesh has {on_old.size} node(s) on the edge at (y, z) = {key.tolist()}")
        on_old = on_old[np.argsort(ref_old[on_old, 0])]
        for name, f in fields.items():
            for c in range(3):
                out[name][on_new, c] = np.interp(ref_new[on_new, 0], ref_old[on_old, 0], f[on_old, c])
    return out


def _truncate(b: Bodies, n: int) -> Bodies:
    """The first ``n`` bodies (the sleeper's nodes come last and own no spheres)."""
    return Bodies(*[np.ascontiguousarray(x[:n]) for x in b[:-1]], np.ascontiguousarray(b.first_sphere[: n + 1]))


def remesh_sleeper(scene, old: SleeperModel, mesh: SleeperMesh, rho: float, E: float, shares: str = "equal",
                   railheads: tuple[float, ...] = (-0.75, 0.75)) -> SleeperModel:  # fmt: skip
    """Replace ``old`` in ``scene`` by a sleeper on ``mesh`` (centred at the origin, as
    ``prism_mesh`` builds it) with node density ``rho`` and link modulus ``E``; everything else
    (contact material, loads and their signal) is the old model's; ``railheads``: the rail
    seat positions [m], one per load group of the old model."""
    first = int(old.node_body.min())
    if first + old.node_body.size != scene.bodies.mass.shape[0] or not np.array_equal(
        old.node_body, np.arange(first, first + old.node_body.size)
    ):
        raise ValueError("remesh: the sleeper's nodes must be the last bodies of the scene")
    b = scene.bodies
    ref_old = old.mesh.nodes
    centre = 0.5 * (ref_old.min(axis=0) + ref_old.max(axis=0))
    nb = old.node_body
    L = b.angmom[nb] / b.inertia[nb]  # body-frame spin (isotropic node inertia)
    fields = dict(u=b.pos[nb] - ref_old, vel=b.vel[nb], rot=quat_to_rotvec(b.quat[nb]), spin=L)
    new_ref = mesh.nodes + centre
    at = interpolate_nodes(ref_old, fields, new_ref)
    scene.bodies = _truncate(b, first)
    ext = old.external
    model = add_sleeper(scene, mesh, rho=rho, E=E, nu=old.internal["nu"], coh_n=old.internal["coh_n"],
                        coh_s=old.internal["coh_s"], E_ext=ext["E"], nu_ext=ext["nu"], mu_ext=ext["mu"],
                        contact_radius=ext["contact_radius"], theta_merge=ext["theta_merge"],
                        block_y=bool(b.blocked[nb[0]]), offset=centre)  # fmt: skip
    b = scene.bodies
    nn = model.node_body
    b.pos[nn] = new_ref + at["u"]
    b.vel[nn] = at["vel"]
    b.quat[nn] = rotvec_to_quat(at["rot"])
    b.angmom[nn] = at["spin"] * b.inertia[nn]
    update_omega(b)
    seat_loads(model, tuple(railheads), old.loads.signal.copy(), old.loads.factor.copy(), shares=shares,
               table=(old.loads.table_time.copy(), old.loads.table_force.copy()))  # fmt: skip
    # find the new mesh's contacts now, so a sample taken before the first step sees them
    # (a zero step: no tangential increment; the first real step evaluates them again)
    rebuild_coupled(scene, model)
    params = scene.params.copy()
    params[P_DT] = 0.0
    sleeper_contacts(scene.bodies, scene.spheres, scene.mats, params, scene.laws, model.contacts)
    return model
