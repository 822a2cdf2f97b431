"""The sleeper on its own: nodes and links with no ballast (calibration cantilever, free vibration).

The nodes are bodies with no spheres (dem.state); the step loop is
``dem.advance_sleeper.advance_sleeper_only``, the time step the leapfrog limit of the link
network (:func:`sleeperstudy.sleeper.stiffness.link_kext`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..dem import timestep
from ..dem.advance_sleeper import advance_sleeper_only
from ..dem.links import make_links, no_loads
from ..dem.state import NONFINITE, P_DT, SPEED, Bodies
from ..scene.assemble import make_spheres
from ..scene.engine import InstabilityError, make_params
from .mesh import THESIS, SleeperMesh
from .model import SleeperModel, node_bodies
from .stiffness import link_kext


@dataclass
class SleeperOnly:
    """Nodes + links with no ballast (cantilever, free vibration)."""

    bodies: Bodies
    spheres: object
    model: SleeperModel
    params: np.ndarray
    clock: np.ndarray
    step: np.ndarray
    cforce: np.ndarray  # (nn, 3) constant extra node forces
    ctorque: np.ndarray


def sleeper_only(
    mesh: SleeperMesh,
    rho=THESIS.internal.rho,
    E=THESIS.internal.E,
    nu=THESIS.internal.nu,
    damping=0.2,
    gravity=(0.0, 0.0, -9.81),
    safety=0.7,
    blocked=None,
) -> SleeperOnly:
    """A sleeper on its own, its links without a cohesion limit; dt from the link network
    (Gershgorin bound), ``blocked`` (nn,) masks."""
    nb = node_bodies(mesh, rho)
    if blocked is not None:
        nb.blocked[:] = blocked
    node_body = np.arange(mesh.n_nodes, dtype=np.int64)
    links = make_links(mesh.nodes, nb.quat, node_body, mesh.links, E, nu, mesh.radius)
    nk = link_kext(mesh, links, nb.mass, nb.inertia)
    nb.kext[:] = nk
    model = SleeperModel(mesh, node_body, links, no_loads(), None, nk, dict(E=E, nu=nu, rho=rho))
    sp = make_spheres(np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64))
    params = make_params(damping=damping, gravity=gravity)
    K = nb.kext.copy()
    t_crit, _ = timestep.critical_step(nb.mass, nb.inertia, K)
    params[P_DT] = safety * math.sqrt(2.0) * t_crit
    nn = mesh.n_nodes
    return SleeperOnly(nb, sp, model, params, np.zeros(1), np.zeros(1, np.int64), np.zeros((nn, 3)), np.zeros((nn, 3)))


def run_sleeper_only(so: SleeperOnly, duration=None, steps=None, chunk=5000, on_chunk=None) -> int:
    """Advance a SleeperOnly; ``on_chunk(so)`` may return True to stop."""
    t_end = so.clock[0] + duration if duration is not None else np.inf
    left = steps if steps is not None else np.iinfo(np.int64).max
    done = 0
    while left > 0 and so.clock[0] < t_end - 0.5 * so.params[P_DT]:
        status, n, _ = advance_sleeper_only(
            so.bodies,
            so.model.links,
            so.model.loads,
            so.cforce,
            so.ctorque,
            so.params,
            so.clock,
            so.step,
            min(chunk, left),
            t_end,
        )
        done += n
        left -= n
        if status != 0:
            what = {NONFINITE: "non-finite position or velocity", SPEED: "a node moves faster than v_limit"}
            raise InstabilityError(
                f"unstable sleeper run at step {int(so.step[0])}, t = {so.clock[0]:.6g} s, "
                f"dt = {so.params[P_DT]:.3g} s: {what.get(status, f'status {status}')}; "
                "lower the time-step safety factor or the load"
            )
        if on_chunk is not None and on_chunk(so):
            break
    return done
