"""The per-sphere lists of near walls (dem.walls.refresh_near_walls) never skip a wall contact.

The step tests only the walls listed for each sphere; the list is refreshed at each neighbour
rebuild and whenever a wall has travelled skin/2. These tests check the invariant behind it
and that a wall travelling much farther than the skin between rebuilds still makes contact.
"""

import numpy as np
from scenes import GLASS, floor, spheres_scene

from sleeperstudy.dem.state import ALL_WALLS, WALL_VELOCITY
from sleeperstudy.dem.walls import refresh_near_walls, walls_travelled
from sleeperstudy.scene import engine


def _plate(z, speed=0.0):
    """A downward-facing plate at height z, moving along z at ``speed`` [m/s]."""
    spec = dict(point=(0, 0, z), normal=(0, 0, -1), u=(1, 0, 0), half=(1.0, 1.0), mat=1)
    if speed:
        spec.update(mode=WALL_VELOCITY, par=[0.0, 0.0, speed, 0.0, 0.0, 0.0, 0.0, 0.0])
    return spec


def test_every_sphere_touching_a_wall_has_its_bit_after_moves_within_half_a_skin():
    rng = np.random.default_rng(4)
    n, r, skin = 400, 0.01, 0.002
    pos = rng.uniform([-0.2, -0.2, 0.0], [0.2, 0.2, 0.1], (n, 3))
    scene = spheres_scene(pos, r, [GLASS, GLASS], walls=[floor(), _plate(0.1)], gravity=(0, 0, 0), skin=skin)
    sp, walls = scene.spheres, scene.walls
    sp.ref_pos[:] = sp.pos
    refresh_near_walls(sp, walls, skin)
    assert np.all(walls.near != ALL_WALLS) and 0 < np.count_nonzero(walls.near) < n
    for trial in range(20):
        step = rng.normal(size=(n, 3))
        step *= (0.5 * skin * rng.uniform(0, 1, n) / np.linalg.norm(step, axis=1))[:, None]
        sp.pos[:] = sp.ref_pos + step
        walls.pos[1, 2] = walls.ref[1, 2] + rng.uniform(-0.5, 0.5) * skin
        assert not walls_travelled(walls, skin)
        for w in range(2):
            d = (sp.pos - walls.pos[w]) @ walls.normal[w]
            touching = np.abs(d) < sp.radius
            assert np.all((walls.near[touching] >> w) & 1 == 1), (trial, w)
    walls.pos[1, 2] = walls.ref[1, 2] + 0.51 * skin
    assert walls_travelled(walls, skin)


def test_a_plate_travelling_many_skins_between_rebuilds_still_presses_a_resting_sphere():
    """One sphere on the floor never moves far enough to rebuild its lists; the plate comes down
    from 20 skins above and must find it: the list is refreshed on the plate's travel."""
    r, skin = 0.01, 0.001
    speed = -0.05
    scene = spheres_scene([[0.0, 0.0, r]], r, [GLASS, GLASS], walls=[floor(), _plate(2 * r + 20 * skin, speed)],
                          gravity=(0, 0, 0), skin=skin, dt_fixed=1e-6)  # fmt: skip
    engine.run(scene, steps=10)
    assert (scene.walls.near[0] >> 1) & 1 == 0  # the plate is out of reach at the start
    rebuilds = int(scene.rebuilds[0])
    touch_time = 20 * skin / -speed
    engine.run(scene, duration=touch_time * 1.02)
    assert int(scene.rebuilds[0]) == rebuilds  # the sphere did not move: no neighbour rebuild
    plate_gap = scene.walls.pos[1, 2] - scene.spheres.pos[0, 2]
    assert plate_gap < r  # the plate is pressing into the sphere now
    assert scene.walls.force[1, 2] > 0.0  # and feels it


def test_a_checkpoint_without_near_wall_lists_resumes_to_the_same_state(tmp_path):
    """Files written before the lists existed load with every wall listed (ALL_WALLS) and
    continue bit for bit like the file that has them."""
    import h5py

    from sleeperstudy.io.checkpoint import load_checkpoint, save_checkpoint

    g = np.arange(4) * 0.02
    pos = np.array(np.meshgrid(g, g, g + 0.01, indexing="ij")).reshape(3, -1).T
    scene = spheres_scene(pos, 0.008, [GLASS, GLASS], walls=[floor()], skin=0.001)
    engine.run(scene, steps=300)
    path = tmp_path / "c.h5"
    save_checkpoint(path, scene, "{}", "test", "mid")
    new, _ = load_checkpoint(path)
    with h5py.File(path, "a") as f:
        del f["state/walls/near"], f["state/walls/ref"]
    old, _ = load_checkpoint(path)
    assert np.all(old.walls.near == ALL_WALLS)
    for s in (new, old):
        engine.run(s, steps=500)
    assert np.array_equal(new.bodies.pos, old.bodies.pos) and np.array_equal(new.walls.hist, old.walls.hist)
