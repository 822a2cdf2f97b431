"""dem.links: the beam-link kernel against its linearisation and basic invariants."""

import numpy as np
import pytest

from sleeperstudy.dem.links import BROKEN, COHESION_LOST, link_range, load_signal, make_links, rotation_vector
from sleeperstudy.scene.assemble import make_bodies
from sleeperstudy.sleeper.mesh import node_masses, prism_mesh
from sleeperstudy.sleeper.stiffness import link_blocks, link_stiffness_values, network_stiffness


def link_forces(bodies, links):
    """Every link's forces, as the coupled step computes them (dem.links.link_range); state changes."""
    return link_range(0, links.bi.shape[0], bodies, links)


def _quat_from_rotvec(v):
    a = np.linalg.norm(v)
    if a == 0:
        return np.array([1.0, 0, 0, 0])
    return np.concatenate([[np.cos(a / 2)], np.sin(a / 2) * v / a])


def _qmul(p, q):
    w1, x1, y1, z1 = p
    w2, x2, y2, z2 = q
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def _setup(stations=4):
    mesh = prism_mesh(0.3, 0.26, 0.16, stations, 0.006)
    m, inertia = node_masses(mesh, 10245.0)
    bodies = make_bodies(mesh.nodes, m, inertia)
    links = make_links(bodies.pos, bodies.quat, np.arange(mesh.n_nodes), mesh.links, 424e9, 0.167, 0.006)
    return mesh, bodies, links


def _node_forces(bodies, links, u):
    """Net force/torque (nn, 6) on the nodes for generalized displacement u (6 nn,)."""
    nn = bodies.mass.shape[0]
    pos0 = bodies.pos.copy()
    uu = u.reshape(nn, 6)
    bodies.pos[:] = pos0 + uu[:, :3]
    for k in range(nn):
        bodies.quat[k] = _quat_from_rotvec(uu[k, 3:])
    link_forces(bodies, links)
    out = np.zeros((nn, 6))
    np.add.at(out[:, :3], links.bi, links.force)
    np.add.at(out[:, :3], links.bj, -links.force)
    np.add.at(out[:, 3:], links.bi, links.torque_i)
    np.add.at(out[:, 3:], links.bj, links.torque_j)
    bodies.pos[:] = pos0
    bodies.quat[:] = [1.0, 0, 0, 0]
    return out.ravel()


def test_link_stiffnesses_are_the_beam_formulas():
    """kn = E pi R^2/L0, ks = 12 E I/L0^3, kr = E I/L0, ktw = G J/L0 (docs/model.md sec. 4)."""
    mesh, bodies, links = _setup()
    E, nu, R = 424e9, 0.167, 0.006
    I = np.pi * R**4 / 4
    L0 = mesh.link_lengths()
    np.testing.assert_allclose(links.kn, E * np.pi * R**2 / L0)
    np.testing.assert_allclose(links.ks, 12 * E * I / L0**3)
    np.testing.assert_allclose(links.kr, E * I / L0)
    np.testing.assert_allclose(links.ktw, E / (2 * (1 + nu)) * 2 * I / L0)
    kn, ks, kr, ktw = link_stiffness_values(mesh, E, nu)
    np.testing.assert_allclose(kn, links.kn)


def test_kernel_linearisation_is_the_frame_element():
    """Finite-difference Jacobian of the kernel == the assembled Euler-Bernoulli stiffness matrix."""
    mesh, bodies, links = _setup()
    K = network_stiffness(mesh.nodes, mesh.links, links.kn, links.ks, links.kr, links.ktw).toarray()
    n = 6 * mesh.n_nodes
    rng = np.random.default_rng(1)
    h = 1e-8
    J = np.zeros((n, n))
    for k in range(n):
        e = np.zeros(n)
        e[k] = h * (1.0 if k % 6 < 3 else 0.1)
        J[:, k] = -(_node_forces(bodies, links, e) - _node_forces(bodies, links, -e)) / (2 * e[k])
    scale = np.abs(K).max(axis=1, keepdims=True)
    assert np.abs(J - K).max() / np.abs(K).max() < 1e-5
    np.testing.assert_allclose(J / scale, K / scale, atol=1e-5)
    # random direction as well
    u = rng.normal(size=n) * 1e-9
    np.testing.assert_allclose(-_node_forces(bodies, links, u), K @ u, rtol=1e-4, atol=1e-6 * np.abs(K @ u).max())


def test_element_matrix_symmetric_and_rigid_modes():
    mesh, bodies, links = _setup()
    Ke = link_blocks(mesh.nodes, mesh.links, links.kn, links.ks, links.kr, links.ktw)
    np.testing.assert_allclose(Ke, np.transpose(Ke, (0, 2, 1)), atol=1e-6 * np.abs(Ke).max())
    K = network_stiffness(mesh.nodes, mesh.links, links.kn, links.ks, links.kr, links.ktw).toarray()
    # a small rigid rotation about z through the origin: u = theta x x, theta on every node
    th = np.array([0.0, 0.0, 1.0])
    u = np.zeros((mesh.n_nodes, 6))
    u[:, :3] = np.cross(th, mesh.nodes)
    u[:, 3:] = th
    assert np.abs(K @ u.ravel()).max() < 1e-8 * np.abs(K).max()


def test_large_rigid_motion_gives_no_force():
    """Total-form forces are objective: a large rigid rotation + translation leaves them zero."""
    mesh, bodies, links = _setup()
    q = _quat_from_rotvec(np.array([0.7, -1.1, 0.4]))
    w, x, y, z = q
    Rm = np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )
    bodies.pos[:] = mesh.nodes @ Rm.T + [1.0, 2.0, 3.0]
    bodies.quat[:] = q
    link_forces(bodies, links)
    assert np.abs(links.force).max() < 1e-3  # N, against kn ~ 1e9 N/m
    assert np.abs(links.torque_i).max() < 1e-4


def test_momentum_balance_under_deformation():
    """sum F = 0 and sum (x x F + T) = 0 over the nodes for any deformed state."""
    mesh, bodies, links = _setup()
    rng = np.random.default_rng(3)
    bodies.pos[:] += rng.normal(size=bodies.pos.shape) * 1e-4
    for k in range(mesh.n_nodes):
        bodies.quat[k] = _quat_from_rotvec(rng.normal(size=3) * 1e-3)
    link_forces(bodies, links)
    F = np.zeros((mesh.n_nodes, 3))
    T = np.zeros((mesh.n_nodes, 3))
    np.add.at(F, links.bi, links.force)
    np.add.at(F, links.bj, -links.force)
    np.add.at(T, links.bi, links.torque_i)
    np.add.at(T, links.bj, links.torque_j)
    scale = np.abs(links.force).max()
    assert np.abs(F.sum(axis=0)).max() < 1e-9 * scale
    moment = (np.cross(bodies.pos, F) + T).sum(axis=0)
    assert np.abs(moment).max() < 1e-9 * scale


def test_breakage_and_cohesion_loss():
    """Tension above coh_n pi R^2 breaks a link; shear above coh_s pi R^2 leaves compression only."""
    pos = np.array([[0.0, 0, 0], [0.1, 0, 0]])
    bodies = make_bodies(pos, np.ones(2), np.full((2, 3), 1e-5))
    links = make_links(pos, bodies.quat, np.arange(2), [[0, 1]], 1e9, 0.3, 0.006, coh_n=1e6, coh_s=1e6)
    limit = 1e6 * np.pi * 0.006**2
    stretch = 0.9 * limit / links.kn[0]
    bodies.pos[1, 0] = 0.1 + stretch
    assert link_forces(bodies, links) == 0
    assert links.f_n[0] == pytest.approx(0.9 * limit)
    bodies.pos[1, 0] = 0.1 + 1.2 * limit / links.kn[0]
    assert link_forces(bodies, links) == 1
    assert links.state[0] == BROKEN and np.all(links.force[0] == 0)
    # shear failure
    links2 = make_links(pos, bodies.quat, np.arange(2), [[0, 1]], 1e9, 0.3, 0.006, coh_n=1e6, coh_s=1e2)
    bodies.pos[:] = pos
    bodies.pos[1, 1] = 1.5 * 1e2 * np.pi * 0.006**2 / links2.ks[0]
    link_forces(bodies, links2)
    assert links2.state[0] == COHESION_LOST
    bodies.pos[1] = [0.099, 0, 0]  # compression still carried
    link_forces(bodies, links2)
    assert links2.f_n[0] < 0 and np.all(links2.torque_i[0] == 0)
    bodies.pos[1] = [0.101, 0, 0]  # tension not
    link_forces(bodies, links2)
    assert np.all(links2.force[0] == 0)


def test_rotation_vector_inverts_the_quaternion():
    for v in ([0.3, -0.2, 0.1], [1e-6, 2e-6, -1e-6], [2.5, 0.1, 0.0]):
        q = _quat_from_rotvec(np.array(v))
        np.testing.assert_allclose(rotation_vector(*q), v, rtol=1e-12, atol=1e-18)
        np.testing.assert_allclose(rotation_vector(*(-q)), v, rtol=1e-12, atol=1e-18)


def test_load_signal_ramps_holds_and_cycles():
    sig = np.array([1, 0.0, 5000.0, 0.1, 0.3, 0, 0, 0])
    assert load_signal(0.0, sig) == 0.0 and load_signal(0.2, sig) == pytest.approx(2500.0)
    assert load_signal(1.0, sig) == 5000.0
    cyc = np.array([2, 5e3, 40e3, 3.0, 1.0, 0, 0, 0])
    assert load_signal(1.0, cyc) == pytest.approx(5e3)
    assert load_signal(1.0 + 0.5 / 3.0, cyc) == pytest.approx(40e3)
    assert load_signal(1.0 + 1.0 / 3.0, cyc) == pytest.approx(5e3)
