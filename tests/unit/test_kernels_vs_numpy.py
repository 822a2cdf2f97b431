"""Each DEM kernel against a naive NumPy twin on small random systems (docs/architecture.md, "Tests")."""

import numpy as np
import pytest
from scenes import spheres_scene

from sleeperstudy.dem import neighbours
from sleeperstudy.dem.contact.linear import linear_stiffness
from sleeperstudy.dem.contact.pairs import pair_forces, pair_forces_serial
from sleeperstudy.dem.contact.sphere_totals import sphere_forces, sphere_forces_serial
from sleeperstudy.dem.integrate import integrate_bodies, integrate_bodies_serial
from sleeperstudy.dem.state import P_DT
from sleeperstudy.scene import engine

MATS = [(1e8, 0.3, 0.4, 2500.0), (5e8, 0.2, 0.6, 3000.0), (2e11, 0.28, 0.2, 7834.0)]


def random_cloud(n=60, seed=0, walls=()):
    rng = np.random.default_rng(seed)
    pos = rng.uniform(0, 0.12, (n, 3))
    radius = rng.uniform(0.008, 0.014, n)
    mat = rng.integers(0, 2, n)
    scene = spheres_scene(pos, radius, MATS, mat=mat, walls=walls, skin=0.004)
    scene.bodies.vel[:] = rng.normal(0, 0.3, (n, 3))
    scene.bodies.omega[:] = rng.normal(0, 5, (n, 3))
    engine.rebuild(scene)
    return scene, rng


def brute_pairs(pos, radius, body, skin):
    d = np.linalg.norm(pos[:, None] - pos[None], axis=2)
    reach = radius[:, None] + radius[None] + skin
    i, j = np.nonzero((d < reach) & (body[:, None] != body[None]))
    keep = i < j
    return set(zip(i[keep].tolist(), j[keep].tolist()))


def listed_pairs(pairs):
    rows = np.repeat(np.arange(pairs.start.size - 1), np.diff(pairs.start))
    return set(zip(rows.tolist(), pairs.j[: pairs.start[-1]].tolist()))


def test_verlet_list_equals_brute_force_pairs_within_reach_plus_skin():
    scene, _ = random_cloud(80, seed=1)
    sp = scene.spheres
    assert listed_pairs(scene.pairs) == brute_pairs(sp.pos, sp.radius, sp.body, scene.params[6])
    # rows sorted by j, transpose lists every pair once under its j
    for i in range(sp.radius.size):
        row = scene.pairs.j[scene.pairs.start[i] : scene.pairs.start[i + 1]]
        assert np.all(np.diff(row) > 0)
    t = scene.pairs.tpair[: scene.pairs.start[-1]]
    assert sorted(t.tolist()) == list(range(scene.pairs.start[-1]))


def test_history_survives_a_rebuild_for_pairs_still_listed():
    scene, rng = random_cloud(50, seed=2)
    n = scene.pairs.start[-1]
    scene.pairs.fs[:n] = rng.normal(size=(n, 3))
    before = {p: scene.pairs.fs[k].copy() for k, p in enumerate(sorted(listed_pairs(scene.pairs)))}
    # reorder nothing, just rebuild: every pair keeps its spring
    engine.rebuild(scene)
    after = sorted(listed_pairs(scene.pairs))
    for k, p in enumerate(after):
        np.testing.assert_array_equal(scene.pairs.fs[k], before[p])


def test_a_sphere_with_more_partners_than_a_scan_row_holds_is_listed_in_full():
    """One large sphere among small ones has more partners j > i than the one-scan build's row
    (dem.neighbours.ROW_WIDTH): the rebuild scans again into the list, and the list is still
    every pair within reach plus skin."""
    rng = np.random.default_rng(3)
    n_small = 3 * neighbours.ROW_WIDTH
    direction = rng.normal(size=(n_small, 3))
    direction /= np.linalg.norm(direction, axis=1)[:, None]
    pos = np.vstack([[0.2, 0.2, 0.2], 0.2 + direction * rng.uniform(0.056, 0.062, n_small)[:, None]])
    radius = np.concatenate([[0.05], np.full(n_small, 0.008)])
    scene = spheres_scene(pos, radius, MATS, mat=np.zeros(n_small + 1, int), skin=0.004)
    engine.rebuild(scene)
    sp = scene.spheres
    assert scene.pairs.start[1] > neighbours.ROW_WIDTH  # the large sphere's row overflows
    assert listed_pairs(scene.pairs) == brute_pairs(sp.pos, sp.radius, sp.body, scene.params[6])
    for i in range(sp.radius.size):
        assert np.all(np.diff(scene.pairs.j[scene.pairs.start[i] : scene.pairs.start[i + 1]]) > 0)


def test_every_history_field_is_carried_for_surviving_pairs_and_zero_for_new_ones():
    scene, rng = random_cloud(80, seed=4)
    fields = ("fs", "force", "point", "overlap", "damage")
    n = scene.pairs.start[-1]
    for name in fields:
        arr = getattr(scene.pairs, name)
        arr[:n] = rng.normal(size=arr[:n].shape)
    before = {p: {f: getattr(scene.pairs, f)[k].copy() for f in fields}
              for k, p in enumerate(sorted(listed_pairs(scene.pairs)))}  # fmt: skip
    scene.spheres.pos[::2] += rng.normal(0, 0.006, scene.spheres.pos[::2].shape)  # some pairs go, others come
    engine.rebuild(scene)
    after = sorted(listed_pairs(scene.pairs))
    kept = [p for p in after if p in before]
    assert 0 < len(kept) < len(after) and len(kept) < len(before)
    for k, p in enumerate(after):
        for f in fields:
            expected = before[p][f] if p in before else np.zeros_like(before[kept[0]][f])
            np.testing.assert_array_equal(getattr(scene.pairs, f)[k], expected)


def numpy_pair_forces(scene):
    """Twin of pair_forces for zero initial history (so no frame rotation)."""
    sp, b, mats, dt = scene.spheres, scene.bodies, np.asarray(MATS), scene.params[P_DT]
    out = {}
    for i, j in sorted(listed_pairs(scene.pairs)):
        d = sp.pos[j] - sp.pos[i]
        dist = np.linalg.norm(d)
        ov = sp.radius[i] + sp.radius[j] - dist
        if ov <= 0:
            out[(i, j)] = np.zeros(3)
            continue
        n = d / dist
        c = sp.pos[i] + (sp.radius[i] - ov / 2) * n
        mi, mj = sp.mat[i], sp.mat[j]
        a, bb = mats[mi, 0] * sp.radius[i], mats[mj, 0] * sp.radius[j]
        kn = 2 * a * bb / (a + bb)
        cc, dd = a * mats[mi, 1], bb * mats[mj, 1]
        ks = 2 * cc * dd / (cc + dd)
        mu = min(mats[mi, 2], mats[mj, 2])
        vi = b.vel[i] + np.cross(b.omega[i], c - b.pos[i])
        vj = b.vel[j] + np.cross(b.omega[j], c - b.pos[j])
        dv = vi - vj
        fs = -ks * (dv - (dv @ n) * n) * dt
        fn = kn * ov
        if np.linalg.norm(fs) > mu * fn:
            fs *= mu * fn / np.linalg.norm(fs)
        out[(i, j)] = fs - fn * n
    return out


@pytest.mark.parametrize("kernel", [pair_forces, pair_forces_serial])
def test_pair_forces_match_numpy_twin(kernel):
    scene, _ = random_cloud(70, seed=3)
    kernel(scene.bodies, scene.spheres, scene.pairs, scene.mats, scene.params, scene.laws)
    twin = numpy_pair_forces(scene)
    assert sum(np.any(v != 0) for v in twin.values()) > 10  # many real contacts
    for k, p in enumerate(sorted(listed_pairs(scene.pairs))):
        np.testing.assert_allclose(scene.pairs.force[k], twin[p], rtol=1e-10, atol=1e-12)


@pytest.mark.parametrize("kernel", [sphere_forces, sphere_forces_serial])
def test_sphere_totals_and_wall_forces_match_numpy_twin(kernel):
    wall = dict(point=(0, 0, 0.02), normal=(0, 0, 1), u=(1, 0, 0), half=(1, 1), mat=2)
    scene, _ = random_cloud(70, seed=4, walls=[wall])
    pair_forces(scene.bodies, scene.spheres, scene.pairs, scene.mats, scene.params, scene.laws)
    kernel(scene.bodies, scene.spheres, scene.pairs, scene.walls, scene.mats, scene.params, scene.laws)
    sp, b = scene.spheres, scene.bodies
    F = np.zeros_like(sp.force)
    T = np.zeros_like(sp.torque)
    for k, (i, j) in enumerate(sorted(listed_pairs(scene.pairs))):
        f, c = scene.pairs.force[k], scene.pairs.point[k]
        if scene.pairs.overlap[k] > 0:
            F[i] += f
            F[j] -= f
            T[i] += np.cross(c - b.pos[sp.body[i]], f)
            T[j] -= np.cross(c - b.pos[sp.body[j]], f)
    mats = np.asarray(MATS)
    n_wall = 0
    for s in range(sp.radius.size):
        d = sp.pos[s, 2] - 0.02
        r = sp.radius[s]
        if abs(d) < r:
            n_wall += 1
            # the wall is solid on both sides: a sphere behind it (d < 0) is pushed back
            side = 1.0 if d >= 0 else -1.0
            ov = r - abs(d)
            kn, ks = linear_stiffness(mats[sp.mat[s], 0], r, mats[sp.mat[s], 1], mats[2, 0], r, mats[2, 1])
            c = sp.pos[s] - side * np.array([0, 0, 1.0]) * (r - ov / 2)
            v = b.vel[s] + np.cross(b.omega[s], c - b.pos[s])
            fs = -ks * np.array([v[0], v[1], 0.0]) * scene.params[P_DT]
            mu = min(mats[sp.mat[s], 2], mats[2, 2])
            if np.linalg.norm(fs) > mu * kn * ov:
                fs *= mu * kn * ov / np.linalg.norm(fs)
            f = fs + side * np.array([0, 0, kn * ov])
            F[s] += f
            T[s] += np.cross(c - b.pos[s], f)
    assert n_wall > 3
    np.testing.assert_allclose(sp.force, F, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(sp.torque, T, rtol=1e-10, atol=1e-14)


@pytest.mark.parametrize("kernel", [integrate_bodies, integrate_bodies_serial])
def test_translation_step_matches_numpy_twin_with_local_damping(kernel):
    scene, rng = random_cloud(40, seed=5)
    scene.params[1] = 0.2  # damping
    sp, b = scene.spheres, scene.bodies
    sp.force[:] = rng.normal(0, 1e-3, sp.force.shape)
    v0, x0 = b.vel.copy(), b.pos.copy()
    dt = scene.params[P_DT]
    g = np.array([0, 0, -9.81])
    a = sp.force / b.mass[:, None] + g
    a *= 1 - 0.2 * np.sign(a * (v0 + 0.5 * dt * a))
    kernel(b, sp, scene.params)
    np.testing.assert_allclose(b.vel, v0 + a * dt, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(b.pos, x0 + (v0 + a * dt) * dt, rtol=1e-12, atol=1e-15)


def test_free_asymmetric_top_follows_euler_equations():
    """Torque-free rigid body: the splitting integrator against RK4 of Euler's equations
    I w' = (I w) x w with quaternion kinematics q' = q (0, w)/2 (body-frame w), dt/50."""
    from sleeperstudy.scene.assemble import make_bodies, make_spheres, make_walls

    I = np.array([1.0, 2.0, 3.0]) * 1e-4
    w0 = np.array([3.0, 0.1, 2.0])  # near the unstable middle axis: a demanding case
    q0 = np.array([1.0, 0, 0, 0])
    bodies = make_bodies([[0, 0, 0]], [1.0], [I], quat=[q0], first_sphere=[0, 0])
    bodies.angmom[0] = I * w0
    spheres = make_spheres(np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64))
    scene = engine.new_scene(bodies, spheres, make_walls([], 0), np.array([MATS[0]]),
                             engine.make_params(damping=0.0, gravity=(0, 0, 0)), dt_fixed=1e-3)  # fmt: skip
    engine.refresh_dt(scene)
    assert scene.params[P_DT] == 1e-3
    T = 1.0
    for _ in range(int(T / 1e-3)):
        integrate_bodies_serial(scene.bodies, scene.spheres, scene.params)

    def qmul(a, b):
        return np.array([a[0] * b[0] - a[1:] @ b[1:], *(a[0] * b[1:] + b[0] * a[1:] + np.cross(a[1:], b[1:]))])

    def rhs(y):
        w, q = y[:3], y[3:]
        dw = np.cross(I * w, w) / I
        dq = 0.5 * qmul(q, np.array([0.0, *w]))
        return np.concatenate([dw, dq])

    y = np.concatenate([w0, q0])
    h = 1e-3 / 50
    for _ in range(int(T / h)):
        k1 = rhs(y)
        k2 = rhs(y + h / 2 * k1)
        k3 = rhs(y + h / 2 * k2)
        k4 = rhs(y + h * k3)
        y = y + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    w_ref, q_ref = y[:3], y[3:] / np.linalg.norm(y[3:])
    w_got = scene.bodies.angmom[0] / I
    q_got = scene.bodies.quat[0] * np.sign(scene.bodies.quat[0] @ q_ref)
    np.testing.assert_allclose(w_got, w_ref, atol=2e-3 * np.linalg.norm(w0))
    np.testing.assert_allclose(q_got, q_ref, atol=2e-3)
    # |L| is exact for the splitting; the energy is symplectic: O(dt^2), no drift
    L = scene.bodies.angmom[0]
    assert np.linalg.norm(L) == pytest.approx(np.linalg.norm(I * w0), rel=1e-12)
    assert (L**2 / I).sum() == pytest.approx((I * w0**2).sum(), rel=1e-6)


def test_grid_puts_every_sphere_in_its_cell():
    rng = np.random.default_rng(7)
    pos = rng.uniform(-1, 1, (500, 3))
    lo, dims, start, items, cell = neighbours.build_grid(pos, 0.1, 100000)
    assert sorted(items.tolist()) == list(range(500))
    for c in range(start.size - 1):
        for s in items[start[c] : start[c + 1]]:
            ijk = np.minimum(((pos[s] - lo) / cell).astype(int), dims - 1)
            assert (ijk[2] * dims[1] + ijk[1]) * dims[0] + ijk[0] == c
