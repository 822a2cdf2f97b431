"""A scene whose contact laws have no damage (linear or scaled in every family it uses) steps
with loops compiled without the Hertzian laws (dem.contact.law.is_linear, chosen in Python),
so a linear run compiles none of their code: the same bits as the generic loops, and a
Hertzian law in any family keeps the generic ones."""

from types import SimpleNamespace

import numba
import numpy as np
import pytest

from sleeperstudy.dem import advance, advance_sleeper, timestep
from sleeperstudy.dem.contact import law, pairs, sleeper, sleeper_twins, sphere_totals
from sleeperstudy.dem.state import FAMILY_PAIR, FAMILY_SLEEPER, FAMILY_WALL, L_MODEL, M_E, M_NU, REBUILD
from sleeperstudy.scene import engine
from sleeperstudy.tools.demo import drop_scene

FAMILIES = {"pair": FAMILY_PAIR, "wall": FAMILY_WALL, "sleeper": FAMILY_SLEEPER}


def _laws(**models):
    laws = law.law_table()
    for name, model in models.items():
        laws[FAMILIES[name], L_MODEL] = model
    return laws


def test_only_laws_without_damage_count_as_linear():
    assert law.is_linear(_laws(), FAMILY_PAIR, FAMILY_WALL, FAMILY_SLEEPER)
    assert law.is_linear(_laws(pair=law.SCALED, wall=law.SCALED), FAMILY_PAIR, FAMILY_WALL)
    for model in (law.HERTZ_MINDLIN, law.CDM):
        assert not law.is_linear(_laws(wall=model), FAMILY_PAIR, FAMILY_WALL)
        assert law.is_linear(_laws(sleeper=model), FAMILY_PAIR, FAMILY_WALL)  # a ballast loop has no sleeper
        assert not law.is_linear(_laws(sleeper=model), FAMILY_PAIR, FAMILY_WALL, FAMILY_SLEEPER)


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("model", [law.HERTZ_MINDLIN, law.CDM])
def test_a_hertzian_law_in_any_family_keeps_the_generic_kernels(family, model):
    laws = _laws(**{family: model})
    for parallel in (True, False):
        assert advance_sleeper.coupled_loop(laws, parallel) is (
            advance_sleeper.coupled_steps if parallel else advance_sleeper.coupled_steps_serial
        )
    if family == "sleeper":  # the ballast's own kernels stay linear: they never meet the sleeper
        generic = (sleeper.sleeper_contact_forces, sleeper.sleeper_contact_forces_serial)
        assert sleeper_twins.sleeper_kernels(laws) == generic
        assert engine.ballast_loop(SimpleNamespace(laws=laws), False) is advance.advance_ballast_serial_linear
        return
    assert engine.ballast_loop(SimpleNamespace(laws=laws), True) is advance.advance_ballast
    assert engine.ballast_loop(SimpleNamespace(laws=laws), False) is advance.advance_ballast_serial
    which = pairs.pair_kernels(laws) if family == "pair" else sphere_totals.sphere_kernels(laws)
    assert which in ((pairs.pair_forces, pairs.pair_forces_serial),
                     (sphere_totals.sphere_forces, sphere_totals.sphere_forces_serial))  # fmt: skip


def test_a_linear_scene_gets_the_linear_kernels():
    laws = _laws()
    assert engine.ballast_loop(SimpleNamespace(laws=laws), True) is advance.advance_ballast_linear
    assert engine.ballast_loop(SimpleNamespace(laws=laws), False) is advance.advance_ballast_serial_linear
    assert advance_sleeper.coupled_loop(laws, False) is advance_sleeper.coupled_steps_serial_linear
    assert sleeper_twins.sleeper_kernels(laws)[1] is sleeper_twins.sleeper_contact_forces_linear_serial
    assert pairs.pair_kernels(laws)[1] is pairs.pair_forces_linear_serial
    assert sphere_totals.sphere_kernels(laws)[1] is sphere_totals.sphere_forces_linear_serial


def _state(scene):
    groups = (scene.bodies, scene.spheres, scene.pairs, scene.walls)
    return [np.ascontiguousarray(a).tobytes() for g in groups for a in g] + [scene.params.tobytes()]


def test_the_linear_ballast_loop_and_time_step_give_the_bits_of_the_generic_ones():
    # soft stones (a long step), so that they land on the floor and on each other within the windows
    generic, linear = (drop_scene(40, seed=2, box=(0.3, 0.3, 0.4), E=1e7) for _ in range(2))
    numba.set_num_threads(1)
    try:
        for scene in (generic, linear):
            engine.rebuild(scene)
        done = 0
        while done < 3000:  # windows between rebuilds, until the stones rest on the floor and each other
            for s, loop in ((generic, advance.advance_ballast_serial), (linear, advance.advance_ballast_serial_linear)):
                status, n, _ = loop(s.bodies, s.spheres, s.pairs, s.walls, s.mats, s.params, s.laws, s.clock, s.step,
                                    3000 - done, 1e9, False)  # fmt: skip
                assert status in (0, REBUILD)
                engine.rebuild(s)
            done += n
            assert _state(generic) == _state(linear)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.count_nonzero(linear.pairs.overlap > 0.0) > 20 and linear.walls.hist.any()  # contacts were stepped
    args = (linear.bodies, linear.spheres, linear.pairs, linear.walls, linear.mats, linear.laws,
            float(linear.mats[:, M_E].max()), float(linear.mats[:, M_NU].max()))  # fmt: skip
    np.testing.assert_array_equal(timestep.body_stiffness_linear(*args), timestep.body_stiffness(*args))
