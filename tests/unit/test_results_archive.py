"""Results archives (``sleeperstudy archive``): a thinned result file keeps every array the
report reads; a report from an archive, or from a store and an archive that each hold part of
the runs, is the report of the whole store; a run never writes into an archive."""

from __future__ import annotations

import json
import shutil
import socket
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest
import typer
import xarray as xr
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402
from test_frames import _frame, _static  # noqa: E402

from sleeperstudy.cli import study_cmds  # noqa: E402
from sleeperstudy.errors import ResultsError  # noqa: E402
from sleeperstudy.io.frames import frame_indices, read_frame, write_frame, write_frame_static  # noqa: E402
from sleeperstudy.io.thin import KEPT_FRAME_ARRAYS, copy_thinned  # noqa: E402
from sleeperstudy.io.timeseries import append_rows, write_static, write_summary  # noqa: E402
from sleeperstudy.report.rebin import extremes_from_frames  # noqa: E402
from sleeperstudy.study.export import check_finished  # noqa: E402

STUDY = str(Path(__file__).parents[2] / "studies" / "quick.toml")


def _datasets(path: Path, skip_frames: bool) -> dict[str, np.ndarray]:
    out: dict[str, np.ndarray] = {}
    with h5py.File(path, "r") as f:
        f.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return {k: v for k, v in out.items() if not (skip_frames and k.startswith("frames/0"))}


def test_a_thinned_result_keeps_all_but_the_ballast_of_its_frames(tmp_path):
    src, dst = tmp_path / "result.h5", tmp_path / "thin.h5"
    rng = np.random.default_rng(5)
    append_rows(src, "series", {"time": np.arange(50) * 1e-3, "contacts": rng.integers(30, 70, 50)})
    append_rows(src, "samples", {"sample_time": np.array([0.1, 0.2]), "pressure": rng.random((2, 13))})
    write_static(src, {"pressure_x": np.linspace(-1.2, 1.2, 13)})
    write_summary(src, {"wall_time": 12.5, "phase": "load"})
    write_frame_static(src, _static())
    for k, label in enumerate(["cycle 0 min", "cycle 1 max", "cycle 1 min"]):
        frame = _frame()
        frame["sleeper_contact_point"] = rng.uniform(-1.3, 1.3, (40, 3))
        frame["sleeper_contact_force"] = rng.uniform(0, 500, (40, 3))
        frame["sphere_pos"] = rng.random((5000, 3))  # the ballast bulk the archive drops
        write_frame(src, k, 0.1 * k, label, frame)
    copy_thinned(src, dst)

    before, after = _datasets(src, skip_frames=True), _datasets(dst, skip_frames=True)
    assert before.keys() == after.keys()
    for name in before:
        np.testing.assert_array_equal(after[name], before[name], err_msg=name)
    with h5py.File(src, "r") as a, h5py.File(dst, "r") as b:
        assert dict(b.attrs) == dict(a.attrs) and dict(b["summary"].attrs) == dict(a["summary"].attrs)
    assert frame_indices(dst) == frame_indices(src) == [0, 1, 2]
    for k in range(3):
        full, t_full, label_full = read_frame(src, k)
        thin, t_thin, label_thin = read_frame(dst, k)
        assert (t_thin, label_thin) == (t_full, label_full)
        assert set(thin) == set(KEPT_FRAME_ARRAYS) & set(full)
        for name in thin:
            np.testing.assert_array_equal(thin[name], full[name])
    (tmp_path / "thin").mkdir()
    shutil.copyfile(dst, tmp_path / "thin" / "result.h5")
    for bins in (20, 26):  # the rebinned pressure of the report, bit for bit
        a = extremes_from_frames(tmp_path, 2.6, 0.26, bins)
        b = extremes_from_frames(tmp_path / "thin", 2.6, 0.26, bins)
        for key in a:
            np.testing.assert_array_equal(b[key], a[key])
    ballast = 3 * 5000 * 3 * 8  # bytes of sphere_pos in the three frames
    assert src.stat().st_size - dst.stat().st_size > 0.95 * ballast


@pytest.fixture
def cli(monkeypatch):
    monkeypatch.setattr(study_cmds, "RUNNERS", study_fakes.RUNNERS)
    monkeypatch.setattr(study_cmds, "READER", study_fakes.read_results)
    app = typer.Typer()
    for name in ("run", "report", "archive", "restore"):
        app.command(name)(getattr(study_cmds, f"{name}_command"))
    runner = CliRunner()
    return lambda *args: runner.invoke(app, [str(a) for a in args])


def _results(folder: Path) -> xr.Dataset:
    with xr.open_dataset(folder / "results.nc") as ds:
        return ds.load()


def test_a_report_joins_a_store_and_an_archive_each_holding_part_of_the_runs(tmp_path, cli):
    store, archive = tmp_path / "runs", tmp_path / "archive"
    assert cli("run", STUDY, "--store", store).exit_code == 0
    assert cli("report", STUDY, "--store", store, "--out", tmp_path / "whole").exit_code == 0
    out = cli("archive", STUDY, "--store", store, "--to", archive, "--json")
    assert out.exit_code == 0, out.output
    assert "archived" in out.output and (archive / "archive.json").exists()
    assert not list(archive.rglob("checkpoint.h5"))

    loads = sorted(p.name for p in store.iterdir() if p.name.startswith("load-"))
    assert len(loads) >= 2
    shutil.rmtree(store / loads[0])  # this sitting's store lost one load ...
    shutil.rmtree(archive / loads[1])  # ... the archive of an earlier one another
    out = cli("report", STUDY, "--store", store, "--store", archive, "--out", tmp_path / "joined")
    assert out.exit_code == 0, out.output
    xr.testing.assert_identical(_results(tmp_path / "joined"), _results(tmp_path / "whole"))
    timed = json.loads((tmp_path / "joined" / "summary.json").read_text())["run_times"]["runs"]
    assert {r["run"] for r in timed} == {p.name for p in store.iterdir() if p.is_dir()} | {loads[0]}
    assert {r["host"] for r in timed} == {socket.gethostname()}  # the archived status keeps the host

    only_archive = cli("report", STUDY, "--store", archive, "--out", tmp_path / "partial", "--json")
    assert only_archive.exit_code == 0, only_archive.output
    assert loads[1].removeprefix("load-") not in _results(tmp_path / "partial").attrs["load_runs"]


def test_archiving_again_keeps_what_is_there_and_leaves_out_unfinished_runs(tmp_path, cli):
    store, archive = tmp_path / "runs", tmp_path / "archive"
    assert cli("run", STUDY, "--store", store).exit_code == 0
    assert cli("archive", STUDY, "--store", store, "--to", archive).exit_code == 0
    loads = sorted(p.name for p in store.iterdir() if p.name.startswith("load-"))
    shutil.rmtree(archive / loads[0])
    (store / loads[1] / "status.json").unlink()  # an interrupted run: not finished
    shutil.rmtree(archive / loads[1])
    out = cli("archive", STUDY, "--store", store, "--to", archive)
    assert out.exit_code == 0, out.output
    assert "1 run(s) archived" in out.output and "1 not finished" in out.output, out.output
    assert (archive / loads[0] / "status.json").exists() and not (archive / loads[1]).exists()


def test_a_run_into_an_archive_is_refused_in_one_line_and_changes_nothing(tmp_path, cli):
    store, archive = tmp_path / "runs", tmp_path / "archive"
    assert cli("run", STUDY, "--store", store).exit_code == 0
    assert cli("archive", STUDY, "--store", store, "--to", archive).exit_code == 0
    loads = sorted(p.name for p in archive.iterdir() if p.name.startswith("load-"))
    shutil.rmtree(archive / loads[0])  # a run the archive lacks: `run` would start it
    before = sorted(str(p) for p in archive.rglob("*"))
    out = cli("run", STUDY, "--store", archive)
    assert out.exit_code == 2
    lines = [line for line in out.output.splitlines() if line.strip()]
    assert len(lines) == 1 and "results archive" in lines[0] and str(archive) in lines[0], out.output
    assert sorted(str(p) for p in archive.rglob("*")) == before
    same = cli("archive", STUDY, "--store", archive, "--to", archive)
    assert same.exit_code == 2 and "the run store itself" in same.output
    with pytest.raises(ResultsError, match="results archive"):
        check_finished(archive / loads[1])


def test_a_mistyped_store_among_several_is_named(tmp_path, cli):
    store = tmp_path / "runs"
    assert cli("run", STUDY, "--store", store).exit_code == 0
    out = cli("report", STUDY, "--store", store, "--store", tmp_path / "nowhere", "--out", tmp_path / "r")
    assert out.exit_code == 2 and "nowhere" in out.output and "does not exist" in out.output, out.output


def _calls(path: Path) -> list[str]:
    return path.read_text().split("\n")[:-1] if path.exists() else []


def test_a_study_restored_from_an_archive_with_checkpoints_reruns_nothing(tmp_path, cli, monkeypatch):
    """Machine A runs the study and archives it with its final states (those a later run starts
    from: the beds' and placements', not the loads'); machine B restores the archive into an
    empty store: every run is there, finished, and `run` calls no phase."""
    store, archive, other = tmp_path / "runs", tmp_path / "archive", tmp_path / "elsewhere"
    assert cli("run", STUDY, "--store", store).exit_code == 0
    out = cli("archive", STUDY, "--store", store, "--to", archive, "--checkpoints")
    assert out.exit_code == 0, out.output
    runs = sorted(p.name for p in store.iterdir() if p.is_dir())
    started_from = sorted(k for k in runs if not k.startswith("load-"))
    assert sorted(p.parent.name for p in archive.rglob("checkpoint.h5")) == started_from
    out = cli("restore", STUDY, "--from", archive, "--store", other, "--json")
    assert out.exit_code == 0, out.output
    counts = json.loads(out.output)["counts"]
    assert counts["restored"] == len(runs) and counts["no checkpoint"] == 0
    for key in runs:
        if key in started_from:
            assert (other / key / "checkpoint.h5").read_bytes() == (store / key / "checkpoint.h5").read_bytes()
        assert json.loads((other / key / "status.json").read_text())["state"] == "done"
    calls = tmp_path / "calls.txt"
    monkeypatch.setenv("FAKE_CALLS", str(calls))
    assert cli("run", STUDY, "--store", other).exit_code == 0
    assert _calls(calls) == []


def test_restore_leaves_out_a_run_whose_dependents_would_need_its_missing_checkpoint(tmp_path, cli, monkeypatch):
    """An archive without checkpoints that lacks one load: the finished loads are restored (no
    run needs their state), the load's placement and bed are not (the load must start from the
    placement's checkpoint), so `run` redoes exactly that chain; a run the store holds finished
    is kept, and a folder that is not an archive is refused in one line."""
    store, archive, other = tmp_path / "runs", tmp_path / "archive", tmp_path / "elsewhere"
    assert cli("run", STUDY, "--store", store).exit_code == 0
    assert cli("archive", STUDY, "--store", store, "--to", archive).exit_code == 0
    loads = sorted(p.name for p in archive.iterdir() if p.name.startswith("load-"))
    missing = loads[0]
    chain = [missing] + [json.loads((store / missing / "spec.json").read_text())["parent"]]
    chain.append(json.loads((store / chain[1] / "spec.json").read_text())["parent"])
    shutil.rmtree(archive / missing)
    out = cli("restore", STUDY, "--from", archive, "--store", other, "--json")
    assert out.exit_code == 0, out.output
    action = {r["run"]: r["action"] for r in json.loads(out.output)["runs"]}
    assert action[missing] == "not archived"
    assert action[chain[1]] == action[chain[2]] == "no checkpoint"
    assert {k for k, a in action.items() if a == "restored"} == set(action) - set(chain)
    calls = tmp_path / "calls.txt"
    monkeypatch.setenv("FAKE_CALLS", str(calls))
    assert cli("run", STUDY, "--store", other).exit_code == 0
    assert sorted(line.split()[1] for line in _calls(calls)) == sorted(chain)
    again = cli("restore", STUDY, "--from", archive, "--store", other, "--json")
    assert set(r["action"] for r in json.loads(again.output)["runs"]) == {"kept"}
    wrong = cli("restore", STUDY, "--from", store, "--store", other)
    assert wrong.exit_code == 2 and "not a results archive" in wrong.output, wrong.output
    missing = cli("restore", STUDY, "--from", tmp_path / "nowhere", "--store", other)
    assert missing.exit_code == 2 and "--from" in missing.output and "does not exist" in missing.output


def test_an_interrupted_run_carried_in_the_archive_resumes_elsewhere_where_it_stopped(tmp_path, cli, monkeypatch):
    """A sitting ends with a load killed mid-run; `archive --checkpoints` carries it whole (its
    mid-run checkpoint included) as unfinished; restored into an empty store beside the finished
    runs, `run` resumes that load from the carried state and redoes no finished run."""
    from sleeperstudy.config.study import load_study
    from sleeperstudy.study.executors import run_local
    from sleeperstudy.study.graph import build_graph
    from sleeperstudy.study.store import RunStore

    store, archive, other = tmp_path / "runs", tmp_path / "archive", tmp_path / "elsewhere"
    calls = tmp_path / "calls.txt"
    monkeypatch.setenv("FAKE_CALLS", str(calls))
    monkeypatch.setenv("FAKE_KILL_LOAD_AT", "2")  # the 2nd load call dies after its first checkpoint
    graph = build_graph(load_study(STUDY).expand())
    assert not run_local(graph, RunStore(store), study_fakes.RUNNERS, workers=2, cores=2).ok
    monkeypatch.delenv("FAKE_KILL_LOAD_AT")
    died = [line.split()[1] for line in _calls(calls) if line.startswith("load")][1]
    assert RunStore(store).state(died) == "interrupted"
    # the pool's other worker may have been cut off mid-run too, or never started its run
    unfinished = {k for k in graph.nodes if RunStore(store).state(k) != "done"}
    out = cli("archive", STUDY, "--store", store, "--to", archive, "--checkpoints", "--json")
    assert out.exit_code == 0, out.output
    action = {r["run"]: r["action"] for r in json.loads(out.output)["runs"]}
    assert action[died] == "carried unfinished", action
    assert (archive / died / "checkpoint.h5").read_bytes() == (store / died / "checkpoint.h5").read_bytes()
    assert RunStore(archive).state(died) == "interrupted"
    out = cli("restore", STUDY, "--from", archive, "--store", other, "--json")
    action = {r["run"]: r["action"] for r in json.loads(out.output)["runs"]}
    assert action[died] == "restored unfinished", action
    calls.unlink()
    again = run_local(graph, RunStore(other), study_fakes.RUNNERS, workers=1)
    assert again.ok, again.as_dict()
    assert sorted(line.split()[1] for line in _calls(calls)) == sorted(unfinished)  # no finished run redone
    assert RunStore(other).summary(died)["resumed"] is True  # continued from the carried checkpoint


def test_a_run_archived_from_another_making_with_other_results_is_not_given_this_store_s_state(tmp_path, cli):
    """The same run id made on another machine with other bits (its summary differs beyond
    timing) stays as archived and gets no checkpoint of this store: the archive never pairs
    one making's results with another's state."""
    store, archive = tmp_path / "runs", tmp_path / "archive"
    assert cli("run", STUDY, "--store", store).exit_code == 0
    assert cli("archive", STUDY, "--store", store, "--to", archive).exit_code == 0
    bed = sorted(p.name for p in store.iterdir() if p.name.startswith("bed-"))[0]
    summary = json.loads((archive / bed / "summary.json").read_text())
    (archive / bed / "summary.json").write_text(json.dumps(summary | {"clumps": summary["clumps"] + 2}))
    out = cli("archive", STUDY, "--store", store, "--to", archive, "--checkpoints", "--json")
    assert out.exit_code == 0, out.output
    action = {r["run"]: r["action"] for r in json.loads(out.output)["runs"]}
    assert action[bed] == "differs" and not (archive / bed / "checkpoint.h5").exists()
    assert {a for k, a in action.items() if k != bed} == {"kept"}
    # the other runs get their state where a later run starts from it (not the loads)
    assert all((archive / k / "checkpoint.h5").exists() == (not k.startswith("load-")) for k in action if k != bed)
