"""The sleeper in a ballast Scene: its model, contact record, railhead loads and coupled runner.

A sleeper node is a body with no spheres (dem.state); :func:`add_sleeper` appends the nodes to a
Scene's bodies and returns a :class:`SleeperModel` holding the links, the prescribed loads and
the contact record. :func:`run_coupled` advances Scene + sleeper like ``engine.run`` (same
rebuild and time-step logic, reused, not copied): before each rebuild the time-step stiffness
``bodies.kext`` is refreshed from the links (Gershgorin bound of the link network, see
:func:`link_kext`) and the current sleeper contacts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..dem.advance_sleeper import advance_coupled
from ..dem.contact.sleeper import MAXC, MAXF, WALL_LIKE, SleeperContacts, clear_history, contact_kext, find_candidates
from ..dem.integrate import update_omega
from ..dem.links import Links, Loads, empty_table, make_links, no_loads
from ..dem.state import (
    N_EXT,
    N_SIGNAL,
    P_SKIN,
    VIRTUAL_SPHERE,
    X_COS_MERGE,
    X_E,
    X_MODE,
    X_MU,
    X_NU,
    X_RADIUS,
    Bodies,
)
from ..scene.assemble import make_bodies
from ..scene.engine import Scene, rebuild, run, use_parallel
from .mesh import THESIS, SleeperMesh, node_masses, railhead_shares
from .stiffness import link_kext

BLOCK_Y = 2  # bodies.blocked bit of the y translation
CLAMPED = 1 | 2 | 4 | 8  # bodies.blocked: every translation and the rotation


@dataclass
class SleeperModel:
    """Everything the sleeper adds to a scene (the node states live in ``scene.bodies``)."""

    mesh: SleeperMesh
    node_body: np.ndarray  # (nn,) int64 body index of each node
    links: Links
    loads: Loads
    contacts: SleeperContacts | None
    node_kext: np.ndarray  # (nn, 2) time-step stiffness of the links on each node
    internal: dict = field(default_factory=dict)
    external: dict = field(default_factory=dict)

    def node_positions(self, bodies: Bodies) -> np.ndarray:
        """(nn, 3) [m] current node centres."""
        return bodies.pos[self.node_body].copy()

    @property
    def contact_count(self) -> int:
        return 0 if self.contacts is None else int(self.contacts.count[0])

    def node_contact_forces(self) -> np.ndarray:
        """(nn, 3) [N] force of the ballast on each node (last step)."""
        return self.contacts.cforce.copy()

    def contact_table(self) -> dict:
        """Active contacts of the last step: sphere, point, force on the sleeper, normal, overlap."""
        sc = self.contacts
        nc = int(sc.n_eval[0])
        on = sc.c_overlap[:nc] > 0
        ci, k = np.nonzero(on)
        return dict(
            sphere=sc.c_sphere[ci],
            point=sc.c_point[ci, k].copy(),
            force=sc.c_force[ci, k].copy(),
            normal=sc.c_normal[ci, k].copy(),
            overlap=sc.c_overlap[ci, k].copy(),
            feature=sc.c_key[ci, k].copy(),
        )


def node_bodies(mesh: SleeperMesh, rho: float, blocked: int = 0) -> Bodies:
    """Bodies for the nodes at rest, identity orientation, lumped mass (sleeper.node_masses)."""
    m, inertia = node_masses(mesh, rho)
    return make_bodies(mesh.nodes, m, inertia, blocked=np.full(mesh.n_nodes, blocked, np.int64))


def append_bodies(a: Bodies, b: Bodies) -> Bodies:
    """a's bodies followed by b's (b must have no spheres)."""
    fs = np.concatenate([a.first_sphere, np.full(b.mass.shape[0], a.first_sphere[-1], np.int64)])
    return Bodies(*[np.ascontiguousarray(np.concatenate([x, y])) for x, y in zip(a[:-1], b[:-1])], fs)


def empty_contacts(mesh, node_body, ns, ext, cap=256, fcap=4096) -> SleeperContacts:
    """A contact record for ``mesh``'s nodes at ``node_body`` and ``ns`` spheres, nothing in contact."""
    return _contacts(node_body, mesh.facets, mesh.facet_links, mesh.links, ns, ext, cap, fcap)


def _contacts(node_body, facets, facet_links, links, ns, ext, cap, fcap) -> SleeperContacts:
    nn = node_body.shape[0]
    return SleeperContacts(
        node_body=np.ascontiguousarray(node_body, np.int64),
        facets=facets.copy(),
        facet_links=facet_links.copy(),
        links=links.copy(),
        ext=np.asarray(ext, float),
        skin=np.zeros(1),
        ref_node_pos=np.zeros((nn, 3)),
        n_cand=np.zeros(1, np.int64),
        cand_sphere=np.zeros(cap, np.int64),
        cand_start=np.zeros(cap + 1, np.int64),
        cand_facet=np.zeros(fcap, np.int64),
        hist=np.zeros((ns, MAXC, 3)),
        hnormal=np.zeros((ns, MAXC, 3)),
        hactive=np.zeros((ns, MAXC), np.int64),
        hdamage=np.zeros((ns, MAXC)),
        hoverlap=np.zeros((ns, MAXC)),
        c_nodes=np.full((cap, MAXC, 3), -1, np.int64),
        c_w=np.zeros((cap, MAXC, 3)),
        c_force=np.zeros((cap, MAXC, 3)),
        c_torque=np.zeros((cap, MAXC, 3)),
        c_point=np.zeros((cap, MAXC, 3)),
        c_normal=np.zeros((cap, MAXC, 3)),
        c_overlap=np.zeros((cap, MAXC)),
        c_kn=np.zeros((cap, MAXC)),
        c_key=np.zeros((cap, MAXC), np.int64),
        c_sphere=np.zeros(cap, np.int64),
        c_count=np.zeros(cap, np.int64),
        c_plastic=np.zeros((cap, MAXC)),
        n_eval=np.zeros(1, np.int64),
        s_key=np.zeros((cap, MAXF), np.int64),
        s_facet=np.zeros((cap, MAXF), np.int64),
        s_d=np.zeros((cap, MAXF)),
        s_p=np.zeros((cap, MAXF, 3)),
        s_w=np.zeros((cap, MAXF, 3)),
        s_nodes=np.zeros((cap, MAXF, 3), np.int64),
        s_keep=np.zeros((cap, MAXF), np.int64),
        cforce=np.zeros((nn, 3)),
        ctorque=np.zeros((nn, 3)),
        count=np.zeros(1, np.int64),
        overflow=np.zeros(1, np.int64),
    )


def rebuild_candidates(bodies, spheres, sc: SleeperContacts, skin: float) -> SleeperContacts:
    """New candidate list (spheres near a facet, with those facets); grows capacity as needed."""
    old = sc.cand_sphere[: int(sc.n_cand[0])].copy()
    while True:
        n, nfe = find_candidates(bodies, spheres, sc, skin, sc.cand_sphere, sc.cand_start, sc.cand_facet)
        cap, fcap = sc.cand_sphere.shape[0], sc.cand_facet.shape[0]
        if n <= cap and nfe <= fcap:
            break
        grown = empty_contacts_like(sc, max(cap, int(1.5 * n) + 16), max(fcap, int(1.5 * nfe) + 64))
        sc = grown
    sc.n_cand[0] = n
    sc.skin[0] = skin
    keep = np.zeros(sc.hactive.shape[0], np.int64)
    keep[sc.cand_sphere[:n]] = 1
    if old.size:
        clear_history(sc, keep)
    return sc


def empty_contacts_like(sc: SleeperContacts, cap: int, fcap: int) -> SleeperContacts:
    """Same mesh, history, node sums and last contacts, larger candidate capacity."""
    nn = sc.node_body.shape[0]
    fresh = _contacts(sc.node_body, sc.facets, sc.facet_links, sc.links, sc.hist.shape[0], sc.ext, cap, fcap)
    n = int(sc.n_eval[0])
    for name in (
        "c_nodes",
        "c_w",
        "c_force",
        "c_torque",
        "c_point",
        "c_normal",
        "c_overlap",
        "c_kn",
        "c_key",
        "c_sphere",
    ):
        getattr(fresh, name)[:n] = getattr(sc, name)[:n]
    fresh.n_eval[0] = n
    return fresh._replace(
        hist=sc.hist,
        hnormal=sc.hnormal,
        hactive=sc.hactive,
        hdamage=sc.hdamage,
        hoverlap=sc.hoverlap,
        cforce=sc.cforce,
        ctorque=sc.ctorque,
        count=sc.count,
        overflow=sc.overflow,
        ref_node_pos=np.zeros((nn, 3)),
    )


def add_sleeper(
    scene: Scene,
    mesh: SleeperMesh,
    rho=THESIS.internal.rho,
    E=THESIS.internal.E,
    nu=THESIS.internal.nu,
    coh_n=1e99,
    coh_s=1e99,
    E_ext=THESIS.external.E,
    nu_ext=THESIS.external.nu,
    mu_ext=THESIS.external.mu,
    contact_radius=THESIS.contact_radius,
    theta_merge=30.0,
    block_y=True,
    offset=(0.0, 0.0, 0.0),
) -> SleeperModel:
    """Append the sleeper's nodes to ``scene.bodies`` (shifted by ``offset``) and build its model.

    Defaults are the thesis values (``config.models.Sleeper``). ``block_y`` blocks every node's y
    translation (the box test's boundary condition). ``theta_merge`` [deg]: contacts whose
    normals differ less are one contact (dem.contact.sleeper step 3).
    """
    if contact_radius not in ("virtual_sphere", "wall_like"):
        raise ValueError(f"contact_radius {contact_radius!r}: expected 'virtual_sphere' or 'wall_like'")
    shifted = SleeperMesh(
        mesh.nodes + np.asarray(offset, float), mesh.links, mesh.facets, mesh.radius, mesh.facet_links, mesh.link_facets
    )
    nb = node_bodies(shifted, rho, BLOCK_Y if block_y else 0)
    first = scene.bodies.mass.shape[0]
    scene.bodies = append_bodies(scene.bodies, nb)
    update_omega(scene.bodies)
    node_body = np.arange(first, first + shifted.n_nodes, dtype=np.int64)
    links = make_links(shifted.nodes, nb.quat, node_body, shifted.links, E, nu, shifted.radius, coh_n, coh_s)
    nk = link_kext(shifted, links, nb.mass, nb.inertia)
    ext = np.zeros(N_EXT)
    ext[X_E], ext[X_NU], ext[X_MU] = E_ext, nu_ext, mu_ext
    ext[X_MODE] = WALL_LIKE if contact_radius == "wall_like" else VIRTUAL_SPHERE
    ext[X_RADIUS], ext[X_COS_MERGE] = shifted.radius, math.cos(math.radians(theta_merge))
    sc = empty_contacts(shifted, node_body, scene.spheres.radius.shape[0], ext)
    model = SleeperModel(
        shifted,
        node_body,
        links,
        no_loads(),
        sc,
        nk,
        dict(E=E, nu=nu, rho=rho, coh_n=coh_n, coh_s=coh_s),
        dict(E=E_ext, nu=nu_ext, mu=mu_ext, contact_radius=contact_radius, theta_merge=theta_merge),
    )
    scene.bodies.kext[node_body] = nk
    scene.rebuilds[0] = 0  # next run rebuilds lists and dt with the sleeper present
    return model


def railhead_loads(
    model: SleeperModel, x_left: float, x_right: float, signal, factors=(1.0, 1.0), n: int = 4, shares: str = "equal",
    table=None,
) -> Loads:  # fmt: skip
    """The thesis's two railheads: :func:`seat_loads` at ``(x_left, x_right)``."""
    return seat_loads(model, (x_left, x_right), signal, factors, n, shares, table)


def seat_loads(model: SleeperModel, xs, signal, factors=None, n: int = 4, shares: str = "equal", table=None) -> Loads:
    """Vertical rail-seat forces on the top nodes, seat g at ``xs[g]`` [m] (load group g;
    ``sleeper.railhead_shares``: ``equal`` over the ``n`` nearest, or ``consistent``
    interpolation between the bracketing stations).

    signal: (N_SIGNAL,) record of dem.links.load_signal (dem.state.*_signal), in N per seat (downward positive).
    factors: (len(xs),) signal factor of each seat (None: 1 each).
    table: (table_time, table_force) of a SIG_TABLE signal (dem.load_table), else empty.
    Sets and returns ``model.loads``.
    """
    nodes, share, group = [], [], []
    for g, x in enumerate(xs):
        sel, w = railhead_shares(model.mesh, x, n, shares)
        nodes += sel.tolist()
        share += [[0.0, 0.0, -float(wi)] for wi in w]
        group += [g] * len(sel)
    if factors is None:
        factors = np.ones(len(xs))
    if len(factors) != len(xs):
        raise ValueError(f"seat_loads: {len(factors)} factors for {len(xs)} seats")
    sig = np.zeros(N_SIGNAL)
    sig[: len(signal)] = signal
    times, forces = empty_table(len(xs)) if table is None else table
    model.loads = Loads(
        np.array(nodes, np.int64), np.array(share, float), np.array(group, np.int64), np.asarray(factors, float), sig,
        np.ascontiguousarray(times, float), np.ascontiguousarray(forces, float),
    )  # fmt: skip
    return model.loads


def set_signal(model: SleeperModel, signal, table=None) -> None:
    """Replace the load signal (e.g. ramp -> hold -> cyclic between phases); ``table``:
    (table_time (nt,) [s], table_force (nt, 2, 2) [N]) of a SIG_TABLE signal (dem.load_table)."""
    model.loads.signal[:] = 0.0
    model.loads.signal[: len(signal)] = signal
    if table is not None:  # new arrays of new sizes: the namedtuple is rebuilt around them
        times, forces = (np.ascontiguousarray(a, float) for a in table)
        model.loads = model.loads._replace(table_time=times, table_force=forces)


def refresh_kext(scene: Scene, model: SleeperModel) -> None:
    contact_kext(scene.bodies, scene.spheres, model.contacts, scene.bodies.kext, model.node_kext)


def rebuild_coupled(scene: Scene, model: SleeperModel) -> None:
    """Verlet list, sleeper candidates and dt (engine.rebuild with kext refreshed first)."""
    refresh_kext(scene, model)
    rebuild(scene)
    model.contacts = rebuild_candidates(scene.bodies, scene.spheres, model.contacts, float(scene.params[P_SKIN]))


def run_coupled(scene: Scene, model: SleeperModel, duration=None, steps=None, chunk: int = 2000, on_chunk=None) -> int:
    """Advance ballast + sleeper by ``duration`` [s] or ``steps``: engine.run's loop (chunk
    boundaries at absolute step multiples, so resumes are bit-identical) with the coupled
    step and rebuild. ``on_chunk(scene, model)`` runs between chunks and may return True
    to stop."""

    def advance(sc, n, t_end):
        status, done, worst, _ = advance_coupled(
            sc.bodies, sc.spheres, sc.pairs, sc.walls, sc.mats, sc.params, sc.laws, model.links, model.loads,
            model.contacts, sc.clock, sc.step, n, t_end, use_parallel(sc),
        )  # fmt: skip
        return status, done, worst

    hook = None if on_chunk is None else (lambda sc: on_chunk(sc, model))
    return run(scene, duration=duration, steps=steps, chunk=chunk, on_chunk=hook, advance=advance,
               rebuild_fn=lambda sc: rebuild_coupled(sc, model),
               needs_rebuild=lambda: model.contacts.skin[0] == 0.0)  # fmt: skip
