"""The batched link law (dem.links_batched) gives bit for bit what the one-pass law
(dem.links.link_range) gives, its rare branches included, and its law loop compiles to SIMD
code."""

import copy

import numpy as np
from simd_probe import vector_markers

from sleeperstudy.dem import links_batched as lb
from sleeperstudy.dem.links import BROKEN, COHESION_LOST, COHESIVE, link_range, make_links
from sleeperstudy.scene.assemble import make_bodies
from sleeperstudy.sleeper.mesh import node_masses, prism_mesh

FIELDS = ("force", "torque_i", "torque_j", "f_n", "state")


def bent_sleeper(seed, stations=40):
    """A prism mesh (more links than two batches, the last one partial) whose nodes are moved
    and turned at random: small turns mostly, some large (past the rotation vector's series),
    some with a negative scalar part."""
    rng = np.random.default_rng(seed)
    mesh = prism_mesh(2.6, 0.26, 0.16, stations, 0.006)
    m, inertia = node_masses(mesh, 10245.0)
    bodies = make_bodies(mesh.nodes, m, inertia)
    links = make_links(bodies.pos, bodies.quat, np.arange(mesh.n_nodes), mesh.links, 424e9, 0.167, 0.006)
    nn = mesh.n_nodes
    bodies.pos[:] += rng.normal(0, 2e-5, (nn, 3))
    q = np.zeros((nn, 4))
    q[:, 0] = 1.0
    q[:, 1:] = rng.normal(0, 2e-4, (nn, 3))
    q[::9, 1:] = rng.normal(0, 0.2, (nn, 3))[::9]  # large turns
    q /= np.linalg.norm(q, axis=1)[:, None]
    q[::4] *= -1.0  # the same orientations, negative scalar part
    bodies.quat[:] = q
    return bodies, links


def both(bodies, links):
    one, bat = copy.deepcopy(links), copy.deepcopy(links)
    changed_one = link_range(0, one.bi.shape[0], bodies, one)
    changed_bat = lb.link_range_batched(bodies, bat, lb.link_constants(bat))
    return (changed_one, one), (changed_bat, bat)


def test_batched_link_law_is_bit_identical_to_the_one_pass_law():
    bodies, links = bent_sleeper(seed=3)
    assert links.bi.shape[0] % lb.CHUNK != 0 and links.bi.shape[0] > 2 * lb.CHUNK
    (c0, one), (c1, bat) = both(bodies, links)
    assert c1 == c0 == 0
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(bat, name), getattr(one, name), err_msg=name)
    assert np.abs(one.torque_i).max() > 0  # the links do carry moments


def test_links_that_break_lose_cohesion_or_turn_far_take_the_one_pass_branch_bit_for_bit():
    bodies, links = bent_sleeper(seed=4)
    nl = links.bi.shape[0]
    links.fn_max[::5] = 1.0  # [N] these break where stretched
    links.fs_max[::7] = 1.0  # these lose their cohesion
    links.state[::13] = COHESION_LOST
    links.state[::17] = BROKEN
    (c0, one), (c1, bat) = both(bodies, links)
    assert c1 == c0 > 0
    for name in FIELDS:
        np.testing.assert_array_equal(getattr(bat, name), getattr(one, name), err_msg=name)
    states = set(one.state.tolist())
    assert {COHESIVE, COHESION_LOST, BROKEN} <= states and np.count_nonzero(one.state == COHESIVE) > nl // 2


def test_batched_link_law_compiles_to_simd_code(tmp_path):
    setup = (
        "import numpy as np\nfrom sleeperstudy.dem import links_batched as lb\n"
        "lb._law_pass(np.ones(lb.N_CONST * lb.CHUNK), 0, np.ones((lb.N_IN + lb.N_OUT) * lb.CHUNK))"
    )
    assert vector_markers(setup, "lb._law_pass", tmp_path / "cache") == ["True", "True"]
