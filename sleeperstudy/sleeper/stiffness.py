"""The linear stiffness of the sleeper's link network, outside the kernels.

The beam link stiffnesses (docs/model.md sec. 4): ``kn = E pi R^2 / L0``, ``ks = 12 E I / L0^3``,
``kr = E I / L0``, ``ktw = G 2 I / L0`` with ``I = pi R^4 / 4`` and ``G = E / (2 (1 + nu))``.
The kernel side builds them in ``dem.links.make_links``; on the Python side
:func:`link_stiffness_values` is the one place that writes them. From those: the
(12, 12) element of each link (:func:`link_blocks`), the global sparse stiffness
(:func:`network_stiffness`), a static solve (:func:`solve_static`) and the time-step stiffness
of each node (:func:`link_kext`).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.linalg import spsolve

from ..dem.links import Links
from .mesh import SleeperMesh


def link_stiffness_values(mesh: SleeperMesh, E: float, nu: float):
    """kn, ks, kr, ktw (nl,) of docs/model.md sec. 4 for the mesh's links."""
    R = mesh.radius
    L0 = mesh.link_lengths()
    I = math.pi * R**4 / 4.0
    G = E / (2.0 * (1.0 + nu))
    return E * math.pi * R**2 / L0, 12.0 * E * I / (L0 * L0 * L0), E * I / L0, G * 2.0 * I / L0


def _skew(n):
    S = np.zeros(n.shape[:-1] + (3, 3))
    S[..., 0, 1] = -n[..., 2]
    S[..., 0, 2] = n[..., 1]
    S[..., 1, 0] = n[..., 2]
    S[..., 1, 2] = -n[..., 0]
    S[..., 2, 0] = -n[..., 1]
    S[..., 2, 1] = n[..., 0]
    return S


def link_blocks(nodes, pairs, kn, ks, kr, ktw):
    """(nl, 12, 12) stiffness of each link in world axes, dofs (u_i, theta_i, u_j, theta_j).

    Linearisation of dem.links about the creation pose (A = kn nn^T + ks P,
    B = kr P + ktw nn^T, P = 1 - nn^T, S u = n x u, h = L/2):
    F_i = A (u_j - u_i) + ks h S (theta_i + theta_j),
    T_i = B (theta_j - theta_i) + ks h S (u_j - u_i) - ks h^2 P (theta_i + theta_j), F_j = -F_i,
    T_j = -B (theta_j - theta_i) + ks h S (u_j - u_i) - ks h^2 P (theta_i + theta_j);
    K = -d(F, T)/d(u, theta). This is the Euler-Bernoulli frame element.
    """
    d = nodes[pairs[:, 1]] - nodes[pairs[:, 0]]
    L = np.linalg.norm(d, axis=1)
    n = d / L[:, None]
    N = n[:, :, None] * n[:, None, :]
    P = np.eye(3) - N
    S = _skew(n)
    h = 0.5 * L
    A = kn[:, None, None] * N + ks[:, None, None] * P
    B = kr[:, None, None] * P + ktw[:, None, None] * N
    C = (ks * h)[:, None, None] * S
    D = (ks * h * h)[:, None, None] * P
    K = np.zeros((len(L), 12, 12))
    ui, ti, uj, tj = slice(0, 3), slice(3, 6), slice(6, 9), slice(9, 12)
    K[:, ui, ui] = A
    K[:, ui, uj] = -A
    K[:, ui, ti] = -C
    K[:, ui, tj] = -C
    K[:, uj, ui] = -A
    K[:, uj, uj] = A
    K[:, uj, ti] = C
    K[:, uj, tj] = C
    K[:, ti, ui] = C
    K[:, ti, uj] = -C
    K[:, ti, ti] = B + D
    K[:, ti, tj] = -B + D
    K[:, tj, ui] = C
    K[:, tj, uj] = -C
    K[:, tj, ti] = -B + D
    K[:, tj, tj] = B + D
    return K


def network_stiffness(nodes, pairs, kn, ks, kr, ktw):
    """Global (6 nn, 6 nn) stiffness of the link network (scipy.sparse CSR)."""
    nn = nodes.shape[0]
    Ke = link_blocks(nodes, pairs, kn, ks, kr, ktw)
    dof = np.concatenate([6 * pairs[:, [0]] + np.arange(6), 6 * pairs[:, [1]] + np.arange(6)], axis=1)
    rows = np.repeat(dof[:, :, None], 12, axis=2).ravel()
    cols = np.repeat(dof[:, None, :], 12, axis=1).ravel()
    return coo_matrix((Ke.ravel(), (rows, cols)), shape=(6 * nn, 6 * nn)).tocsr()


def solve_static(K, f, fixed_dofs):
    """u with K u = f on the free dofs, u = 0 on ``fixed_dofs`` (K sparse)."""
    ndof = f.shape[0]
    free = np.setdiff1d(np.arange(ndof), fixed_dofs)
    u = np.zeros(ndof)
    u[free] = spsolve(K[free][:, free].tocsc(), f[free])
    return u


def link_kext(mesh: SleeperMesh, links: Links, mass, inertia) -> np.ndarray:
    """(nn, 2) stiffness for the time step from the link network's stiffness matrix K.

    Gershgorin on the mass-scaled K: omega_max^2 <= max_r sum_c |K_rc| / sqrt(M_r M_c). The
    engine uses dt = safety sqrt(2) sqrt(m / K_b), so K_b = m max_(rows of b) (row sum) / 2
    makes sqrt(2) sqrt(m / K_b) = 2 / omega_bound, the leapfrog limit (translation and rotation
    rows separately, with mass m and inertia I).
    """
    K = network_stiffness(mesh.nodes, mesh.links, links.kn, links.ks, links.kr, links.ktw)
    M = np.column_stack([mass, mass, mass, inertia[:, 0], inertia[:, 1], inertia[:, 2]]).ravel()
    inv = 1.0 / np.sqrt(M)
    A = abs(K).multiply(inv[:, None]).multiply(inv[None, :])
    rows = np.asarray(A.sum(axis=1)).ravel().reshape(-1, 6)
    out = np.zeros((mesh.n_nodes, 2))
    out[:, 0] = 0.5 * mass * rows[:, :3].max(axis=1)
    out[:, 1] = 0.5 * inertia.min(axis=1) * rows[:, 3:].max(axis=1)
    return out
