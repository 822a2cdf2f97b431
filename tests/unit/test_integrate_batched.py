"""The batched integrator block (dem.integrate_batched) gives bit for bit what the one-pass
block (dem.integrate.integrate_block) gives, and its rotation loop compiles to SIMD code."""

import copy

import numpy as np
import pytest
from simd_probe import vector_markers

from sleeperstudy.dem import integrate_batched
from sleeperstudy.dem.integrate import integrate_block
from sleeperstudy.dem.state import DRIVEN
from sleeperstudy.scene.assemble import make_bodies, make_spheres


def tumbling_clumps(nb, seed):
    """nb three-sphere clumps with unequal principal moments, turned at random, moving and
    spinning under random sphere forces and torques and external loads; some bodies have
    blocked translations, blocked rotation, or a prescribed velocity."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(nb, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    bodies = make_bodies(
        rng.uniform(0, 1, (nb, 3)), rng.uniform(0.1, 0.3, nb), rng.uniform(1e-4, 5e-4, (nb, 3)), quat=q,
        first_sphere=np.arange(0, 3 * nb + 1, 3),
        blocked=rng.choice([0, 0, 0, 0, 0, 1, 4, 8, 8 | 3, 7 | DRIVEN], nb),
    )  # fmt: skip
    bodies.vel[:] = rng.normal(0, 0.2, (nb, 3))
    bodies.angmom[:] = rng.normal(0, 1e-3, (nb, 3))
    bodies.omega[:] = rng.normal(0, 5, (nb, 3))
    bodies.fext[:] = rng.normal(0, 1, (nb, 3))
    bodies.text[:] = rng.normal(0, 1e-2, (nb, 3))
    spheres = make_spheres(
        np.repeat(np.arange(nb), 3), rng.normal(0, 0.02, (3 * nb, 3)), np.full(3 * nb, 0.02), np.zeros(3 * nb)
    )
    spheres.force[:] = rng.normal(0, 2, (3 * nb, 3))
    spheres.torque[:] = rng.normal(0, 1e-2, (3 * nb, 3))
    spheres.ref_pos[:] = rng.uniform(0, 1, (3 * nb, 3))
    return bodies, spheres


@pytest.mark.parametrize("lam", [0.0, 0.3])
def test_batched_integrator_block_is_bit_identical_to_the_one_pass_block(lam):
    nb = 3 * integrate_batched.CHUNK + 17  # full batches and a partial one
    bodies, spheres = tumbling_clumps(nb, seed=5)
    runs = []
    for block in (integrate_block, integrate_batched.integrate_block_batched):
        b, s = copy.deepcopy(bodies), copy.deepcopy(spheres)
        out = [block(lo, min(nb, lo + 100), b, s, 1e-4, lam, 0.0, 0.0, -9.81) for lo in range(0, nb, 100)]
        runs.append((out, b, s))
    (ref, b0, s0), (new, b1, s1) = runs
    assert new == ref  # (max displacement^2, max speed, non-finite, damping work) per block
    if lam > 0:
        assert all(r[3] > 0 for r in ref)
    for name in ("pos", "vel", "quat", "angmom", "omega"):
        np.testing.assert_array_equal(getattr(b1, name), getattr(b0, name), err_msg=name)
    np.testing.assert_array_equal(s1.pos, s0.pos)
    assert not np.array_equal(b0.quat, bodies.quat)  # the bodies did turn


def test_batched_rotation_loop_compiles_to_simd_code(tmp_path):
    setup = (
        "import numpy as np\nfrom sleeperstudy.dem import integrate_batched as ib\n"
        "ib._rotor_pass(ib.CHUNK, np.ones(ib.N_ROWS * ib.CHUNK), 1e-6, 0.1)"
    )
    assert vector_markers(setup, "ib._rotor_pass", tmp_path / "cache") == ["True", "True"]
