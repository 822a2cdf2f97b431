"""Resuming a checkpoint written by an older version of the models (protocols.job)."""

import json

import numpy as np
import pytest

from sleeperstudy.config.models import preset
from sleeperstudy.errors import SleeperstudyError
from sleeperstudy.protocols import job as protocol
from sleeperstudy.protocols.job import Job, same_phase_config
from sleeperstudy.scene.assemble import make_bodies, make_spheres, make_walls
from sleeperstudy.scene.engine import make_params, new_scene


def _json(cfg) -> str:
    return cfg.model_dump_json()


def test_a_field_added_since_the_checkpoint_takes_its_default():
    cfg = preset("small")
    old = json.loads(_json(cfg))
    del old["placement"]["railhead_shares"]  # as a checkpoint written before the field existed
    saved = json.dumps(old)
    for phase in ("bed", "placement", "load"):
        assert same_phase_config(saved, _json(cfg), phase)


def test_only_the_fields_a_phase_depends_on_must_match():
    cfg = preset("small")
    d = cfg.model_dump()
    d["loading"]["fmax"] = 50e3
    other = type(cfg).model_validate(d)
    assert same_phase_config(_json(cfg), _json(other), "bed")
    assert same_phase_config(_json(cfg), _json(other), "placement")  # ramps to F_min only
    assert not same_phase_config(_json(cfg), _json(other), "load")
    d["ballast"]["E"] = 1e9
    assert not same_phase_config(_json(cfg), _json(type(cfg).model_validate(d)), "bed")
    assert not same_phase_config("{not json", _json(cfg), "bed")


def test_a_mid_stage_checkpoint_without_an_energy_start_resumes(tmp_path, monkeypatch):
    """A stage checkpointed before the energy ledger existed has no ctl['e_start']: its
    balance starts where the run resumes instead of failing at the end of the stage."""
    c = np.array([[0.0, 0.0, 0.02]])
    b = make_bodies(c, np.full(1, 0.1), np.full((1, 3), 1.6e-5), first_sphere=np.arange(2))
    s = make_spheres(np.arange(1), np.zeros((1, 3)), np.full(1, 0.02), np.zeros(1, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0]])
    scene = new_scene(b, s, make_walls([], 1), mats, make_params())
    job = Job(tmp_path, "bed", _json(preset("small")))
    job.scene = scene
    job.stage_name = "settle"
    ctl = {"t_end": scene.time + 1e-4, "t_start": scene.time, "next_sample": scene.time}
    monkeypatch.setattr(protocol.engine, "run", lambda sc, duration, chunk, on_chunk: None)
    job.advance(ctl, chunk=10)
    assert "settle" in job.stage_energy and "e_start" not in ctl
    assert job.health()["energy"]["relative_error"] == pytest.approx(0.0, abs=1e-12)


def test_a_checkpoint_of_another_configuration_is_a_one_line_project_error(tmp_path):
    """Resuming over another configuration's checkpoint stops with the project's error (the
    CLI prints it as one line), which is still a RuntimeError for older callers."""
    c = np.array([[0.0, 0.0, 0.02]])
    b = make_bodies(c, np.full(1, 0.1), np.full((1, 3), 1.6e-5), first_sphere=np.arange(2))
    s = make_spheres(np.arange(1), np.zeros((1, 3)), np.full(1, 0.02), np.zeros(1, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0]])
    cfg = preset("small")
    job = Job(tmp_path, "bed", _json(cfg))
    job.scene = new_scene(b, s, make_walls([], 1), mats, make_params())
    job.save(1, {})
    d = cfg.model_dump()
    d["ballast"]["E"] = 1e9
    other = Job(tmp_path, "bed", _json(type(cfg).model_validate(d)))
    with pytest.raises(SleeperstudyError, match="written for another configuration") as err:
        other.try_resume()
    assert isinstance(err.value, RuntimeError)


def test_a_mid_stage_checkpoint_from_before_the_plastic_ledger_resumes(tmp_path, monkeypatch):
    """A stage begun before the ledger had its plastic entry (a thesis bed resumed under the
    CDM-era code failed with KeyError 'plastic' when the stage ended): the entry counts from
    zero, as the loader pads the old params with zeros."""
    c = np.array([[0.0, 0.0, 0.02]])
    b = make_bodies(c, np.full(1, 0.1), np.full((1, 3), 1.6e-5), first_sphere=np.arange(2))
    s = make_spheres(np.arange(1), np.zeros((1, 3)), np.full(1, 0.02), np.zeros(1, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0]])
    scene = new_scene(b, s, make_walls([], 1), mats, make_params())
    job = Job(tmp_path, "bed", _json(preset("small")))
    job.scene = scene
    job.stage_name = "compaction-1"
    old_start = job.energy_snapshot(scene)
    del old_start["plastic"]
    old_start["damping"] = -2.5  # the ledger had moved before the checkpoint
    ctl = {"t_end": scene.time + 1e-4, "t_start": scene.time, "next_sample": scene.time, "e_start": old_start}
    monkeypatch.setattr(protocol.engine, "run", lambda sc, duration, chunk, on_chunk: None)
    job.advance(ctl, chunk=10)
    done = job.stage_energy["compaction-1"]
    assert done["plastic"] == 0.0 and done["damping"] == 2.5


def _one_sphere_job(tmp_path, stage):
    c = np.array([[0.0, 0.0, 0.02]])
    b = make_bodies(c, np.full(1, 0.1), np.full((1, 3), 1.6e-5), first_sphere=np.arange(2))
    s = make_spheres(np.arange(1), np.zeros((1, 3)), np.full(1, 0.02), np.zeros(1, np.int64))
    mats = np.array([[30e9, 0.2, 0.45, 2660.0]])
    job = Job(tmp_path, "bed", _json(preset("small")))
    job.scene = new_scene(b, s, make_walls([], 1), mats, make_params())
    job.stage_name = stage
    return job


def _busy(seconds):
    """A stand-in for the step loop that spends ``seconds`` of CPU time."""
    import time

    def run(sc, duration, chunk, on_chunk):
        t0 = time.process_time()
        while time.process_time() - t0 < seconds:
            pass

    return run


def test_a_stage_counts_its_cpu_time_across_a_mid_stage_checkpoint(tmp_path, monkeypatch):
    """CPU time accrues per stage like the wall time, including what the process before a
    mid-stage checkpoint spent (ctl['cpu_before'])."""
    job = _one_sphere_job(tmp_path, "settle")
    sc = job.scene
    ctl = {"t_end": sc.time + 1e-4, "t_start": sc.time, "next_sample": sc.time, "wall_before": 3.0, "cpu_before": 2.0}
    monkeypatch.setattr(protocol.engine, "run", _busy(0.05))
    job.advance(ctl, chunk=10)
    cpu = job.stage_cpu_time("settle")
    assert 2.05 <= cpu < 2.05 + 1.0 and job.cpu_time() == cpu
    assert job.stage_rows(["settle"])[0]["cpu_time"] == cpu
    assert job.stage_wall["settle"] >= 3.0 + 0.05 - 1e-3  # busy for 0.05 s of CPU: at least that of wall
    # saved and resumed: the count carries over
    job.save(1, {})
    again = Job(tmp_path, "bed", _json(preset("small")))
    assert again.try_resume() and again.stage_cpu_time("settle") == cpu


def test_cpu_time_is_none_for_a_stage_begun_before_it_was_counted(tmp_path, monkeypatch):
    """A mid-stage checkpoint of an older version has wall_before but no cpu_before: that stage's
    CPU time is unknown (None), and so the phase's, rather than a figure that leaves part out."""
    job = _one_sphere_job(tmp_path, "compaction-1")
    sc = job.scene
    ctl = {"t_end": sc.time + 1e-4, "t_start": sc.time, "next_sample": sc.time, "wall_before": 3.0}
    monkeypatch.setattr(protocol.engine, "run", _busy(0.01))
    job.advance(ctl, chunk=10)
    assert job.stage_cpu_time("compaction-1") is None and job.cpu_time() is None
    assert job.stage_rows(["compaction-1"])[0]["cpu_time"] is None
    # a checkpoint whose finished stages carry no CPU time at all (written before it was counted)
    fresh = _one_sphere_job(tmp_path / "old", "settle")
    fresh.stage_wall = {"settle": 10.0}
    fresh.save(1, {})
    scene, meta = protocol.load_checkpoint(fresh.run_dir / protocol.RESUME_FILE)
    info = json.loads(meta["stage"])
    del info["cpu"], info["cpu_unknown"]  # as an older version wrote it
    meta["stage"] = json.dumps(info)
    monkeypatch.setattr(protocol, "load_checkpoint", lambda path: (scene, meta))
    old = Job(tmp_path / "old", "bed", _json(preset("small")))
    assert old.try_resume() and old.stage_cpu_time("settle") is None and old.cpu_time() is None
