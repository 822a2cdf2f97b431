"""Calibration cantilever of the PFM sleeper (thesis sec. 3.3.2, docs/model.md sec. 5).

7.8 m (3 x 2.6 m) shell beam, cross-section 0.26 x 0.16 m, node radius 6 mm, nodes on the
4 long edges every 2.6/30 m, clamped at x = 0 (all dofs of the first station), 2500 N
downward at the free end shared by its 4 nodes, node E = 424 GPa. Reference:
Euler-Bernoulli ``delta = F L^3 / (3 E_real I_real)`` with E_real = 13.82 GPa,
I_real = W H^3 / 12: 0.3224 m (thesis eq. 10); profile ``w(x) = F x^2 (3 L - x) / (6 E I)``.
"""

import math

import numpy as np
import pytest

from sleeperstudy.sleeper.calibrate import analytic_modulus, cantilever_mesh, dynamic_cantilever, static_cantilever
from sleeperstudy.sleeper.mesh import THESIS, node_masses, station_nodes
from sleeperstudy.sleeper.model import CLAMPED
from sleeperstudy.sleeper.standalone import run_sleeper_only, sleeper_only
from sleeperstudy.sleeper.stiffness import link_stiffness_values, network_stiffness, solve_static

EI_REAL = 13.82e9 * 0.26 * 0.16**3 / 12.0
TIP_EB = 2500.0 * 7.8**3 / (3.0 * EI_REAL)


def test_euler_bernoulli_tip_is_0p3224_m_and_analytic_modulus_423p6_gpa():
    assert TIP_EB == pytest.approx(0.3224, abs=1e-4)
    # E_node ~ E_real I_real / (4 pi R^2 (H/2)^2) = 423.6 GPa (docs/model.md sec. 5)
    assert analytic_modulus() == pytest.approx(423.6e9, rel=1e-3)


def test_static_tip_and_profile():
    """Linear static solve at 424 GPa: tip within 0.5 % of 0.3224 m, profile rms within 1 %."""
    r = static_cantilever(424e9)
    assert abs(r.tip / TIP_EB - 1.0) < 0.005
    assert r.profile_rms < 0.01
    assert r.wall_time < 5.0
    # the calibrated modulus reproduces the thesis's 424 GPa
    assert r.E_calibrated == pytest.approx(424e9, rel=0.005)


def test_mesh_resolution_converges():
    """16, 31 and 61 stations per 2.6 m (46, 91, 181 on the cantilever) give the same tip within
    0.5 % and the differences shrink towards the thesis's 31 (thesis sec. 3.3.2)."""
    tips = {s: static_cantilever(424e9, THESIS.model_copy(update={"stations": s})).tip for s in (16, 31, 61)}
    for s, tip in tips.items():
        assert abs(tip / TIP_EB - 1.0) < 0.005, (s, tip)
    assert abs(tips[61] - tips[31]) / TIP_EB < 0.005
    assert abs(tips[31] - tips[16]) / TIP_EB < 0.005


def test_dynamic_cantilever_settles_to_the_static_answer():
    """Dynamic run (local damping, geometric nonlinearity included) at 424 GPa: tip within
    0.5 % of Euler-Bernoulli, profile rms < 1 %, and within 0.05 % of linear-static x the
    elastica's large-deflection factor (Bisshopp & Drucker 1945; -0.175 % for
    F L^2 / (E I) = 0.124, from the elastica ODE theta'' = -(F/EI) cos theta)."""
    r = dynamic_cantilever(424e9)
    assert abs(r.tip / TIP_EB - 1.0) < 0.005
    assert r.profile_rms < 0.01
    lin = static_cantilever(424e9).tip
    assert r.tip / (lin * (1.0 - 0.0017519)) == pytest.approx(1.0, abs=5e-4)


def _first_mode(mesh, E, rho, clamp):
    mass, inertia = node_masses(mesh, rho)
    kn, ks, kr, ktw = link_stiffness_values(mesh, E, 0.167)
    K = network_stiffness(mesh.nodes, mesh.links, kn, ks, kr, ktw)
    M = np.column_stack([mass, mass, mass, inertia]).ravel()
    fixed = (6 * clamp[:, None] + np.arange(6)).ravel()
    free = np.setdiff1d(np.arange(K.shape[0]), fixed)
    from scipy.sparse import diags
    from scipy.sparse.linalg import eigsh

    w2 = eigsh(K[free][:, free], k=1, M=diags(M[free]), sigma=-1.0)[0]
    return math.sqrt(w2[0]) / (2 * math.pi), mass.sum()


def test_first_bending_frequency():
    """First vertical bending frequency of the cantilever, f1 = (1.8751^2 / 2 pi) sqrt(EI / (mu L^4))
    (Euler-Bernoulli, e.g. Blevins, "Formulas for natural frequency", table 8-1), mu = the lumped
    mass per length: the network's eigenvalue within 1 %, and a free vibration released from the
    static deflection oscillates at that eigenvalue within 1 %."""
    pytest.importorskip("scipy")
    mesh = cantilever_mesh()
    st = station_nodes(mesh)
    clamp, tip = st[0], st[-1]
    f_eig, m_tot = _first_mode(mesh, 424e9, 10245.0, clamp)
    f_eb = 1.8751**2 / (2 * math.pi) * math.sqrt(EI_REAL / (m_tot / 7.8 * 7.8**4))
    assert f_eig == pytest.approx(f_eb, rel=0.01)
    # dynamic: release from the static shape, undamped, count zero crossings of the tip
    kn, ks, kr, ktw = link_stiffness_values(mesh, 424e9, 0.167)
    K = network_stiffness(mesh.nodes, mesh.links, kn, ks, kr, ktw)
    f = np.zeros(6 * mesh.n_nodes)
    f[6 * tip + 2] = -2500.0 / len(tip)
    u = solve_static(K, f, (6 * clamp[:, None] + np.arange(6)).ravel()).reshape(-1, 6)
    blocked = np.zeros(mesh.n_nodes, np.int64)
    blocked[clamp] = CLAMPED
    so = sleeper_only(mesh, 10245.0, 424e9, damping=0.0, gravity=(0, 0, 0), blocked=blocked)
    so.bodies.pos[:] += u[:, :3]
    for k in range(mesh.n_nodes):
        a = np.linalg.norm(u[k, 3:])
        if a > 0:
            so.bodies.quat[k] = np.concatenate([[math.cos(a / 2)], math.sin(a / 2) * u[k, 3:] / a])
    z0 = mesh.nodes[tip, 2].mean()
    ts, zs = [], []

    def record(s):
        ts.append(s.clock[0])
        zs.append(s.bodies.pos[tip, 2].mean() - z0)

    run_sleeper_only(so, duration=1.6 / f_eig, chunk=50, on_chunk=record)
    ts, zs = np.array(ts), np.array(zs)
    up = np.flatnonzero((zs[:-1] < 0) & (zs[1:] >= 0))
    cross = ts[up] - zs[up] * (ts[up + 1] - ts[up]) / (zs[up + 1] - zs[up])
    assert len(cross) >= 1
    down = np.flatnonzero((zs[:-1] > 0) & (zs[1:] <= 0))
    dcross = ts[down] - zs[down] * (ts[down + 1] - ts[down]) / (zs[down + 1] - zs[down])
    half_periods = np.diff(np.sort(np.concatenate([cross, dcross])))
    f_dyn = 1.0 / (2.0 * half_periods.mean())
    print(f"f_eig {f_eig:.5f} Hz, f_EB {f_eb:.5f} Hz, f_dyn {f_dyn:.5f} Hz")
    assert f_dyn == pytest.approx(f_eig, rel=0.01)


def test_calibrate_command_stores_a_usable_result(tmp_path):
    """``sleeperstudy calibrate``: rho_node = m / (pi R^2 sum L) = 10245 kg/m3 for 74.63 kg and
    E_node within 0.5 % of the thesis's 424 GPa (static); the JSON is read back by studies."""
    import json

    import typer
    from typer.testing import CliRunner

    from sleeperstudy.cli.calibrate import calibrate_command
    from sleeperstudy.sleeper.calibrate import load_calibration

    app = typer.Typer()
    app.command("calibrate")(calibrate_command)
    app.command("noop")(lambda: None)
    out = tmp_path / "cal.json"
    res = CliRunner().invoke(app, ["calibrate", "--no-dynamic", "--json", "--out", str(out)])
    assert res.exit_code == 0, res.output
    data = json.loads(res.output)
    assert data["rho_node"] == pytest.approx(10245.0, rel=1e-3)
    assert data["E_static"] == pytest.approx(424e9, rel=5e-3)
    assert abs(data["static"]["tip_error"]) < 1e-6
    got = load_calibration(out)
    assert got["rho"] == pytest.approx(data["rho_node"]) and got["E"] == pytest.approx(data["E_static"])
    bad = CliRunner().invoke(app, ["calibrate", "--no-dynamic", "--node-radius", "0.1"])
    assert bad.exit_code == 2 and "node radius" in bad.output
