"""A store on a full or read-only disk: one line naming the file, the last good checkpoint kept."""

from __future__ import annotations

import errno
import os
import stat
import sys
from pathlib import Path

import pytest
import typer
from typer.testing import CliRunner

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.cli import study_cmds  # noqa: E402
from sleeperstudy.errors import StorageError  # noqa: E402
from sleeperstudy.io.checkpoint import load_checkpoint, save_checkpoint  # noqa: E402

STUDY = 'name = "one"\npreset = "small"\n[[sweep]]\nseed = [1]\nfmax = [30e3]\n'


@pytest.fixture
def disk_fault(monkeypatch):
    """``fail(code, part)``: from now on, flushing a file whose name contains ``part`` to
    disk raises ``OSError(code)``, as a full (ENOSPC) or read-only (EROFS) disk does."""
    real = os.fsync

    def fail(code: int, part: str) -> None:
        def fsync(fd: int) -> None:
            if part in Path(os.readlink(f"/proc/self/fd/{fd}")).name:
                raise OSError(code, os.strerror(code))
            real(fd)

        monkeypatch.setattr(os, "fsync", fsync)

    return fail


@pytest.fixture
def app(monkeypatch):
    monkeypatch.setattr(study_cmds, "RUNNERS", study_fakes.RUNNERS)
    cli = typer.Typer()
    cli.command("run")(study_cmds.run_command)
    cli.command("status")(study_cmds.status_command)
    return cli


def _tiny_scene():
    from scenes import GLASS, floor, spheres_scene

    return spheres_scene([[0, 0, 0.02], [0, 0, 0.05]], 0.01, [GLASS, GLASS], walls=[floor(mat=1)])


def test_a_full_disk_during_a_checkpoint_is_one_line_and_keeps_the_last_good_one(tmp_path, disk_fault):
    scene = _tiny_scene()
    path = tmp_path / "resume.h5"
    save_checkpoint(path, scene, "{}", "bed", "stage 1")
    good = path.read_bytes()
    scene.bodies.pos[:] += 1.0
    disk_fault(errno.ENOSPC, "resume.h5.tmp")
    with pytest.raises(StorageError) as info:
        save_checkpoint(path, scene, "{}", "bed", "stage 2")
    message = str(info.value)
    assert len(message.splitlines()) == 1
    assert message.startswith(f"store: cannot write {path} -- No space left on device; the last good checkpoint")
    assert path.read_bytes() == good
    _, meta = load_checkpoint(path)
    assert meta["stage"] == "stage 1"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["resume.h5"]  # the partial temporary file is gone


def test_a_full_disk_in_a_study_run_is_one_line_and_the_next_run_resumes(tmp_path, app, disk_fault, monkeypatch):
    study = tmp_path / "one.toml"
    study.write_text(STUDY)
    store = tmp_path / "runs"
    disk_fault(errno.ENOSPC, "summary.json")  # the bed computes, then its summary finds the disk full
    res = CliRunner().invoke(app, ["run", str(study), "--store", str(store), "--workers", "1"])
    assert res.exit_code == 1
    failed = [line for line in res.output.splitlines() if line.startswith("  failed:")]
    assert len(failed) == 1 and "-- No space left on device; the last good checkpoint is kept" in failed[0]
    assert "Traceback" not in res.output
    bed = next(store.glob("bed-*"))
    assert (bed / "checkpoint.h5").exists() and not list(bed.glob(".*tmp"))
    monkeypatch.setattr(os, "fsync", _real_fsync)  # space freed
    again = CliRunner().invoke(app, ["run", str(study), "--store", str(store), "--workers", "1"])
    assert again.exit_code == 0 and "3 done" in again.output


_real_fsync = os.fsync


def test_a_read_only_disk_is_one_line_before_anything_is_written(tmp_path, app, disk_fault):
    study = tmp_path / "one.toml"
    study.write_text(STUDY)
    disk_fault(errno.EROFS, "writer.lock")
    res = CliRunner().invoke(app, ["run", str(study), "--store", str(tmp_path / "runs"), "--workers", "1"])
    assert res.exit_code == 1
    failed = [line for line in res.output.splitlines() if line.startswith("  failed:")]
    assert len(failed) == 1 and "writer.lock -- Read-only file system" in failed[0]
    assert "use a writable --store" in failed[0]


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes through chmod; the EROFS test above stands in")
def test_a_chmod_read_only_store_is_one_line_and_keeps_the_checkpoint(tmp_path, app):
    study = tmp_path / "one.toml"
    study.write_text(STUDY)
    store = tmp_path / "runs"
    assert CliRunner().invoke(app, ["run", str(study), "--store", str(store), "--workers", "1"]).exit_code == 0
    bed = next(store.glob("bed-*"))
    (bed / "status.json").unlink()  # as after a kill: interrupted, to be resumed from its checkpoint
    before = (bed / "checkpoint.h5").read_bytes()
    for path in [*store.rglob("*"), store]:
        path.chmod(path.stat().st_mode & ~(stat.S_IWUSR | stat.S_IWGRP | stat.S_IWOTH))
    try:
        res = CliRunner().invoke(app, ["run", str(study), "--store", str(store), "--workers", "1"])
    finally:
        for path in [store, *store.rglob("*")]:
            path.chmod(path.stat().st_mode | stat.S_IWUSR)
    assert res.exit_code == 1
    failed = [line for line in res.output.splitlines() if line.startswith("  failed:")]
    assert len(failed) == 1 and "Permission denied" in failed[0], res.output
    assert (bed / "checkpoint.h5").read_bytes() == before
