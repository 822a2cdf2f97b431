"""Unit quaternions (w, x, y, z) rotating body-frame vectors into the world frame."""

import math

from ._jit import jit


@jit
def rotate(q, v0, v1, v2):
    """World components of body vector v under q: v' = q v q*."""
    return rotate4(q[0], q[1], q[2], q[3], v0, v1, v2)


@jit
def turned(w, x, y, z, axis, angle):
    """(w, x, y, z) * (cos(a/2), sin(a/2) e_axis) as a tuple (no array views)."""
    c = math.cos(0.5 * angle)
    s = math.sin(0.5 * angle)
    if axis == 0:
        return w * c - x * s, x * c + w * s, y * c + z * s, z * c - y * s
    if axis == 1:
        return w * c - y * s, x * c - z * s, y * c + w * s, z * c + x * s
    return w * c - z * s, x * c + y * s, y * c - x * s, z * c + w * s


@jit
def rotate4(w, x, y, z, v0, v1, v2):
    """v' = q v q* for q = (w, x, y, z) given as scalars: with t = 2 (q_vec x v),
    v' = v + w t + q_vec x t."""
    t0 = 2.0 * (y * v2 - z * v1)
    t1 = 2.0 * (z * v0 - x * v2)
    t2 = 2.0 * (x * v1 - y * v0)
    return (
        v0 + w * t0 + (y * t2 - z * t1),
        v1 + w * t1 + (z * t0 - x * t2),
        v2 + w * t2 + (x * t1 - y * t0),
    )
