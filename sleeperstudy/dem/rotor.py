"""The rotor primitives of the integrators (dem.integrate and its batched twin,
dem.integrate_batched; the sign also serves dem.advance_sleeper)."""

import numpy as np

from ._jit import jit


@jit
def sign(x):
    """+1, -1 or 0 (the local damping's sign; also used by dem.advance_sleeper). Written
    without a branch: the sign of a damped body's acceleration is a coin toss per step."""
    return np.float64(x > 0.0) - np.float64(x < 0.0)


@jit
def rotor_step(q0, q1, q2, q3, L0, L1, L2, I0, I1, I2, axis, h):
    """Flow of the part L_axis^2 / (2 I_axis) of the rotor Hamiltonian for time h: a
    rotation about the principal axis by phi = h L_axis / I_axis; a world-fixed L appears
    turned by -phi in the body frame. The angle enters through its rational (Cayley)
    half-angle form, t = tan(phi'/4) = phi/4, which keeps the map exactly orthogonal and
    time-reversible with no trigonometric calls (phi' = phi (1 - phi^2/48 + ...); phi is
    ~1e-4 here). Scalars in and out."""
    if axis == 0:
        phi = h * L0 / I0
    elif axis == 1:
        phi = h * L1 / I1
    else:
        phi = h * L2 / I2
    if phi == 0.0:
        return q0, q1, q2, q3, L0, L1, L2
    t = 0.25 * phi
    d = 1.0 / (1.0 + t * t)
    ch = (1.0 - t * t) * d  # cos(phi'/2)
    sh = 2.0 * t * d  # sin(phi'/2)
    c = ch * ch - sh * sh  # cos(phi')
    s = 2.0 * sh * ch  # sin(phi')
    if axis == 0:
        q = (q0 * ch - q1 * sh, q1 * ch + q0 * sh, q2 * ch + q3 * sh, q3 * ch - q2 * sh)
        return q[0], q[1], q[2], q[3], L0, c * L1 + s * L2, -s * L1 + c * L2
    if axis == 1:
        q = (q0 * ch - q2 * sh, q1 * ch - q3 * sh, q2 * ch + q0 * sh, q3 * ch + q1 * sh)
        return q[0], q[1], q[2], q[3], -s * L2 + c * L0, L1, c * L2 + s * L0
    q = (q0 * ch - q3 * sh, q1 * ch + q2 * sh, q2 * ch - q1 * sh, q3 * ch + q0 * sh)
    return q[0], q[1], q[2], q[3], c * L0 + s * L1, -s * L0 + c * L1, L2
