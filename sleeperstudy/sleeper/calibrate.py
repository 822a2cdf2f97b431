"""Calibration of the PFM sleeper (PHYSICS.md sec. 5): node density and node Young's modulus.

Three ways to the node modulus that makes the shell bend like the real sleeper
(E_real, I_real = W H^3 / 12; thesis sec. 3.3.2, eqs. 9-10):

1. analytic: bending is carried by the axial stiffness of the four edge chains at +-H/2, so
   ``E_node I_shell = E_real I_real`` with ``I_shell ~ 4 pi R^2 (H/2)^2``:
   ``E_node ~ E_real I_real / (4 pi R^2 (H/2)^2)`` (424 GPa for the thesis sleeper);
2. static: the linear stiffness matrix of the link network (:func:`network_stiffness`) of a
   cantilever 3x the sleeper length, clamped at one end, 2500 N at the free end shared by the
   end nodes; every link stiffness is proportional to E, so one solve gives
   ``E_static = E_trial delta(E_trial) / delta_EB`` with ``delta_EB = F L^3 / (3 E_real I_real)``;
3. dynamic: the same cantilever integrated in time with local damping until it is at rest
   (:func:`dynamic_cantilever`), the geometric nonlinearity included.

The node-by-node profile error is ``rms_k(w_k - w_EB(x_k)) / delta_EB`` over every non-clamped
node with ``w_EB(x) = F x^2 (3 L - x) / (6 E_real I_real)`` (Euler-Bernoulli).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from .mesh import SleeperMesh, density_for_mass, node_masses, prism_mesh, station_nodes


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

    Linearisation of dem.pfm_links about the creation pose (A = kn nn^T + ks P,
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


def network_stiffness(nodes, pairs, kn, ks, kr, ktw, dense: bool = False):
    """Global (6 nn, 6 nn) stiffness of the link network (scipy.sparse CSR, or dense)."""
    nn = nodes.shape[0]
    Ke = link_blocks(nodes, pairs, kn, ks, kr, ktw)
    dof = np.concatenate([6 * pairs[:, [0]] + np.arange(6), 6 * pairs[:, [1]] + np.arange(6)], axis=1)
    rows = np.repeat(dof[:, :, None], 12, axis=2).ravel()
    cols = np.repeat(dof[:, None, :], 12, axis=1).ravel()
    try:
        if dense:
            raise ImportError
        from scipy.sparse import coo_matrix

        return coo_matrix((Ke.ravel(), (rows, cols)), shape=(6 * nn, 6 * nn)).tocsr()
    except ImportError:
        K = np.zeros((6 * nn, 6 * nn))
        np.add.at(K, (rows, cols), Ke.ravel())
        return K


def link_stiffness_values(mesh: SleeperMesh, E: float, nu: float):
    """kn, ks, kr, ktw (nl,) of PHYSICS.md sec. 4 for the mesh's links."""
    R = mesh.radius
    L0 = mesh.link_lengths()
    I = math.pi * R**4 / 4.0
    G = E / (2.0 * (1.0 + nu))
    return E * math.pi * R**2 / L0, 12.0 * E * I / L0**3, E * I / L0, G * 2.0 * I / L0


def solve_static(K, f, fixed_dofs):
    """u with K u = f on the free dofs, u = 0 on ``fixed_dofs``."""
    ndof = f.shape[0]
    free = np.setdiff1d(np.arange(ndof), fixed_dofs)
    u = np.zeros(ndof)
    if hasattr(K, "tocsc"):
        from scipy.sparse.linalg import spsolve

        u[free] = spsolve(K[free][:, free].tocsc(), f[free])
    else:
        u[free] = np.linalg.solve(K[np.ix_(free, free)], f[free])
    return u


@dataclass
class CantileverResult:
    """One cantilever solve: tip deflection and profile against Euler-Bernoulli."""

    method: str
    E_node: float  # [Pa] node modulus used
    tip: float  # [m] downward tip deflection (mean of the tip nodes)
    tip_EB: float  # [m] F L^3 / (3 E_real I_real)
    tip_error: float  # [-] tip / tip_EB - 1
    profile_rms: float  # [-] rms_k (w_k - w_EB(x_k)) / tip_EB over non-clamped nodes
    E_calibrated: float  # [Pa] E_node scaled so that the tip matches tip_EB
    x: list  # [m] station positions from the clamp
    w: list  # [m] mean downward deflection per station
    w_EB: list  # [m] Euler-Bernoulli deflection per station
    wall_time: float  # [s]
    steps: int = 0


def cantilever_mesh(length=2.6, width=0.26, height=0.16, stations=31, radius=0.006, factor=3.0) -> SleeperMesh:
    """The calibration cantilever: ``factor`` x the sleeper length, the same node spacing."""
    segments = (stations - 1) * factor
    if abs(segments - round(segments)) > 1e-9:
        raise ValueError(f"factor {factor} x {stations - 1} segments is not an integer")
    return prism_mesh(
        factor * length, width, height, int(round(segments)) + 1, radius, centre=(0.5 * factor * length, 0, 0)
    )


def _profile(mesh, w_node, clamp, F, EI, L_beam, x0):
    st = station_nodes(mesh)
    x = np.array([mesh.nodes[g, 0].mean() - x0 for g in st])
    w = np.array([w_node[g].mean() for g in st])
    w_eb = F * x**2 * (3 * L_beam - x) / (6.0 * EI)
    free = np.setdiff1d(np.arange(mesh.n_nodes), clamp)
    xn = mesh.nodes[free, 0] - x0
    rms = float(np.sqrt(np.mean((w_node[free] - F * xn**2 * (3 * L_beam - xn) / (6 * EI)) ** 2)))
    return x, w, w_eb, rms


def static_cantilever(
    E_node,
    E_real=13.82e9,
    width=0.26,
    height=0.16,
    length=2.6,
    stations=31,
    radius=0.006,
    nu=0.167,
    force=2500.0,
    factor=3.0,
) -> CantileverResult:
    """Linear static solve of the clamped cantilever (all dofs of the first station fixed)."""
    t0 = time.perf_counter()
    mesh = cantilever_mesh(length, width, height, stations, radius, factor)
    kn, ks, kr, ktw = link_stiffness_values(mesh, E_node, nu)
    K = network_stiffness(mesh.nodes, mesh.links, kn, ks, kr, ktw)
    st = station_nodes(mesh)
    clamp, tip = st[0], st[-1]
    f = np.zeros(6 * mesh.n_nodes)
    f[6 * tip + 2] = -force / len(tip)
    fixed = (6 * clamp[:, None] + np.arange(6)).ravel()
    u = solve_static(K, f, fixed)
    w_node = -u[2::6]
    L_beam = float(mesh.nodes[tip, 0].mean() - mesh.nodes[clamp, 0].mean())
    EI = E_real * width * height**3 / 12.0
    tip_eb = force * L_beam**3 / (3.0 * EI)
    x, w, w_eb, rms = _profile(mesh, w_node, clamp, force, EI, L_beam, mesh.nodes[clamp, 0].mean())
    tip_d = float(w_node[tip].mean())
    return CantileverResult(
        "static",
        E_node,
        tip_d,
        tip_eb,
        tip_d / tip_eb - 1.0,
        rms / tip_eb,
        E_node * tip_d / tip_eb,
        x.tolist(),
        w.tolist(),
        w_eb.tolist(),
        time.perf_counter() - t0,
    )


def analytic_modulus(E_real=13.82e9, width=0.26, height=0.16, radius=0.006) -> float:
    """E_node ~ E_real (W H^3 / 12) / (4 pi R^2 (H/2)^2) (PHYSICS.md sec. 5)."""
    return E_real * width * height**3 / 12.0 / (4.0 * math.pi * radius**2 * (0.5 * height) ** 2)


@dataclass
class Calibration:
    """Result of :func:`calibrate`, stored as JSON by ``sleeperstudy calibrate --out``."""

    target_mass: float
    rho_node: float
    mass_check: float
    E_real: float
    width: float
    height: float
    length: float
    stations: int
    radius: float
    E_analytic: float
    E_static: float
    E_dynamic: float | None
    static: dict
    dynamic: dict | None

    def asdict(self) -> dict:
        return asdict(self)


def calibrate(
    target_mass=74.63,
    E_real=13.82e9,
    width=0.26,
    height=0.16,
    length=2.6,
    stations=31,
    radius=0.006,
    nu=0.167,
    force=2500.0,
    factor=3.0,
    dynamic: bool = True,
    **dyn_kw,
) -> Calibration:
    """Node density and modulus three ways (analytic, static, dynamic at E_static)."""
    mesh = prism_mesh(length, width, height, stations, radius)
    rho = density_for_mass(mesh, target_mass)
    mass = float(node_masses(mesh, rho)[0].sum())
    e_an = analytic_modulus(E_real, width, height, radius)
    trial = static_cantilever(e_an, E_real, width, height, length, stations, radius, nu, force, factor)
    st = static_cantilever(trial.E_calibrated, E_real, width, height, length, stations, radius, nu, force, factor)
    dyn = None
    if dynamic:
        from .model import dynamic_cantilever

        dyn = dynamic_cantilever(
            st.E_calibrated,
            rho=rho,
            E_real=E_real,
            width=width,
            height=height,
            length=length,
            stations=stations,
            radius=radius,
            nu=nu,
            force=force,
            factor=factor,
            **dyn_kw,
        )
    return Calibration(
        target_mass,
        rho,
        mass,
        E_real,
        width,
        height,
        length,
        stations,
        radius,
        e_an,
        st.E_calibrated,
        None if dyn is None else dyn.E_calibrated,
        asdict(st),
        None if dyn is None else asdict(dyn),
    )


def load_calibration(path) -> dict:
    """Read a ``sleeperstudy calibrate --out`` file; returns the node material for a study:
    ``rho`` [kg/m3] and ``E`` [Pa] (the dynamic value when present, else the static one)."""
    import json
    from pathlib import Path

    data = json.loads(Path(path).read_text())
    E = data.get("E_dynamic") or data["E_static"]
    return {"rho": float(data["rho_node"]), "E": float(E), "radius": float(data["radius"]), "source": str(path)}
