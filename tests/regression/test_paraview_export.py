"""ParaView export of whole runs (issue 20) on the tiny box: frames at every sampling instant,
read back from the XDMF + HDF5 files equal to the run's own state, results unchanged by frames,
frames of a resumed run, bad input as one line."""

import h5py
import numpy as np
import pytest
from phase_configs import tiny_config
from typer.testing import CliRunner
from xdmf_reader import read_xdmf_series

from sleeperstudy.cli.app import app
from sleeperstudy.cli.phase_cmds import run_phase
from sleeperstudy.config.models import RunConfig
from sleeperstudy.errors import ResultsError
from sleeperstudy.io.checkpoint import load_checkpoint
from sleeperstudy.io.frame_views import BALLAST
from sleeperstudy.io.frames import frame_indices, read_frame
from sleeperstudy.io.timeseries import read_group
from sleeperstudy.protocols.bed import stages_for
from sleeperstudy.protocols.loading import cyclic_load
from sleeperstudy.sleeper.persist import model_from_extra
from sleeperstudy.study.export import export_paraview


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    root = tmp_path_factory.mktemp("store")
    cfg = RunConfig.model_validate(tiny_config(1).model_dump() | dict(frames=True))
    _, key = run_phase("load", cfg, root, quiet=True)
    runs = {p.name.split("-")[0]: p for p in root.iterdir()}
    return cfg, runs, key


def _sleeper_nodes(checkpoint):
    scene, meta = load_checkpoint(checkpoint)
    return model_from_extra(meta["extra"]).node_positions(scene.bodies)


def test_frames_are_stored_at_every_load_extreme_and_every_stage_end(store):
    cfg, runs, _ = store
    n = 2 * cfg.loading.cycles + 1
    load = runs["load"] / "result.h5"
    assert frame_indices(load) == list(range(n))
    t0 = read_group(load, "static")["t0"][0]
    times = np.array([read_frame(load, k)[1] for k in range(n)]) - t0
    np.testing.assert_allclose(times, read_group(load, "samples")["sample_time"], rtol=0, atol=1e-12)
    assert read_frame(load, 1)[2] == "cycle 0 max"
    bed = runs["bed"] / "result.h5"
    assert [read_frame(bed, k)[2] for k in frame_indices(bed)] == [name for name, _ in stages_for(cfg)]
    assert len(frame_indices(runs["placement"] / "result.h5")) == 4


def test_exported_load_run_reads_back_as_the_run_state_to_round_off(store, tmp_path):
    _, runs, _ = store
    out = export_paraview(runs["load"], tmp_path / "pv")
    spheres = read_xdmf_series(out["xdmf"]["spheres"])
    contacts = read_xdmf_series(out["xdmf"]["contacts"])
    sleeper = read_xdmf_series(out["xdmf"]["sleeper"])
    assert len(spheres) == len(contacts) == len(sleeper) == len(out["frames"]) == out["stored_frames"]
    # the run ends at its last extreme: the last frame is the final checkpoint
    scene, _ = load_checkpoint(runs["load"] / "checkpoint.h5")
    last = spheres[-1]
    np.testing.assert_array_equal(last["points"], scene.spheres.pos)
    np.testing.assert_array_equal(last["data"]["radius"][0], scene.spheres.radius)
    np.testing.assert_array_equal(last["data"]["clump"][0], scene.spheres.body)
    # sphere-sphere lines: one per touching pair, |force| split without loss
    p = scene.pairs
    rows = p.start[scene.spheres.radius.size]
    touching = p.overlap[:rows] > 0
    lines = contacts[-1]
    ballast = lines["data"]["kind"][0] == BALLAST
    assert ballast.sum() == touching.sum()
    fn, ft = lines["data"]["normal_force"][0][ballast], lines["data"]["tangential_force"][0][ballast]
    np.testing.assert_allclose(np.hypot(fn, ft), np.linalg.norm(p.force[:rows][touching], axis=1), rtol=1e-12)
    np.testing.assert_array_equal(lines["data"]["overlap"][0][ballast], p.overlap[:rows][touching])
    assert (fn > 0).mean() > 0.9  # ballast contacts are compressive (a few barely-touching pairs aside)
    # sleeper displacement from the placed state (the placement's final state)
    placed = _sleeper_nodes(runs["placement"] / "checkpoint.h5")
    np.testing.assert_array_equal(sleeper[0]["data"]["displacement"][0], np.zeros_like(placed))
    np.testing.assert_allclose(
        sleeper[-1]["data"]["displacement"][0], _sleeper_nodes(runs["load"] / "checkpoint.h5") - placed, atol=1e-15
    )


def test_facet_pressure_integrates_to_the_normal_contact_force(store):
    _, runs, _ = store
    arrays, _, _ = read_frame(runs["load"] / "result.h5", 1)  # first peak
    with h5py.File(runs["load"] / "result.h5", "r") as f:
        nodes, facets = f["frames/static/node_body"][()], f["frames/static/facets"][()]
    pos = arrays["body_pos"][nodes]
    a, b, c = (pos[facets[:, k]] for k in range(3))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    normal = np.einsum("ij,ij->i", arrays["sleeper_contact_force"], arrays["sleeper_contact_normal"])
    assert normal.size > 0
    np.testing.assert_allclose((arrays["facet_pressure"] * area).sum(), normal.sum(), rtol=1e-12)


def test_frames_leave_the_results_bit_identical_and_default_files_without_them(store, tmp_path):
    cfg, runs, _ = store
    plain = tmp_path / "plain"
    cyclic_load(tiny_config(1), plain, runs["placement"])
    for group in ("series", "samples", "static"):
        framed, unframed = read_group(runs["load"] / "result.h5", group), read_group(plain / "result.h5", group)
        assert framed.keys() == unframed.keys()
        for name in framed:
            np.testing.assert_array_equal(framed[name], unframed[name], err_msg=f"{group}/{name}")
    with h5py.File(plain / "result.h5", "r") as f:
        assert "frames" not in f
    # a run without frames exports its final state as one frame
    out = export_paraview(plain, tmp_path / "pv")
    assert out["stored_frames"] == 0 and len(out["frames"]) == 1
    scene, _ = load_checkpoint(plain / "checkpoint.h5")
    np.testing.assert_array_equal(read_xdmf_series(out["xdmf"]["spheres"])[0]["points"], scene.spheres.pos)


def test_a_load_run_resumed_mid_cycle_stores_the_frames_of_an_uninterrupted_one(store, tmp_path):
    cfg, runs, _ = store
    calls = {"n": 0}

    def interrupt(phase, t, t_end, steps, wall):  # about 20 chunks per half period
        calls["n"] += 1
        if phase == "cyclic" and calls["n"] > 30:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cyclic_load(cfg, tmp_path, runs["placement"], progress=interrupt, checkpoint_every=0.0)
    assert frame_indices(tmp_path / "result.h5") == [0, 1]
    cyclic_load(cfg, tmp_path, runs["placement"])
    reference = runs["load"] / "result.h5"
    assert frame_indices(tmp_path / "result.h5") == frame_indices(reference)
    for k in frame_indices(reference):
        want, got = read_frame(reference, k)[0], read_frame(tmp_path / "result.h5", k)[0]
        assert want.keys() == got.keys()
        for name in want:
            np.testing.assert_array_equal(got[name], want[name], err_msg=f"frame {k} {name}")


def test_a_load_carried_unfinished_with_cut_frames_resumes_to_the_uninterrupted_results(store, tmp_path):
    """`archive --checkpoints` carries a load stopped mid-run with its frames cut to the
    sleeper's part (a thesis-scale load: about 1 MB instead of up to 70); resumed from that copy
    it ends with the uninterrupted run's state and samples, its earlier frames cut and the later
    ones whole."""
    from sleeperstudy.io.results import read_results
    from sleeperstudy.io.thin import KEPT_FRAME_ARRAYS
    from sleeperstudy.study.archive import _carry_unfinished

    cfg, runs, _ = store
    calls = {"n": 0}

    def interrupt(phase, t, t_end, steps, wall):
        calls["n"] += 1
        if phase == "cyclic" and calls["n"] > 30:
            raise KeyboardInterrupt

    stopped, carried = tmp_path / "stopped", tmp_path / "carried"
    with pytest.raises(KeyboardInterrupt):
        cyclic_load(cfg, stopped, runs["placement"], progress=interrupt, checkpoint_every=0.0)
    _carry_unfinished(stopped, carried)
    cyclic_load(cfg, carried, runs["placement"])
    ref, _ = load_checkpoint(runs["load"] / "checkpoint.h5")
    got, _ = load_checkpoint(carried / "checkpoint.h5")
    for f in ("pos", "vel", "quat", "angmom"):
        np.testing.assert_array_equal(getattr(got.bodies, f), getattr(ref.bodies, f), err_msg=f)
    a, b = read_results(runs["load"]), read_results(carried)
    for k in ("sample_time", "deflection_z", "pressure", "settlement_left", "force_contacts"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    reference, result = runs["load"] / "result.h5", carried / "result.h5"
    assert frame_indices(result) == frame_indices(reference)
    for k in frame_indices(reference):
        want, got_frame = read_frame(reference, k)[0], read_frame(result, k)[0]
        keys = {n for n in want if n in KEPT_FRAME_ARRAYS} if k < 2 else set(want)  # frames 0, 1 were carried
        assert set(got_frame) == keys, k
        for name in keys:
            np.testing.assert_array_equal(got_frame[name], want[name], err_msg=f"frame {k} {name}")
    # ParaView gets the whole frames and is told which were cut; asking for a cut one is one line
    (carried / "status.json").write_text('{"state": "done"}')  # as `run` marks it; here the phase ran alone
    out = export_paraview(carried, tmp_path / "pv")
    assert [f["frame"] for f in out["frames"]] == frame_indices(reference)[2:] and out["cut_frames"] == [0, 1]
    with pytest.raises(ResultsError, match=r"frame 1 -- the ballast of frames 0\.\.1 was cut"):
        export_paraview(carried, tmp_path / "pv1", frame=1)


def test_cli_thins_with_every_and_bad_input_is_one_line(store, tmp_path):
    _, runs, _ = store
    runner = CliRunner()
    ok = runner.invoke(app, ["export-paraview", str(runs["load"]), "--every", "2", "--out", str(tmp_path), "--json"])
    assert ok.exit_code == 0, ok.output
    assert '"label": "cycle 1 min"' in ok.output and '"label": "cycle 0 max"' not in ok.output
    for args, says in (
        ([str(runs["load"]), "--frame", "99"], "frame 99 -- out of range; this run has frames 0..4"),
        ([str(tmp_path / "load-nope")], "no such run folder"),
        ([str(tmp_path)], "is not finished"),
    ):
        bad = runner.invoke(app, ["export-paraview", *args])
        assert bad.exit_code == 2, bad.output
        assert len(bad.output.strip().splitlines()) == 1 and says in bad.output, bad.output


def test_pressure_rebinned_from_frames_equals_the_runs_own_bins(store):
    """report.rebin bins the frames' contacts as the run bins its own pressure: with the run's
    bin count it gives the stored pressure at every extreme; finer bins keep the total force."""
    from sleeperstudy.report.rebin import extremes_from_frames, rebin_runs

    cfg, runs, _ = store
    s = cfg.sleeper
    own = read_group(runs["load"] / "result.h5", "samples")
    ext = extremes_from_frames(runs["load"], s.length, s.width, cfg.loading.pressure_bins)
    np.testing.assert_allclose(ext["pressure"], own["pressure"], rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(ext["is_max"], own["sample_is_max"] == 1)
    fine = extremes_from_frames(runs["load"], s.length, s.width, 26)
    total = lambda e, n: e["pressure"].sum(axis=1) * (s.length / n) * s.width  # noqa: E731
    np.testing.assert_allclose(total(fine, 26), total(ext, cfg.loading.pressure_bins), rtol=1e-12)
    rows = rebin_runs([("tiny", runs["load"], cfg)], [20, 26])
    assert [r["bins"] for r in rows] == [20, 26]
    assert rows[0]["maxima"] == cfg.loading.cycles
    assert 0.0 <= rows[0]["railhead_peak_share"] <= 1.0
    assert rows[0]["left_peak"] >= rows[0]["left_railhead_bin"]


def test_force_sums_from_frames_give_the_runs_own_balance_and_magnitudes_above_it(store):
    """report.force_sums from the frames: the vertical sum over the applied load is the run's
    own force balance (its samples, 1e-12), and each contact's |F| >= |F_n| >= 0 makes the
    magnitude sums bound the vertical one from above."""
    from sleeperstudy.report.force_sums import frame_sums, magnitude_rows

    cfg, runs, _ = store
    own = read_group(runs["load"] / "result.h5", "samples")
    f = frame_sums(runs["load"])
    np.testing.assert_allclose(f["sum_fz"], own["force_contacts"], rtol=1e-12)
    np.testing.assert_array_equal(f["applied"], own["force_applied"])
    assert np.all(f["contacts"] > 0) and np.all(f["sum_abs_f"] >= f["sum_abs_fn"] - 1e-9)
    assert np.all(f["sum_abs_fn"] >= f["sum_fz"] - 1e-9)
    (row,) = magnitude_rows([("tiny", runs["load"], cfg)])
    last = int(np.flatnonzero(f["is_max"])[-1])
    assert row["sum_fz_excess_max_last"] == pytest.approx(own["force_contacts"][last] / own["force_applied"][last] - 1)
    assert row["maxima"] == cfg.loading.cycles and row["sum_abs_f_excess_max_mean"] >= row["sum_fz_excess_max_mean"]
