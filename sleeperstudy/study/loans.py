"""Thread loans: cores that no waiting run can use are lent to a running run.

A study's last runs would otherwise hold one thread each while the other cores idle (the tail
of a study on two one-thread workers: a last bed's placement and load alone on one core). The
local pool writes each running run's thread count into a file of its own; the run reads it at
its progress ticks, between chunks of steps, in the thread that runs the kernels, and sets
numba's thread count to it. Results do not depend on the thread count (bit for bit), so a loan
changes only the wall time. A loan is taken back as soon as a waiting run can start.
"""

from __future__ import annotations

import shutil
import tempfile
import time
from pathlib import Path
from typing import Any

from .store import write_json_atomic

# a loan costs the run a compilation of the parallel kernels if its cache lacks them (tens of
# seconds cold): lent only to a run with at least this much left by its own estimate
LEND_MIN_ETA_S = 300.0
# how often the pool looks for a run to lend to, and a run for its file [s]
LEND_EVERY_S = 10.0
FOLLOW_EVERY_S = 2.0


class ThreadLoans:
    """The pool's side: the thread count each running run started with and has now."""

    def __init__(self, store, reporter) -> None:
        self.store = store
        self.reporter = reporter
        self.folder = Path(tempfile.mkdtemp(prefix="sleeperstudy-threads-"))
        self.base: dict[str, int] = {}
        self.now: dict[str, int] = {}
        self._next_lend = 0.0

    def path(self, key: str) -> str:
        """The file the run ``key`` follows."""
        return str(self.folder / key)

    def started(self, key: str, threads: int) -> None:
        self.base[key] = self.now[key] = threads
        self._write(key)

    def ended(self, key: str) -> None:
        self.base.pop(key, None)
        self.now.pop(key, None)

    def in_use(self) -> int:
        return sum(self.now.values())

    def reclaim(self) -> None:
        """Every loan back (a waiting run can start)."""
        for key, base in self.base.items():
            if self.now[key] > base:
                self.now[key] = base
                self._write(key)
                self.reporter.line(f"  {key}: back to {base} thread{'s' * (base > 1)}")

    def lend(self, free: int) -> None:
        """``free`` idle cores to the running run with the most time left, if it has enough left."""
        if free < 1 or not self.now or time.monotonic() < self._next_lend:
            return
        self._next_lend = time.monotonic() + LEND_EVERY_S
        eta = {key: _eta(self.store.progress(key)) for key in self.now}
        key = max(eta, key=lambda k: eta[k])
        if eta[key] < LEND_MIN_ETA_S:
            return
        self.now[key] += free
        self._write(key)
        lent = self.now[key] - self.base[key]
        self.reporter.line(f"  {key}: {self.now[key]} threads (lent {lent} idle core{'s' * (lent > 1)})")

    def close(self) -> None:
        shutil.rmtree(self.folder, ignore_errors=True)

    def _write(self, key: str) -> None:
        write_json_atomic(Path(self.path(key)), self.now[key])


def _eta(record: dict | None) -> float:
    try:
        return float((record or {}).get("run_eta_s") or 0.0)
    except (TypeError, ValueError):
        return 0.0


class FollowLoan:
    """The run's side: a progress sink that passes everything on to ``sink`` and, at most every
    FOLLOW_EVERY_S, sets numba's thread count to the one in ``path`` (if it can be read)."""

    def __init__(self, sink, path: str) -> None:
        self.sink = sink
        self.path = Path(path)
        self._next = 0.0

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        self._follow()
        return self.sink(*args, **kwargs)

    def update(self, record) -> Any:
        self._follow()
        return self.sink.update(record)

    def _follow(self) -> None:
        now = time.monotonic()
        if now < self._next:
            return
        self._next = now + FOLLOW_EVERY_S
        try:
            threads = int(self.path.read_text().split()[0])
        except (OSError, ValueError, IndexError):
            return
        import numba

        threads = max(1, min(threads, numba.config.NUMBA_NUM_THREADS))
        if threads != numba.get_num_threads():
            numba.set_num_threads(threads)
