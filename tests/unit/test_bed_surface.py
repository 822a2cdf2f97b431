"""The bed's surface under the sleeper (dem.surface, scene.bed_stats.footprint_surface) against
surfaces whose heights are known exactly: one sphere's cap, and a lattice raised by zone."""

import numpy as np
import pytest

from sleeperstudy.dem.surface import height_map
from sleeperstudy.scene.bed_stats import footprint_surface


def test_the_height_map_of_one_sphere_is_its_cap_and_nothing_beside_it():
    r, c = 0.01, np.array([0.0012, -0.0007, 0.1])
    spacing, n = 0.002, 16
    grid = np.full((n, n), -np.inf)
    x0 = y0 = -0.016
    height_map(c[None, :], np.array([r]), x0, y0, spacing, grid)
    x = x0 + (np.arange(n) + 0.5) * spacing
    d2 = (x[:, None] - c[0]) ** 2 + (x[None, :] - c[1]) ** 2
    covered = d2 < r * r
    assert covered.sum() > 50 and (~covered).sum() > 50
    np.testing.assert_allclose(grid[covered], c[2] + np.sqrt(r * r - d2[covered]), rtol=0, atol=1e-15)
    assert np.all(np.isneginf(grid[~covered]))


def test_the_higher_of_two_overlapping_spheres_is_the_surface():
    grid = np.full((1, 1), -np.inf)
    pos = np.array([[0.0, 0.0, 0.10], [0.0, 0.0, 0.105]])
    height_map(pos, np.array([0.01, 0.002]), -0.0005, -0.0005, 0.001, grid)  # one point above both centres
    assert grid[0, 0] == pytest.approx(0.11, abs=1e-15)  # 0.10 + 0.01 beats 0.105 + 0.002


def _lattice(length, width, z_of_x, pitch=0.01):
    """One sphere per square cell of side ``pitch`` (radius pitch / 2): every point of the
    footprint is under at most one sphere, so each zone's heights are its own spheres' caps."""
    x = -0.5 * length + (np.arange(round(length / pitch)) + 0.5) * pitch
    y = -0.5 * width + (np.arange(round(width / pitch)) + 0.5) * pitch
    xx, yy = np.meshgrid(x, y, indexing="ij")
    pos = np.stack([xx.ravel(), yy.ravel(), z_of_x(xx.ravel())], axis=1)
    return pos, np.full(len(pos), 0.5 * pitch)


def test_a_bed_raised_in_its_middle_and_lowered_at_its_ends_gives_those_rises_over_the_seats():
    """Zones of a 2.4 m sleeper with railheads at +-0.72 m fall on cell edges of a 10 mm
    lattice: middle |x| < 0.24 m raised 1.5 mm, ends |x| > 0.94 m lowered 1.0 mm."""
    length, width, rx = 2.4, 0.26, 0.72
    z = lambda x: 0.28 + np.where(np.abs(x) < 0.24, 1.5e-3, 0.0) + np.where(np.abs(x) > 0.94, -1.0e-3, 0.0)  # noqa: E731
    pos, radius = _lattice(length, width, z)
    s = footprint_surface(pos, radius, length, width, rx, spacing=0.0025)
    assert s["surface_middle_over_seats"] == pytest.approx(1.5e-3, abs=1e-12)
    assert s["surface_ends_over_seats"] == pytest.approx(-1.0e-3, abs=1e-12)
    flat = footprint_surface(*_lattice(length, width, lambda x: np.full_like(x, 0.28)), length, width, rx, 0.0025)
    assert 0.28 < flat["surface_seats"] < 0.285 and abs(flat["surface_middle_over_seats"]) < 1e-12
