"""The single-sleeper push test (issue 18 item 1, docs/lateral.md) on the tiny box widened for a
crib: crib filling, the push's force balance, the record, resume, the report and the ids."""

import shutil

import numpy as np
import pytest
from phase_configs import tiny_config, tiny_lateral_config

from sleeperstudy.cli.phase_cmds import run_phase
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.results import read_results
from sleeperstudy.protocols.lateral import push_test, sleeper_box
from sleeperstudy.report.lateral import lateral_report
from sleeperstudy.sleeper.persist import model_from_extra
from sleeperstudy.study.graph import run_id


@pytest.fixture(scope="module")
def pushed(tmp_path_factory):
    root = tmp_path_factory.mktemp("store")
    cfg = tiny_lateral_config(1)
    summary, key = run_phase("lateral", cfg, root, quiet=True)
    return root, cfg, summary, root / key


def test_push_force_balances_the_contact_forces_along_the_axis(pushed):
    """Every node is driven along x, so the drive's force (minus the nodes' total x force: links,
    contacts, loads) is the ballast's resistance (minus the sum of the x contact forces): the
    links cancel pairwise and the loads are vertical. Tolerance: 1e-9 of the peak (round-off)."""
    _, _, summary, run_dir = pushed
    r = read_results(run_dir)
    scale = np.abs(r["push_force"]).max()
    assert scale > 10.0  # a real resistance, not zeros
    np.testing.assert_allclose(r["push_force"], r["resistance"], rtol=0, atol=1e-9 * scale)
    parts = r["resistance_base"] + r["resistance_crib"] + r["resistance_shoulder"]
    np.testing.assert_allclose(parts, r["resistance"], rtol=0, atol=1e-9 * scale)
    assert abs(summary["force_balance_offset"]) < 1e-9
    shares = [summary[f"share_{k}"] for k in ("base", "crib", "shoulder")]
    assert abs(sum(shares) - 1.0) < 1e-12
    assert summary["resistance_at"] > 0


def test_push_is_displacement_controlled_up_to_the_travel(pushed):
    _, cfg, summary, run_dir = pushed
    lat = cfg.lateral
    r = read_results(run_dir)
    assert 150 <= r["push_time"].size <= 201
    # the driven nodes move at exactly the prescribed speed
    np.testing.assert_allclose(r["push_displacement"], lat.speed * r["push_time"], atol=1e-12)
    assert summary["push_displacement_end"] == pytest.approx(lat.travel, rel=0.02)
    assert np.all(np.diff(r["push_displacement"]) > 0)


def test_crib_and_shoulders_are_filled_up_to_the_sleeper_top_and_not_over_it(pushed):
    _, cfg, summary, run_dir = pushed
    assert summary["crib_clumps"] > 50 and summary["crib_rained"] >= summary["crib_clumps"]
    scene, meta = load_checkpoint(run_dir / "checkpoint.h5")
    model = model_from_extra(meta["extra"])
    hl, hw, _, z_top = sleeper_box(scene, model)
    assert summary["crib_level"] == pytest.approx(z_top, abs=2e-3)  # the sleeper hardly moved
    has = np.diff(scene.bodies.first_sphere) > 0
    pos = scene.bodies.pos
    over = has & (np.abs(pos[:, 0]) < hl) & (np.abs(pos[:, 1]) < hw) & (pos[:, 2] > z_top - model.mesh.radius)
    assert not over.any()  # no stone rests on the top face
    # crib and shoulder stones touch the sleeper: side and end face contacts during the push
    r = read_results(run_dir)
    assert r["contacts_crib"].max() > 0 and r["contacts_shoulder"].max() > 0
    # the crib's material row was switched to the ballast's
    np.testing.assert_allclose(scene.mats[-1, :3], [cfg.ballast.E, cfg.ballast.nu, cfg.ballast.mu])


def test_energy_balance_closes_with_the_drive_work(pushed):
    _, _, summary, _ = pushed
    e = summary["health"]["energy"]
    assert abs(e["relative_error"]) < 0.01, e
    # the crib's material update starts its interval from the contacts evaluated anew, sleeper included
    assert summary["health"]["energy_error_worst_stage"] < 0.01, summary["health"]["energy_stages"]


def test_resume_during_the_push_equals_the_uninterrupted_run(pushed, tmp_path):
    root, cfg, _, ref_dir = pushed
    placed = root / f"placement-{run_id(cfg, 'placement')}"
    calls = {"n": 0}

    def interrupt(stage, t, t_end, steps, wall):  # a third of the way into the push
        calls["n"] += stage == "push"
        if calls["n"] > 60:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        push_test(cfg, tmp_path, placed, progress=interrupt, checkpoint_every=0.0)
    push_test(cfg, tmp_path, placed)
    ref, _ = load_checkpoint(ref_dir / "checkpoint.h5")
    got, _ = load_checkpoint(tmp_path / "checkpoint.h5")
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(got.bodies, f), getattr(ref.bodies, f), err_msg=f)
    a, b = read_results(ref_dir), read_results(tmp_path)
    for k in ("push_time", "push_force", "push_displacement", "resistance_crib"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


class _Stop(Exception):
    pass


def test_a_push_resumed_at_another_time_step_keeps_its_chunk_length(pushed, tmp_path, monkeypatch):
    """Rows and the drive's work are taken where chunks end, so the push's chunk length is
    control state: a push resumed after the time step moved (it follows the contacts) keeps the
    length it began with. The control: the same resume without the saved length takes another."""
    from sleeperstudy.dem.state import P_DT
    from sleeperstudy.protocols.job import Job

    root, cfg, _, _ = pushed
    placed = root / f"placement-{run_id(cfg, 'placement')}"
    calls, chunks, resumed = {"n": 0}, [], {"forget": False}
    advance, try_resume = Job.advance, Job.try_resume

    def recording_advance(self, ctl, *a, chunk=2000, **kw):
        if "chunk_push" in ctl:  # the push stage: its chunk is what this test is about
            chunks.append(chunk)
            if resumed.get("done"):
                raise _Stop  # the resumed push's length is known: no need to run it
        return advance(self, ctl, *a, chunk=chunk, **kw)

    def resume_at_a_smaller_step(self):
        found = try_resume(self)
        if found:
            self.scene.params[P_DT] *= 0.8
            if resumed["forget"]:
                self.ctl.pop("chunk_push")
            resumed["done"] = True
        return found

    def interrupt(stage, t, t_end, steps, wall):  # a few chunks into the push
        calls["n"] += stage == "push"
        if calls["n"] > 3:
            raise KeyboardInterrupt

    monkeypatch.setattr(Job, "advance", recording_advance)
    monkeypatch.setattr(Job, "try_resume", resume_at_a_smaller_step)
    with pytest.raises(KeyboardInterrupt):
        push_test(cfg, tmp_path / "a", placed, progress=interrupt, checkpoint_every=0.0)
    shutil.copytree(tmp_path / "a", tmp_path / "b")
    with pytest.raises(_Stop):
        push_test(cfg, tmp_path / "a", placed)
    resumed.update(forget=True, done=False)
    with pytest.raises(_Stop):
        push_test(cfg, tmp_path / "b", placed)
    began, kept, recomputed = chunks
    assert kept == began
    assert recomputed != began  # the test can fail: a length taken anew differs


def test_the_push_test_shares_the_bed_and_placement_of_the_cyclic_runs(pushed):
    root, cfg, _, _ = pushed
    plain = tiny_lateral_config(1).model_copy(update={"lateral": None})
    assert run_id(plain, "bed") == run_id(cfg, "bed")
    assert run_id(plain, "placement") == run_id(cfg, "placement")
    assert run_id(plain, "load") == run_id(cfg, "load")  # the block changes nothing in a load
    assert len(list(root.glob("placement-*"))) == 1


def test_report_draws_the_curve_and_tabulates_the_shares(pushed, tmp_path):
    _, _, _, run_dir = pushed
    out = lateral_report([("bed 1, 0 kN", read_results(run_dir))], tmp_path)
    assert (tmp_path / "lateral.png").stat().st_size > 1000
    md = (tmp_path / "lateral.md").read_text()
    assert "| bed 1, 0 kN |" in md and "Le Pen & Powrie 2011" in md
    assert out["runs"]["bed 1, 0 kN"]["resistance_at"] > 0


def test_push_without_crib_rains_nothing(tmp_path):
    """The crib off: the stages are skipped and the push runs on the bare bed (the tiny box
    without widening: crib strips too narrow for a stone would be left out anyway)."""
    d = tiny_config(1).model_dump()
    d["lateral"] = dict(crib=False, speed=0.05, travel=0.2e-3, resistance_at=0.1e-3, load_ramp_time=0.01,
                        hold_time=0.0)  # fmt: skip
    from sleeperstudy.config.models import RunConfig

    cfg = RunConfig.model_validate(d)
    summary, key = run_phase("lateral", cfg, tmp_path, quiet=True)
    assert summary["crib_clumps"] == 0 and summary["crib_level"] is None
    r = read_results(tmp_path / key)
    assert r["contacts_crib"].max() == 0 and r["push_force"].size >= 20  # chunks of 10 steps: 40 records


def test_study_report_of_push_tests_reads_the_store(pushed, tmp_path):
    """``sleeperstudy report`` on a study of push tests: lateral.png and lateral.md from the
    finished lateral runs of its graph (cli.study_cmds._lateral_report)."""
    from sleeperstudy.cli.study_cmds import _lateral_report
    from sleeperstudy.study.graph import build_graph
    from sleeperstudy.study.store import StoreView

    root, cfg, summary, _ = pushed
    graph = build_graph([({"seed": 1}, cfg)])
    assert graph.counts() == {"bed": 1, "placement": 1, "load": 0, "lateral": 1}
    out = _lateral_report(graph, StoreView([root]), tmp_path)
    assert list(out["runs"]) == ["bed 1, 0 kN"]
    assert out["runs"]["bed 1, 0 kN"]["resistance_at"] == summary["resistance_at"]
    assert (tmp_path / "lateral.png").exists() and (tmp_path / "lateral.md").exists()
