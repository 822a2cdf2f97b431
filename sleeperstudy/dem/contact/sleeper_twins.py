"""The sphere-sleeper contact kernels per contact law (dem.contact.sleeper holds the generic
ones): for a sleeper whose law has no damage, twins compiled without the Hertzian laws, their
layer iteration and stiffness (dem.contact.law.is_linear, chosen in Python; the same results,
less to compile: docs/architecture.md "Law-kind twins")."""

import numba

from .._jit import dual, jit, specialised
from ..state import FAMILY_SLEEPER
from .law import is_linear, released_energy_linear, respond_linear
from .layer import contact_share_linear, step_stiffness_linear
from .sleeper import (
    _candidate_block,
    _contact_forces,
    _match_slots,
    _sleeper_contact_forces,
    parallel_pays,
    sleeper_contact_forces,
    sleeper_contact_forces_serial,
)

_match_slots_linear = jit(specialised(_match_slots.py_func, "_linear", released_energy=released_energy_linear))
_contact_forces_linear = jit(
    specialised(_contact_forces.py_func, "_linear", respond=respond_linear, contact_share=contact_share_linear,
                step_stiffness=step_stiffness_linear)
)  # fmt: skip
_candidate_block_linear = jit(
    specialised(_candidate_block.py_func, "_linear", _match_slots=_match_slots_linear,
                _contact_forces=_contact_forces_linear)
)  # fmt: skip
sleeper_contact_forces_linear, sleeper_contact_forces_linear_serial = dual(
    specialised(_sleeper_contact_forces, "_linear_chain", _candidate_block=_candidate_block_linear)
)


def sleeper_contacts(bodies, spheres, mats, params, laws, sc):
    """:func:`sleeper_contact_forces` called from Python; ``laws`` is Scene.laws (the law of each pair family)."""
    parallel, serial = sleeper_kernels(laws)
    if numba.get_num_threads() > 1 and parallel_pays(sc):
        return parallel(bodies, spheres, mats, params, sc, laws, False)
    return serial(bodies, spheres, mats, params, sc, laws, False)


def sleeper_kernels(laws):
    """(parallel, serial) sleeper contact kernels for Scene.laws: the twins without the Hertzian
    laws' code when the sleeper's law has no damage (the same results, less to compile)."""
    if is_linear(laws, FAMILY_SLEEPER):
        return sleeper_contact_forces_linear, sleeper_contact_forces_linear_serial
    return sleeper_contact_forces, sleeper_contact_forces_serial
