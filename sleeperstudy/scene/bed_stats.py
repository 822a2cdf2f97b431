"""Bed statistics after preparation: mass, clump count, height, porosity, coordination.

Definitions (docs/bed.md):
- height: mean over a grid of columns (cells of one stone major axis, the outer column
  row next to each wall excluded) of the highest sphere top in each column;
- porosity (whole bed): 1 - V_solid / (L W height), V_solid the sphere volume below
  ``height`` inside the box;
- porosity (interior): the same in a sampling box inset from the side walls by
  max(0.1 m, 1.5 major axes), from z = 1 major axis up to height - 1 major axis (away
  from the wall and surface layers, where the packing is looser within about one stone);
- coordination: 2 x (sphere-sphere contacts between different clumps) / clumps;
- the surface under the sleeper (``footprint_surface``): the height map of the stone tops
  over the sleeper's footprint, its 90th percentile per zone (the high points a sleeper
  lowered onto the bed bears on first): the middle (|x| < the railheads' distance / 3), the
  rail seats (within 0.13 m of each railhead) and the ends (the outer 0.26 m).
"""

from __future__ import annotations

import numpy as np

from ..dem.surface import height_map
from ..dem.volume import sphere_volume_in_box


def surface_height(pos, radius, length, width, cell):
    top = pos[:, 2] + radius
    nx = max(1, int(length // cell))
    ny = max(1, int(width // cell))
    ix = np.clip(((pos[:, 0] + length / 2) / length * nx).astype(int), 0, nx - 1)
    iy = np.clip(((pos[:, 1] + width / 2) / width * ny).astype(int), 0, ny - 1)
    grid = np.full((nx, ny), np.nan)
    np.fmax.at(grid, (ix, iy), top)
    inner = grid[1:-1, 1:-1] if nx > 2 and ny > 2 else grid
    return float(np.nanmean(inner)), float(np.nanmax(grid))


def porosity(pos, radius, lo, hi, h):
    vol = float(np.prod(np.asarray(hi) - np.asarray(lo)))
    solid = float(sphere_volume_in_box(pos, radius, np.asarray(lo, float), np.asarray(hi, float), h))
    return 1.0 - solid / vol


def bed_statistics(scene, length: float, width: float, major_axis: float) -> dict:
    sp = scene.spheres
    b = scene.bodies
    height, height_max = surface_height(sp.pos, sp.radius, length, width, major_axis)
    h = float(sp.radius.min()) / 12.0
    phi = porosity(sp.pos, sp.radius, (-length / 2, -width / 2, 0.0), (length / 2, width / 2, height), h)
    inset = max(0.1, 1.5 * major_axis)
    lo = (-length / 2 + inset, -width / 2 + inset, major_axis)
    hi = (length / 2 - inset, width / 2 - inset, height - major_axis)
    phi_in = porosity(sp.pos, sp.radius, lo, hi, h) if min(np.subtract(hi, lo)) > 0 else float("nan")
    n = int(scene.pairs.start[-1])
    contacts = int(np.count_nonzero(scene.pairs.overlap[:n] > 0))
    nb = int(b.mass.size)
    return dict(
        mass=float(b.mass.sum()),
        clumps=nb,
        spheres=int(sp.radius.size),
        height=height,
        height_max=height_max,
        porosity=phi,
        porosity_interior=phi_in,
        interior_box=[list(lo), list(hi)],
        coordination=2.0 * contacts / nb if nb else 0.0,
    )


# the share of a zone's surface that lies above its level: the top tenth, where a flat sleeper
# bottom lowered onto the stones bears first
SURFACE_QUANTILE = 90.0


def footprint_surface(pos, radius, length: float, width: float, railhead_x: float, spacing: float = 0.005) -> dict:
    """The bed's surface under a sleeper of ``length`` x ``width`` centred on the origin: the
    90th percentile of the height map [m] in the middle, at the rail seats and at the ends,
    and the middle's and the ends' rise over the seats. A middle above the seats is a sleeper
    landing on its centre (its loads then bend it into an arch, not a W)."""
    nx, ny = max(1, int(round(length / spacing))), max(1, int(round(width / spacing)))
    grid = np.full((nx, ny), -np.inf)
    x0, y0 = -0.5 * length, -0.5 * width
    height_map(np.ascontiguousarray(pos, float), np.ascontiguousarray(radius, float), x0, y0, length / nx,
               grid)  # fmt: skip
    x = x0 + (np.arange(nx) + 0.5) * (length / nx)
    zones = {"middle": np.abs(x) < railhead_x / 3.0, "seats": np.abs(np.abs(x) - railhead_x) < 0.13,
             "ends": np.abs(x) > 0.5 * length - 0.26}  # fmt: skip
    out = {}
    for name, cols in zones.items():
        z = grid[cols].ravel()
        z = z[np.isfinite(z)]
        out[f"surface_{name}"] = float(np.percentile(z, SURFACE_QUANTILE)) if z.size else float("nan")
    out["surface_middle_over_seats"] = out["surface_middle"] - out["surface_seats"]
    out["surface_ends_over_seats"] = out["surface_ends"] - out["surface_seats"]
    return out
