"""Console progress: one line per run plus a bar for the running phase (only on a terminal)."""

from __future__ import annotations

import shutil
import sys
import time
from typing import IO, Any

from .store import RunStore


class Reporter:
    """Prints run transitions; draws a one-line bar over the running runs' ``progress.json``.

    Parameters
    ----------
    enabled : bool, optional
        Default: only when ``stream`` is a terminal (quiet in pipes, logs and ``--json``).
    """

    def __init__(self, store: RunStore | None = None, stream: IO[str] | None = None, enabled: bool | None = None):
        self.stream = stream or sys.stdout
        self.enabled = self.stream.isatty() if enabled is None else enabled
        self.store = store
        self.total = 0
        self.finished = 0
        self._bar = False
        self._started: dict[str, float] = {}

    def _clear(self) -> None:
        if self._bar:
            self.stream.write("\r" + " " * (shutil.get_terminal_size().columns - 1) + "\r")
            self._bar = False

    def line(self, text: str) -> None:
        """Print one line (above the bar)."""
        if not self.enabled:
            return
        self._clear()
        self.stream.write(text + "\n")
        self.stream.flush()

    def plan(self, total: int, skipped: int) -> None:
        """Announce how many runs will execute."""
        self.total = total
        self.line(f"{total} run(s) to execute, {skipped} already done")

    def started(self, key: str, threads: int | None = None, resumed: bool = False) -> None:
        """A run started (or resumed from its checkpoint)."""
        self._started[key] = time.time()
        what = "resume" if resumed else "start "
        self.line(f"  {what} {key}" + (f"  ({threads} thread{'s' if threads != 1 else ''})" if threads else ""))

    def ended(self, key: str, state: str, message: str = "") -> None:
        """A run ended: ``done``, ``failed``, ``blocked`` or ``interrupted``."""
        self.finished += 1
        wall = time.time() - self._started.pop(key, time.time())
        tail = f"  {message}" if message else ""
        self.line(f"  {state:<6} {key}  [{self.finished}/{self.total}, {wall:.1f} s]{tail}")

    def tick(self, running: list[str]) -> None:
        """Redraw the bar for the running runs."""
        if not self.enabled or self.store is None or not running:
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
        self.stream.write("\r" + text[:cols].ljust(cols))
        self.stream.flush()
        self._bar = True

    def close(self) -> None:
        """Remove the bar."""
        if self.enabled:
            self._clear()
            self.stream.flush()


class NullReporter(Reporter):
    """Prints nothing."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(enabled=False)
