"""Test double of the law interface, law id ``SCALED`` of dem.contact.law: the linear law
with both stiffnesses multiplied by the factor ``law[L_SCALE]`` of its law record.

It exists to prove that the kernels see a law only through dem.contact.law (a factor of 1
reproduces the linear law bit for bit; a factor of 4 halves a collision's duration), and it
is the template for the next law. A new law (Hertz-Mindlin, the conical damage model of
docs/model.md sec. 3a) is one module like this one:

1. its parameter slots, named in dem.state next to ``L_SCALE`` (the record is
   ``N_LAW`` floats; slot ``L_MODEL`` holds the law id), packed by dem.contact.law.pack_law;
2. the four functions below, with the same arguments and results;
3. one branch per function in dem.contact.law's dispatchers, and its id there;
4. if it keeps more per-contact history (CDM: the current radius), the field in
   dem.state's history lists (``PAIR_HISTORY`` ...), which the carry and edit code copies.
"""

from .._jit import jit
from ..state import L_SCALE
from . import linear


@jit
def stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap):
    """(f kn, f ks) of the linear law, f = law[L_SCALE]."""
    kn, ks = linear.linear_stiffness(E_i, R_i, nu_i, E_j, R_j, nu_j)
    f = law[L_SCALE]
    return f * kn, f * ks


@jit
def respond(law, E_i, R_i, nu_i, mu_i, E_j, R_j, nu_j, mu_j, m_eff, xi,
            fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt):  # fmt: skip
    """The linear contact step with the scaled stiffnesses."""
    kn, ks = stiffness(law, E_i, R_i, nu_i, E_j, R_j, nu_j, overlap)
    return linear.respond_with(
        kn, ks, mu_i, mu_j, m_eff, xi, fs0, fs1, fs2, n0, n1, n2, dv0, dv1, dv2, spin_n, overlap, dt
    )


@jit
def stored_energy(law, kn, ks, overlap, f_n, fs2):
    """A linear spring's energy (kn, ks are already this law's, from :func:`stiffness`)."""
    return linear.stored_energy(law, kn, ks, overlap, f_n, fs2)


@jit
def released_energy(law, ks, fs2):
    return linear.released_energy(law, ks, fs2)
