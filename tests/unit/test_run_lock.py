"""One writer per run folder, with real processes: refused or waited for, stale locks taken over."""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import h5py
import pytest

from sleeperstudy.study.lock import RunBusy, RunLock
from sleeperstudy.study.store import RunStore

TESTS = Path(__file__).parents[1]
ROOT = TESTS.parent

HOLD = """
import sys, time
from sleeperstudy.study.lock import RunLock
lock = RunLock(sys.argv[1], "bed-x").acquire()
print("held", flush=True)
time.sleep(60)
"""

# `sleeperstudy run` of a one-point study with the fake phases (study_fakes), in its own process
RUN = f"""
import sys
sys.path.insert(0, {str(TESTS)!r})
import study_fakes
from sleeperstudy.cli import study_cmds
from sleeperstudy.cli.app import app
study_cmds.RUNNERS = study_fakes.RUNNERS
app(["run", sys.argv[1], "--store", sys.argv[2], "--workers", "1", "--if-busy", sys.argv[3]])
"""


def _env(**extra) -> dict:
    return dict(os.environ, PYTHONPATH=str(ROOT), **extra)


def _hold(folder: Path) -> subprocess.Popen:
    proc = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], stdout=subprocess.PIPE, text=True, env=_env())
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_held_run_is_refused_naming_host_pid_and_since(tmp_path):
    holder = _hold(tmp_path)
    try:
        with pytest.raises(RunBusy) as info:
            RunLock(tmp_path, "bed-x").acquire("skip")
        message = str(info.value)
        assert f"host {socket.gethostname()}, pid {holder.pid}, since 20" in message
        assert len(message.splitlines()) == 1 and "--if-busy wait" in message
    finally:
        holder.kill()
        holder.wait()


def test_the_lock_of_a_killed_process_is_taken_over_at_once(tmp_path):
    holder = _hold(tmp_path)
    os.kill(holder.pid, signal.SIGKILL)
    holder.wait()
    start = time.perf_counter()
    with RunLock(tmp_path, "bed-x").acquire("skip") as lock:
        took = time.perf_counter() - start
        assert lock.took_over is not None and lock.took_over.pid == holder.pid
    assert took < 1.0, f"takeover took {took:.3f} s"
    assert (tmp_path / "writer.lock").read_text() == ""  # released: a free lock is empty
    with RunLock(tmp_path, "bed-x").acquire("skip") as lock:
        assert lock.took_over is None  # a clean release leaves no holder behind


def test_waiting_for_a_killed_holder_takes_over_without_a_timeout(tmp_path):
    holder = _hold(tmp_path)
    told = []
    killer = f"import os, time; time.sleep(0.5); os.kill({holder.pid}, 9)"
    delayed_kill = subprocess.Popen([sys.executable, "-c", killer])
    try:
        with RunLock(tmp_path, "bed-x").acquire("wait", poll=0.05, on_wait=told.append) as lock:
            assert lock.took_over.pid == holder.pid
        assert len(told) == 1 and f"pid {holder.pid}" in told[0].what
    finally:
        delayed_kill.wait()
        holder.kill()
        holder.wait()


def _start_run(study: Path, store: Path, policy: str, calls: Path, release: Path) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-c", RUN, str(study), str(store), policy],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env=_env(FAKE_CALLS=str(calls), FAKE_SLOW_ROWS="30", FAKE_BED_HOLD_UNTIL=str(release)),
    )  # fmt: skip


def _wait_for_lock(folder_glob, root: Path, timeout: float = 30.0) -> Path:
    end = time.time() + timeout
    while time.time() < end:
        for lock in root.glob(folder_glob):
            if lock.read_text():
                return lock.parent
        time.sleep(0.05)
    raise AssertionError("the first run never took its lock")


@pytest.fixture
def one_point_study(tmp_path) -> Path:
    study = tmp_path / "one.toml"
    study.write_text('name = "one"\npreset = "small"\n[[sweep]]\nseed = [1]\nfmax = [30e3]\n')
    return study


def test_two_overlapping_runs_write_each_run_once(tmp_path, one_point_study):
    """Before the lock both processes wrote the bed: 60 rows in rows.h5 instead of 30."""
    store, calls, release = tmp_path / "runs", tmp_path / "calls.txt", tmp_path / "release"
    first = _start_run(one_point_study, store, "skip", calls, release)
    bed = _wait_for_lock("bed-*/writer.lock", store)
    waiter = _start_run(one_point_study, store, "wait", calls, release)
    skipper = _start_run(one_point_study, store, "skip", calls, release)
    # the first holds its bed until the skipper is refused and the waiter waits (on a busy
    # machine the two take seconds to start: a first that finished before would meet neither)
    out_skip, err_skip = skipper.communicate(timeout=120)
    said = [waiter.stderr.readline()]  # the waiter's lines up to its "waiting:"
    while said[-1] and not said[-1].startswith("waiting:"):
        said.append(waiter.stderr.readline())
    release.touch()
    out_wait, err_wait = waiter.communicate(timeout=120)
    err_wait = "".join(said) + err_wait
    out_first, err_first = first.communicate(timeout=120)
    assert first.returncode == 0, err_first
    assert "3 done" in out_first
    # the skipper is refused with one line naming the first process, and blocks the rest
    assert skipper.returncode == 1, (out_skip, err_skip)
    busy = [line for line in err_skip.splitlines() if line.startswith("  busy:")]
    assert len(busy) == 1 and f"pid {first.pid}, since" in busy[0] and bed.name in busy[0], err_skip
    assert "2 blocked" in out_skip
    # the waiter says whom it waits for, then finds the bed done and writes it no more
    assert waiter.returncode == 0, err_wait
    assert f"waiting: run {bed.name} is being written by host" in err_wait and f"pid {first.pid}" in err_wait
    assert "3 skipped" in out_wait, out_wait
    phases = [line.split()[0] for line in calls.read_text().splitlines()]
    assert sorted(phases) == ["bed", "load", "placement"], "a run was written twice"
    with h5py.File(bed / "rows.h5") as fh:
        assert fh["series/row"][()].tolist() == list(range(30))
    assert RunStore(store).state(bed.name) == "done"


def test_prepare_bed_on_a_bed_another_process_writes_is_one_line_naming_it(tmp_path):
    """The issue's case: a second ``prepare-bed`` of the same seed and store is refused before
    it computes anything (before the lock both wrote the bed's result.h5)."""
    from typer.testing import CliRunner

    from sleeperstudy.cli.app import app
    from sleeperstudy.cli.phase_cmds import _config
    from sleeperstudy.study.graph import run_id

    key = f"bed-{run_id(_config('small', 1), 'bed')}"
    holder = _hold(tmp_path / key)
    try:
        res = CliRunner().invoke(app, ["prepare-bed", "--preset", "small", "--seed", "1", "--store", str(tmp_path)])
    finally:
        holder.kill()
        holder.wait()
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.splitlines() if line.startswith("error:")]
    assert lines == [
        f"error: run {key} is being written by host {socket.gethostname()}, pid {holder.pid}, since "
        + lines[0].split("since ")[1]
    ]
    assert lines[0].endswith("; not started twice (--if-busy wait waits for it)")
    assert sorted(p.name for p in (tmp_path / key).iterdir()) == ["writer.lock"]  # nothing else written
