"""Energy balance: state energies + the kernels' work ledger close (issue 7).

d(kinetic + potential + elastic) = W_walls + W_loads - D_damping - D_slip - D_viscous, with
the residual relative to the largest term (or the kinetic + elastic energy present, if that
is larger). Tolerance 1 % (issue 7), with each ledger term dominant in one case.
"""

import numpy as np
import pytest
from scenes import GLASS, floor, spheres_scene

from sleeperstudy.scene import energy, engine


def _balance(scene, duration):
    start = energy.snapshot(scene)
    engine.run(scene, duration=duration)
    delta = {}
    energy.accumulate(delta, start, energy.snapshot(scene))
    return energy.balance(delta)


def _heap(damping=0.0, xi=0.0, mu=0.5, n=5, seed=3, speed=0.1, safety=0.35):
    """n^3 spheres jostled in a walled box under gravity: many contacts open and close."""
    rng = np.random.default_rng(seed)
    r = 0.01
    g = (np.arange(n) + 0.5) * 2.05 * r
    pos = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    pos += rng.normal(0, 2e-5, pos.shape)  # the gaps stay open: no overlap at the start
    mats = np.array([[GLASS[0], GLASS[1], mu, GLASS[3]], [GLASS[0], GLASS[1], mu, GLASS[3]]])
    L = n * 2.05 * r
    walls = [floor(mat=1, half=L)]
    for ax in (0, 1):
        for side, nrm in ((0.0, 1.0), (L, -1.0)):
            p = [L / 2, L / 2, L / 2]
            p[ax] = side
            nv = [0.0, 0.0, 0.0]
            nv[ax] = nrm
            u = (0.0, 0.0, 1.0)
            walls.append(dict(point=tuple(p), normal=tuple(nv), u=u, half=(4 * L, L), mat=1))
    sc = spheres_scene(pos, r, mats, walls=walls, damping=damping, xi=xi, safety=safety)
    sc.bodies.vel[:] = rng.normal(0, speed, sc.bodies.vel.shape)
    return sc


@pytest.mark.parametrize(
    "damping, mu",
    [
        (0.0, 0.0),  # conservative: only the integrator's own error
        (0.3, 0.0),  # local damping
        (0.0, 0.5),  # Coulomb slip (and the springs dropped when contacts open)
    ],
)
def test_jostled_heap_closes_its_energy_balance_within_1_percent(damping, mu):
    sc = _heap(damping=damping, mu=mu, safety=0.175)
    b = _balance(sc, 0.15)
    assert b["scale"] > 1e-2  # energy really flowed
    if damping:
        assert b["damping"] > 0.2 * b["scale"]
    if mu:
        assert b["slip"] > 0.5 * b["scale"]
    assert abs(b["relative_error"]) < 0.01, b


def test_energy_error_of_gas_like_collisions_falls_with_the_time_step():
    """Binary impacts are resolved by ~3 steps at the default safety 0.7, so such a heap's
    balance closes only to ~20 %; the leapfrog error falls at least 3x per halving of dt
    (measured 15x and 4.7x on an Intel machine's trajectory, 36x and 1.2x on an AMD one: below
    ~0.5 % the heap's chaos sets the error), so it is the time step, not the ledger."""
    errors = [abs(_balance(_heap(mu=0.0, safety=s), 0.15)["relative_error"]) for s in (0.7, 0.35, 0.175)]
    assert errors[0] > 10 * errors[1] and errors[2] < errors[1], errors


def test_viscous_dissipation_converges_at_first_order_in_dt():
    """The dashpot's work uses the step's old velocity: the residual halves with dt."""
    out = [_balance(_heap(xi=0.3, mu=0.5, safety=s), 0.15) for s in (0.35, 0.175)]
    assert all(b["viscous"] > 0.5 * b["scale"] for b in out)
    e1, e2 = (abs(b["relative_error"]) for b in out)
    assert e2 < 0.05 and 1.5 < e1 / e2 < 3.0, (e1, e2)


def test_work_of_a_moving_wall_is_what_it_puts_into_the_heap():
    """A wall pushing at 0.2 m/s: its work appears as stored + dissipated energy."""
    sc = _heap(damping=0.2, mu=0.5, safety=0.175)
    engine.run(sc, duration=0.1)  # settle first
    w = sc.walls
    w.mode[1] = 1
    w.par[1, 0:3] = (0.2, 0.0, 0.0)
    w.p0[1] = w.pos[1]
    w.par[1, 7] = sc.time
    b = _balance(sc, 0.05)
    assert b["walls"] > 0.5 * b["scale"]
    assert abs(b["relative_error"]) < 0.01, b
