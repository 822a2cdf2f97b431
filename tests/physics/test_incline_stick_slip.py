"""A clump lying flat on an inclined wall sticks when tan(theta) < mu and slides when
tan(theta) > mu, then with acceleration g (sin theta - mu cos theta) (Coulomb friction;
e.g. any mechanics text). The thesis clump's three coplanar spheres touch the plane
together, so it cannot roll."""

import math

import numpy as np
import pytest

from sleeperstudy.dem.state import P_DAMPING, P_GX, P_GY, P_GZ
from sleeperstudy.scene import engine
from sleeperstudy.scene.assemble import clumps_from_template, make_walls
from sleeperstudy.scene.clump import thesis_template

MU = 0.4


def incline_scene(theta, damping):
    tpl = thesis_template()
    n = np.array([-math.sin(theta), 0.0, math.cos(theta)])  # plane normal
    down = np.array([-math.cos(theta), 0.0, -math.sin(theta)])  # downhill direction in the plane
    # the template's members lie in its principal plane whose normal is the axis of the
    # largest moment (index 2); turn that axis onto n: rotation about y by -theta
    q = np.array([math.cos(-theta / 2), 0.0, math.sin(-theta / 2), 0.0])
    r_max = tpl.radii.max()
    # lift so that each sphere just touches: distance of member centres to the plane = r_k
    bodies, spheres = clumps_from_template(tpl, np.zeros((1, 3)), q[None, :], mat=0)
    mats = np.array([[1e8, 0.3, MU, 2660.0], [2e11, 0.28, MU, 7834.0]])
    walls = make_walls(
        [dict(point=(0, 0, 0), normal=n, u=(math.cos(theta), 0, math.sin(theta)), half=(5, 5), mat=1)], 3
    )
    params = engine.make_params(damping=0.3, xi=0.9, skin=0.002)
    scene = engine.new_scene(bodies, spheres, walls, mats, params, safety=0.5)
    # put each member sphere onto the plane: shift the body so the lowest touches it
    d = spheres.pos @ n - spheres.radius
    scene.bodies.pos[0] += n * (-d.min() + 1e-6)
    from sleeperstudy.dem.integrate import place_spheres

    place_spheres(scene.bodies, scene.spheres)
    assert r_max > 0
    # seat it: gravity normal to the plane until all three spheres touch and it rests,
    # then the true vertical gravity with its downhill component
    scene.params[[P_GX, P_GY, P_GZ]] = -9.81 * n
    engine.run(scene, duration=0.15)
    scene.params[[P_GX, P_GY, P_GZ]] = (0.0, 0.0, -9.81)
    scene.params[P_DAMPING] = damping
    scene.bodies.vel[:] = 0.0
    scene.bodies.angmom[:] = 0.0
    scene.bodies.omega[:] = 0.0
    assert np.count_nonzero(np.abs(scene.walls.sphere_force[:, 0]).sum(axis=1)) == 3
    return scene, down


def test_clump_sticks_below_friction_angle():
    theta = math.atan(0.8 * MU)
    scene, down = incline_scene(theta, damping=0.2)
    x0 = scene.bodies.pos[0].copy()
    engine.run(scene, duration=0.3)
    engine.run(scene, duration=0.2)
    moved = float((scene.bodies.pos[0] - x0) @ down)
    assert abs(moved) < 2e-4  # elastic shear deflection only (m g sin / ks ~ 1e-5 m)
    assert np.linalg.norm(scene.bodies.vel[0]) < 1e-3


def test_clump_slides_above_friction_angle_with_coulomb_acceleration():
    theta = math.atan(1.25 * MU)
    scene, down = incline_scene(theta, damping=0.0)
    engine.run(scene, duration=0.02)
    v1 = float(scene.bodies.vel[0] @ down)
    t1 = scene.time
    engine.run(scene, duration=0.2)
    a = (float(scene.bodies.vel[0] @ down) - v1) / (scene.time - t1)
    expected = 9.81 * (math.sin(theta) - MU * math.cos(theta))
    assert a == pytest.approx(expected, rel=0.01)
