"""The sleeper coupled to ballast spheres: determinism, load transfer and sliding under load.

Force balance at rest (Newton): the ballast carries the sleeper weight plus the railhead
loads, sum_k F_z,k = m_sleeper g + F_L + F_R (docs/model.md sec. 8, thesis sec. 4.5).
"""

import math

import numba
import numpy as np
import pytest

from sleeperstudy.dem.contact.sleeper import SERIAL_CANDIDATES
from sleeperstudy.dem.contact.sleeper_twins import sleeper_contacts
from sleeperstudy.scene import engine
from sleeperstudy.scene.assemble import box_walls, make_bodies, make_spheres, make_walls
from sleeperstudy.scene.engine import make_params, new_scene
from sleeperstudy.sleeper.mesh import _topology, prism_mesh
from sleeperstudy.sleeper.model import (
    CLAMPED,
    add_sleeper,
    empty_contacts_like,
    railhead_loads,
    rebuild_candidates,
    run_coupled,
)

R_S = 0.02


def _spheres_scene(centres, gravity=(0, 0, -9.81), walls=(), mass=0.1):
    centres = np.atleast_2d(np.asarray(centres, float))
    n = len(centres)
    b = make_bodies(centres, np.full(n, mass), np.full((n, 3), 0.4 * mass * R_S**2), first_sphere=np.arange(n + 1))
    s = make_spheres(np.arange(n), np.zeros((n, 3)), np.full(n, R_S), np.zeros(n, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0], [200e9, 0.28, 0.2, 7834.0]])
    return new_scene(b, s, make_walls(list(walls), n), mats, make_params(gravity=gravity))


def _random_contacts(n, seed):
    rng = np.random.default_rng(seed)
    side = rng.integers(0, 3, n)
    x = rng.uniform(-1.35, 1.35, n)
    y = rng.uniform(-0.14, 0.14, n)
    gap = 0.08 + 0.006 + R_S - rng.uniform(1e-4, 1e-3, n)
    z = np.where(side == 0, -gap, np.where(side == 1, gap, rng.uniform(-0.09, 0.09, n)))
    y = np.where(side == 2, np.sign(y) * (0.13 + 0.006 + R_S - rng.uniform(1e-4, 1e-3, n)), y)
    return np.column_stack([x, y, z])


def test_element_and_node_order_do_not_change_results():
    """Renumbered nodes, shuffled facets with rotated vertex order: identical sphere forces and
    node reactions (to round-off)."""
    mesh = prism_mesh()
    centres = _random_contacts(60, 7)
    rng = np.random.default_rng(11)
    perm = rng.permutation(mesh.n_nodes)  # new id of old node
    inv = np.argsort(perm)
    fac = perm[mesh.facets][rng.permutation(mesh.n_facets)]
    fac = np.array([np.roll(f, k) for f, k in zip(fac, rng.integers(0, 3, len(fac)))])
    other = _topology(mesh.nodes[inv], perm[mesh.links], fac, mesh.radius)
    out = []
    for m, tiny in ((mesh, False), (other, False), (mesh, True)):
        scene = _spheres_scene(centres, gravity=(0, 0, 0))
        model = add_sleeper(scene, m, block_y=False)
        if tiny:  # capacity growth on the way
            model.contacts = empty_contacts_like(model.contacts, 4, 8)
        model.contacts = rebuild_candidates(scene.bodies, scene.spheres, model.contacts, 0.002)
        sleeper_contacts(scene.bodies, scene.spheres, scene.mats, scene.params, scene.laws, model.contacts)
        out.append((scene.spheres.force.copy(), model.contacts.cforce.copy(), model.contact_count))
    assert out[0][2] == out[1][2] == out[2][2] > 30
    scale = np.abs(out[0][0]).max()
    np.testing.assert_allclose(out[1][0], out[0][0], atol=1e-10 * scale)
    np.testing.assert_allclose(out[1][1][perm], out[0][1], atol=1e-10 * scale)
    assert np.array_equal(out[2][0], out[0][0]) and np.array_equal(out[2][1], out[0][1])


def _bed_with_sleeper(load=0.0, gap=0.001):
    """One layer of touching spheres on a floor under the thesis sleeper, ``gap`` above them."""
    xs = np.arange(-1.36, 1.36 + 1e-9, 2 * R_S)
    ys = np.arange(-0.16, 0.16 + 1e-9, 2 * R_S)
    X, Y = np.meshgrid(xs, ys, indexing="ij")
    centres = np.column_stack([X.ravel(), Y.ravel(), np.full(X.size, R_S)])
    floor = box_walls(3.0, 0.6, 0.4, mat=1)[:1]
    scene = _spheres_scene(centres, walls=floor)
    z = 2 * R_S + 0.006 + 0.08 + gap
    model = add_sleeper(scene, prism_mesh(), offset=(0.0, 0.0, z))
    if load:
        railhead_loads(model, -0.75, 0.75, [1, 0.0, load, 0.0, 0.02])
    return scene, model


def test_thread_count_does_not_change_results(monkeypatch):
    """1 vs 2 numba threads: bit-identical state after a coupled run with contacts."""
    monkeypatch.setattr(engine, "PARALLEL_MIN_SPHERES", 0)  # a small scene: force the parallel kernels
    states = []
    for threads in (1, 2):
        numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))
        scene, model = _bed_with_sleeper(load=5000.0, gap=0.0)
        run_coupled(scene, model, steps=400, chunk=200)
        states.append((scene.bodies.pos.copy(), scene.bodies.vel.copy(), model.contacts.cforce.copy()))
        assert model.contact_count > 0
        assert model.contacts.n_cand[0] > SERIAL_CANDIDATES  # the parallel contact path runs
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("one numba thread only")
    for a, b in zip(*states):
        assert np.array_equal(a, b)


def test_resting_sleeper_force_balance():
    """At rest under 2 x 5 kN (ramped), the ballast reaction equals 2 F + m g within 0.5 %; the
    y-blocked nodes do not move along y."""
    scene, model = _bed_with_sleeper(load=5000.0)
    y0 = scene.bodies.pos[model.node_body, 1].copy()
    numba.set_num_threads(1)  # a small scene: one thread is fastest on a shared machine
    run_coupled(scene, model, duration=0.08, chunk=2000)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    m = scene.bodies.mass[model.node_body].sum()
    expected = 2 * 5000.0 + m * 9.81
    fz = model.contacts.cforce[:, 2].sum()
    assert fz == pytest.approx(expected, rel=5e-3)
    assert np.array_equal(scene.bodies.pos[model.node_body, 1], y0)
    assert model.contact_count > 20
    assert math.isfinite(scene.params[0]) and scene.params[0] > 1e-6


def test_sliding_under_constant_load():
    """A sphere pressed against the clamped sleeper's bottom face by F_v and pushed along it by
    F_h > mu F_v slides across stations: f_n = F_v within 0.5 %, |f_t| = mu f_n (the spring
    stays on the Coulomb cone; a lost history would drop it)."""
    F_v, F_h, mu = 1000.0, 470.0, 0.45
    z = -0.08 - 0.006 - R_S + 2.5e-6
    scene = _spheres_scene([[-0.05, 0.02, z]], gravity=(0, 0, 0))
    model = add_sleeper(scene, prism_mesh(), block_y=False)
    scene.bodies.blocked[model.node_body] = CLAMPED
    scene.bodies.blocked[0] = 2 | 8  # no y motion, no rolling
    scene.bodies.fext[0] = [F_h, 0.0, F_v]
    scene.params[1] = 0.0  # no local damping: the load is exactly F_v
    scene.params[2] = 0.3  # viscous normal damping settles the small start-up bounce
    fn, ft, x = [], [], []
    numba.set_num_threads(1)

    def record(sc, md):
        f = sc.spheres.force[0]
        fn.append(-f[2])
        ft.append(abs(f[0]))
        x.append(sc.bodies.pos[0, 0])

    run_coupled(scene, model, steps=12000, chunk=50, on_chunk=record)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    fn, ft, x = np.array(fn), np.array(ft), np.array(x)
    late = slice(len(fn) // 4, None)
    assert x[-1] - x[0] > 2 * 2.6 / 30  # crossed at least two stations
    np.testing.assert_allclose(fn[late], F_v, rtol=5e-3)
    np.testing.assert_allclose(ft[late], mu * fn[late], rtol=1e-6)


def test_checkpoint_round_trip_resumes_identically(tmp_path):
    """The production path (sleeper.persist through a checkpoint file's ``extra`` groups): a
    restored model continues bit-identically."""
    import copy

    from sleeperstudy.io.checkpoint import load_checkpoint, save_checkpoint
    from sleeperstudy.sleeper.persist import model_from_extra, model_to_extra

    numba.set_num_threads(1)
    scene, model = _bed_with_sleeper(load=5000.0, gap=0.0)
    run_coupled(scene, model, steps=200, chunk=100)
    saved_scene = copy.deepcopy(scene)
    save_checkpoint(tmp_path / "checkpoint.h5", scene, "{}", "placement", "test", extra=model_to_extra(model))
    restored = model_from_extra(load_checkpoint(tmp_path / "checkpoint.h5")[1]["extra"])
    for sc in (scene, saved_scene):  # as after load_checkpoint: lists and dt are rebuilt
        sc.rebuilds[0] = 0
    run_coupled(scene, model, steps=200, chunk=100)
    run_coupled(saved_scene, restored, steps=200, chunk=100)
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert restored.internal["E"] == 424e9 and restored.external["contact_radius"] == "virtual_sphere"
    assert np.array_equal(saved_scene.bodies.pos, scene.bodies.pos)
