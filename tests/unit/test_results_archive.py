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
    for name, command in (("run", study_cmds.run_command), ("report", study_cmds.report_command),
                          ("archive", study_cmds.archive_command)):  # fmt: skip
        app.command(name)(command)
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
