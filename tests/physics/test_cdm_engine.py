"""The conical damage model in the engine (docs/model.md sec. 3a): every pair family damages,
the energy ledger closes with the plastic work, and the damage is contact history like the
shear spring (carried across neighbour rebuilds, checkpoints and restarts bit for bit, the
same on 1 and 2 threads, forgotten when the bodies separate).

sigma_max 1e8 Pa on 30 GPa stones (E* 15.6 GPa): a 1 cm contact yields at ~0.2 N, so the
spheres falling into their pockets and the sleeper dropped on them flow plastically.
"""

import copy
import math

import h5py
import numba
import numpy as np
import pytest
from scenes import box_with_sleeper, drop_balance

from sleeperstudy.dem._jit import set_threads
from sleeperstudy.dem.contact import law
from sleeperstudy.dem.state import P_E_PLASTIC
from sleeperstudy.io.checkpoint import load_checkpoint, save_checkpoint
from sleeperstudy.scene import engine
from sleeperstudy.sleeper.model import run_coupled
from sleeperstudy.sleeper.persist import model_from_extra, model_to_extra
from sleeperstudy.tools.demo import drop_scene

SIGMA, ALPHA = 1e8, math.radians(80.0)


def _cdm_everywhere():
    return law.law_table(
        pair=law.pack_law(law.CDM, sigma_max=SIGMA, alpha=ALPHA),
        wall=law.pack_law(law.CDM, flat=True, sigma_max=SIGMA, alpha=ALPHA),
        sleeper=law.pack_law(law.CDM, flat=True, sigma_max=SIGMA, alpha=ALPHA),
    )


def test_cdm_on_every_family_damages_and_closes_the_energy_balance_with_the_plastic_work():
    scene, model = box_with_sleeper(_cdm_everywhere())
    b = drop_balance(scene, model)
    assert b["plastic"] > 0.05 * b["scale"], b  # plastic flow is a real share of the budget
    assert abs(b["relative_error"]) < 0.01, b  # issue 15: every stage within 1 %
    # the per-sphere plastic work (where it is done) sums to the ledger's
    assert scene.spheres.plastic.sum() == pytest.approx(scene.params[P_E_PLASTIC], rel=1e-12)
    in_contact = scene.pairs.overlap[: scene.pairs.start[-1]] > 0
    assert np.count_nonzero(scene.pairs.damage[: scene.pairs.start[-1]][in_contact] > 0) > 0
    assert np.count_nonzero(scene.walls.damage > 0) > 0
    assert np.count_nonzero(model.contacts.hdamage[model.contacts.hactive == 1] > 0) > 0
    # damage lives only on contacts: open pairs and free slots hold none
    assert not np.any(scene.pairs.damage[: scene.pairs.start[-1]][~in_contact])
    assert not np.any(model.contacts.hdamage[model.contacts.hactive == 0])


def _cdm_drop(n=60, seed=3):
    scene = drop_scene(n, seed=seed, box=(0.4, 0.3, 0.5))
    scene.laws = _cdm_everywhere()
    return scene


def _state(scene):
    n = scene.pairs.start[-1]
    return {f: getattr(scene.bodies, f).copy() for f in ("pos", "vel", "quat", "angmom")} | {
        "fs": scene.pairs.fs[:n].copy(),
        "damage": scene.pairs.damage[:n].copy(),
        "wall_damage": scene.walls.damage.copy(),
        "params": scene.params.copy(),
    }


def test_cdm_restart_from_a_checkpoint_continues_bit_for_bit(tmp_path):
    scene = _cdm_drop()
    engine.run(scene, steps=4000)
    assert np.count_nonzero(scene.pairs.damage) > 0
    save_checkpoint(tmp_path / "c.h5", scene, "{}", "test", "mid")
    engine.run(scene, steps=4000)
    again, _ = load_checkpoint(tmp_path / "c.h5")
    engine.run(again, steps=4000)
    ref, got = _state(scene), _state(again)
    for k in ref:
        np.testing.assert_array_equal(got[k], ref[k], err_msg=k)


def test_cdm_one_and_two_threads_agree_bit_for_bit(monkeypatch):
    if numba.config.NUMBA_NUM_THREADS < 2:
        pytest.skip("two numba threads needed")
    monkeypatch.setattr(engine, "PARALLEL_MIN_SPHERES", 0)  # force the parallel kernels
    base = _cdm_drop(80, seed=5)
    out = []
    for n in (1, 2):
        set_threads(n)
        s = copy.deepcopy(base)
        engine.run(s, steps=3000)
        out.append(_state(s))
    set_threads(numba.config.NUMBA_NUM_THREADS)
    assert np.count_nonzero(out[0]["damage"]) > 0
    for k in out[0]:
        np.testing.assert_array_equal(out[1][k], out[0][k], err_msg=k)


def _damage_by_pair(scene):
    p = scene.pairs
    rows = np.repeat(np.arange(p.start.size - 1), np.diff(p.start))
    n = p.start[-1]
    return {(int(i), int(j)): d for i, j, d in zip(rows, p.j[:n], p.damage[:n]) if d > 0}


def test_damage_is_carried_across_a_neighbour_rebuild():
    scene = _cdm_drop()
    engine.run(scene, steps=3000)
    before = _damage_by_pair(scene)
    assert before
    engine.rebuild(scene)
    assert _damage_by_pair(scene) == before


def test_sleeper_slot_damage_survives_the_checkpoint_and_an_older_file_loads_undamaged(tmp_path):
    scene, model = box_with_sleeper(_cdm_everywhere())
    run_coupled(scene, model, steps=3000, chunk=500)
    assert np.count_nonzero(model.contacts.hdamage) > 0
    save_checkpoint(tmp_path / "c.h5", scene, "{}", "test", "mid", extra=model_to_extra(model))
    loaded, meta = load_checkpoint(tmp_path / "c.h5")
    back = model_from_extra(meta["extra"])
    np.testing.assert_array_equal(back.contacts.hdamage, model.contacts.hdamage)
    np.testing.assert_array_equal(back.contacts.hoverlap, model.contacts.hoverlap)
    np.testing.assert_array_equal(loaded.pairs.damage, scene.pairs.damage)
    np.testing.assert_array_equal(loaded.walls.damage, scene.walls.damage)
    with h5py.File(tmp_path / "c.h5", "a") as f:  # a file from before the damage
        for name in ("state/pairs/damage", "state/walls/damage", "state/extra/sleeper_contacts/hdamage",
                     "state/extra/sleeper_contacts/hoverlap"):  # fmt: skip
            del f[name]
    older, meta = load_checkpoint(tmp_path / "c.h5")
    assert not older.pairs.damage.any() and not older.walls.damage.any()
    assert not model_from_extra(meta["extra"]).contacts.hdamage.any()


def test_damage_is_forgotten_when_the_bodies_separate():
    """A sphere pressed into the floor past yield and then lifted off: while in contact the
    damage stays (unloading is elastic), once the overlap is gone it is zero."""
    from scenes import floor, spheres_scene

    r = 0.01
    scene = spheres_scene([[0, 0, r]], r, [(30e9, 0.2, 0.45, 2660.0), (200e9, 0.28, 0.2, 7834.0)],
                          walls=[floor()], gravity=(0, 0, 0), dt_fixed=1e-7)  # fmt: skip
    scene.laws = _cdm_everywhere()
    scene.bodies.vel[0, 2] = -0.5
    engine.run(scene, steps=400, chunk=1)
    assert scene.walls.damage[0, 0] > 0.0
    scene.bodies.vel[0, 2] = 2.0
    engine.run(scene, steps=3000, chunk=1)
    assert scene.walls.sphere_force[0, 0, 2] == 0.0 and scene.walls.damage[0, 0] == 0.0
