"""Executors with fake phase runners: skip on rerun, resume after a kill, failures, Dask, SLURM."""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parents[1]))
import study_fakes  # noqa: E402

from sleeperstudy.config.study import load_study, parse_study  # noqa: E402
from sleeperstudy.protocols.stop import StopRequested  # noqa: E402
from sleeperstudy.study.executors import ExecutorError, resolve_parallelism, run_dask, run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.slurm import emit_slurm  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

STUDIES = Path(__file__).parents[2] / "studies"


@pytest.fixture
def calls(tmp_path, monkeypatch):
    path = tmp_path / "calls.txt"
    monkeypatch.setenv("FAKE_CALLS", str(path))

    def read() -> list[str]:
        return path.read_text().splitlines() if path.exists() else []

    return read


def _quick_graph():
    return build_graph(load_study(STUDIES / "quick.toml").expand())


def test_rerun_skips_everything(tmp_path, calls):
    graph, store = _quick_graph(), RunStore(tmp_path / "runs")
    first = run_local(graph, store, study_fakes.RUNNERS, workers=1)
    assert first.ok and first.counts() == {"done": 8}
    assert sorted(c.split()[0] for c in calls()) == ["bed"] * 2 + ["load"] * 4 + ["placement"] * 2
    before = {p: p.read_bytes() for p in store.root.rglob("*") if p.is_file()}
    second = run_local(graph, store, study_fakes.RUNNERS, workers=1)
    assert second.counts() == {"skipped": 8}
    assert len(calls()) == 8, "a finished run was executed again"
    assert {p: p.read_bytes() for p in store.root.rglob("*") if p.is_file()} == before


def test_a_study_finishes_each_beds_chain_before_it_starts_the_next_bed(tmp_path, calls):
    graph = _quick_graph()
    assert run_local(graph, RunStore(tmp_path / "runs"), study_fakes.RUNNERS, workers=1).ok
    phases = [c.split()[0] for c in calls()]
    assert phases == ["bed", "placement", "load", "load"] * 2  # results of whole chains come early


def test_placement_is_shared_by_every_fmax(tmp_path, calls):
    graph = build_graph(parse_study('name = "a"\n[[sweep]]\nseed = [3]\nfmax = [30e3, 40e3, 50e3]').expand())
    assert run_local(graph, RunStore(tmp_path), study_fakes.RUNNERS, workers=1).ok
    phases = [c.split()[0] for c in calls()]
    assert phases.count("bed") == 1 and phases.count("placement") == 1 and phases.count("load") == 3


def test_killed_mid_run_resumes_without_redoing_finished_runs(tmp_path, calls, monkeypatch):
    graph, store = _quick_graph(), RunStore(tmp_path / "runs")
    monkeypatch.setenv("FAKE_KILL_LOAD_AT", "2")  # the 2nd load call dies after its first checkpoint
    first = run_local(graph, store, study_fakes.RUNNERS, workers=2, cores=2)
    assert not first.ok
    died = [c.split()[1] for c in calls() if c.startswith("load")][1]
    assert store.state(died) == "interrupted" and first.states[died] == "interrupted"
    assert (store.run_dir(died) / "checkpoint.h5").exists() and not (store.run_dir(died) / "result.h5").exists()
    done_before = {k for k in graph.nodes if store.state(k) == "done"}
    assert any(k.startswith("bed-") for k in done_before)  # what finished before the kill stays finished
    n_calls = len(calls())

    monkeypatch.delenv("FAKE_KILL_LOAD_AT")
    second = run_local(graph, store, study_fakes.RUNNERS, workers=1)
    assert second.ok, second.as_dict()
    assert all(store.state(k) == "done" for k in graph.nodes)
    rerun = {c.split()[1] for c in calls()[n_calls:]}
    assert rerun.isdisjoint(done_before), "a finished run was redone"
    assert rerun == set(graph.nodes) - done_before
    assert store.summary(died)["resumed"] is True  # continued from its own checkpoint
    assert store.status(died)["attempts"] == 2


def test_a_worker_dying_while_another_runs_ends_the_study_with_both_runs_resumable(tmp_path, calls, monkeypatch):
    """A pool worker dies while the other is inside a run: the pool breaks, Python ends the
    other worker with SIGTERM (a stop request to it), and the study must end -- not wait for a
    worker of the broken pool -- with both runs interrupted and resumable. (CI once hung
    here: a surviving worker asleep on the pool's queue, the pool's shutdown joining it; the
    executor now kills the survivors of a broken pool, executors._discard_broken.)"""
    graph, store = _quick_graph(), RunStore(tmp_path / "runs")
    monkeypatch.setenv("FAKE_LOAD_UNTIL_STOPPED", str(tmp_path / "load_started"))
    monkeypatch.setenv("FAKE_ONLY_FIRST_LOAD_UNTIL_STOPPED", "1")
    monkeypatch.setenv("FAKE_KILL_LOAD_AT", "2")
    result = {}
    study = threading.Thread(
        target=lambda: result.update(out=run_local(graph, store, study_fakes.RUNNERS, workers=2, cores=2)),
        daemon=True,
    )
    study.start()
    study.join(timeout=45)  # the running load would run 60 s, and the old code waited for it
    assert not study.is_alive(), "the study waited for a worker of its broken pool"
    out = result["out"]
    assert not out.ok
    interrupted = [k for k, v in out.states.items() if v == "interrupted"]
    assert len(interrupted) == 2 and all(store.state(k) == "interrupted" for k in interrupted)
    monkeypatch.delenv("FAKE_KILL_LOAD_AT")
    assert run_local(graph, store, study_fakes.RUNNERS, workers=1).ok  # both resume and finish


def _sigterm_once_a_load_runs(started: Path) -> threading.Thread:
    """SIGTERM to this (the study's) process once a load has started."""

    def send():
        for _ in range(3000):
            if started.exists():
                os.kill(os.getpid(), signal.SIGTERM)
                return
            time.sleep(0.01)

    thread = threading.Thread(target=send, daemon=True)
    thread.start()
    return thread


@pytest.mark.parametrize("workers", [1, 2])
def test_sigterm_stops_the_running_run_after_its_checkpoint_and_starts_no_other(tmp_path, calls, monkeypatch, workers):
    graph, store = _quick_graph(), RunStore(tmp_path / "runs")
    started = tmp_path / "load_started"
    monkeypatch.setenv("FAKE_LOAD_UNTIL_STOPPED", str(started))
    handler = signal.getsignal(signal.SIGTERM)
    thread = _sigterm_once_a_load_runs(started)
    with pytest.raises(StopRequested):
        run_local(graph, store, study_fakes.RUNNERS, workers=workers, cores=2)
    thread.join()
    assert signal.getsignal(signal.SIGTERM) is handler
    loads = [c.split()[1] for c in calls() if c.startswith("load")]
    stopped = [k for k in loads if store.state(k) == "interrupted"]
    assert stopped and all(store.state(k) in ("interrupted", "done") for k in loads)
    for key in stopped:  # each stopped run wrote its checkpoint after the signal
        with h5py.File(store.run_dir(key) / "checkpoint.h5", "r") as fh:
            assert fh["stopped"][()] == 1
    # nothing started after the signal: in one process the first load was the only one;
    # the pool started at most one run per worker
    assert len(loads) <= workers
    n_calls = len(calls())
    done_before = {k for k in graph.nodes if store.state(k) == "done"}
    monkeypatch.delenv("FAKE_LOAD_UNTIL_STOPPED")
    again = run_local(graph, store, study_fakes.RUNNERS, workers=1)
    assert again.ok and all(store.state(k) == "done" for k in graph.nodes)
    assert all(store.summary(k)["resumed"] for k in stopped)  # from the checkpoint the stop wrote
    assert sorted(c.split()[1] for c in calls()[n_calls:]) == sorted(set(graph.nodes) - done_before)


def _boom(config, run_dir, placed_dir, progress=None):
    if config.loading.fmax == 40e3:
        raise RuntimeError("instability: overlap 0.5 R at t = 0.1 s\n(detail)")
    return study_fakes.fake_load(config, run_dir, placed_dir, progress)


def _bad_bed(config, run_dir, progress=None):
    if config.seed == 2:
        raise ValueError("bed 2 failed")
    return study_fakes.fake_bed(config, run_dir, progress)


def test_a_failure_is_one_line_in_status_and_blocks_dependents(tmp_path, calls):
    graph, store = _quick_graph(), RunStore(tmp_path)
    runners = dict(study_fakes.RUNNERS, load=_boom)
    out = run_local(graph, store, runners, workers=1)
    failed = [k for k, s in out.states.items() if s == "failed"]
    assert len(failed) == 2 and all(store.state(k) == "failed" for k in failed)
    assert store.status(failed[0])["error"] == "instability: overlap 0.5 R at t = 0.1 s (detail)"
    runners = dict(study_fakes.RUNNERS, bed=_bad_bed)
    out = run_local(graph, RunStore(tmp_path / "b"), runners, workers=2, cores=2)
    assert sorted(out.counts().items()) == [("blocked", 3), ("done", 4), ("failed", 1)]


def test_parallelism_never_oversubscribes():
    assert resolve_parallelism(None, None, cores=8) == (8, None)
    assert resolve_parallelism(None, 2, cores=8) == (4, 2)
    assert resolve_parallelism(2, 4, cores=8) == (2, 4)
    with pytest.raises(ExecutorError, match="--workers 2 x --threads 2 = 4 exceeds the 2 cores"):
        resolve_parallelism(2, 2, cores=2)
    with pytest.raises(ExecutorError, match="exceeds the 2 cores"):
        resolve_parallelism(None, 3, cores=2)


def _threads_seen(config, run_dir, progress=None):
    import os

    out = study_fakes.fake_bed(config, run_dir, progress)
    out["threads"] = config.numerics.threads
    out["env"] = int(os.environ.get("NUMBA_NUM_THREADS", "0"))
    return out


def test_pool_shares_cores_between_concurrent_runs(tmp_path):
    graph = build_graph(parse_study('name = "t"\n[[sweep]]\nseed = [1, 2]\nfmax = [40e3]').expand())
    store = RunStore(tmp_path)
    assert run_local(graph, store, dict(study_fakes.RUNNERS, bed=_threads_seen), workers=2, cores=2).ok
    for node in graph.by_phase("bed"):
        summary = store.summary(node.key)
        assert summary["threads"] == 1 and summary["env"] <= 2


def _files(root: Path) -> dict[str, object]:
    out: dict[str, object] = {}
    for path in sorted(root.rglob("*")):
        rel = str(path.relative_to(root))
        if path.suffix == ".h5":
            with h5py.File(path) as fh:
                out[rel] = {k: np.asarray(fh[k][()]).tolist() for k in fh}
        elif path.name == "status.json":
            out[rel] = json.loads(path.read_text())["state"]
        elif path.is_file():
            out[rel] = path.read_bytes()
    return out


def test_dask_local_cluster_writes_the_same_files_as_the_local_pool(tmp_path):
    distributed = pytest.importorskip("distributed")
    graph = _quick_graph()
    local = RunStore(tmp_path / "local")
    assert run_local(graph, local, study_fakes.RUNNERS, workers=1).ok
    with distributed.LocalCluster(n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None) as cl:
        with distributed.Client(cl) as client:
            dask_store = RunStore(tmp_path / "dask")
            out = run_dask(graph, dask_store, client, study_fakes.RUNNERS)
            assert out.ok and out.counts() == {"done": 8}
            again = run_dask(graph, dask_store, client, study_fakes.RUNNERS)
            assert again.counts() == {"skipped": 8}
    a, b = _files(local.root), _files(dask_store.root)
    assert a.keys() == b.keys() and len(a) == 8 * 6  # spec, status, summary, checkpoint, result, writer.lock
    assert a == b


def test_slurm_arrays_cover_the_missing_runs_in_dependency_order(tmp_path):
    graph, store = _quick_graph(), RunStore(tmp_path / "runs")
    counts = emit_slurm(graph, store, tmp_path / "slurm", study="quick", threads=2)
    assert counts == {"bed": 2, "placement": 2, "load": 4}
    submit = (tmp_path / "slurm" / "submit.sh").read_text()
    assert submit.index("bed.sbatch") < submit.index("placement.sbatch") < submit.index("load.sbatch")
    assert "--dependency=afterok" in submit
    script = (tmp_path / "slurm" / "load.sbatch").read_text()
    assert "#SBATCH --array=0-3" in script and "#SBATCH --cpus-per-task=2" in script
    payloads = json.loads((tmp_path / "slurm" / "load.json").read_text())
    assert sorted(p["run_id"] for p in payloads) == sorted(n.run_id for n in graph.by_phase("load"))
    run_local(graph, store, study_fakes.RUNNERS, workers=1)
    assert emit_slurm(graph, store, tmp_path / "slurm2") == {"bed": 0, "placement": 0, "load": 0}
