"""Placement and cyclic loading (issue 5) on the tiny box: sampling instants, force
balance, reuse of the placed state, resume during cyclic loading."""

import json

import numpy as np
import pytest
from phase_configs import tiny_config

from sleeperstudy.cli.phase_cmds import run_phase
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.results import phase_summary, read_results
from sleeperstudy.protocols.loading import cyclic_load
from sleeperstudy.study.graph import run_id


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    root = tmp_path_factory.mktemp("store")
    runs = {}
    for fmax in (6e3, 8e3):
        cfg = tiny_config(1, fmax=fmax)
        summary, key = run_phase("load", cfg, root, quiet=True)
        runs[fmax] = (cfg, summary, root / key)
    return root, runs


def test_placed_state_is_reused_across_fmax(store):
    root, runs = store
    (cfg6, _, _), (cfg8, _, _) = runs[6e3], runs[8e3]
    assert run_id(cfg6, "placement") == run_id(cfg8, "placement")
    assert run_id(cfg6, "load") != run_id(cfg8, "load")
    placements = sorted(p.name for p in root.glob("placement-*"))
    beds = sorted(p.name for p in root.glob("bed-*"))
    assert len(placements) == 1 and len(beds) == 1
    status = json.loads((root / placements[0] / "status.json").read_text())
    assert status["attempts"] == 1  # run once, not recomputed for the second F_max


def test_extremes_are_sampled_at_k_over_f_and_k_plus_half_over_f(store):
    _, runs = store
    cfg, _, run_dir = runs[8e3]
    r = read_results(run_dir)
    f = cfg.loading.frequency
    n = 2 * cfg.loading.cycles + 1
    assert r["sample_time"].shape == (n,)
    expected = np.arange(n) * 0.5 / f
    dt = 1e-4  # far above the time step: instants are met to within half a step
    np.testing.assert_allclose(r["sample_time"], expected, atol=dt)
    np.testing.assert_array_equal(r["sample_is_max"], np.arange(n) % 2)
    # the recorded load signal is F_min at minima and F_max at maxima
    applied = r["force_applied"] - r["force_applied"][0] + 2 * cfg.loading.fmin
    np.testing.assert_allclose(applied[1::2], 2 * cfg.loading.fmax, rtol=1e-6)
    np.testing.assert_allclose(applied[0::2], 2 * cfg.loading.fmin, rtol=1e-6)


def test_force_balance_within_2_percent_at_peak_load(store):
    _, runs = store
    for cfg, _summary, run_dir in runs.values():
        r = read_results(run_dir)
        peak = r["sample_is_max"] == 1
        off = (r["force_contacts"][peak] - r["force_applied"][peak]) / r["force_applied"][peak]
        assert np.all(np.abs(off) < 0.02), off
        assert r["sample_contacts"][peak].min() > 0
        assert r["deflection_z"].shape == (len(r["sample_time"]), cfg.sleeper.stations)
        assert r["pressure"].shape[1] == cfg.loading.pressure_bins
        # the pressure integrates to the vertical contact force
        area = cfg.sleeper.length / cfg.loading.pressure_bins * cfg.sleeper.width
        np.testing.assert_allclose(r["pressure"].sum(axis=1) * area, r["force_contacts"], rtol=1e-9)


def test_higher_peak_load_gives_a_larger_elastic_stroke(store):
    """Within each cycle the sleeper goes down from minimum to maximum load and back: that
    stroke grows with the load amplitude F_max - F_min (a stiffer response would still be
    monotonic; the permanent settlement of one bed over two cycles is too noisy to rank)."""
    _, runs = store

    def stroke(run_dir):
        r = read_results(run_dir)
        s = 0.5 * (r["settlement_left"] + r["settlement_right"])
        return float(np.mean(s[1::2] - s[0:-1:2]))

    s6, s8 = stroke(runs[6e3][2]), stroke(runs[8e3][2])
    assert 0 < s6 < s8


def test_resume_during_cyclic_loading_equals_uninterrupted_run(store, tmp_path):
    root, runs = store
    cfg, _, ref_dir = runs[8e3]
    placed = root / f"placement-{run_id(cfg, 'placement')}"
    calls = {"n": 0}

    def interrupt(phase, t, t_end, steps, wall):
        calls["n"] += 1
        if phase == "cyclic" and calls["n"] > 15:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cyclic_load(cfg, tmp_path, placed, progress=interrupt, checkpoint_every=0.0)
    cyclic_load(cfg, tmp_path, placed)
    ref, _ = load_checkpoint(ref_dir / "checkpoint.h5")
    got, _ = load_checkpoint(tmp_path / "checkpoint.h5")
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(got.bodies, f), getattr(ref.bodies, f), err_msg=f)
    a, b = read_results(ref_dir), read_results(tmp_path)
    for k in ("sample_time", "deflection_z", "pressure", "settlement_left", "force_contacts"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_every_phase_reports_its_numerical_health_and_closes_its_energy_balance(store):
    _, runs = store
    _, summary, run_dir = runs[8e3]
    placed = phase_summary(next(run_dir.parent.glob("placement-*")))
    for h in (summary["health"], placed["health"]):
        assert 0 < h["dt"] <= h["dt_safety"] * h["dt_critical"] * (1 + 1e-12)
        assert h["dt_limiting_body"] >= 0
        assert 0 < h["peak_overlap_ratio"] < 0.3
        e = h["energy"]
        assert e["loads"] > 0 and e["damping"] > 0 and e["slip"] > 0
        assert abs(e["relative_error"]) < 0.01, e  # issue 7: closes within 1 %
    assert abs(summary["health"]["force_balance_error"]) < 0.02


def test_load_summary_accounts_for_its_stages_and_the_profile_shape(store):
    _, runs = store
    cfg, summary, run_dir = runs[8e3]
    stages = {row["name"]: row for row in summary["stages"]}
    assert set(stages) == {"start-loading", "cyclic"}
    # the cyclic stage simulates exactly the cycles, in steps of the run's time step
    cyclic = stages["cyclic"]
    assert cyclic["simulated_time"] == pytest.approx(cfg.loading.cycles / cfg.loading.frequency, rel=1e-3)
    assert cyclic["steps"] == pytest.approx(cyclic["simulated_time"] / summary["health"]["dt"], rel=0.05)
    assert summary["wall_time"] == pytest.approx(sum(row["wall_time"] for row in summary["stages"]))
    # CPU time per stage as well (the compute cost, whatever else the machine runs)
    assert summary["cpu_time"] == pytest.approx(sum(row["cpu_time"] for row in summary["stages"]))
    assert cyclic["cpu_time"] > 0
    # the W-shape numbers are the shape of the stored profile at the last peak
    from sleeperstudy.sleeper.profile_shape import w_shape

    r = read_results(run_dir)
    rx = 0.5 * cfg.sleeper.length - cfg.placement.railhead_offset
    shape = w_shape(r["deflection_x"], r["deflection_z"][-2], -rx, rx)
    assert summary["w_centre_rise_at_last_max"] == pytest.approx(shape["centre_rise"], abs=1e-12)
    assert summary["w_end_rise_at_last_max"] == pytest.approx(shape["end_rise"], abs=1e-12)


def test_the_floor_carries_the_bed_the_sleeper_and_the_railhead_loads(store):
    """Floor pressure at each extreme (scene.floor_pressure) times the floor area against the
    weight of ballast and sleeper plus the railhead loads. Not an identity: the side walls'
    friction holds part of the load while the bed is pressed and pushes down on it while it
    rebounds, and the extremes are not static; measured on this box 0.65-3 % above. The swing
    of the load between the extremes reaches the floor."""
    _, runs = store
    cfg, summary, run_dir = runs[8e3]
    r = read_results(run_dir)
    box = cfg.box
    nb = r["floor_x"].size
    floor_force = r["floor_pressure"].sum(axis=1) * (box.length / nb) * box.width
    ck, _ = load_checkpoint(run_dir / "checkpoint.h5")
    ballast = float(ck.bodies.mass[: ck.spheres.body.max() + 1].sum()) * 9.81
    total = ballast + r["force_applied"]  # force_applied: railhead loads plus sleeper weight
    # within 8 % at every extreme on an AMD machine's trajectory (docs/dem.md), 5 % on an Intel one
    np.testing.assert_allclose(floor_force, total, rtol=0.1)
    swing = floor_force[1::2].mean() - floor_force[0::2].mean()
    assert swing == pytest.approx(2 * (cfg.loading.fmax - cfg.loading.fmin), rel=0.05)
    assert summary["floor_pressure_peak_at_last_max"] == pytest.approx(r["floor_pressure"][-2].max())


def test_contacts_are_counted_three_ways_consistently(store):
    """Touching contacts >= those with a compressive normal force, and >= the stones touching
    (a stone touches with one or more of its spheres); under load more stones touch."""
    _, runs = store
    cfg, summary, run_dir = runs[8e3]
    r = read_results(run_dir)
    touching, loaded, stones = r["sample_contacts"], r["sample_contacts_loaded"], r["sample_contact_stones"]
    assert np.all(loaded <= touching) and np.all(stones <= touching)
    assert np.all(stones >= 1) and np.all(loaded >= 1)
    is_max = r["sample_is_max"] == 1
    assert stones[is_max].mean() > stones[~is_max].mean()
    assert summary["contact_stones_at_max"] == pytest.approx(stones[is_max].mean())
    assert summary["contacts_loaded_at_min"] == pytest.approx(loaded[~is_max].mean())


def test_peak_forces_sum_the_contacts_three_ways_at_the_next_peak(store):
    from sleeperstudy.tools.peak_forces import at_next_peak, next_peak

    root, runs = store
    cfg, _summary, run_dir = runs[8e3]
    with pytest.raises(ValueError, match="not cyclic"):  # a placement holds its load constant
        at_next_peak(next(root.glob("placement-*")))
    f = cfg.loading.frequency
    assert next_peak(0.0, f, 0.0) == (0.5 / f, 1)
    assert next_peak(0.5 / f, f, 0.0) == (0.5 / f, 1)  # on a peak: that peak
    assert next_peak(0.5 / f + 1e-9, f, 0.0)[1] == 2
    before = {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()}
    out = at_next_peak(run_dir)
    assert {p.name: p.read_bytes() for p in run_dir.iterdir() if p.is_file()} == before  # run untouched
    assert out["cycle"] == cfg.loading.cycles + 1  # the finished run ends at a minimum
    # the applied load as the load phase records it at its peaks: both railheads and the weight
    r = read_results(run_dir)
    # (the sample instants meet the peak to within half a step: 1e-6)
    assert out["applied"] == pytest.approx(r["force_applied"][r["sample_is_max"] == 1][-1], rel=1e-6)
    assert abs(out["fz_over_applied"] - 1.0) < 0.02  # equilibrium at the peak, as the load phase checks
    # |F| >= |F_n| and |F| >= F_z contact by contact, and friction is mobilised at the peak
    assert out["sum_abs_f"] > out["sum_abs_fn"] and out["sum_abs_f"] > out["sum_fz"]
    assert out["contacts"] > 0
    # every bin count shares out the same F_z: pressure x bin area sums to it
    area = cfg.sleeper.length * cfg.sleeper.width
    for n, b in out["bins"].items():
        assert len(b["pressure"]) == int(n) and len(b["seat_bins"]) == 2
        assert sum(b["pressure"]) * area / int(n) == pytest.approx(out["sum_fz"], rel=1e-12)
        assert b["peak_pressure"] == max(b["pressure"])
