"""The small drop-into-a-box scene: clumps on a jittered lattice fall into an open box."""

import numpy as np

from .assemble import box_walls, clumps_from_template, make_walls
from .clump import thesis_template
from .engine import make_params, new_scene


def random_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniformly distributed unit quaternions (Shoemake 1992)."""
    u1, u2, u3 = rng.random((3, n))
    a = np.sqrt(1.0 - u1)
    b = np.sqrt(u1)
    return np.column_stack(
        [a * np.sin(2 * np.pi * u2), a * np.cos(2 * np.pi * u2), b * np.sin(2 * np.pi * u3), b * np.cos(2 * np.pi * u3)]
    )


def drop_scene(n_clumps: int = 200, seed: int = 0, box=(0.6, 0.4, 0.6), E=30e9, mu=0.45, scale=1.0, safety=0.7):
    """Clumps of the thesis template (times ``scale``) in a lattice above the floor of a box."""
    rng = np.random.default_rng(seed)
    tpl = thesis_template(scale=scale)
    pitch = 2.0 * tpl.extent * 1.02
    nx = max(1, int((box[0] - pitch) // pitch))
    ny = max(1, int((box[1] - pitch) // pitch))
    nz = -(-n_clumps // (nx * ny))
    g = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), -1).reshape(-1, 3)
    g = g[np.lexsort((g[:, 0], g[:, 1], g[:, 2]))][:n_clumps]
    centres = np.column_stack(
        [(g[:, 0] - (nx - 1) / 2) * pitch, (g[:, 1] - (ny - 1) / 2) * pitch, (g[:, 2] + 0.5) * pitch + 0.01]
    )
    centres += rng.uniform(-0.005, 0.005, centres.shape) * pitch
    bodies, spheres = clumps_from_template(tpl, centres, random_quaternions(rng, len(centres)), mat=0)
    mats = np.array([[E, 0.2, mu, 2660.0], [200e9, 0.28, 0.2, 7834.0]])
    walls = make_walls(box_walls(box[0], box[1], max(box[2], centres[:, 2].max() + pitch), mat=1), spheres.radius.size)
    return new_scene(bodies, spheres, walls, mats, make_params(), safety=safety)
