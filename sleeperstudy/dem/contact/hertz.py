"""Hertz-Mindlin and the conical damage model (CDM), law ids ``HERTZ_MINDLIN`` and ``CDM`` of
dem.contact.law (docs/model.md sec. 3a).

One implementation serves both: plain Hertz-Mindlin is the CDM without a stress limit
(``law[L_SIGMA_MAX]`` = 0) and with constant friction (c1 = 0).

Per pair: E* = Ei Ej / ((1 - nui^2) Ej + (1 - nuj^2) Ei), G* = 1 / ((2 - nui)/Gi + (2 - nuj)/Gj),
R0 = Ri Rj / (Ri + Rj), or Ri against a flat partner (``law[L_FLAT]``: walls, the sleeper).
The per-contact history is the damage d = R - R0 >= 0, the growth of the contact radius by
plastic flow (0 for a new contact, so zeroed history arrays are undamaged contacts). Per step,
with geometric overlap u > 0:

- elastic overlap uN = u - d afac; uN <= 0: no force (the contact and its damage stay, the shear
  spring is dropped);
- yield when the peak stress (2 E*/pi) sqrt(uN/R) exceeds sigma_max: R = (u + R0 afac) /
  (h + afac), h = (pi sigma_max / 2 E*)^2, after which uN = h R (the stress is sigma_max);
- kn = 4/3 E* sqrt(R uN), Fn = kn uN; ks = 8 G* sqrt(R uN); the Cundall-Strack shear spring of
  dem.contact.linear with friction mu = mu0 + c1 / (1 + c2 p_m), p_m = Fn / (pi R uN).

Energy: the normal spring holds 2/5 kn uN^2; plastic flow from R to R' dissipates
(4/9) E* h^1.5 (afac - h/5) (R'^3 - R^3), the work of the plastic branch Fn = 4/3 E* h^1.5 R^2
over du = (h + afac) dR less the growth of the stored energy (2/5)(4/3) E* h^2.5 R^3.
"""

import math

from .._jit import inlined, jit
from ..state import L_ALPHA_FAC, L_C1, L_C2, L_FLAT, L_SIGMA_MAX
from . import linear

# the time step's floor for a body with no contact yet: the stiffness at this elastic overlap
# per unit R0 (Hertzian stiffness is zero at first touch; 1 % of R0 is a loaded ballast
# contact's overlap: 30 GPa stones of R0 = 8 mm carry ~1.5 kN there)
FLOOR_OVERLAP = 0.01


@inlined
def moduli(E_i, nu_i, E_j, nu_j):
    """(E*, G*) [Pa] of the pair."""
    e_star = E_i * E_j / ((1.0 - nu_i * nu_i) * E_j + (1.0 - nu_j * nu_j) * E_i)
    G_i = E_i / (2.0 * (1.0 + nu_i))
    G_j = E_j / (2.0 * (1.0 + nu_j))
    g_star = 1.0 / ((2.0 - nu_i) / G_i + (2.0 - nu_j) / G_j)
    return e_star, g_star


@inlined
def initial_radius(law, R_i, R_j):
    """R0 [m]: the equivalent radius of two spheres, or R_i against a flat partner."""
    if law[L_FLAT] != 0.0:
        return R_i
    return R_i * R_j / (R_i + R_j)


@inlined
def yield_factor(law, e_star):
    """h = (pi sigma_max / 2 E*)^2 [-] (uN / R on the plastic branch), 0 without a limit."""
    sigma = law[L_SIGMA_MAX]
    if sigma <= 0.0:
        return 0.0
    q = math.pi * sigma / (2.0 * e_star)
    return q * q


@inlined
def normal_state(law, e_star, R0, overlap, damage):
    """(R, uN, new damage, plastic work [J]) of a contact at geometric ``overlap`` > 0 with
    ``damage`` = R - R0 before this step (CDM yield; plain Hertz: no change)."""
    afac = law[L_ALPHA_FAC]
    R = R0 + damage
    u_n = overlap - damage * afac
    h = yield_factor(law, e_star)
    plastic = 0.0
    if h > 0.0 and u_n > h * R:  # (2 E*/pi) sqrt(uN/R) > sigma_max
        R_new = (overlap + R0 * afac) / (h + afac)
        plastic = (4.0 / 9.0) * e_star * h * math.sqrt(h) * (afac - 0.2 * h) * (R_new**3 - R**3)
        R = R_new
        damage = R - R0
        u_n = overlap - damage * afac
    return R, u_n, damage, plastic


@inlined
def _elastic_overlap(law, e_star, R0, overlap, damage, f_n):
    """(R, uN) from the geometric overlap, or, for a caller that keeps only forces (overlap
    = 0), from the normal force f_n = 4/3 E* sqrt(R) uN^1.5."""
    R = R0 + damage
    if overlap > 0.0:
        return R, overlap - damage * law[L_ALPHA_FAC]
    if f_n > 0.0:
        return R, (f_n / ((4.0 / 3.0) * e_star * math.sqrt(R))) ** (2.0 / 3.0)
    return R, 0.0


# ------------------------------------------------------------------ the law interface


@inlined
def stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage):
    """(kn, ks) [N/m] for the time step at ``overlap`` with ``damage``: the tangent normal
    stiffness dFn/du = 2 E* sqrt(R uN) (1.5 x the secant kn) and ks = 8 G* sqrt(R uN); at
    no overlap, both at uN = FLOOR_OVERLAP R0 (the floor of an uncontacted body)."""
    e_star, g_star = moduli(E_i, nu_i, E_j, nu_j)
    R0 = initial_radius(law, R_i, R_j)
    R = R0 + damage
    u_n = overlap - damage * law[L_ALPHA_FAC]
    if not overlap > 0.0:
        R = R0
        u_n = FLOOR_OVERLAP * R0
    if u_n <= 0.0:
        return 0.0, 0.0
    a = math.sqrt(R * u_n)
    return 2.0 * e_star * a, 8.0 * g_star * a


@jit
def respond(law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
            fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt, damage):  # fmt: skip
    """One step of a contact in touch (see dem.contact.law.respond). The viscous normal
    dashpot, if any, is c_n = 2 xi sqrt(m_eff kn) with the current secant kn."""
    e_star, g_star = moduli(E_i, nu_i, E_j, nu_j)
    R0 = initial_radius(law, R_i, R_j)
    R, u_n, damage, plastic = normal_state(law, e_star, R0, overlap, damage)
    if u_n <= 0.0:
        # unloaded inside the permanent offset: no force; the shear spring (kn = ks = 0) is dropped
        return 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, damage, plastic
    a = math.sqrt(R * u_n)
    kn = (4.0 / 3.0) * e_star * a
    ks = 8.0 * g_star * a
    p_m = kn / (math.pi * R)  # Fn / (pi R uN): the mean stress over the contact circle
    mu = min(mu_i, mu_j) + law[L_C1] / (1.0 + law[L_C2] * p_m)
    cn = linear.viscous_coefficient(xi, kn, m_eff) if xi > 0.0 else 0.0
    f0, f1, f2, f_n, s0, s1, s2, slip, visc = linear.shear_and_normal(
        fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, u_n, kn, ks, cn, mu, dt
    )
    return f0, f1, f2, f_n, s0, s1, s2, slip, visc, max(1.5 * kn, ks), damage, plastic


@jit
def stored_energy(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, f_n, fs2):
    """(normal, shear) spring energy [J]: 2/5 kn uN^2 and |f_s|^2 / 2 ks at the contact's
    elastic overlap (from ``overlap`` > 0, or from the normal force f_n when overlap = 0)."""
    e_star, g_star = moduli(E_i, nu_i, E_j, nu_j)
    R0 = initial_radius(law, R_i, R_j)
    R, u_n = _elastic_overlap(law, e_star, R0, overlap, damage, f_n)
    if u_n <= 0.0:
        return 0.0, 0.0
    a = math.sqrt(R * u_n)
    e_n = 0.4 * (4.0 / 3.0) * e_star * a * u_n * u_n
    e_s = 0.5 * fs2 / (8.0 * g_star * a) if fs2 > 0.0 else 0.0
    return e_n, e_s
