"""A sphere resting on a wall carries its weight: at static equilibrium the wall force
equals m g (Newton's first law); with local damping the bounce decays to rest."""

import math

import pytest
from scenes import floor, spheres_scene

from sleeperstudy.scene import engine

R = 0.02
MATS = [(1e8, 0.3, 0.5, 2500.0), (2e11, 0.28, 0.2, 7834.0)]


def test_resting_sphere_floor_force_equals_weight_within_0p1_percent():
    scene = spheres_scene([[0.0, 0.0, R + 0.001]], R, MATS, walls=[floor()], damping=0.3)
    engine.run(scene, duration=0.5)
    m = scene.bodies.mass[0]
    weight = m * 9.81
    assert -scene.walls.force[0, 2] == pytest.approx(weight, rel=1e-3)
    kn = 2 * (1e8 * R) * (2e11 * R) / (1e8 * R + 2e11 * R)
    # and the overlap is the static one, weight / kn
    assert R - scene.bodies.pos[0, 2] == pytest.approx(weight / kn, rel=1e-2)
    assert math.isclose(scene.walls.force[0, 0], 0.0, abs_tol=1e-9 * weight)
