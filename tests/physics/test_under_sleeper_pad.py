"""The under-sleeper pad (dem.contact.layer, docs/model.md sec. 4a): a sphere pressed on a
padded face feels the series spring of its contact and the pad under every law, the node
forces still sum to the reaction, and a sleeper dropped on a padded bed closes its energy
balance with the pad's spring energy in it."""

import math

import numba
import numpy as np
import pytest
from scenes import box_with_sleeper, drop_balance

from sleeperstudy.dem.contact import law
from sleeperstudy.dem.contact.hertz import moduli
from sleeperstudy.dem.contact.linear import linear_stiffness
from sleeperstudy.io.checkpoint import load_checkpoint, save_checkpoint
from sleeperstudy.sleeper.model import run_coupled
from sleeperstudy.sleeper.persist import model_from_extra, model_to_extra
from sleeperstudy.verify.scenes import clamped_sleeper_scene, plate, probe_sleeper

R_S, R_N = 0.02, 0.006
E_S, NU_S, MU_S = 30e9, 0.2, 0.45
E_X, NU_X, MU_X = 51.409e9, 0.167, 0.7
SIGMA, ALPHA = 1e9, math.radians(80.0)
OVERLAPS = (2e-4, 5e-4, 1e-3)
# a thesis-range pad (0.25 N/mm3, far softer than a stone contact) and one as stiff as the contact
MODULI = (2.5e8, 3e11)


def _contact_overlap(name, f):
    """Geometric overlap [m] of the bare contact that carries the normal force f [N], from
    each law's closed form (independent of the kernel's root finding)."""
    e_star, _ = moduli(E_S, NU_S, E_X, NU_X)
    if name == "linear":
        return f / linear_stiffness(E_S, R_S, NU_S, E_X, R_N, NU_X)[0]
    elastic = (f / (4.0 / 3.0 * e_star * math.sqrt(R_S))) ** (2.0 / 3.0)
    h = (math.pi * SIGMA / (2.0 * e_star)) ** 2
    if name == "hertz_mindlin" or elastic <= h * R_S:  # below the CDM's first yield: Hertz
        return elastic
    # CDM on its plastic branch: f = 4/3 E* h^1.5 R^2, overlap = R (h + afac) - R0 afac
    afac = (1.0 - math.sin(ALPHA)) / math.sin(ALPHA)
    R = math.sqrt(f / (4.0 / 3.0 * e_star * h**1.5))
    return R * (h + afac) - R_S * afac


def _record(name, modulus):
    if name == "linear":
        return law.pack_law(law.LINEAR, layer=modulus)
    if name == "hertz_mindlin":
        return law.pack_law(law.HERTZ_MINDLIN, flat=True, layer=modulus)
    return law.pack_law(law.CDM, flat=True, sigma_max=SIGMA, alpha=ALPHA, layer=modulus)


@pytest.mark.parametrize("modulus", MODULI)
@pytest.mark.parametrize("name", ["linear", "hertz_mindlin", "cdm"])
def test_sphere_on_a_padded_face_feels_the_series_spring(name, modulus):
    """overlap = the contact's overlap at F + the pad's compression F / (C pi r^2), within 0.5 %
    (the CDM pressed once from undamaged: Hertz below its first yield, its plastic branch above)."""
    k_pad = modulus * math.pi * R_S**2
    plastic = []
    for u in OVERLAPS:
        centre = np.array([[0.11, 0.06, R_N + R_S - u]])
        scene, model = clamped_sleeper_scene(plate(radius=R_N), centre, R_S, (E_S, NU_S, MU_S, 2660.0),
                                             E_ext=E_X, nu_ext=NU_X, mu_ext=MU_X)  # fmt: skip
        scene.laws = law.law_table(sleeper=_record(name, modulus))
        f = probe_sleeper(scene, model, centre)[0, 2]
        assert f > 0.0
        share = _contact_overlap(name, f)
        assert share + f / k_pad == pytest.approx(u, rel=5e-3)
        assert 0.0 < share < u
        plastic.append(model.contacts.hdamage[0].max() > 0.0)
        if name == "linear":  # the time step sees the series stiffness
            kn = linear_stiffness(E_S, R_S, NU_S, E_X, R_N, NU_X)[0]
            assert model.contacts.c_kn[0, 0] == pytest.approx(kn * k_pad / (kn + k_pad), rel=1e-12)
            assert f == pytest.approx(kn * k_pad / (kn + k_pad) * u, rel=5e-3)
    if name == "cdm" and modulus > 1e9:  # the stiff pad leaves enough overlap to the stones to yield
        assert any(plastic)


def test_a_pad_softens_the_contact_and_off_changes_nothing():
    centre = np.array([[0.11, 0.06, R_N + R_S - 5e-4]])
    forces = []
    for rec in (law.pack_law(law.HERTZ_MINDLIN, flat=True), _record("hertz_mindlin", 0.0),
                _record("hertz_mindlin", 2.5e8)):  # fmt: skip
        scene, model = clamped_sleeper_scene(plate(radius=R_N), centre, R_S, (E_S, NU_S, MU_S, 2660.0),
                                             E_ext=E_X, nu_ext=NU_X, mu_ext=MU_X)  # fmt: skip
        scene.laws = law.law_table(sleeper=rec)
        forces.append(probe_sleeper(scene, model, centre)[0, 2])
    assert forces[0] == forces[1]  # a zero modulus is no pad, bit for bit
    assert forces[2] < 0.01 * forces[0]


def test_padded_node_forces_sum_to_the_reaction():
    rng = np.random.default_rng(7)
    n = 8
    centres = np.column_stack([rng.uniform(0.06, 0.24, n), rng.uniform(0.06, 0.14, n),
                               R_N + R_S - rng.uniform(1e-4, 8e-4, n)])  # fmt: skip
    scene, model = clamped_sleeper_scene(plate(nx=7, ny=5), centres[:1], R_S, (E_S, NU_S, MU_S, 2660.0),
                                         E_ext=E_X, nu_ext=NU_X, mu_ext=MU_X)  # fmt: skip
    for rec in (_record("linear", 2.5e8), _record("cdm", 2.5e8)):
        scene.laws = law.law_table(sleeper=rec)
        for c in centres:
            F = probe_sleeper(scene, model, c[None], vel=np.array([[0.2, -0.1, 0.05]]))
            np.testing.assert_allclose(model.contacts.cforce.sum(axis=0), -F[0], rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("name", ["linear", "cdm"])
def test_sleeper_dropped_on_a_padded_bed_closes_its_energy_balance(name):
    """Most of the sleeper contacts' spring energy sits in the soft pad: leaving it out of the
    elastic energy would break the balance by far more than 1 %."""
    laws = law.law_table(sleeper=_record(name, 2.5e8))
    if name == "cdm":
        laws = law.law_table(
            pair=law.pack_law(law.CDM, sigma_max=1e8, alpha=ALPHA),
            wall=law.pack_law(law.CDM, flat=True, sigma_max=1e8, alpha=ALPHA),
            sleeper=law.pack_law(law.CDM, flat=True, sigma_max=1e8, alpha=ALPHA, layer=2.5e8),
        )
    scene, model = box_with_sleeper(laws)
    b = drop_balance(scene, model)
    assert model.contact_count > 0
    assert abs(b["relative_error"]) < 0.01, b


def test_a_padded_sleeper_on_a_mat_restarts_from_its_checkpoint_bit_for_bit(tmp_path):
    """The layers live in the law table (saved with the scene); the split needs no history."""
    laws = law.law_table(wall=law.pack_law(law.LINEAR, layer=1e8), sleeper=_record("cdm", 2.5e8))
    scene, model = box_with_sleeper(laws)
    numba.set_num_threads(1)
    try:
        run_coupled(scene, model, steps=1500, chunk=500)
        save_checkpoint(tmp_path / "c.h5", scene, "{}", "test", "mid", extra=model_to_extra(model))
        run_coupled(scene, model, steps=1000, chunk=500)
        again, meta = load_checkpoint(tmp_path / "c.h5")
        back = model_from_extra(meta["extra"])
        np.testing.assert_array_equal(again.laws, laws)
        run_coupled(again, back, steps=1000, chunk=500)
    finally:
        numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)
    assert model.contact_count > 0
    np.testing.assert_array_equal(again.bodies.pos, scene.bodies.pos)
    np.testing.assert_array_equal(back.contacts.hoverlap, model.contacts.hoverlap)
