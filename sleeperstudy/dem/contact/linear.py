"""The linear contact law of docs/model.md sec. 3 (Yade FrictPhys + Cundall-Strack), law id
``LINEAR`` of dem.contact.law.

Shared vocabulary: ``overlap`` > 0 in contact, ``normal`` points from body i to body j,
forces returned are those acting on i (j receives the opposite). The law's four interface
functions (``stiffness``, ``respond``, ``stored_energy``, ``released_energy``) are at the
end; kernels reach them only through dem.contact.law, which dispatches on the law id. The
linear law takes no parameters from its law record (every slot may be zero).
"""

import math

from .._jit import jit


@jit
def linear_stiffness(E_i, R_i, nu_i, E_j, R_j, nu_j):
    """Yade FrictPhys stiffnesses.

    kn = 2 (E_i R_i)(E_j R_j) / (E_i R_i + E_j R_j),
    ks = 2 (E_i R_i nu_i)(E_j R_j nu_j) / (E_i R_i nu_i + E_j R_j nu_j)
    (Ip2_FrictMat_FrictMat_FrictPhys; ``nu`` acts as the ks/kn ratio of each body).
    """
    a = E_i * R_i
    b = E_j * R_j
    kn = 2.0 * a * b / (a + b)
    c = a * nu_i
    d = b * nu_j
    ks = 2.0 * c * d / (c + d) if c + d > 0.0 else 0.0
    return kn, ks


@jit
def viscous_coefficient(xi, kn, m_eff):
    """Normal dashpot c_n = 2 xi sqrt(m_eff kn) (critical-damping ratio xi)."""
    return 2.0 * xi * math.sqrt(m_eff * kn)


@jit
def damping_ratio_from_restitution(e):
    """xi = -ln e / sqrt(pi^2 + ln^2 e) for a linear spring-dashpot (e = 1 gives 0)."""
    if e >= 1.0:
        return 0.0
    le = math.log(max(e, 1e-12))
    return -le / math.sqrt(math.pi * math.pi + le * le)


@jit
def shear_and_normal(fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, kn, ks, cn, mu, dt):
    """Advance the Cundall-Strack shear spring (fs0, fs1, fs2) and return the force on i.

    fs      : shear force on i, stored between steps [N]; rotated with the contact frame
    n       : contact normal, i -> j
    dv      : velocity of i's contact point minus j's [m/s]
    spin_n  : mean spin of the two bodies about n [rad/s] (twists the frame)
    Steps (Law2_ScGeom_FrictPhys_CundallStrack):
      1. rotate: drop fs's normal part, keep its length (frame tilt), turn it by spin_n dt
         about n (frame twist);
      2. fs <- fs - ks dus, dus = dv_t dt;
      3. f_n = kn overlap + cn v_approach, Coulomb cap |fs| <= mu max(f_n, 0).
    Scalars in and out (no array views in hot loops). Returns
    (f0, f1, f2, f_n, new fs0, fs1, fs2, slip work, viscous work): the energy this step
    dissipates by sliding, -(fs_old + fs_new)/2 . du - (|fs_new|^2 - |fs_old|^2) / 2 ks (the
    work of the step's mean shear force less the spring's energy change; zero while sticking;
    Yade's cap (|fs_trial| - cap) / ks misses the energy released when the cap falls), and
    by the dashpot, cn v_n^2 dt, both >= 0 [J].
    """
    # 1. frame rotation
    old = math.sqrt(fs0 * fs0 + fs1 * fs1 + fs2 * fs2)
    if old > 0.0:
        p = fs0 * n0 + fs1 * n1 + fs2 * n2
        fs0 -= p * n0
        fs1 -= p * n1
        fs2 -= p * n2
        new = math.sqrt(fs0 * fs0 + fs1 * fs1 + fs2 * fs2)
        if new > 0.0:
            s = old / new
            fs0 *= s
            fs1 *= s
            fs2 *= s
        a = spin_n * dt
        if a != 0.0:
            # rotation by a' = 2 atan(a/2) ~ a (1 - a^2/12) in rational form: exactly
            # orthogonal, no trigonometric calls (a ~ 1e-5 rad per step)
            hh = 0.25 * a * a
            c = (1.0 - hh) / (1.0 + hh)
            sn = a / (1.0 + hh)
            # fs is perpendicular to n: R fs = fs cos a + (n x fs) sin a
            x0 = n1 * fs2 - n2 * fs1
            x1 = n2 * fs0 - n0 * fs2
            x2 = n0 * fs1 - n1 * fs0
            fs0 = fs0 * c + x0 * sn
            fs1 = fs1 * c + x1 * sn
            fs2 = fs2 * c + x2 * sn
    # 2. increment from the tangential relative velocity
    v_rel_n = dv0 * n0 + dv1 * n1 + dv2 * n2
    o0, o1, o2 = fs0, fs1, fs2
    t0 = dv0 - v_rel_n * n0
    t1 = dv1 - v_rel_n * n1
    t2 = dv2 - v_rel_n * n2
    fs0 -= ks * t0 * dt
    fs1 -= ks * t1 * dt
    fs2 -= ks * t2 * dt
    du0, du1, du2 = t0 * dt, t1 * dt, t2 * dt
    # 3. normal force and Coulomb cap; v_rel_n > 0 means approach
    f_n = kn * overlap + cn * v_rel_n
    cap = mu * max(f_n, 0.0)
    mag = math.sqrt(fs0 * fs0 + fs1 * fs1 + fs2 * fs2)
    slip = 0.0
    if mag > cap:
        s = cap / mag if mag > 0.0 else 0.0
        fs0 *= s
        fs1 *= s
        fs2 *= s
        if ks > 0.0:
            # work put in over du by the mean of the old and new force (the leapfrog's
            # effective force over a step) less the change of the stored spring energy
            slip = (
                -0.5 * ((o0 + fs0) * du0 + (o1 + fs1) * du1 + (o2 + fs2) * du2)
                - 0.5 * (fs0 * fs0 + fs1 * fs1 + fs2 * fs2 - o0 * o0 - o1 * o1 - o2 * o2) / ks
            )
    visc = cn * v_rel_n * v_rel_n * dt
    return fs0 - f_n * n0, fs1 - f_n * n1, fs2 - f_n * n2, f_n, fs0, fs1, fs2, slip, visc


# ------------------------------------------------------------------ the law interface


@jit
def stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap):
    """(kn, ks) [N/m]: constant, independent of the overlap."""
    return linear_stiffness(E_i, R_i, nu_i, E_j, R_j, nu_j)


@jit
def respond_with(kn, ks, mu_i, mu_j, m_eff, xi, fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt):
    """One step of a linear spring pair (kn, ks) with the dashpot c_n = 2 xi sqrt(m_eff kn)
    (none for xi = 0) and friction min(mu_i, mu_j): :func:`shear_and_normal`. Returns
    (f0, f1, f2, f_n, new fs0, fs1, fs2, slip work, viscous work, kn)."""
    mu = min(mu_i, mu_j)
    cn = viscous_coefficient(xi, kn, m_eff) if xi > 0.0 else 0.0
    f0, f1, f2, f_n, s0, s1, s2, slip, visc = shear_and_normal(
        fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, kn, ks, cn, mu, dt
    )
    return f0, f1, f2, f_n, s0, s1, s2, slip, visc, kn


@jit
def respond(law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
            fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt):  # fmt: skip
    """Force and new shear history of one contact this step (see dem.contact.law.respond)."""
    kn, ks = linear_stiffness(E_i, R_i, nu_i, E_j, R_j, nu_j)
    return respond_with(kn, ks, mu_i, mu_j, m_eff, xi, fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt)


@jit
def stored_energy(law, kn, ks, overlap, f_n, fs2):
    """(normal, shear) spring energy [J]: kn overlap^2 / 2 (or f_n^2 / 2 kn when the caller
    keeps only forces and passes overlap = 0) and |f_s|^2 / 2 ks (fs2 = |f_s|^2)."""
    if overlap > 0.0:
        e_n = 0.5 * kn * overlap * overlap
    else:
        e_n = 0.5 * f_n * f_n / kn
    e_s = 0.5 * fs2 / ks if ks > 0.0 else 0.0
    return e_n, e_s


@jit
def released_energy(law, ks, fs2):
    """Energy [J] of the shear spring (fs2 = |f_s|^2) dropped when its contact opens: the
    normal spring is empty at zero overlap, the shear spring's |f_s|^2 / 2 ks is dissipated."""
    if fs2 > 0.0 and ks > 0.0:
        return 0.5 * fs2 / ks
    return 0.0
