"""Calibration of the PFM sleeper (docs/model.md sec. 5): node density and node Young's modulus.

Three ways to the node modulus that makes the shell bend like the real sleeper
(E_real, I_real = W H^3 / 12; thesis sec. 3.3.2, eqs. 9-10):

1. analytic: bending is carried by the axial stiffness of the four edge chains at +-H/2, so
   ``E_node I_shell = E_real I_real`` with ``I_shell ~ 4 pi R^2 (H/2)^2``:
   ``E_node ~ E_real I_real / (4 pi R^2 (H/2)^2)`` (424 GPa for the thesis sleeper);
2. static: the linear stiffness matrix of the link network (``stiffness.network_stiffness``) of a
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

from ..config.models import Cantilever, Sleeper
from ..dem.state import P_DT
from .mesh import THESIS, SleeperMesh, density_for_mass, node_masses, prism_mesh, station_nodes
from .model import CLAMPED
from .standalone import run_sleeper_only, sleeper_only
from .stiffness import link_stiffness_values, network_stiffness, solve_static

CANTILEVER = Cantilever()  # the defaults below: config/models.py's thesis cantilever (and mesh.THESIS)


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


def cantilever_mesh(sleeper: Sleeper = THESIS, factor: float = CANTILEVER.factor) -> SleeperMesh:
    """The calibration cantilever: ``factor`` x the sleeper length, the same node spacing."""
    s = sleeper
    segments = (s.stations - 1) * factor
    if abs(segments - round(segments)) > 1e-9:
        raise ValueError(f"factor {factor} x {s.stations - 1} segments is not an integer")
    return prism_mesh(
        factor * s.length, s.width, s.height, int(round(segments)) + 1, s.node_radius,
        centre=(0.5 * factor * s.length, 0, 0),
    )  # fmt: skip


def _profile(mesh, w_node, clamp, F, EI, L_beam, x0):
    st = station_nodes(mesh)
    x = np.array([mesh.nodes[g, 0].mean() - x0 for g in st])
    w = np.array([w_node[g].mean() for g in st])
    w_eb = F * x**2 * (3 * L_beam - x) / (6.0 * EI)
    free = np.setdiff1d(np.arange(mesh.n_nodes), clamp)
    xn = mesh.nodes[free, 0] - x0
    rms = float(np.sqrt(np.mean((w_node[free] - F * xn**2 * (3 * L_beam - xn) / (6 * EI)) ** 2)))
    return x, w, w_eb, rms


def _result(method, mesh, w_node, clamp, tip, E_node, sleeper, cantilever, t0, steps=0) -> CantileverResult:
    """The cantilever result of node deflections ``w_node`` (downward) against Euler-Bernoulli."""
    force = cantilever.force
    L_beam = float(mesh.nodes[tip, 0].mean() - mesh.nodes[clamp, 0].mean())
    EI = cantilever.E_real * sleeper.width * sleeper.height**3 / 12.0
    tip_eb = force * L_beam**3 / (3.0 * EI)
    x, w, w_eb, rms = _profile(mesh, w_node, clamp, force, EI, L_beam, mesh.nodes[clamp, 0].mean())
    tip_d = float(w_node[tip].mean())
    return CantileverResult(
        method,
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
        steps,
    )


def static_cantilever(E_node, sleeper: Sleeper = THESIS, cantilever: Cantilever = CANTILEVER) -> CantileverResult:
    """Linear static solve of the clamped cantilever (all dofs of the first station fixed) of
    ``sleeper``'s section, stations and node material's Poisson ratio."""
    t0 = time.perf_counter()
    mesh = cantilever_mesh(sleeper, cantilever.factor)
    kn, ks, kr, ktw = link_stiffness_values(mesh, E_node, sleeper.internal.nu)
    K = network_stiffness(mesh.nodes, mesh.links, kn, ks, kr, ktw)
    st = station_nodes(mesh)
    clamp, tip = st[0], st[-1]
    f = np.zeros(6 * mesh.n_nodes)
    f[6 * tip + 2] = -cantilever.force / len(tip)
    fixed = (6 * clamp[:, None] + np.arange(6)).ravel()
    u = solve_static(K, f, fixed)
    return _result("static", mesh, -u[2::6], clamp, tip, E_node, sleeper, cantilever, t0)


def dynamic_cantilever(
    E_node,
    sleeper: Sleeper = THESIS,
    cantilever: Cantilever = CANTILEVER,
    rho: float | None = None,
    damping=0.8,
    tol=2e-6,
    max_time=30.0,
    chunk_time=0.05,
) -> CantileverResult:
    """Cantilever of ``factor`` x the sleeper length, clamped at x = 0, ``force`` at the tip
    (shared by the tip nodes, constant), no gravity, integrated with local damping until the tip
    deflection changes by less than ``tol`` (relative) over ``chunk_time``. Node density ``rho``
    (default: ``sleeper``'s node material's)."""
    t0 = time.perf_counter()
    mesh = cantilever_mesh(sleeper, cantilever.factor)
    force, rho = cantilever.force, sleeper.internal.rho if rho is None else rho
    st = station_nodes(mesh)
    clamp, tip = st[0], st[-1]
    blocked = np.zeros(mesh.n_nodes, np.int64)
    blocked[clamp] = CLAMPED
    so = sleeper_only(mesh, rho, E_node, sleeper.internal.nu, damping=damping, gravity=(0.0, 0.0, 0.0), blocked=blocked)
    so.cforce[tip, 2] = -force / len(tip)
    z0 = so.bodies.pos[tip, 2].mean()
    last = [np.inf]

    def settled(s):
        w = z0 - s.bodies.pos[tip, 2].mean()
        done = abs(w - last[0]) < tol * abs(w) or s.clock[0] > max_time
        last[0] = w
        return done

    n_chunk = max(1, int(chunk_time / so.params[P_DT]))
    steps = run_sleeper_only(so, duration=max_time, chunk=n_chunk, on_chunk=settled)
    w_node = mesh.nodes[:, 2] - so.bodies.pos[:, 2]
    return _result("dynamic", mesh, w_node, clamp, tip, E_node, sleeper, cantilever, t0, int(steps))


def analytic_modulus(sleeper: Sleeper = THESIS, cantilever: Cantilever = CANTILEVER) -> float:
    """E_node ~ E_real (W H^3 / 12) / (4 pi R^2 (H/2)^2) (docs/model.md sec. 5)."""
    E_real, width, height, radius = cantilever.E_real, sleeper.width, sleeper.height, sleeper.node_radius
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
    sleeper: Sleeper = THESIS, cantilever: Cantilever = CANTILEVER, dynamic: bool = True, **dyn_kw
) -> Calibration:
    """Node density and modulus three ways (analytic, static, dynamic at E_static) for
    ``sleeper``'s geometry and node Poisson ratio and ``cantilever``'s mass, E_real and load."""
    s, c = sleeper, cantilever
    mesh = prism_mesh(s.length, s.width, s.height, s.stations, s.node_radius)
    rho = density_for_mass(mesh, c.target_mass)
    mass = float(node_masses(mesh, rho)[0].sum())
    e_an = analytic_modulus(s, c)
    trial = static_cantilever(e_an, s, c)
    st = static_cantilever(trial.E_calibrated, s, c)
    dyn = dynamic_cantilever(st.E_calibrated, s, c, rho=rho, **dyn_kw) if dynamic else None
    return Calibration(
        c.target_mass,
        rho,
        mass,
        c.E_real,
        s.width,
        s.height,
        s.length,
        s.stations,
        s.node_radius,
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
