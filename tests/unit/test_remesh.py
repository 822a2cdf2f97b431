"""sleeper.remesh: another discretisation of a placed sleeper swapped in on the same ballast."""

import numpy as np
import pytest

from sleeperstudy.scene.assemble import make_bodies, make_spheres, make_walls
from sleeperstudy.scene.engine import make_params, new_scene
from sleeperstudy.sleeper.mesh import node_masses, prism_mesh, railhead_shares
from sleeperstudy.sleeper.model import BLOCK_Y, add_sleeper, railhead_loads
from sleeperstudy.sleeper.remesh import interpolate_nodes, quat_to_rotvec, remesh_sleeper, rotvec_to_quat

OFFSET = np.array([0.1, 0.0, 0.5])


def _scene_with_sleeper(stations=9):
    """Two resting stones far below a free-standing sleeper (they take no part)."""
    c = np.array([[-1.0, 0.0, 0.02], [1.0, 0.0, 0.02]])
    b = make_bodies(c, np.full(2, 0.1), np.full((2, 3), 1.6e-5), first_sphere=np.arange(3))
    s = make_spheres(np.arange(2), np.zeros((2, 3)), np.full(2, 0.02), np.zeros(2, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0], [200e9, 0.28, 0.2, 7834.0]])
    scene = new_scene(b, s, make_walls([], 2), mats, make_params())
    model = add_sleeper(scene, prism_mesh(stations=stations), offset=OFFSET)
    railhead_loads(model, -0.65, 0.85, [0.0, 5e3], (1.0, 0.5))
    return scene, model


def test_rotation_vector_round_trip():
    rng = np.random.default_rng(3)
    v = rng.normal(size=(20, 3)) * 0.3
    assert np.allclose(quat_to_rotvec(rotvec_to_quat(v)), v, atol=1e-13)
    q = rotvec_to_quat(v)
    assert np.allclose(quat_to_rotvec(-q), v, atol=1e-13)  # q and -q: the same rotation
    assert np.allclose(quat_to_rotvec(np.array([[1.0, 0, 0, 0]])), 0.0)


def test_linear_fields_are_interpolated_exactly_along_each_edge():
    old, new = prism_mesh(stations=5).nodes, prism_mesh(stations=17).nodes
    field = np.column_stack([0.01 * old[:, 0], 0.02 * old[:, 1] + 0.003 * old[:, 0], -0.004 * old[:, 0] + old[:, 2]])
    out = interpolate_nodes(old, {"f": field}, new)["f"]
    expect = np.column_stack([0.01 * new[:, 0], 0.02 * new[:, 1] + 0.003 * new[:, 0], -0.004 * new[:, 0] + new[:, 2]])
    assert np.allclose(out, expect, atol=1e-15)


def test_remesh_keeps_a_rigid_motion_the_ballast_and_the_loads():
    scene, model = _scene_with_sleeper(stations=5)
    nb = model.node_body
    b = scene.bodies
    ballast_before = b.pos[:2].copy()
    # a rigid motion of the placed sleeper: translation, small rotation about y, a velocity
    theta = 2e-3
    ref = model.mesh.nodes
    centre = 0.5 * (ref.min(axis=0) + ref.max(axis=0))
    rel = ref - centre
    rot = np.array([[np.cos(theta), 0, np.sin(theta)], [0, 1, 0], [-np.sin(theta), 0, np.cos(theta)]])
    b.pos[nb] = centre + rel @ rot.T + [0.0, 0.0, -0.003]
    b.quat[nb] = rotvec_to_quat(np.tile([0.0, theta, 0.0], (nb.size, 1)))
    b.vel[nb] = [0.0, 0.0, -0.01]
    mesh = prism_mesh(stations=17)
    rho = 10245.0 * node_masses(prism_mesh(stations=5), 1.0)[0].sum() / node_masses(mesh, 1.0)[0].sum()
    new = remesh_sleeper(scene, model, mesh, rho=rho, E=400e9, railheads=(-0.65, 0.85))
    b = scene.bodies
    nn = new.node_body
    assert nn.size == 68 and b.mass.shape[0] == 2 + 68
    assert np.array_equal(b.pos[:2], ballast_before)
    assert b.mass[nn].sum() == pytest.approx(model_mass(model), rel=1e-12)  # the same sleeper mass
    expect = centre + (mesh.nodes) @ rot.T + [0.0, 0.0, -0.003]
    assert np.allclose(b.pos[nn], expect, atol=1e-15)
    assert np.allclose(quat_to_rotvec(b.quat[nn]), [0.0, theta, 0.0], atol=1e-15)
    assert np.allclose(b.vel[nn], [0.0, 0.0, -0.01])
    assert np.all(b.blocked[nn] == BLOCK_Y)
    assert new.internal["E"] == 400e9 and new.internal["rho"] == pytest.approx(rho)
    # the loads: same signal and factors, on the new mesh's top nodes
    assert np.array_equal(new.loads.signal, model.loads.signal) and np.array_equal(new.loads.factor, [1.0, 0.5])
    left, _ = railhead_shares(new.mesh, -0.65)
    assert np.array_equal(new.loads.node[new.loads.group == 0], left)


def model_mass(model):
    return float(node_masses(model.mesh, model.internal["rho"])[0].sum())


def test_remesh_needs_the_sleeper_nodes_last():
    scene, model = _scene_with_sleeper()
    model.node_body = model.node_body - 1
    with pytest.raises(ValueError, match="last bodies"):
        remesh_sleeper(scene, model, prism_mesh(stations=5), rho=10245.0, E=424e9)
