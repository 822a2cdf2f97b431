"""Dask with worker processes that die mid-run (fake phases): the study loses nothing."""

from __future__ import annotations

import os
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).parents[1]
sys.path.insert(0, str(TESTS))
import study_fakes  # noqa: E402

from sleeperstudy.config.study import load_study  # noqa: E402
from sleeperstudy.study.executors import run_dask, run_local  # noqa: E402
from sleeperstudy.study.graph import build_graph  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

distributed = pytest.importorskip("distributed")
QUICK = TESTS.parent / "studies" / "quick.toml"


@pytest.fixture
def killing_workers(tmp_path, monkeypatch):
    """Worker processes (not threads) that import the fakes, whose first load call kills its
    own worker process after its first checkpoint (``os._exit``, like kill -9)."""
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join([str(TESTS.parent), str(TESTS)]))
    monkeypatch.setenv("FAKE_CALLS", str(tmp_path / "calls.txt"))
    monkeypatch.setenv("FAKE_KILL_LOAD_AT", "1")

    def cluster(allowed_failures: int):
        import dask

        with dask.config.set({"distributed.scheduler.allowed-failures": allowed_failures}):
            return distributed.LocalCluster(
                n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=50
            )

    return cluster


def _killed_load(tmp_path) -> str:
    loads = [line.split()[1] for line in (tmp_path / "calls.txt").read_text().splitlines() if line.startswith("load")]
    return loads[0]


def test_a_killed_worker_s_run_is_resumed_by_the_restarted_worker_with_the_same_result(
    tmp_path, killing_workers, monkeypatch
):
    graph = build_graph(load_study(QUICK).expand())
    with killing_workers(allowed_failures=3) as cluster, distributed.Client(cluster) as client:
        store = RunStore(tmp_path / "dask")
        out = run_dask(graph, store, client, study_fakes.RUNNERS)
    # a finished task whose result died with the worker is recomputed by Dask: found done, "skipped"
    assert out.ok and sum(out.counts().values()) == 8, out.as_dict()
    died = _killed_load(tmp_path)
    calls = [line.split()[1] for line in (tmp_path / "calls.txt").read_text().splitlines()]
    assert sorted(calls) == sorted([*graph.nodes, died]), "a run was written twice"  # only the killed one again
    assert store.summary(died)["resumed"] is True  # continued from the dead worker's checkpoint
    assert store.status(died)["attempts"] == 2
    monkeypatch.delenv("FAKE_KILL_LOAD_AT")
    reference = RunStore(tmp_path / "local")
    assert run_local(graph, reference, study_fakes.RUNNERS, workers=1).ok
    for key in graph.nodes:
        assert (store.run_dir(key) / "result.h5").read_bytes() == (reference.run_dir(key) / "result.h5").read_bytes()


def test_a_run_dask_gave_up_on_is_interrupted_and_resumes_on_the_next_run(tmp_path, killing_workers):
    graph = build_graph(load_study(QUICK).expand())
    store = RunStore(tmp_path / "dask")
    with killing_workers(allowed_failures=0) as cluster, distributed.Client(cluster) as client:
        first = run_dask(graph, store, client, study_fakes.RUNNERS)
        died = _killed_load(tmp_path)
        assert first.states[died] == "interrupted" and "run again to resume" in first.errors[died]
        assert store.state(died) == "interrupted"
        again = run_dask(graph, store, client, study_fakes.RUNNERS)
    assert again.states[died] == "done" and again.ok
    assert store.summary(died)["resumed"] is True
