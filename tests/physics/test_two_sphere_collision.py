"""Head-on collision of two spheres with the linear law (docs/model.md sec. 3).

Linear spring kn (+ dashpot c_n = 2 xi sqrt(m_eff kn)): the overlap obeys
m_eff d'' + c_n d' + kn d = 0 while in contact, so (e.g. Schwager & Poeschel 2007,
"Coefficient of restitution and linear-dashpot model revisited")
  contact duration  t_c = pi / (omega_0 sqrt(1 - xi^2)),  omega_0 = sqrt(kn / m_eff),
  restitution       e   = exp(-xi pi / sqrt(1 - xi^2)).
Our dashpot force is not clipped at separation, so both formulas hold exactly.
"""

import math

import numpy as np
import pytest
from scenes import spheres_scene

from sleeperstudy.dem.contact.law import damping_ratio_from_restitution
from sleeperstudy.scene import engine

R = 0.01
E = 1e8
RHO = 2500.0
V0 = 0.5  # each sphere's approach speed [m/s]


def collide(restitution):
    m = RHO * 4 / 3 * math.pi * R**3
    m_eff = m / 2
    kn = E * R  # 2 (E R)^2 / (2 E R)
    xi = damping_ratio_from_restitution(restitution)
    t_c = math.pi / (math.sqrt(kn / m_eff) * math.sqrt(1 - xi * xi))
    dt = t_c / 2000
    scene = spheres_scene(
        [[-R - 2 * V0 * dt, 0, 0], [R + 2 * V0 * dt, 0, 0]], R, [(E, 0.3, 0.0, RHO)], gravity=(0, 0, 0),
        xi=xi, dt_fixed=dt,
    )  # fmt: skip
    scene.bodies.vel[0, 0] = V0
    scene.bodies.vel[1, 0] = -V0
    in_contact = []
    engine.run(scene, steps=int(1.5 * t_c / dt), chunk=1, on_chunk=lambda s: in_contact.append(s.pairs.overlap[0] > 0))
    duration = np.count_nonzero(in_contact) * dt
    v_out = scene.bodies.vel[1, 0] - scene.bodies.vel[0, 0]
    return duration, t_c, v_out / (2 * V0), dt


@pytest.mark.parametrize("restitution", [1.0, 0.5])
def test_contact_duration_matches_pi_sqrt_meff_over_kn(restitution):
    duration, t_c, _, dt = collide(restitution)
    assert abs(duration - t_c) <= 2 * dt + 0.002 * t_c


@pytest.mark.parametrize("restitution", [1.0, 0.8, 0.5])
def test_rebound_speed_matches_restitution(restitution):
    _, _, e, _ = collide(restitution)
    assert e == pytest.approx(restitution, rel=5e-3)
