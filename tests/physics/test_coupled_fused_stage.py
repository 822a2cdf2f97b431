"""The coupled step runs the ballast's fused totals-and-integration stage, the sleeper's forces
on the spheres added per block after the spheres' totals (dem.advance_sleeper): every state it
writes equals, bit for bit, that of the stages run one after the other (pair forces, sphere
totals, sleeper contacts adding to the spheres, links, integration), under the linear law and
under CDM everywhere (the spheres' plastic work included)."""

import copy
import math

import numba
import numpy as np
import pytest
from scenes import box_with_sleeper

from sleeperstudy.dem.advance import move_walls_checked
from sleeperstudy.dem.advance_sleeper import (
    coupled_steps_serial,
    coupled_steps_serial_linear,
    load_power,
    sleeper_internal,
)
from sleeperstudy.dem.contact import law
from sleeperstudy.dem.contact.pairs import pair_forces_serial
from sleeperstudy.dem.contact.sleeper import sleeper_contact_forces_serial
from sleeperstudy.dem.contact.sphere_totals import sphere_forces_serial
from sleeperstudy.dem.integrate import integrate_bodies_serial
from sleeperstudy.dem.links_batched import link_constants
from sleeperstudy.dem.state import OK, P_DT, P_E_LOADS, P_SKIN, REBUILD
from sleeperstudy.sleeper.model import rebuild_coupled, run_coupled

SIGMA, ALPHA = 1e8, math.radians(80.0)
LAWS = {
    "linear": law.law_table(),
    "cdm": law.law_table(
        pair=law.pack_law(law.CDM, sigma_max=SIGMA, alpha=ALPHA),
        wall=law.pack_law(law.CDM, flat=True, sigma_max=SIGMA, alpha=ALPHA),
        sleeper=law.pack_law(law.CDM, flat=True, sigma_max=SIGMA, alpha=ALPHA),
    ),
}
STEPS = 1000


def _in_sequence(scene, model, steps):
    """The coupled step as separate stages, the sleeper adding its forces to the spheres itself."""
    b, sp, pr, w, m, p = scene.bodies, scene.spheres, scene.pairs, scene.walls, scene.mats, scene.params
    laws = scene.laws
    sc, cst = model.contacts, link_constants(model.links)
    for _ in range(steps):
        move_walls_checked(sp, w, scene.clock[0], p[P_SKIN])
        pair_forces_serial(b, sp, pr, m, p, laws)
        sphere_forces_serial(b, sp, pr, w, m, p, laws)
        sleeper_contact_forces_serial(b, sp, m, p, sc, laws, False)
        sleeper_internal(b, model.links, model.loads, scene.clock[0], sc.cforce, sc.ctorque, cst)
        integrate_bodies_serial(b, sp, p)
        p[P_E_LOADS] += load_power(b, model.links, model.loads, scene.clock[0]) * p[P_DT]
        scene.clock[0] += p[P_DT]
        scene.step[0] += 1


@pytest.mark.parametrize("name", sorted(LAWS))
def test_fused_coupled_step_equals_the_stages_in_sequence(name):
    scene, model = box_with_sleeper(LAWS[name])
    numba.set_num_threads(1)
    try:
        run_coupled(scene, model, steps=200, chunk=200)  # the sleeper is landing: contacts grow
        fused, fused_model = copy.deepcopy(scene), copy.deepcopy(model)
        plastic0 = scene.spheres.plastic.copy()
        total = windows = 0
        while total < STEPS:  # windows between neighbour rebuilds, each rebuilt the same way
            s = fused
            status, done, _, _ = coupled_steps_serial(
                s.bodies, s.spheres, s.pairs, s.walls, s.mats, s.params, s.laws, fused_model.links,
                fused_model.loads, fused_model.contacts, s.clock, s.step, STEPS - total, 1e9, False,
            )  # fmt: skip
            _in_sequence(scene, model, done)
            assert status in (OK, REBUILD)
            if status == REBUILD:
                rebuild_coupled(fused, fused_model)
                rebuild_coupled(scene, model)
            total += done
            windows += 1
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert model.contacts.count[0] >= 2 and np.abs(model.contacts.cforce).max() > 0.0  # the sleeper rests on stones
    if name == "cdm":  # the stones under the sleeper flow plastically within the window
        rows = model.contacts.cand_sphere[: model.contacts.n_cand[0]]
        assert np.any(scene.spheres.plastic[rows] > plastic0[rows])
    for f in ("pos", "vel", "omega", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(fused.bodies, f), getattr(scene.bodies, f), err_msg=f)
    for f in ("force", "torque", "plastic"):
        np.testing.assert_array_equal(getattr(fused.spheres, f), getattr(scene.spheres, f), err_msg=f)
    for f in ("hist", "hdamage", "cforce", "ctorque"):
        np.testing.assert_array_equal(getattr(fused_model.contacts, f), getattr(model.contacts, f), err_msg=f)
    # the ledger: the same terms, the sleeper's summed before the spheres' now (round-off only)
    np.testing.assert_allclose(fused.params, scene.params, rtol=1e-12, atol=0.0)


def test_the_linear_coupled_loop_gives_the_bits_of_the_generic_one():
    # the twin compiled without the Hertzian laws (what a linear run steps) against the loop
    # that holds every law, over the sleeper's landing and rebuilds
    generic, generic_model = box_with_sleeper(LAWS["linear"])
    linear, linear_model = copy.deepcopy(generic), copy.deepcopy(generic_model)
    numba.set_num_threads(1)
    try:
        total = 0
        while total < STEPS:
            done = []
            for s, m, loop in ((generic, generic_model, coupled_steps_serial),
                               (linear, linear_model, coupled_steps_serial_linear)):  # fmt: skip
                status, n, _, _ = loop(s.bodies, s.spheres, s.pairs, s.walls, s.mats, s.params, s.laws, m.links,
                                       m.loads, m.contacts, s.clock, s.step, STEPS - total, 1e9, False)  # fmt: skip
                assert status in (OK, REBUILD)
                rebuild_coupled(s, m)
                done.append(n)
            assert done[0] == done[1]
            total += done[0]
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert linear_model.contacts.count[0] >= 2
    for group in ("bodies", "spheres", "pairs", "walls"):
        for a, b, f in zip(getattr(generic, group), getattr(linear, group), getattr(generic, group)._fields):
            np.testing.assert_array_equal(a, b, err_msg=f"{group}.{f}")
    for f in ("hist", "hdamage", "cforce", "ctorque", "c_force", "c_kn"):
        np.testing.assert_array_equal(getattr(generic_model.contacts, f), getattr(linear_model.contacts, f), err_msg=f)
    np.testing.assert_array_equal(generic.params, linear.params)
