"""kill -9 of a Dask worker process in the middle of a real bed: the run is resumed from its
checkpoint by the restarted worker and ends bit-identical to an uninterrupted bed."""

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

TESTS = Path(__file__).parents[1]
sys.path.insert(0, str(TESTS))
from phase_configs import tiny_config  # noqa: E402

from sleeperstudy.config.models import RunConfig  # noqa: E402
from sleeperstudy.protocols import run_bed  # noqa: E402
from sleeperstudy.study.executors import run_dask  # noqa: E402
from sleeperstudy.study.graph import RunGraph, RunNode, run_id  # noqa: E402
from sleeperstudy.study.store import RunStore  # noqa: E402

distributed = pytest.importorskip("distributed")


def _arrays(path: Path) -> dict[str, np.ndarray]:
    out = {}
    with h5py.File(path) as fh:
        fh.visititems(lambda name, obj: out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None)
    return out


def _kill_when_settling(store: RunStore, key: str, pid: int, timeout: float = 300.0) -> float:
    """kill -9 the worker once the bed is past its first checkpoint and settling; returns the
    simulated time the bed had reached."""
    end = time.time() + timeout
    while time.time() < end:
        if (store.status(key) or {}).get("state") == "done":
            break  # finished before the kill: fail now, not after the timeout
        progress = store.progress(key) or {}
        if (store.run_dir(key) / "resume.h5").exists() and progress.get("stage") == "settle":
            if progress.get("stage_time", 0.0) > 0.05:
                os.kill(pid, signal.SIGKILL)
                return float(progress["stage_time"])
        time.sleep(0.05)
    raise AssertionError("the bed was not caught in its settling stage")


def test_a_worker_killed_mid_bed_is_resumed_bit_identically(tmp_path, monkeypatch):
    d = tiny_config(1).model_dump()
    # settle to a time limit, not to rest, and long enough (2.4 s simulated, a few seconds of
    # wall time with the batched kernels) that the kill lands inside the settling stage:
    # progress.json, which the killer watches, is written once a second
    d["rainfall"]["settle_ke_per_clump"] = 1e-12
    d["rainfall"]["settle_max_time"] = 2.4
    cfg = RunConfig.model_validate(d)
    node = RunNode("bed", run_id(cfg, "bed"), cfg)
    graph = RunGraph({node.key: node}, [])
    monkeypatch.setenv("PYTHONPATH", str(TESTS.parent))
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")
    store = RunStore(tmp_path / "dask")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=50
    ) as cluster, distributed.Client(cluster) as client:  # fmt: skip
        (pid,) = client.run(os.getpid).values()
        reached: list[float] = []
        killer = threading.Thread(target=lambda: reached.append(_kill_when_settling(store, node.key, pid)))
        killer.start()
        outcome = run_dask(graph, store, client, None, threads=1)
        killer.join()
    assert reached and reached[0] > 0.05  # killed in the middle of the settling stage
    assert outcome.ok, outcome.as_dict()
    summary = store.summary(node.key)
    assert summary["resumed"] is True and store.status(node.key)["attempts"] == 2
    reference = tmp_path / "reference"
    run_bed(cfg, reference)
    for name in ("checkpoint.h5", "result.h5"):
        got, ref = _arrays(store.run_dir(node.key) / name), _arrays(reference / name)
        assert got.keys() == ref.keys()
        for k in ref:
            np.testing.assert_array_equal(got[k], ref[k], err_msg=f"{name}:{k}")
    assert json.loads((store.run_dir(node.key) / "status.json").read_text())["state"] == "done"
