"""Arithmetic outside the kernels whose last bits do not depend on the CPU.

numpy picks its ufunc loops at run time by CPU: on AVX-512 machines ``sin``, ``cos``,
``arctan2``, ``exp`` and ``power`` of float64 run Intel's SVML code, which rounds differently
from the C library used elsewhere; its matrix products and ``linalg`` run the OpenBLAS kernel
chosen for the CPU (measured here: the clump template's offsets differ in their last bits
between OpenBLAS's Haswell and Sandybridge kernels). One such bit in a clump's shape or a
stone's orientation grows into a different bed. Whatever shapes a run's state outside the
numba kernels is therefore computed here: the C library's functions element by element (the
kernels call the same ones), products written out as multiplies and adds in a fixed order, and
the 3 x 3 inertia tensor diagonalised by Jacobi rotations in Python floats.
"""

from __future__ import annotations

import math

import numpy as np


def _each(fn, *arrays: np.ndarray) -> np.ndarray:
    args = np.broadcast_arrays(*[np.asarray(a, dtype=float) for a in arrays])
    flat = [a.ravel() for a in args]
    out = np.fromiter((fn(*vals) for vals in zip(*flat)), dtype=float, count=flat[0].size)
    return out.reshape(args[0].shape)


def sin(a) -> np.ndarray:
    return _each(math.sin, a)


def cos(a) -> np.ndarray:
    return _each(math.cos, a)


def arctan2(y, x) -> np.ndarray:
    return _each(math.atan2, y, x)


def dot_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot products of (n, 3) arrays, summed x, y, z in that order."""
    return a[:, 0] * b[:, 0] + a[:, 1] * b[:, 1] + a[:, 2] * b[:, 2]


def matmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``a @ b`` for 2-D ``a`` and ``b``, each entry summed over k in increasing order."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    out = a[:, :1] * b[:1, :]
    for k in range(1, a.shape[1]):
        out = out + a[:, k : k + 1] * b[k : k + 1, :]
    return out


def eigh3(tensor) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues (ascending) and eigenvectors (columns, right-handed; each column's largest
    component positive, the third column's sign then set by the handedness) of a symmetric
    3 x 3 matrix, by cyclic Jacobi rotations until the off-diagonal part underflows."""
    a = [[float(tensor[i][j]) for j in range(3)] for i in range(3)]
    v = [[1.0 if i == j else 0.0 for j in range(3)] for i in range(3)]
    for _ in range(100):
        scale = sum(a[i][i] * a[i][i] for i in range(3))
        if a[0][1] ** 2 + a[0][2] ** 2 + a[1][2] ** 2 <= 1e-36 * scale:
            break
        for p, q in ((0, 1), (0, 2), (1, 2)):
            if a[p][q] == 0.0:
                continue
            theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q])
            t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
            c = 1.0 / math.sqrt(t * t + 1.0)
            s = t * c
            for k in range(3):  # A P
                akp, akq = a[k][p], a[k][q]
                a[k][p], a[k][q] = c * akp - s * akq, s * akp + c * akq
            for k in range(3):  # P^T (A P)
                apk, aqk = a[p][k], a[q][k]
                a[p][k], a[q][k] = c * apk - s * aqk, s * apk + c * aqk
            for k in range(3):  # V P
                vkp, vkq = v[k][p], v[k][q]
                v[k][p], v[k][q] = c * vkp - s * vkq, s * vkp + c * vkq
    order = sorted(range(3), key=lambda i: a[i][i])
    values = np.array([a[i][i] for i in order])
    vectors = np.array([[v[k][i] for i in order] for k in range(3)])
    for j in range(3):
        if vectors[int(np.argmax(np.abs(vectors[:, j]))), j] < 0.0:
            vectors[:, j] = -vectors[:, j]
    c0, c1 = vectors[:, 0], vectors[:, 1]
    cross = np.array([c0[1] * c1[2] - c0[2] * c1[1], c0[2] * c1[0] - c0[0] * c1[2], c0[0] * c1[1] - c0[1] * c1[0]])
    if cross[0] * vectors[0, 2] + cross[1] * vectors[1, 2] + cross[2] * vectors[2, 2] < 0.0:
        vectors[:, 2] = -vectors[:, 2]
    return values, vectors
