"""Solid volume of spheres inside an axis-aligned box (porosity measurements)."""

import math

import numpy as np

from ._jit import auto, prange


@auto
def sphere_volume_in_box(pos, radius, lo, hi, h):
    """Volume [m3] of the union of non-overlapping spheres clipped to the box [lo, hi].

    Midpoint quadrature on a grid of spacing h aligned with ``lo``: each sphere counts the
    grid cells whose centre lies inside it and inside the box (error ~ h / R relative on the
    clipped caps; exact volume for spheres wholly inside the box is used instead).
    """
    total = np.zeros(pos.shape[0])
    for s in prange(pos.shape[0]):
        r = radius[s]
        inside = True
        for k in range(3):
            if pos[s, k] - r < lo[k] or pos[s, k] + r > hi[k]:
                inside = False
        if inside:
            total[s] = 4.0 / 3.0 * math.pi * r * r * r
            continue
        outside = False
        for k in range(3):
            if pos[s, k] + r < lo[k] or pos[s, k] - r > hi[k]:
                outside = True
        if outside:
            continue
        i0 = max(0, int(math.floor((pos[s, 0] - r - lo[0]) / h)))
        i1 = int(math.floor((min(pos[s, 0] + r, hi[0]) - lo[0]) / h))
        j0 = max(0, int(math.floor((pos[s, 1] - r - lo[1]) / h)))
        j1 = int(math.floor((min(pos[s, 1] + r, hi[1]) - lo[1]) / h))
        k0 = max(0, int(math.floor((pos[s, 2] - r - lo[2]) / h)))
        k1 = int(math.floor((min(pos[s, 2] + r, hi[2]) - lo[2]) / h))
        n = 0
        r2 = r * r
        for i in range(i0, i1 + 1):
            x = lo[0] + (i + 0.5) * h
            if x > hi[0]:
                continue
            dx = x - pos[s, 0]
            for j in range(j0, j1 + 1):
                y = lo[1] + (j + 0.5) * h
                if y > hi[1]:
                    continue
                dy = y - pos[s, 1]
                for k in range(k0, k1 + 1):
                    z = lo[2] + (k + 0.5) * h
                    if z > hi[2]:
                        continue
                    dz = z - pos[s, 2]
                    if dx * dx + dy * dy + dz * dz <= r2:
                        n += 1
        total[s] = n * h * h * h
    return total.sum()
