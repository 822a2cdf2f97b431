"""Rainfall: clumps at random, non-overlapping positions and orientations in a cuboid."""

from __future__ import annotations

import numpy as np

from ..dem.packing import grid_for, place_candidates
from ..errors import SleeperstudyError
from . import portable
from .clump import ClumpTemplate


class PackingError(SleeperstudyError, RuntimeError):
    pass


def random_quaternions(rng: np.random.Generator, n: int) -> np.ndarray:
    """Uniformly distributed unit quaternions (Shoemake 1992, 'Uniform random rotations')."""
    u1, u2, u3 = rng.random((3, n))
    a = np.sqrt(1.0 - u1)
    b = np.sqrt(u1)
    t2, t3 = 2 * np.pi * u2, 2 * np.pi * u3  # the C library's sin and cos: the same bits on every CPU
    return np.column_stack([a * portable.sin(t2), a * portable.cos(t2), b * portable.sin(t3), b * portable.cos(t3)])


def rain_clumps(
    template: ClumpTemplate, n: int, lo, hi, rng: np.random.Generator, batch: int = 20000, max_batches: int = 400
):
    """Centres (n, 3) and quaternions (n, 4) of ``n`` non-overlapping clumps inside [lo, hi].

    Random sequential addition: uniform candidates are accepted when none of their spheres
    overlaps a placed sphere or leaves the cuboid. Raises PackingError if the cuboid is too
    full to take ``n`` clumps (random sequential addition jams near 30 % solid fraction).
    """
    lo = np.asarray(lo, float)
    hi = np.asarray(hi, float)
    vol = float(np.prod(hi - lo))
    solid = n * float((4.0 / 3.0 * np.pi * (template.radii * template.radii * template.radii)).sum())
    if solid > 0.3 * vol:
        raise PackingError(
            f"rainfall: {n} clumps fill {solid / vol:.0%} of the {vol:.3g} m3 cuboid; "
            "random placement needs at most 30 %: raise rainfall.height or lower the clump count"
        )
    k = template.radii.size
    cell, dims, ncell = grid_for(lo, hi, float(template.radii.max()))
    per_cell = 16
    placed_pos = np.zeros((n * k, 3))
    placed_rad = np.zeros(n * k)
    fill = np.zeros(ncell, np.int64)
    items = np.zeros((ncell, per_cell), np.int64)
    centres = np.empty((0, 3))
    quats = np.empty((0, 4))
    n_placed = 0
    inset = template.radii.min()
    for _ in range(max_batches):
        need = n - centres.shape[0]
        if need <= 0:
            break
        cand = rng.uniform(lo + inset, hi - inset, size=(batch, 3))
        cq = random_quaternions(rng, batch)
        acc, n_placed, overflow = place_candidates(
            cand, cq, template.offsets, template.radii, lo, hi, need, placed_pos, placed_rad, n_placed,
            cell, dims, fill, items,
        )  # fmt: skip
        if overflow:
            raise PackingError("rainfall: packing hash overflow (too many spheres per cell)")
        centres = np.vstack([centres, cand[acc]])
        quats = np.vstack([quats, cq[acc]])
    if centres.shape[0] < n:
        raise PackingError(f"rainfall: placed only {centres.shape[0]} of {n} clumps; raise rainfall.height")
    return centres, quats
