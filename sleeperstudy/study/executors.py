"""Executors: a local process pool (default) and Dask distributed; both call :func:`execute_node`.

Local pool: at most ``workers`` runs at once and ``workers x threads <= cores``. With
``threads`` unset, each run gets an equal share of the cores free when it starts
(a lone bed gets every core, two beds half each), so numba never oversubscribes.
Dependencies are respected: a run is started only once its upstream run is done, and
the dependents of a failed run are reported ``blocked``.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import sys
import uuid
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from ..errors import SleeperstudyError
from ..protocols import stop as graceful_stop
from .graph import RunGraph, RunNode
from .loans import ThreadLoans
from .progress import NullReporter, Reporter
from .store import RunStore
from .worker import PhaseRunners, RunFailed, UpstreamNotDone, execute_node

PR_SET_PDEATHSIG = 1  # prctl option (linux/prctl.h): a signal for this process when its parent dies


class ExecutorError(SleeperstudyError, RuntimeError):
    """Bad executor settings (one line)."""


def available_cores() -> int:
    """CPU cores this process may use (affinity-aware)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


@dataclass
class Outcome:
    """What an execution did: ``states[key]`` is done / skipped / failed / blocked / busy."""

    states: dict[str, str] = field(default_factory=dict)
    errors: dict[str, str] = field(default_factory=dict)
    wall_s: dict[str, float] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        """True when every run is done or was already done."""
        return all(s in ("done", "skipped") for s in self.states.values())

    def counts(self) -> dict[str, int]:
        """Number of runs per outcome."""
        out: dict[str, int] = {}
        for s in self.states.values():
            out[s] = out.get(s, 0) + 1
        return out

    def as_dict(self) -> dict[str, Any]:
        """JSON-able form."""
        return {"ok": self.ok, "counts": self.counts(), "states": self.states, "errors": self.errors}


def plan(graph: RunGraph, store: RunStore) -> dict[str, str]:
    """Current state of every run of the graph (``pending``, ``interrupted``, ``done``, ...)."""
    return {node.key: store.state(node.key) for node in graph.order()}


def resolve_parallelism(workers: int | None, threads: int | None, cores: int | None = None) -> tuple[int, int | None]:
    """Workers and fixed threads per run (``None``: share the free cores), never above ``cores``."""
    cores = cores or available_cores()
    if threads is not None and threads < 1:
        raise ExecutorError(f"--threads: {threads} -- must be >= 1")
    if workers is not None and workers < 1:
        raise ExecutorError(f"--workers: {workers} -- must be >= 1")
    if threads is not None and threads > cores:
        raise ExecutorError(f"--threads: {threads} -- exceeds the {cores} cores available")
    if workers is None:
        workers = max(1, cores // (threads or 1))
    if workers * (threads or 1) > cores:
        raise ExecutorError(
            f"--workers {workers} x --threads {threads or 1} = {workers * (threads or 1)} "
            f"exceeds the {cores} cores available (numba would oversubscribe)"
        )
    return workers, threads


def _mark_blocked(graph: RunGraph, key: str, outcome: Outcome, reporter: Reporter, reason: str) -> None:
    for dep in graph.dependents(key):
        if dep not in outcome.states:
            outcome.states[dep] = "blocked"
            outcome.errors[dep] = reason
            reporter.ended(dep, "blocked", reason)


def _record(graph: RunGraph, key: str, result: dict, outcome: Outcome, reporter: Reporter) -> None:
    """Book what :func:`execute_node` returned: ``done`` (or ``skipped``: finished by the
    writer it waited for) or ``busy`` (another process writes it; its dependents are blocked)."""
    state = {"busy": "busy", "skipped": "skipped"}.get(result["state"], "done")
    outcome.states[key] = state
    outcome.wall_s[key] = result["wall_s"]
    if state == "busy":
        outcome.errors[key] = result["message"]
        reporter.ended(key, "busy", result["message"])
        _mark_blocked(graph, key, outcome, reporter, f"upstream {key} is busy")
    else:
        reporter.ended(key, state)


def _run_serially(
    graph: RunGraph, todo: list[RunNode], states: dict[str, str], root: str, runners: PhaseRunners | None, t: int,
    if_busy: str, outcome: Outcome, reporter: Reporter,
) -> None:  # fmt: skip
    """Run ``todo`` one after another in this process (``workers == 1``); a stop signal
    ends the run in progress at its next checkpoint and starts no other (protocols.stop)."""
    with graceful_stop.graceful():
        for node in todo:
            graceful_stop.check()
            if node.key in outcome.states:
                continue
            _run_one(graph, node, states, root, runners, t, if_busy, outcome, reporter)


def _run_one(
    graph: RunGraph, node: RunNode, states: dict[str, str], root: str, runners: PhaseRunners | None, t: int,
    if_busy: str, outcome: Outcome, reporter: Reporter,
) -> None:  # fmt: skip
    reporter.started(node.key, t, resumed=states[node.key] == "interrupted")
    try:
        result = execute_node(node.payload(), root, runners, t, if_busy=if_busy)
    except RunFailed as err:
        outcome.states[node.key], outcome.errors[node.key] = "failed", err.message
        reporter.ended(node.key, "failed", err.message)
        _mark_blocked(graph, node.key, outcome, reporter, f"upstream {node.key} failed")
        return
    except KeyboardInterrupt:
        reporter.ended(node.key, "interrupted", "stopped; run again to resume from its checkpoint")
        raise
    _record(graph, node.key, result, outcome, reporter)


def _pool_init(max_threads: int, parent: int | None = None) -> None:
    os.environ["NUMBA_NUM_THREADS"] = str(max_threads)
    # between runs a worker ignores Ctrl-C, which a terminal sends the whole process group: the
    # study process decides (an idle worker that died would break the pool); inside a run
    # Ctrl-C and SIGTERM ask the run to stop after a checkpoint (protocols.stop). SIGTERM keeps
    # its default between runs, so the parent-death signal below still ends an idle orphan.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if parent is not None:
        _die_with_parent(parent)


def _die_with_parent(parent: int) -> None:
    """Stop this pool worker when the study process that started it dies (Linux): an orphan
    would go on stepping its run with nobody to collect it. The SIGTERM it gets stops its run
    after a checkpoint at the next chunk (protocols.stop), so the run resumes from there."""
    if sys.platform.startswith("linux"):
        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
        except (OSError, AttributeError):
            return
    if os.getppid() != parent:  # the parent died before the request took effect
        os._exit(1)


def run_local(
    graph: RunGraph,
    store: RunStore,
    runners: PhaseRunners | None = None,
    workers: int | None = None,
    threads: int | None = None,
    reporter: Reporter | None = None,
    cores: int | None = None,
    if_busy: str = "skip",
) -> Outcome:
    """Execute the graph on this machine; done runs are skipped, interrupted ones resumed.

    A run another process writes (its writer lock is held) is ``busy`` with ``if_busy``
    ``skip`` (its dependents ``blocked``), or waited for with ``wait``.

    ``workers == 1`` runs in this process (no pool); otherwise a ``spawn`` process pool
    (fresh interpreters: numba's threading layer is never forked).

    Long because the pool loop keeps its bookkeeping (ready set, futures, interrupts) in one
    place that reads top to bottom.
    """
    reporter = reporter or NullReporter()
    cores = cores or available_cores()
    workers, threads = resolve_parallelism(workers, threads, cores)
    states = plan(graph, store)
    outcome = Outcome()
    todo: list[RunNode] = []
    for node in graph.depth_first():  # a ready run of a started chain goes before a new bed
        if states[node.key] == "done":
            outcome.states[node.key] = "skipped"
        else:  # a run held by a live process is refused (or waited for) by its writer lock
            todo.append(node)
    reporter.plan(len(todo), len(graph.nodes) - len(todo))
    root = str(store.root.resolve())

    def ready(node: RunNode) -> bool:
        return node.parent is None or outcome.states.get(node.parent) in ("done", "skipped")

    if workers == 1 or len(todo) <= 1:
        try:
            _run_serially(graph, todo, states, root, runners, threads or cores, if_busy, outcome, reporter)
        finally:
            reporter.close()
        return outcome

    context = multiprocessing.get_context("spawn")

    def new_pool() -> ProcessPoolExecutor:
        return ProcessPoolExecutor(workers, mp_context=context, initializer=_pool_init, initargs=(cores, os.getpid()))

    running: dict[Future, tuple[RunNode, int]] = {}
    pending = list(todo)
    pool = new_pool()
    loans = ThreadLoans(store, reporter)

    def submit(node: RunNode, t: int) -> Future:
        loans.started(node.key, t)
        return pool.submit(execute_node, node.payload(), root, runners, t, if_busy=if_busy,
                           loan_file=loans.path(node.key))  # the current pool  # fmt: skip

    asked: set[int] = set()  # pool workers sent SIGTERM after a stop request
    stopper = graceful_stop.graceful()
    stopper.__enter__()  # left in the finally clause below
    try:
        while pending or running:
            if graceful_stop.requested() is not None:
                # a stop signal: no new run; the running ones checkpoint and stop (each worker
                # gets SIGTERM once, which it takes as the same request), then this one stops
                asked |= _ask_workers_to_stop(pool, store, [n.key for n, _ in running.values()], asked)
                if not running:
                    break
            startable = [n for n in pending if ready(n)] if graceful_stop.requested() is None else []
            if startable and len(running) < workers:
                loans.reclaim()  # a run can start: the cores lent out come back first
            free_cores = cores - loans.in_use()
            slots = min(workers - len(running), len(startable), free_cores)
            for node in startable[: max(slots, 0)]:
                t = threads or max(1, free_cores // slots)
                pending.remove(node)
                reporter.started(node.key, t, resumed=states[node.key] == "interrupted")
                try:
                    running[submit(node, t)] = (node, t)
                except BrokenProcessPool:  # the pool broke between two waits: retry in a fresh one
                    _discard_broken(pool)
                    pool = new_pool()
                    running[submit(node, t)] = (node, t)
            if not running:
                break  # the rest is blocked (or a stop was asked for)
            if not [n for n in pending if ready(n)] or len(running) == workers:
                loans.lend(cores - loans.in_use())  # nothing can start: idle cores to a running run
            done, _ = wait(list(running), timeout=0.5, return_when=FIRST_COMPLETED)
            reporter.tick([n.key for n, _ in running.values()])
            broken = False
            for fut in done:
                node, _ = running.pop(fut)
                loans.ended(node.key)
                err = fut.exception()
                if err is None:
                    _record(graph, node.key, fut.result(), outcome, reporter)
                    pending = [n for n in pending if n.key not in outcome.states]
                    continue
                if isinstance(err, KeyboardInterrupt):  # the worker stopped after a checkpoint
                    message = "stopped; run again to resume from its checkpoint"
                    outcome.states[node.key], outcome.errors[node.key] = "interrupted", message
                    reporter.ended(node.key, "interrupted", message)
                    continue
                if isinstance(err, BrokenProcessPool):
                    broken = True
                    message = "a worker process died (killed?); run again to resume from the checkpoint"
                    outcome.states[node.key], outcome.errors[node.key] = "interrupted", message
                    reporter.ended(node.key, "interrupted", message)
                else:
                    message = err.message if isinstance(err, RunFailed) else f"{type(err).__name__}: {err}"
                    outcome.states[node.key], outcome.errors[node.key] = "failed", message
                    reporter.ended(node.key, "failed", message)
                _mark_blocked(graph, node.key, outcome, reporter, f"upstream {node.key} did not finish")
                pending = [n for n in pending if n.key not in outcome.states]
            if broken:  # every run in flight died with the pool; carry on with a fresh pool
                _discard_broken(pool)
                pool = new_pool()
        if pending:  # stopped before the end (a stop that came as the last run ended stops nothing)
            graceful_stop.check()
    except KeyboardInterrupt:
        pool.shutdown(wait=True, cancel_futures=True)
        raise
    finally:
        stopper.__exit__(None, None, None)
        pool.shutdown(wait=True)
        loans.close()
        reporter.close()
    return outcome


def _discard_broken(pool: ProcessPoolExecutor) -> None:
    """Shut down a pool one of whose workers died. Python's pool ends the others with SIGTERM
    and waits for them, but a worker takes SIGTERM as a stop request (protocols.stop): it stops
    its run after a checkpoint and then waits for work that never comes, and the shutdown with
    it, for ever. So the workers still alive are killed outright; their runs were reported
    interrupted with the pool, and resume from their last checkpoint (written atomically)."""
    for process in list((getattr(pool, "_processes", None) or {}).values()):
        if process.is_alive():
            process.kill()
    pool.shutdown(wait=True, cancel_futures=True)


def _ask_workers_to_stop(pool: ProcessPoolExecutor, store: RunStore, keys: list[str], asked: set[int]) -> set[int]:
    """SIGTERM to the pool workers writing the runs ``keys`` (the pid in their status; a worker
    takes it as a stop request: protocols.stop), each once; an idle worker is left alone, as
    it would die of it and break the pool. Returns the pids signalled now. A run that has not
    yet written its status is asked on a later call."""
    workers = set(getattr(pool, "_processes", None) or {})
    sent = set()
    for key in keys:
        pid = (store.status(key) or {}).get("pid")
        if pid in workers and pid not in asked:
            try:
                os.kill(pid, signal.SIGTERM)
                sent.add(pid)
            except OSError:
                pass  # already gone
    return sent


def dask_client(scheduler: str | None = None, slurm: dict | None = None, local_workers: int | None = None):
    """A ``distributed.Client``: connect to ``scheduler``, start a dask-jobqueue SLURM cluster from
    ``slurm``, or (``local_workers``) start a ``LocalCluster`` of that many one-slot workers."""
    try:
        from distributed import Client
    except ImportError:
        raise ExecutorError("the Dask executor needs dask[distributed]: pip install 'sleeperstudy[dask]'") from None
    if scheduler:
        try:
            return Client(scheduler, timeout="20s")
        except (OSError, TimeoutError) as err:
            raise ExecutorError(f"--scheduler: {scheduler!r} -- cannot connect ({err})") from None
    if slurm is not None:
        try:
            from dask_jobqueue import SLURMCluster
        except ImportError:
            raise ExecutorError("executor.slurm needs dask-jobqueue: pip install dask-jobqueue") from None
        kwargs = dict(slurm)
        jobs = int(kwargs.pop("jobs", 1))
        cluster = SLURMCluster(**kwargs)
        cluster.scale(jobs=jobs)
        return Client(cluster)
    if local_workers:
        from distributed import LocalCluster

        cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1, dashboard_address=None)
        return Client(cluster)
    raise ExecutorError("the Dask executor needs --scheduler ADDRESS or an [executor.slurm] block")


def run_dask(
    graph: RunGraph,
    store: RunStore,
    client: Any,
    runners: PhaseRunners | None = None,
    threads: int | None = None,
    reporter: Reporter | None = None,
    if_busy: str = "skip",
) -> Outcome:
    """Execute the graph on a Dask cluster (the store must be on a file system every worker sees).

    Each run is one task that depends on its upstream task; ``threads`` numba threads per
    run (default 1: start Dask workers with as many task slots as cores). A worker that dies
    mid-run loses nothing: Dask gives its task to another worker (up to the scheduler's
    ``allowed-failures``), which takes over the dead writer's lock and resumes the run from
    its last checkpoint; a task Dask gives up on is ``interrupted`` and resumes on the next
    ``run``.
    """
    from distributed import KilledWorker, as_completed

    reporter = reporter or NullReporter()
    threads = threads or 1
    states = plan(graph, store)
    outcome = Outcome()
    root = str(store.root.resolve())
    tag = uuid.uuid4().hex[:8]
    futures: dict[str, Any] = {}
    for node in graph.order():
        if states[node.key] == "done":
            outcome.states[node.key] = "skipped"
            continue
        deps = [futures[node.parent]] if node.parent in futures else []
        futures[node.key] = client.submit(
            execute_node, node.payload(), root, runners, threads, *deps, if_busy=if_busy, key=f"{node.key}-{tag}",
            pure=False,
        )  # fmt: skip
    reporter.plan(len(futures), len(graph.nodes) - len(futures))
    by_future = {f.key: k for k, f in futures.items()}
    for key in futures:
        reporter.started(key, threads, resumed=states[key] == "interrupted")
    try:
        for fut in as_completed(list(futures.values())):
            key = by_future[fut.key]
            if fut.status == "finished":
                _record(graph, key, fut.result(), outcome, reporter)
                continue
            err = fut.exception()
            if isinstance(err, RunFailed) and err.key != key:
                outcome.states[key], outcome.errors[key] = "blocked", f"upstream {err.key} failed"
            elif isinstance(err, UpstreamNotDone):
                outcome.states[key], outcome.errors[key] = "blocked", err.message
            elif isinstance(err, KilledWorker):  # Dask gave up on it after allowed-failures worker deaths
                message = "its Dask workers died (killed?); run again to resume from the checkpoint"
                outcome.states[key], outcome.errors[key] = "interrupted", message
            else:
                message = err.message if isinstance(err, RunFailed) else f"{type(err).__name__}: {err}"
                outcome.states[key], outcome.errors[key] = "failed", message
            reporter.ended(key, outcome.states[key], outcome.errors[key])
    finally:
        reporter.close()
    return outcome
