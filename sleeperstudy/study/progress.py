"""Console progress on stderr: one line per run; on a terminal a bar over the running runs,
in a log (not a terminal) one line per stage and a progress line at a steady interval."""

from __future__ import annotations

import shutil
import sys
import threading
import time
from typing import IO, Any

from .progress_lines import log_interval, progress_line, stage_line
from .store import RunStore


class Reporter:
    """Prints run transitions; on a terminal draws a one-line bar over the running runs'
    ``progress.json``, in a log prints their stages and progress lines (:meth:`watching`).

    Parameters
    ----------
    enabled : bool, optional
        Default: on (``--json`` turns it off).
    log : bool, optional
        Log lines instead of a bar; default: when ``stream`` (stderr) is not a terminal.
    """

    def __init__(self, store: RunStore | None = None, stream: IO[str] | None = None, enabled: bool | None = None,
                 log: bool | None = None, every: float | None = None):  # fmt: skip
        self.stream = stream or sys.stderr
        self.enabled = True if enabled is None else enabled
        self.log = (not self.stream.isatty()) if log is None else log
        self.every = log_interval() if every is None else every
        self.store = store
        self.total = 0
        self.finished = 0
        self._bar = False
        self._started: dict[str, float] = {}
        self._write_lock = threading.Lock()
        self.poll = 1.0
        self._watcher: threading.Thread | None = None
        self._stop = threading.Event()

    def _clear(self) -> None:
        if self._bar:
            self.stream.write("\r" + " " * (shutil.get_terminal_size().columns - 1) + "\r")
            self._bar = False

    def line(self, text: str) -> None:
        """Print one line (above the bar)."""
        if not self.enabled:
            return
        with self._write_lock:
            self._clear()
            self.stream.write(text + "\n")
            self.stream.flush()

    def _start_watching(self) -> None:
        """In a log: a thread (from the first run started until :meth:`close`) reads the
        running runs' ``progress.json`` every ``poll`` s and prints a line at each new stage
        and a progress line every ``every`` s."""
        if self._watcher is not None or not (self.enabled and self.log and self.store is not None):
            return
        self._stop = threading.Event()
        self._watcher = threading.Thread(target=self._watch, args=(self._stop, self.poll), daemon=True)
        self._watcher.start()

    def _stop_watching(self) -> None:
        if self._watcher is not None:
            self._stop.set()
            self._watcher.join()
            self._watcher = None

    def _watch(self, stop: threading.Event, poll: float) -> None:
        stages: dict[str, tuple] = {}
        last = time.time()
        while not stop.wait(poll):
            due = time.time() - last >= self.every
            for key in list(self._started):
                record = self.store.progress(key) or {}
                if "stage_index" not in record:
                    continue  # not started yet, or a phase without stage records
                stage = (record["stage_index"], record["stage"])
                if stages.get(key) != stage:
                    stages[key] = stage
                    self.line("  " + stage_line(key, record))
                elif due:
                    self.line("  " + progress_line(key, record))
            if due:
                last = time.time()

    def plan(self, total: int, skipped: int) -> None:
        """Announce how many runs will execute."""
        self.total = total
        self.line(f"{total} run(s) to execute, {skipped} already done")

    def started(self, key: str, threads: int | None = None, resumed: bool = False) -> None:
        """A run started (or resumed from its checkpoint)."""
        self._started[key] = time.time()
        self._start_watching()
        what = "resume" if resumed else "start "
        self.line(f"  {what} {key}" + (f"  ({threads} thread{'s' if threads != 1 else ''})" if threads else ""))

    def ended(self, key: str, state: str, message: str = "") -> None:
        """A run ended: ``done``, ``failed``, ``blocked`` or ``interrupted``."""
        self.finished += 1
        wall = time.time() - self._started.pop(key, time.time())
        tail = f"  {message}" if message else ""
        self.line(f"  {state:<6} {key}  [{self.finished}/{self.total}, {wall:.1f} s]{tail}")

    def tick(self, running: list[str]) -> None:
        """Redraw the bar for the running runs (on a terminal; a log has :meth:`watching`)."""
        if not self.enabled or self.log or self.store is None or not running:
            return
        parts = []
        for key in running[:3]:
            record = self.store.progress(key) or {}
            frac = record.get("fraction")
            if isinstance(frac, int | float):
                width = 20
                filled = int(round(max(0.0, min(1.0, frac)) * width))
                parts.append(f"{key[:16]} [{'#' * filled}{'.' * (width - filled)}] {100 * frac:5.1f}%")
            else:
                parts.append(f"{key[:16]} {record.get('message', '...')[:30]}")
        text = " | ".join(parts)
        cols = shutil.get_terminal_size().columns - 1
        with self._write_lock:
            self.stream.write("\r" + text[:cols].ljust(cols))
            self.stream.flush()
            self._bar = True

    def close(self) -> None:
        """Stop watching the runs' progress; remove the bar."""
        self._stop_watching()
        if self.enabled:
            self._clear()
            self.stream.flush()


class NullReporter(Reporter):
    """Prints nothing."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(enabled=False)
