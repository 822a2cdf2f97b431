"""An undamped, frictionless clump bouncing in a closed box conserves its total energy
(kinetic translational + rotational + gravity potential + elastic): leapfrog is symplectic
and the free-rotor splitting conserves |L| and rotational energy exactly, so the energy
error stays bounded (O(dt^2)) instead of drifting. Requirement: within 0.5 % over 1e5 steps.
Energy is sampled in free flight, where the half-step kinetic energy is exact to O(g dt).
The step is 0.1 x the automatic one so that each wall impact spans ~30 steps: the energy
error of leapfrog through an impact scales with (omega dt)^2.
"""

import numpy as np

from sleeperstudy.dem.integrate import update_omega
from sleeperstudy.scene import engine
from sleeperstudy.scene.assemble import box_walls, clumps_from_template, make_walls
from sleeperstudy.scene.clump import thesis_template


def test_undamped_clump_in_box_conserves_energy_within_half_percent_over_1e5_steps():
    tpl = thesis_template()
    q = np.array([[0.9, 0.3, -0.2, 0.25]])
    q /= np.linalg.norm(q)
    bodies, spheres = clumps_from_template(tpl, [[0.01, -0.02, 0.12]], q, mat=0)
    bodies.vel[0] = (1.1, -0.7, 0.4)
    mats = np.array([[1e8, 0.25, 0.0, 2660.0], [1e9, 0.28, 0.0, 7834.0]])
    walls = box_walls(0.3, 0.25, 0.3, mat=1)
    walls.append(dict(point=(0, 0, 0.3), normal=(0, 0, -1), u=(1, 0, 0), half=(0.2, 0.2), mat=1))  # lid
    params = engine.make_params(damping=0.0, skin=0.002)
    scene = engine.new_scene(bodies, spheres, make_walls(walls, 3), mats, params, safety=0.1)
    # angular momentum in the body frame: a tumbling, aspherical spin
    scene.bodies.angmom[0] = np.array([0.8, -1.3, 2.1]) * scene.bodies.inertia[0] * 10
    update_omega(scene.bodies)
    energies = []
    impacts = []
    was = [False]

    def sample(s):
        d = engine.diagnose(s)
        touching = d.contacts_sphere + d.contacts_wall > 0
        if touching and not was[0]:
            impacts.append(d.time)
        was[0] = touching
        if not touching:
            energies.append(d.kinetic + d.potential + d.elastic)
        return False

    sample(scene)
    steps = engine.run(scene, steps=100_000, chunk=50, on_chunk=sample)
    assert steps == 100_000
    e = np.array(energies)
    assert len(e) > 50
    assert len(impacts) >= 8  # it really bounced
    assert np.max(np.abs(e - e[0])) / e[0] < 5e-3
