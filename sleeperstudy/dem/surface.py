"""Height map of a bed's top surface: the highest sphere point above each point of a grid."""

import math

from ._jit import jit


@jit
def height_map(pos, radius, x0, y0, spacing, out):
    """``out[i, j]`` = the highest point of any sphere above (x0 + (i + 1/2) spacing,
    y0 + (j + 1/2) spacing): max over the spheres covering it of z + sqrt(r^2 - d^2), d the
    horizontal distance to the centre; left as it was (e.g. -inf) where no sphere covers it."""
    nx, ny = out.shape
    for s in range(pos.shape[0]):
        r = radius[s]
        px, py, pz = pos[s, 0], pos[s, 1], pos[s, 2]
        i0 = max(0, int(math.ceil((px - r - x0) / spacing - 0.5)))
        i1 = min(nx - 1, int(math.floor((px + r - x0) / spacing - 0.5)))
        j0 = max(0, int(math.ceil((py - r - y0) / spacing - 0.5)))
        j1 = min(ny - 1, int(math.floor((py + r - y0) / spacing - 0.5)))
        r2 = r * r
        for i in range(i0, i1 + 1):
            dx = x0 + (i + 0.5) * spacing - px
            for j in range(j0, j1 + 1):
                dy = y0 + (j + 0.5) * spacing - py
                d2 = dx * dx + dy * dy
                if d2 < r2:
                    z = pz + math.sqrt(r2 - d2)
                    if z > out[i, j]:
                        out[i, j] = z
