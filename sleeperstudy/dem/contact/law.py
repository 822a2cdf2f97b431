"""The contact-law interface: every kernel that needs a contact law calls these four
functions, never a law's internals (LAMMPS GRANULAR style: the traversal computes the
geometry once, a law is chosen by an integer id, and its parameters come in a flat record).

| function          | role                                                             |
|-------------------|------------------------------------------------------------------|
| ``stiffness``       | (kn, ks) of a pair at an overlap: the time step, the sleeper kext |
| ``respond``         | force, new shear history, slip and viscous work of one step      |
| ``stored_energy``   | (normal, shear) spring energy of a contact: the energy ledger    |
| ``released_energy`` | the spring energy dissipated when a contact opens                |

Each takes ``(model, law, ...)``: ``model`` the law id (``LINEAR``, ``SCALED``), ``law`` the
pair family's law record, a (N_LAW,) float64 row of ``Scene.laws`` (one row per pair family:
``FAMILY_PAIR`` ballast-ballast, ``FAMILY_WALL`` ballast-box, ``FAMILY_SLEEPER``
ballast-sleeper; slots named ``L_*`` in dem.state). :func:`pack_law` is the one place that
fills a record; an all-zero record is the linear law, so scenes and checkpoints from before
the law table read as linear. Laws: dem.contact.linear (docs/model.md sec. 3) and
dem.contact.scaled (a test double, and the template for the next law).
"""

import numpy as np

from .._jit import jit
from ..state import FAMILY_PAIR, FAMILY_SLEEPER, FAMILY_WALL, L_MODEL, L_SCALE, N_FAMILIES, N_LAW
from . import linear, scaled
from .linear import damping_ratio_from_restitution  # noqa: F401  (protocols set xi from e)

LINEAR = 0  # docs/model.md sec. 3, dem.contact.linear
SCALED = 1  # linear with both stiffnesses times law[L_SCALE], dem.contact.scaled (test double)
MODELS = {"linear": LINEAR, "scaled": SCALED}
FAMILIES = {"pair": FAMILY_PAIR, "wall": FAMILY_WALL, "sleeper": FAMILY_SLEEPER}


def pack_law(model: int = LINEAR, scale: float = 1.0) -> np.ndarray:
    """The (N_LAW,) law record of one pair family (the one place records are packed)."""
    if model not in MODELS.values():
        raise ValueError(f"contact law: unknown law id {model}; known {MODELS}")
    rec = np.zeros(N_LAW)
    rec[L_MODEL] = model
    if model == SCALED:
        if not scale > 0.0:
            raise ValueError(f"contact law: the scaled law needs a stiffness factor > 0, got {scale}")
        rec[L_SCALE] = scale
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


@jit
def stiffness(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap):
    """(kn, ks) [N/m] of bodies i, j (E [Pa], R [m], nu [-]) at ``overlap`` [m]."""
    if model == SCALED:
        return scaled.stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap)
    return linear.stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap)


@jit
def respond(model, law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
            fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt):  # fmt: skip
    """One step of a contact in touch (overlap > 0).

    Materials of i and j (E, R, nu, mu), the pair's effective mass m_eff [kg] and damping
    ratio xi [-]; history fs (the stored shear force on i [N]); geometry: normal n (i -> j),
    dv (velocity of i's contact point minus j's [m/s]), spin_n (mean spin about n [rad/s]),
    overlap [m]; dt [s]. Returns (f0, f1, f2 force on i [N], f_n [N], new fs0, fs1, fs2,
    slip work, viscous work [J], kn [N/m]).
    """
    if model == SCALED:
        return scaled.respond(law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
                              fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt)  # fmt: skip
    return linear.respond(law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
                          fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt)  # fmt: skip


@jit
def stored_energy(model, law, kn, ks, overlap, f_n, fs2):
    """(normal, shear) spring energy [J] of a contact with stiffnesses (kn, ks) from
    :func:`stiffness`, at ``overlap`` > 0 (or, for a caller that keeps only forces, overlap
    = 0 and the normal force f_n [N]), with stored shear force |f_s|^2 = fs2 [N^2]."""
    if model == SCALED:
        return scaled.stored_energy(law, kn, ks, overlap, f_n, fs2)
    return linear.stored_energy(law, kn, ks, overlap, f_n, fs2)


@jit
def released_energy(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, fs2):
    """Spring energy [J] dissipated when a contact of bodies i, j opens with stored shear
    force |f_s|^2 = fs2 [N^2] (the history is dropped by the caller)."""
    if fs2 <= 0.0:
        return 0.0
    _, ks = stiffness(model, law, E_i, R_i, nu_i, E_j, R_j, nu_j, 0.0)
    if model == SCALED:
        return scaled.released_energy(law, ks, fs2)
    return linear.released_energy(law, ks, fs2)
