"""The kernels see a contact law only through dem.contact.law: proved with the SCALED test
double (the linear law with kn and ks times a factor, dem.contact.scaled).

- factor 1 reproduces the linear law bit for bit on all three pair families;
- factor 4 on a head-on collision halves its duration, t_c = pi sqrt(m_eff / kn) (the
  linear spring of docs/model.md sec. 3, see test_two_sphere_collision);
- a small box with spheres, walls and a dropped sleeper runs with the test double on every
  family and closes its energy balance as the linear law does (the elastic energy and the
  released springs come from the law, so a law the ledger did not see would not close).
"""

import math

import h5py
import numpy as np
import pytest
from scenes import box_with_sleeper, drop_balance, spheres_scene

from sleeperstudy.dem.contact import law
from sleeperstudy.io.checkpoint import load_checkpoint, save_checkpoint
from sleeperstudy.scene import engine

R = 0.01
E = 1e8
RHO = 2500.0
V0 = 0.5
R_S = 0.02


def _scaled_everywhere(factor):
    rec = law.pack_law(law.SCALED, factor)
    return law.law_table(pair=rec, wall=rec, sleeper=rec)


T_C = math.pi * math.sqrt(RHO * 4 / 3 * math.pi * R**3 / 2 / (E * R))  # linear: kn = E R, m_eff = m / 2


def test_scaled_law_with_factor_4_halves_the_contact_duration_of_a_head_on_collision():
    """kn -> 4 kn: t_c = pi sqrt(m_eff / 4 kn) = t_c(linear) / 2, within 2 steps + 0.2 % of
    t_c(linear) (the tolerance of test_two_sphere_collision); elastic, so the rebound speed
    is unchanged (0.5 %)."""
    dt = T_C / 2000
    scene = spheres_scene([[-R - 2 * V0 * dt, 0, 0], [R + 2 * V0 * dt, 0, 0]], R, [(E, 0.3, 0.0, RHO)],
                          gravity=(0, 0, 0), dt_fixed=dt)  # fmt: skip
    scene.laws = law.law_table(pair=law.pack_law(law.SCALED, 4.0))
    scene.bodies.vel[0, 0] = V0
    scene.bodies.vel[1, 0] = -V0
    in_contact = []
    engine.run(scene, steps=int(0.75 * T_C / dt), chunk=1, on_chunk=lambda s: in_contact.append(s.pairs.overlap[0] > 0))
    duration = np.count_nonzero(in_contact) * dt
    assert abs(duration - T_C / 2) <= 2 * dt + 0.002 * T_C
    assert (scene.bodies.vel[1, 0] - scene.bodies.vel[0, 0]) / (2 * V0) == pytest.approx(1.0, rel=5e-3)


def _run(laws, steps):
    scene, model = box_with_sleeper(laws)
    return scene, model, drop_balance(scene, model, steps=steps)  # 500 steps first: contacts evaluated


def _arrays(scene, model):
    out = {f"bodies.{k}": getattr(scene.bodies, k) for k in scene.bodies._fields}
    out |= {f"spheres.{k}": getattr(scene.spheres, k) for k in scene.spheres._fields}
    out |= {f"pairs.{k}": getattr(scene.pairs, k) for k in scene.pairs._fields}
    out |= {f"walls.{k}": getattr(scene.walls, k) for k in scene.walls._fields}
    out |= {f"contacts.{k}": getattr(model.contacts, k) for k in model.contacts._fields}
    return out | {"params": scene.params, "clock": scene.clock, "dt_info": scene.dt_info}


def test_scaled_law_with_factor_1_gives_arrays_identical_to_the_linear_law():
    a = _run(law.law_table(), 4000)
    b = _run(_scaled_everywhere(1.0), 4000)
    assert b[1].contact_count > 0 and int(b[0].pairs.start[-1]) > 0
    assert np.count_nonzero(b[0].walls.sphere_force) > 0
    x, y = _arrays(*a[:2]), _arrays(*b[:2])
    for k in x:
        assert np.array_equal(x[k], y[k]), k


def test_box_with_sleeper_closes_its_energy_balance_with_the_test_double_on_every_family():
    """Factor 2 on ballast-ballast, ballast-box and ballast-sleeper: the balance closes within
    1 % of the largest term, as the linear law's does; the stiffer contacts shorten dt."""
    scene_l, model_l, lin = _run(law.law_table(), 4000)
    scene_s, model_s, sca = _run(_scaled_everywhere(2.0), 4000)
    for b in (lin, sca):
        assert b["scale"] > 0.0 and b["slip"] >= 0.0 and b["damping"] > 0.0
        assert abs(b["relative_error"]) < 0.01, b
    assert model_s.contact_count > 0 and model_l.contact_count > 0
    assert np.count_nonzero(scene_s.walls.sphere_force) > 0
    kn_ratio = model_s.contacts.c_kn[model_s.contacts.c_overlap > 0].max() / model_l.contacts.c_kn[
        model_l.contacts.c_overlap > 0].max()  # fmt: skip
    assert kn_ratio == pytest.approx(2.0, rel=1e-12)


def test_a_checkpoint_carries_the_law_table_and_an_older_one_loads_as_linear(tmp_path):
    """The law table is saved with the scene (a resumed run keeps its law); a checkpoint written
    before the table existed (no ``laws`` dataset) loads with the linear law on every family."""
    scene = spheres_scene([[0, 0, 0.05]], R, [(E, 0.3, 0.5, RHO)])
    scene.laws = _scaled_everywhere(3.0)
    save_checkpoint(tmp_path / "c.h5", scene, "{}", "test", "mid")
    loaded, _ = load_checkpoint(tmp_path / "c.h5")
    assert np.array_equal(loaded.laws, scene.laws)
    with h5py.File(tmp_path / "c.h5", "a") as f:
        del f["state/scene/laws"]
    older, _ = load_checkpoint(tmp_path / "c.h5")
    assert np.array_equal(older.laws, law.law_table())
