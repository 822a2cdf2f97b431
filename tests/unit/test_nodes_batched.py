"""The batched node integrator (dem.nodes_batched) gives bit for bit what the one-pass
integrate_nodes gives, beyond its series too, and its rotation loop compiles to SIMD code."""

import copy

import numpy as np
import pytest
from simd_probe import vector_markers

from sleeperstudy.dem import nodes_batched
from sleeperstudy.dem.advance_sleeper import integrate_nodes
from sleeperstudy.dem.state import DRIVEN, P_DT
from sleeperstudy.scene.assemble import make_bodies
from sleeperstudy.scene.engine import make_params


def spinning_nodes(n, seed):
    """n isotropic nodes turned at random, moving and spinning under random loads; some spin
    fast enough for the sine-and-cosine branch, some not at all, some have blocked
    translations, blocked rotation or a prescribed velocity."""
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1)[:, None]
    inertia = np.repeat(rng.uniform(1e-4, 5e-4, n)[:, None], 3, axis=1)
    blocked = rng.choice([0, 0, 0, 0, 0, 1, 4, 8, 8 | 3, 7 | DRIVEN], n)
    bodies = make_bodies(rng.uniform(0, 1, (n, 3)), rng.uniform(0.1, 0.3, n), inertia, quat=q, blocked=blocked)
    bodies.vel[:] = rng.normal(0, 0.2, (n, 3))
    # spins from zero through the series (|w| dt / 2 < 1e-3) to beyond it
    bodies.omega[:] = rng.normal(0, 1, (n, 3)) * rng.choice([0.0, 1.0, 100.0, 1e4], n)[:, None]
    bodies.fext[:] = rng.normal(0, 1, (n, 3))
    bodies.text[:] = rng.normal(0, 1e-2, (n, 3)) * rng.choice([0.0, 1.0], n)[:, None]
    return bodies


@pytest.mark.parametrize("lam", [0.0, 0.2])
def test_batched_node_integrator_is_bit_identical_to_the_one_pass_loop(lam):
    n = 3 * nodes_batched.CHUNK + 17  # full batches and a partial one
    nodes = spinning_nodes(n, seed=3)
    params = make_params(damping=lam, gravity=(0.0, 0.0, -9.81))
    params[P_DT] = 1e-3
    runs = []
    for integrate in (integrate_nodes, nodes_batched.integrate_nodes_batched):
        b = copy.deepcopy(nodes)
        runs.append(([integrate(b, params) for _ in range(5)], b))
    (ref, b0), (new, b1) = runs
    assert new == ref  # (max speed, any non-finite) per step
    for name in ("pos", "vel", "quat", "angmom", "omega"):
        np.testing.assert_array_equal(getattr(b1, name), getattr(b0, name), err_msg=name)
    h2 = 0.25 * 1e-6 * (b0.omega**2).sum(axis=1)
    assert (h2 >= nodes_batched.SERIES_H2).any() and ((h2 > 0) & (h2 < nodes_batched.SERIES_H2)).any()
    assert not np.array_equal(b0.quat, nodes.quat)  # the nodes did turn


def test_batched_node_integrator_flags_a_non_finite_node():
    nodes = spinning_nodes(10, seed=4)
    nodes.blocked[:] = 0
    nodes.fext[6, 1] = np.inf
    params = make_params()
    params[P_DT] = 1e-4
    speed, bad = nodes_batched.integrate_nodes_batched(nodes, params)
    assert bad == 1 and np.isfinite(nodes.vel[:6]).all()


def test_batched_node_rotation_loop_compiles_to_simd_code(tmp_path):
    setup = (
        "import numpy as np\nfrom sleeperstudy.dem import nodes_batched as nb\n"
        "nb._turn_pass(np.ones(nb.N_ROWS * nb.CHUNK), 1e-6, 0.1)"
    )
    assert vector_markers(setup, "nb._turn_pass", tmp_path / "cache") == ["True", "True"]
