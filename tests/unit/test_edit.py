"""Scene edits between chunks: spatial renumbering and removal keep the physics."""

import copy

import numpy as np

from sleeperstudy.scene import engine
from sleeperstudy.scene.edit import remove_bodies, spatial_sort
from sleeperstudy.tools.demo import drop_scene


def _settled():
    s = drop_scene(120, seed=4, box=(0.4, 0.3, 0.5), E=1e8, mu=0.4)
    engine.run(s, steps=6000)
    return s


def test_spatial_sort_is_a_renumbering_that_keeps_contacts_and_their_history():
    a = _settled()
    b = copy.deepcopy(a)
    spatial_sort(b)
    # the same bodies, in another order: match them by position
    order = np.lexsort(a.bodies.pos.T)
    order_b = np.lexsort(b.bodies.pos.T)
    np.testing.assert_array_equal(a.bodies.pos[order], b.bodies.pos[order_b])
    assert not np.array_equal(a.bodies.pos, b.bodies.pos)  # it did reorder
    # every contact and its shear spring survive (as a multiset of |fs|)
    na, nb = a.pairs.start[-1], b.pairs.start[-1]
    fa = np.sort(np.linalg.norm(a.pairs.fs[:na], axis=1))
    fb = np.sort(np.linalg.norm(b.pairs.fs[:nb], axis=1))
    np.testing.assert_allclose(fa[fa > 0], fb[fb > 0], rtol=0, atol=0)
    # and the next steps agree to round-off
    b_of_a = np.empty_like(order)
    b_of_a[order] = order_b
    engine.rebuild(a)  # the sort rebuilt b's list and refreshed its dt: do the same for a
    assert a.params[0] == np.float64(b.params[0]) or abs(a.params[0] / b.params[0] - 1) < 1e-12
    engine.run(a, steps=500)
    engine.run(b, steps=500)
    np.testing.assert_allclose(b.bodies.pos[b_of_a], a.bodies.pos, rtol=0, atol=1e-9)
    np.testing.assert_allclose(b.bodies.vel[b_of_a], a.bodies.vel, rtol=0, atol=1e-6)


def test_remove_bodies_drops_their_spheres_and_contacts_only():
    s = _settled()
    z = s.bodies.pos[:, 2]
    top = z > np.quantile(z, 0.8)
    n_before = s.bodies.mass.size
    removed = remove_bodies(s, top)
    assert removed == int(top.sum())
    assert s.bodies.mass.size == n_before - removed
    assert s.spheres.radius.size == 3 * s.bodies.mass.size
    assert s.spheres.body.max() == s.bodies.mass.size - 1
    assert np.all(s.bodies.pos[:, 2] <= np.quantile(z, 0.8))
    engine.run(s, steps=200)  # still a valid scene
