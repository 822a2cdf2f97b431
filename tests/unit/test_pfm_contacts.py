"""dem.triangle.closest_on_triangle against a NumPy twin; node integrator vs dem.integrate."""

import numpy as np

from sleeperstudy.dem.advance_sleeper import integrate_nodes
from sleeperstudy.dem.integrate import integrate_bodies
from sleeperstudy.dem.triangle import closest_on_triangle
from sleeperstudy.scene.assemble import make_bodies, make_spheres
from sleeperstudy.scene.engine import make_params


def _twin(p, a, b, c):
    """Closest point: plane projection if inside, else the best of the three segments."""
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n)
    q = p - (p - a) @ n * n
    T = np.column_stack([b - a, c - a])
    uv = np.linalg.lstsq(T, q - a, rcond=None)[0]
    if uv.min() >= 0 and uv.sum() <= 1:
        return q
    best = None
    for s, e in ((a, b), (b, c), (c, a)):
        t = np.clip((p - s) @ (e - s) / ((e - s) @ (e - s)), 0, 1)
        x = s + t * (e - s)
        if best is None or np.linalg.norm(p - x) < np.linalg.norm(p - best):
            best = x
    return best


def test_closest_point_matches_twin():
    rng = np.random.default_rng(0)
    for _ in range(400):
        a, b, c = rng.normal(size=(3, 3))
        p = rng.normal(size=3) * 2
        region, wa, wb, wc = closest_on_triangle(*p, *a, *b, *c)
        got = wa * a + wb * b + wc * c
        np.testing.assert_allclose(got, _twin(p, a, b, c), atol=1e-9)
        assert abs(wa + wb + wc - 1) < 1e-12 and min(wa, wb, wc) >= -1e-12
        assert (region == 0) == (min(wa, wb, wc) > 0)


def test_node_integrator_matches_dem_integrate():
    """integrate_nodes (isotropic exact rotor) == integrate_bodies (free-rotor splitting) for
    translation exactly and for rotation to O(dt^3) per step, damping included."""
    rng = np.random.default_rng(2)
    n = 20
    states = []
    for which in range(2):
        b = make_bodies(rng.normal(size=(n, 3)) * 0 + np.arange(n)[:, None], np.full(n, 0.6), np.full((n, 3), 8.6e-6))
        sp = make_spheres(np.zeros(0, np.int64), np.zeros((0, 3)), np.zeros(0), np.zeros(0, np.int64))
        b.blocked[::5] = 2
        p = make_params(damping=0.2)
        p[0] = 1e-5
        r = np.random.default_rng(3)
        for _ in range(300):
            b.fext[:] = r.normal(size=(n, 3)) * 10
            b.text[:] = r.normal(size=(n, 3)) * 1e-3
            if which == 0:
                integrate_nodes(b, p)
            else:
                integrate_bodies(b, sp, p)
        states.append(b)
    a, c = states
    np.testing.assert_array_equal(a.pos, c.pos)
    np.testing.assert_allclose(a.omega, c.omega, rtol=1e-6, atol=1e-9 * np.abs(c.omega).max())
    np.testing.assert_allclose(np.abs(a.quat), np.abs(c.quat), atol=1e-9)
