"""A compliant layer in series with a contact: the under-sleeper pad (USP) and the
under-ballast mat (UBM) of docs/model.md sec. 4a.

The layer is a bedding: modulus C [N/m3] times the contact's tributary area, here the
sphere's projected area pi r^2, gives its spring k_l = C pi r^2 [N/m]. The layer is massless
and elastic, so at every step it carries the contact's elastic normal force: the geometric
overlap u splits into the contact's share u_c and the layer's compression u - u_c with

    F(u_c) = k_l (u - u_c),

F the law's normal force (without the dashpot) at geometric overlap u_c. The law then runs at
u_c, unchanged, so it stays exact for every law: the linear laws in closed form (the series
stiffness kn k_l / (kn + k_l)), the Hertzian ones (and the CDM's plastic branch, F increasing
in u_c) by a bracketed Newton iteration. No history is needed: the split is a function of the
geometry and the contact's damage. Only the normal direction is in series (the shear spring
and the dashpot act on the contact as without the layer).
"""

import math

from .._jit import jit
from ..state import L_LAYER
from . import hertz
from .law import _hertzian, stiffness, stiffness_linear

NEWTON_ITERATIONS = 60
NEWTON_TOL = 1e-14  # [-] relative to the overlap


@jit
def layer_stiffness(law, r):
    """k_l = C pi r^2 [N/m] of the family's layer under a sphere of radius r (0: no layer)."""
    return law[L_LAYER] * math.pi * r * r


@jit
def series(k, k_l):
    """Stiffness [N/m] of two springs in series."""
    return k * k_l / (k + k_l)


@jit
def normal_force(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage):
    """(F [N], dF/du [N/m]) of the law's elastic normal spring at geometric ``overlap`` with
    ``damage`` (the CDM's yield included, the dashpot left out)."""
    if overlap <= 0.0:
        return 0.0, 0.0
    if _hertzian(model):
        e_star, _ = hertz.moduli(E_i, nu_i, E_j, nu_j)
        R0 = hertz.initial_radius(law, R_i, R_j)
        R, u_n, _, _ = hertz.normal_state(law, e_star, R0, overlap, damage)
        if u_n <= 0.0:
            return 0.0, 0.0
        a = math.sqrt(R * u_n)
        return (4.0 / 3.0) * e_star * a * u_n, 2.0 * e_star * a
    kn, _ = stiffness(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage)
    return kn * overlap, kn


@jit
def contact_share(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, k_l):
    """The contact's share u_c [m] of the geometric ``overlap`` > 0 with a layer k_l > 0 in
    series: the root of F(u_c) = k_l (overlap - u_c) in (0, overlap)."""
    if not _hertzian(model):
        return contact_share_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, k_l)
    lo = 0.0
    hi = overlap
    # g(u) = F(u) - k_l (overlap - u) rises from -k_l overlap at 0 to F(overlap) > 0: one root
    u = 0.5 * overlap
    for _ in range(NEWTON_ITERATIONS):
        f, df = normal_force(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, u, damage)
        g = f - k_l * (overlap - u)
        if g > 0.0:
            hi = u
        else:
            lo = u
        step = g / (df + k_l)
        nxt = u - step
        if not lo < nxt < hi:  # Newton left the bracket (F has a kink at first yield): bisect
            nxt = 0.5 * (lo + hi)
        if abs(nxt - u) <= NEWTON_TOL * overlap or hi - lo <= NEWTON_TOL * overlap:
            return nxt
        u = nxt
    return u


@jit
def contact_share_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, k_l):
    """:func:`contact_share` for the laws without damage, in closed form: the overlap split in
    the ratio of the series springs."""
    kn, _ = stiffness_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage)
    return overlap * k_l / (kn + k_l)


@jit
def layer_energy(f_n, k_l):
    """Elastic energy [J] of a layer k_l carrying the normal force f_n: f_n^2 / 2 k_l."""
    return 0.5 * f_n * f_n / k_l


@jit
def step_stiffness(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, u_c, damage, kn_law, k_l):
    """Normal stiffness [N/m] for the time step of a contact at share u_c in series with k_l:
    the linear laws' kn (``kn_law``, from respond) in series; the Hertzian laws' tangent kn in
    series, or their shear ks where that is stiffer (the layer does not soften the shear)."""
    if not _hertzian(model):
        return step_stiffness_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, u_c, damage, kn_law, k_l)
    _, kt = normal_force(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, u_c, damage)
    _, ks = stiffness(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, u_c, damage)
    return max(series(kt, k_l), ks)


@jit
def step_stiffness_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, u_c, damage, kn_law, k_l):
    """:func:`step_stiffness` for the laws without damage: the law's kn in series."""
    return series(kn_law, k_l)
