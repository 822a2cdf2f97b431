"""Execute one run of the graph in the current process (used by every executor).

:func:`execute_node` is the single place that calls a phase function, so the local pool,
Dask and SLURM array tasks write exactly the same files.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..errors import SleeperstudyError
from .graph import node_from_payload
from .loans import FollowLoan
from .lock import RunBusy
from .store import RunStore, one_line

PhaseRunners = Mapping[str, Callable[..., dict]]


class RunFailed(SleeperstudyError, RuntimeError):
    """A phase function raised; ``args = (key, one-line message)``."""

    def __init__(self, key: str, message: str) -> None:
        super().__init__(key, message)
        self.key = key
        self.message = message

    def __str__(self) -> str:
        return f"{self.key}: {self.message}"


class UpstreamNotDone(RunFailed):
    """The run's upstream run is not done (it failed, is busy or was interrupted)."""


def default_runners() -> dict[str, Callable[..., dict]]:
    """The real phase functions of :mod:`sleeperstudy.protocols`."""
    from .. import protocols

    return {"bed": protocols.run_bed, "placement": protocols.run_placement, "load": protocols.run_load,
            "lateral": protocols.run_lateral}  # fmt: skip


def limit_threads(threads: int | None, import_numba: bool) -> None:
    """Cap numba's threads for this process/thread; sets ``NUMBA_NUM_THREADS`` if numba is not loaded yet."""
    if not threads:
        return
    if "numba" not in sys.modules:
        os.environ["NUMBA_NUM_THREADS"] = str(max(threads, int(os.environ.get("NUMBA_NUM_THREADS", threads))))
        if not import_numba:
            return
    import numba

    numba.set_num_threads(min(threads, numba.config.NUMBA_NUM_THREADS))


def execute_node(
    payload: dict,
    store_root: str,
    runners: PhaseRunners | None = None,
    threads: int | None = None,
    *upstream: Any,
    if_busy: str = "skip",
    loan_file: str | None = None,
) -> dict[str, Any]:
    """Run one node unless it is done; resume it if interrupted (the phase function resumes itself).

    Parameters
    ----------
    payload : dict
        :meth:`RunNode.payload` of the run.
    store_root : str
        Root folder of the run store.
    runners : mapping, optional
        ``{"bed": f, "placement": g, "load": h}``; default :func:`default_runners`.
    threads : int, optional
        numba threads for this run (also set as ``config.numerics.threads``).
    *upstream
        Results of upstream tasks; ignored, they only order the tasks (Dask).
    if_busy : str
        Another process writes the run: ``skip`` (state ``busy``) or ``wait`` for it.
    loan_file : str, optional
        File with the thread count the local pool lends the run now (sleeperstudy.study.loans),
        followed at the run's progress ticks.

    Returns
    -------
    dict
        ``key``, ``state`` (``done``, ``skipped`` or ``busy``), ``summary``, ``wall_s``
        (``busy``: ``message`` names the holder).
    """
    node = node_from_payload(payload)
    store = RunStore(store_root)
    key = node.key
    if store.state(key) == "done":
        return {"key": key, "state": "skipped", "summary": store.summary(key), "wall_s": 0.0}
    if node.parent is not None and store.state(node.parent) != "done":
        raise UpstreamNotDone(key, f"upstream run {node.parent} is not done")
    real = runners is None
    runners = default_runners() if runners is None else runners
    limit_threads(threads, import_numba=real)
    config = node.config
    if threads:
        config = config.model_copy(update={"numerics": config.numerics.model_copy(update={"threads": threads})})
    start = time.time()
    called = []

    def call(folder: Path, progress) -> dict | None:
        called.append(True)
        if loan_file is not None and real:
            progress = FollowLoan(progress, loan_file)
        func = runners[node.phase]
        if node.parent is None:
            return func(config, folder, progress=progress)
        return func(config, folder, store.run_dir(node.parent), progress=progress)

    try:
        summary = store.run(key, node.spec, call, if_busy=if_busy, on_wait=_say_waiting)
    except RunBusy as busy:
        return {"key": key, "state": "busy", "summary": None, "wall_s": 0.0, "message": str(busy)}
    except Exception as err:  # noqa: BLE001 - every failure is a one-line status (RunStore.run wrote it)
        raise RunFailed(key, one_line(err)) from None
    state = "done" if called else "skipped"  # not called: the writer it waited for finished it
    return {"key": key, "state": state, "summary": summary, "wall_s": time.time() - start}


def _say_waiting(busy: RunBusy) -> None:
    print(f"waiting: {busy.what}", file=sys.stderr, flush=True)


def run_payload_file(path: str, index: int, store_root: str, threads: int | None = None) -> dict:
    """Run entry ``index`` of a JSON list of payloads (the SLURM array task entry point)."""
    import json

    payloads = json.loads(Path(path).read_text(encoding="utf-8"))
    return execute_node(payloads[index], store_root, None, threads)
