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
