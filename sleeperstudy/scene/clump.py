"""Rigid clump templates: member spheres, mass, centre and principal inertia."""

from dataclasses import dataclass

import numpy as np

from . import portable

# thesis table 2 (scaled Suhr et al. stone, major axis 72 mm) [m]
THESIS_RADII = (0.0196875, 0.0163125, 0.0140625)


@dataclass(frozen=True)
class ClumpTemplate:
    """A clump in its principal frame: centre of mass at the origin, inertia diagonal.

    radii: (k,) [m]; offsets: (k, 3) [m] member centres; mass [kg]; inertia (3,) [kg m2].
    """

    radii: np.ndarray
    offsets: np.ndarray
    mass: float
    inertia: np.ndarray

    @property
    def extent(self) -> float:
        """Radius of the smallest origin-centred sphere that holds the clump [m]."""
        return float(np.max(np.linalg.norm(self.offsets, axis=1) + self.radii))


def three_sphere_offsets(r1: float, r2: float, r3: float) -> np.ndarray:
    """Centres of three touching spheres in one plane: 1 and 2 on the x axis, 3 touching both.

    The thesis gives radii only; this planar, mutually touching layout (docs/model.md sec. 2)
    keeps the major axis 2 (r1 + r2).
    """
    d12 = r1 + r2
    d13 = r1 + r3
    d23 = r2 + r3
    x3 = (d13**2 - d23**2 + d12**2) / (2.0 * d12)
    y3 = np.sqrt(max(d13**2 - x3**2, 0.0))
    return np.array([[0.0, 0.0, 0.0], [d12, 0.0, 0.0], [x3, y3, 0.0]])


def rigid_template(radii, offsets, density: float) -> ClumpTemplate:
    """Mass, centre and principal inertia of non-overlapping member spheres.

    I = sum_k [ (2/5) m_k r_k^2 1 + m_k (|d_k|^2 1 - d_k d_k^T) ], d_k from the centre of
    mass; diagonalised, members expressed in the principal frame (right-handed). Computed
    without BLAS or LAPACK (scene.portable): the same bits on every CPU.
    """
    radii = np.asarray(radii, float)
    offsets = np.asarray(offsets, float)
    masses = density * 4.0 / 3.0 * np.pi * (radii * radii * radii)  # not numpy power: its loop depends on the CPU
    mass = float(masses.sum())
    com = (masses[:, None] * offsets).sum(axis=0) / mass
    d = offsets - com
    tensor = np.zeros((3, 3))
    for mk, rk, dk in zip(masses, radii, d):
        dd = float(dk[0] * dk[0] + dk[1] * dk[1] + dk[2] * dk[2])
        tensor += 0.4 * mk * rk**2 * np.eye(3) + mk * (dd * np.eye(3) - np.outer(dk, dk))
    moments, axes = portable.eigh3(tensor)
    return ClumpTemplate(radii=radii, offsets=portable.matmul(d, axes), mass=mass, inertia=moments)


def thesis_template(density: float = 2660.0, scale: float = 1.0, radii=THESIS_RADII) -> ClumpTemplate:
    """The thesis ballast clump (table 2), optionally scaled (``scale`` multiplies every length)."""
    r = np.asarray(radii, float) * scale
    return rigid_template(r, three_sphere_offsets(*r), density)
