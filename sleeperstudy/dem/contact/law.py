"""The contact-law interface: every kernel that needs a contact law calls these four
functions, never a law's internals (LAMMPS GRANULAR style: the traversal computes the
geometry once, a law is chosen by an integer id, and its parameters come in a flat record).

| function          | role                                                             |
|-------------------|------------------------------------------------------------------|
| ``stiffness``       | (kn, ks) of a pair at an overlap: the time step, the sleeper kext |
| ``respond``         | force, new history, slip, viscous and plastic work of one step   |
| ``stored_energy``   | (normal, shear) spring energy of a contact: the energy ledger    |
| ``released_energy`` | the spring energy dissipated when a contact opens                |

Each takes ``(model, law, ...)``: ``model`` the law id (``LINEAR``, ``SCALED``,
``HERTZ_MINDLIN``, ``CDM``), ``law`` the
pair family's law record, a (N_LAW,) float64 row of ``Scene.laws`` (one row per pair family:
``FAMILY_PAIR`` ballast-ballast, ``FAMILY_WALL`` ballast-box, ``FAMILY_SLEEPER``
ballast-sleeper; slots named ``L_*`` in dem.state). :func:`pack_law` is the one place that
fills a record; an all-zero record is the linear law, so scenes and checkpoints from before
the law table read as linear. Laws: dem.contact.linear (docs/model.md sec. 3),
dem.contact.hertz (Hertz-Mindlin and the CDM, sec. 3a) and dem.contact.scaled (a test double).

Per-contact history besides the shear spring: ``damage`` [m], the CDM's growth of the contact
radius (0 for the other laws and for a new contact); it lives as long as the contact (the
caller zeroes it when the bodies separate, as Yade does).
"""

import math

import numpy as np

from .._jit import inlined, jit
from ..state import (
    FAMILY_PAIR,
    FAMILY_SLEEPER,
    FAMILY_WALL,
    L_ALPHA_FAC,
    L_C1,
    L_C2,
    L_FLAT,
    L_LAYER,
    L_MODEL,
    L_SCALE,
    L_SIGMA_MAX,
    N_FAMILIES,
    N_LAW,
)
from . import hertz, linear, scaled
from .linear import damping_ratio_from_restitution  # noqa: F401  (protocols set xi from e)

LINEAR = 0  # docs/model.md sec. 3, dem.contact.linear
SCALED = 1  # linear with both stiffnesses times law[L_SCALE], dem.contact.scaled (test double)
HERTZ_MINDLIN = 2  # docs/model.md sec. 3a without the stress limit, dem.contact.hertz
CDM = 3  # the conical damage model, docs/model.md sec. 3a, dem.contact.hertz
MODELS = {"linear": LINEAR, "scaled": SCALED, "hertz_mindlin": HERTZ_MINDLIN, "cdm": CDM}
FAMILIES = {"pair": FAMILY_PAIR, "wall": FAMILY_WALL, "sleeper": FAMILY_SLEEPER}


def pack_law(
    model: int = LINEAR,
    scale: float = 1.0,
    flat: bool = False,
    sigma_max: float = 0.0,
    alpha: float = 0.0,
    c1: float = 0.0,
    c2: float = 0.0,
    layer: float = 0.0,
) -> np.ndarray:
    """The (N_LAW,) law record of one pair family (the one place records are packed).

    Hertz-Mindlin and CDM: ``flat`` for a family whose partner is a flat surface (R0 = the
    sphere's radius); CDM: the pair's (already mixed) sigma_max [Pa] > 0, cone angle alpha
    [rad] in (0, pi/2), c1 [-] >= 0, c2 [1/Pa] >= 0. Any law: ``layer``, the bedding modulus
    [N/m3] >= 0 of a compliant layer in series with the family's contacts (0: none;
    dem.contact.layer).
    """
    if model not in MODELS.values():
        raise ValueError(f"contact law: unknown law id {model}; known {MODELS}")
    rec = np.zeros(N_LAW)
    rec[L_MODEL] = model
    if model == SCALED:
        if not scale > 0.0:
            raise ValueError(f"contact law: the scaled law needs a stiffness factor > 0, got {scale}")
        rec[L_SCALE] = scale
    if model in (HERTZ_MINDLIN, CDM):
        rec[L_FLAT] = 1.0 if flat else 0.0
    if model == CDM:
        if not sigma_max > 0.0:
            raise ValueError(f"contact law: CDM needs sigma_max > 0 Pa, got {sigma_max}")
        if not 0.0 < alpha < 0.5 * np.pi:
            raise ValueError(f"contact law: CDM needs alpha in (0, pi/2) rad, got {alpha}")
        if c1 < 0.0 or c2 < 0.0:
            raise ValueError(f"contact law: CDM needs c1, c2 >= 0, got {c1}, {c2}")
        rec[L_SIGMA_MAX] = sigma_max
        rec[L_ALPHA_FAC] = (1.0 - math.sin(alpha)) / math.sin(alpha)  # the C library's: any CPU
        rec[L_C1] = c1
        rec[L_C2] = c2
    if not layer >= 0.0:
        raise ValueError(f"contact law: a layer's bedding modulus must be >= 0 N/m3, got {layer}")
    rec[L_LAYER] = layer
    return rec


def law_table(**families) -> np.ndarray:
    """(N_FAMILIES, N_LAW) table for ``Scene.laws``: ``families`` maps "pair", "wall",
    "sleeper" to a record from :func:`pack_law`; families not named get the linear law."""
    table = np.zeros((N_FAMILIES, N_LAW))
    for name, rec in families.items():
        table[FAMILIES[name]] = rec
    return table


def model_of(laws: np.ndarray, family: int) -> int:
    return int(laws[family, L_MODEL])


def is_linear(laws: np.ndarray, *families: int) -> bool:
    """Whether every one of ``families`` (rows of Scene.laws) has a law without damage
    (``LINEAR`` or ``SCALED``): such a scene runs the traversals compiled without the Hertzian
    laws' code (the ``*_linear`` kernels), with the same results."""
    return all(model_of(laws, f) in (LINEAR, SCALED) for f in families)


assert N_LAW == 8, "law_tuple lists every slot of a law record"


@inlined
def law_tuple(law):
    """A law record (N_LAW,) as a tuple of floats, indexed like the array. A kernel hands this
    to the laws it inlines per contact: an array argument costs each call a reference-count
    round trip (two atomic operations), a tuple of floats nothing."""
    return (law[0], law[1], law[2], law[3], law[4], law[5], law[6], law[7])


@inlined
def _hertzian(model):
    return model == HERTZ_MINDLIN or model == CDM


@inlined
def stiffness(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage):
    """(kn, ks) [N/m] of bodies i, j (E [Pa], R [m], nu [-]) at ``overlap`` [m] with
    ``damage`` [m], for the time step (the Hertzian laws: tangent kn, at a floor overlap when
    there is none)."""
    if _hertzian(model):
        return hertz.stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage)
    return stiffness_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage)


@jit
def stiffness_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage):
    """:func:`stiffness` for the laws without damage (see :func:`respond_linear`)."""
    if model == SCALED:
        return scaled.stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap)
    return linear.stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap)


@inlined
def respond(model, law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
            fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt, damage):  # fmt: skip
    """One step of a contact in touch (overlap > 0).

    Materials of i and j (E, R, nu, mu), the pair's effective mass m_eff [kg] and damping
    ratio xi [-]; history fs (the stored shear force on i [N]) and ``damage`` [m]; geometry:
    normal n (i -> j), dv (velocity of i's contact point minus j's [m/s]), spin_n (mean spin
    about n [rad/s]), overlap [m]; dt [s]. Returns (f0, f1, f2 force on i [N], f_n [N], new
    fs0, fs1, fs2, slip work, viscous work [J], normal stiffness for the time step [N/m], new
    damage [m], plastic work [J]).
    """
    if _hertzian(model):
        return hertz.respond(law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
                             fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt, damage)  # fmt: skip
    return respond_linear(model, law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
                          fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt, damage)  # fmt: skip


@inlined
def respond_linear(model, law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
                   fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt, damage):  # fmt: skip
    """:func:`respond` for the laws without damage (``LINEAR``, ``SCALED``): what a traversal
    compiled without the Hertzian laws calls (they return damage and plastic work 0)."""
    if model == SCALED:
        f0, f1, f2, f_n, s0, s1, s2, slip, visc, kn = scaled.respond(
            law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
            fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt,
        )  # fmt: skip
        return f0, f1, f2, f_n, s0, s1, s2, slip, visc, kn, 0.0, 0.0
    f0, f1, f2, f_n, s0, s1, s2, slip, visc, kn = linear.respond(
        law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
        fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt,
    )  # fmt: skip
    return f0, f1, f2, f_n, s0, s1, s2, slip, visc, kn, 0.0, 0.0


@inlined
def stored_energy(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, f_n, fs2):
    """(normal, shear) spring energy [J] of a contact of bodies i, j at ``overlap`` > 0 with
    ``damage`` (or, for a caller that keeps only forces, overlap = 0 and the normal force f_n
    [N]), with stored shear force |f_s|^2 = fs2 [N^2]."""
    if _hertzian(model):
        return hertz.stored_energy(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, f_n, fs2)
    kn, ks = stiffness(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage)
    if model == SCALED:
        return scaled.stored_energy(law, kn, ks, overlap, f_n, fs2)
    return linear.stored_energy(law, kn, ks, overlap, f_n, fs2)


@inlined
def released_energy(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, f_n, fs2):
    """Spring energy [J] dissipated when a contact of bodies i, j opens with stored shear
    force |f_s|^2 = fs2 [N^2] (the history is dropped by the caller); its last state is
    ``overlap``, ``damage`` or the normal force f_n as for :func:`stored_energy` (the linear
    laws need neither)."""
    if fs2 <= 0.0:
        return 0.0
    if _hertzian(model):
        return hertz.stored_energy(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, f_n, fs2)[1]
    return released_energy_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, f_n, fs2)


@jit
def released_energy_linear(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap, damage, f_n, fs2):
    """:func:`released_energy` for the laws without damage (see :func:`respond_linear`)."""
    if fs2 <= 0.0:
        return 0.0
    if model == SCALED:
        _, ks = scaled.stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, 0.0)
        return scaled.released_energy(law, ks, fs2)
    _, ks = linear.stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, 0.0)
    return linear.released_energy(law, ks, fs2)
