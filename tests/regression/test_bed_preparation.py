"""Bed preparation (issue 3) on a tiny box: determinism, accounting, resume, statistics."""

import json
import os
import signal
from types import SimpleNamespace

import numpy as np
import pytest
from phase_configs import tiny_config

from sleeperstudy.config.models import RunConfig
from sleeperstudy.dem.state import P_DT
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.results import phase_summary
from sleeperstudy.protocols.bed import clump_count, prepare_bed, stages_for, template_for
from sleeperstudy.protocols.stop import StopRequested
from sleeperstudy.scene.bed_stats import porosity


@pytest.fixture(scope="module")
def beds(tmp_path_factory):
    root = tmp_path_factory.mktemp("beds")
    out = {}
    for name, seed in (("a", 1), ("b", 1), ("c", 2)):
        out[name] = (prepare_bed(tiny_config(seed), root / name), root / name)
    return out


def _state(run_dir):
    scene, _ = load_checkpoint(run_dir / "checkpoint.h5")
    return scene


def test_same_seed_gives_identical_bed_different_seed_differs(beds):
    a, b, c = (_state(beds[k][1]) for k in "abc")
    np.testing.assert_array_equal(a.bodies.pos, b.bodies.pos)
    np.testing.assert_array_equal(a.bodies.quat, b.bodies.quat)
    assert beds["a"][0]["porosity"] == beds["b"][0]["porosity"]
    assert a.bodies.pos.shape != c.bodies.pos.shape or not np.array_equal(a.bodies.pos, c.bodies.pos)


def test_mass_and_clump_count_are_accounted_through_trimming(beds):
    s, run_dir = beds["a"]
    cfg = tiny_config(1)
    assert s["clumps_rained"] == clump_count(cfg)
    assert s["removed_by_trimming"] > 0
    assert s["clumps"] == s["clumps_rained"] - s["removed_by_trimming"]
    assert s["mass"] == pytest.approx(s["clumps"] * template_for(cfg).mass, rel=1e-12)
    scene = _state(run_dir)
    assert scene.bodies.mass.size == s["clumps"]
    assert scene.spheres.radius.size == 3 * s["clumps"]


def test_bed_is_compacted_below_the_trim_height_and_at_rest(beds):
    s, run_dir = beds["a"]
    scene = _state(run_dir)
    # trimmed at the centres; the second compaction may lift a stone by a fraction of its size
    assert scene.bodies.pos[:, 2].max() <= 0.15 + 0.25 * 2 * (0.0196875 + 0.0163125) * 1.6
    assert 0.3 < s["porosity"] < 0.7  # a 0.3 m wide box of 6 cm stones: wall layers dominate
    ke = np.sum(0.5 * scene.bodies.mass * (scene.bodies.vel**2).sum(axis=1))
    assert ke / s["clumps"] < 1e-3  # J per clump, the small preset's settling scale
    assert s["coordination"] > 1.5  # sphere-sphere only; in a box this narrow many contacts are wall contacts
    saved = phase_summary(run_dir)  # result.h5 /summary, the one stored copy
    assert saved["clumps"] == s["clumps"]
    assert not (run_dir / "bed_summary.json").exists()


def test_resume_after_interruption_equals_uninterrupted_run(beds, tmp_path):
    ref = _state(beds["a"][1])
    calls = {"n": 0}

    def interrupt(phase, t, t_end, steps, wall):
        calls["n"] += 1
        if calls["n"] == 40:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        prepare_bed(tiny_config(1), tmp_path, progress=interrupt, checkpoint_every=0.0)
    assert (tmp_path / "resume.h5").exists()
    s = prepare_bed(tiny_config(1), tmp_path)
    assert s["resumed"]
    got = _state(tmp_path)
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(got.bodies, f), getattr(ref.bodies, f), err_msg=f)
    assert got.time == ref.time
    # the interrupted stage counts the steps done before the interruption too
    ref_steps = {st["name"]: st["steps"] for st in beds["a"][0]["stages"]}
    assert {st["name"]: st["steps"] for st in s["stages"]} == ref_steps
    assert s["steps"] == sum(ref_steps.values())


def test_sigterm_checkpoints_at_the_next_chunk_and_the_resumed_bed_equals_the_uninterrupted_one(beds, tmp_path):
    """A stop signal mid-stage loses no stepping: the checkpoint is written at the chunk where
    the signal came (no periodic checkpoint in between), the run stops with StopRequested, and
    the resumed bed is the uninterrupted one bit for bit."""
    ref = _state(beds["a"][1])
    seen = []

    def signal_at_call_40(phase, t, t_end, steps, wall):
        seen.append((phase, t))
        if len(seen) == 40:
            os.kill(os.getpid(), signal.SIGTERM)

    handler = signal.getsignal(signal.SIGTERM)
    with pytest.raises(StopRequested) as stopped:
        prepare_bed(tiny_config(1), tmp_path, progress=signal_at_call_40, checkpoint_every=1e9)
    assert stopped.value.signum == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is handler  # the default comes back after the phase
    assert len(seen) == 40  # stopped at that chunk, not later
    saved, meta = load_checkpoint(tmp_path / "resume.h5")
    stage, t_signal = seen[-1]
    # mid-stage, where the signal came (stage time t counts from the stage's start)
    assert json.loads(meta["stage"])["ctl"].get("t_start", 0.0) + t_signal == pytest.approx(saved.time, abs=1e-12)
    assert 0.0 < t_signal
    s = prepare_bed(tiny_config(1), tmp_path)
    assert s["resumed"]
    got = _state(tmp_path)
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(got.bodies, f), getattr(ref.bodies, f), err_msg=f)
    assert {st["name"]: st["steps"] for st in s["stages"]} == {st["name"]: st["steps"] for st in beds["a"][0]["stages"]}


def test_a_compaction_round_resumed_at_another_time_step_keeps_its_chunk_length(beds):
    """The plate controller acts where chunks end, so the chunk length is control state: a round
    resumed after the time step has moved on (it follows the contacts) must not take a length
    from the new step. (It did: the thesis bed 1 resumed in its first round on one machine went
    from 2240-step to 2290-step rows there and ended with 9035 clumps against 9037 unresumed.)"""
    d = tiny_config(1).model_dump()
    d["compaction"].update(plate_speed=0.01, free_speed=0.05)  # so the length is not the floor of 10
    cfg = RunConfig.model_validate(d)
    compaction = dict(stages_for(cfg))["compaction-1"]
    scene = _state(beds["a"][1])
    chunks = []
    job = SimpleNamespace(scene=scene, advance=lambda ctl, chunk, **kw: chunks.append(chunk))

    def cycles_from(ctl):  # the round from its plate cycles on (the plate is in)
        compaction(job, ctl)
        return ctl

    inserted = {"sub": 1, "z_start": 0.2, "cycle": 0, "down": True, "peak": []}
    ctl = cycles_from(dict(inserted))
    # the round's state as a checkpoint in its cycles holds it (JSON in the file)
    at_checkpoint = json.loads(json.dumps(ctl | {"sub": 1}))
    scene.params[P_DT] *= 0.8
    cycles_from(dict(inserted))  # a round that begins at the new step takes another length ...
    assert chunks[1] != chunks[0]
    cycles_from(at_checkpoint)  # ... a resumed one keeps its own
    assert chunks[2] == chunks[0]


def test_porosity_of_a_simple_cubic_packing_is_1_minus_pi_over_6():
    """Spheres of radius r on a cubic lattice of pitch 2r: solid fraction pi/6 exactly,
    also in a sampling box that cuts through spheres (cut at lattice mid-planes)."""
    r = 0.01
    n = 10
    g = (np.arange(n) + 0.5) * 2 * r
    pos = np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
    rad = np.full(len(pos), r)
    L = n * 2 * r
    assert porosity(pos, rad, (0, 0, 0), (L, L, L), r / 12) == pytest.approx(1 - np.pi / 6, abs=1e-12)
    # a box through sphere centres: each cut sphere contributes the same fraction
    cut = porosity(pos, rad, (g[1], g[1], g[1]), (g[-2], g[-2], g[-2]), r / 20)
    assert cut == pytest.approx(1 - np.pi / 6, abs=3e-3)


def test_every_bed_stage_closes_its_energy_balance_within_1_percent(beds):
    """Issue 7 on the tiny bed: each stage's work against stored plus dissipated energy,
    including the material switch (its interval starts from the contacts evaluated with the
    new material; before that fix the stage showed +1.0 %, a 30 GPa small bed 15.7 %)."""
    s, _ = beds["a"]
    stages = s["health"]["energy_stages"]
    assert {"settle", "vibration", "material", "final-relax"} <= set(stages)
    for name, b in stages.items():
        assert abs(b["relative_error"]) < 0.01, (name, b)
    assert abs(s["health"]["energy"]["relative_error"]) < 0.01


def test_stage_times_add_up_to_the_simulated_time(beds):
    """Stages with several stepping intervals (vibration: bursts and relaxations) count every
    interval; the rainfall itself does not step."""
    s, _ = beds["a"]
    cfg = tiny_config(1)
    stages = {st["name"]: st for st in s["stages"]}
    assert sum(st["simulated_time"] for st in s["stages"]) == pytest.approx(s["simulated_time"], abs=1e-6)
    r = cfg.rainfall
    vib = r.vib_bursts * r.vib_burst_time + (r.vib_bursts - 1) * r.vib_relax
    assert stages["vibration"]["simulated_time"] >= vib - 1e-6
