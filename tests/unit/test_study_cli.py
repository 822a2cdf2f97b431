"""The study commands through Typer: dry run, run, rerun, status, report, clean one-line errors."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.cli import study_cmds  # noqa: E402

STUDIES = Path(__file__).parents[2] / "studies"
QUICK = str(STUDIES / "quick.toml")


@pytest.fixture
def app(monkeypatch):
    monkeypatch.setattr(study_cmds, "RUNNERS", study_fakes.RUNNERS)
    monkeypatch.setattr(study_cmds, "READER", study_fakes.read_results)
    app = typer.Typer()
    app.command("run")(study_cmds.run_command)
    app.command("status")(study_cmds.status_command)
    app.command("report")(study_cmds.report_command)
    app.command("export-paraview")(study_cmds.export_paraview_command)
    return app


def _json(app, args):
    result = CliRunner().invoke(app, [*args, "--json"])
    assert result.exit_code == 0, result.output
    return json.loads(result.stdout)


def test_dry_run_lists_the_graph_and_runs_nothing(app, tmp_path):
    store = str(tmp_path / "runs")
    data = _json(app, ["run", "--dry-run", "--store", store, str(STUDIES / "thesis.toml")])
    assert data["counts"] == {"bed": 6, "placement": 6, "load": 8}
    assert {r["action"] for r in data["runs"]} == {"run"}
    assert not Path(store).exists()


def test_run_rerun_status_report(app, tmp_path):
    store = str(tmp_path / "runs")
    first = _json(app, ["run", QUICK, "--store", store, "--workers", "1"])
    assert first["ok"] and first["counts"] == {"done": 8}
    second = _json(app, ["run", QUICK, "--store", store, "--workers", "1"])
    assert second["counts"] == {"skipped": 8}
    status = _json(app, ["status", QUICK, "--store", store])
    assert status["states"] == {"done": 8}
    assert status["remaining"]["total_s"] == 0.0 and status["remaining"]["phases"]["load"]["finished"] == 4
    report = _json(app, ["report", QUICK, "--store", store, "--out", str(tmp_path / "rep")])
    assert len(report["figures"]) == 16 and Path(report["netcdf"]).exists()
    plain = CliRunner().invoke(app, ["status", QUICK, "--store", store])
    assert plain.exit_code == 0 and "8 done" in plain.stdout and "left: nothing" in plain.stdout


def test_no_study_argument_uses_the_embedded_quick_study(app, tmp_path):
    data = _json(app, ["run", "--dry-run", "--store", str(tmp_path)])
    assert data["study"] == "quick" and data["counts"] == {"bed": 2, "placement": 2, "load": 4}


def test_errors_are_one_line_without_traceback(app, tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "b"\n[[sweep]]\nfmax = [-1.0]\n')
    result = CliRunner().invoke(app, ["run", str(bad), "--store", str(tmp_path)])
    assert result.exit_code == 2
    assert result.output.strip().splitlines() == [
        f"error: {bad}: sweep point 0 (loading.fmax=-1.0): loading.fmax: -1 N -- too small; allowed: > 0 and <= 1e+07 N"
    ]
    result = CliRunner().invoke(app, ["run", QUICK, "--store", str(tmp_path), "--workers", "4", "--threads", "4"])
    assert result.exit_code == 2 and "exceeds the" in result.output and "Traceback" not in result.output
    other = tmp_path / "other"
    (other / "bed-000000000000").mkdir(parents=True)
    (other / "bed-000000000000" / "spec.json").write_text("{}")
    result = CliRunner().invoke(app, ["report", QUICK, "--store", str(other)])
    assert result.exit_code == 2 and "no finished load run" in result.output
    result = CliRunner().invoke(app, ["export-paraview", str(tmp_path / "nope")])
    assert result.exit_code == 2 and "no such run folder" in result.output
    assert len(result.output.strip().splitlines()) == 1


def test_a_missing_store_and_an_empty_store_give_different_messages(app, tmp_path):
    missing = CliRunner().invoke(app, ["report", QUICK, "--store", str(tmp_path / "nope")])
    assert missing.exit_code == 2
    assert missing.output.strip().splitlines() == [
        f"error: store: {str(tmp_path / 'nope')!r} does not exist -- check --store (no run was written there)"
    ]
    (tmp_path / "empty").mkdir()
    empty = CliRunner().invoke(app, ["report", QUICK, "--store", str(tmp_path / "empty")])
    assert empty.exit_code == 2 and len(empty.output.strip().splitlines()) == 1
    assert "holds no runs yet -- run `sleeperstudy run`" in empty.output
    status = CliRunner().invoke(app, ["status", QUICK, "--store", str(tmp_path / "nope")])
    assert status.exit_code == 2 and "does not exist -- check --store" in status.output
    status = CliRunner().invoke(app, ["status", QUICK, "--store", str(tmp_path / "empty")])
    assert status.exit_code == 0 and "8 pending (the store holds no runs yet)" in status.output


def test_a_failed_run_exits_1_and_says_why(app, tmp_path, monkeypatch):
    def broken(config, run_dir, placed_dir, progress=None):
        raise RuntimeError("dt above the stable limit")

    monkeypatch.setattr(study_cmds, "RUNNERS", dict(study_fakes.RUNNERS, load=broken))
    result = CliRunner().invoke(app, ["run", QUICK, "--store", str(tmp_path), "--workers", "1"])
    assert result.exit_code == 1
    assert "failed: load-" in result.output and "dt above the stable limit" in result.output


def test_importing_the_commands_is_light():
    heavy = "('xarray', 'matplotlib', 'numba', 'dask', 'h5py')"
    code = f"import sys, sleeperstudy.cli.study_cmds; print(sorted(m for m in {heavy} if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
