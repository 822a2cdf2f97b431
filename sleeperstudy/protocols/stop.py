"""A clean stop at the next chunk: SIGTERM (a batch scheduler's time limit, ``kill``, the end
of a session) or a first Ctrl-C while a phase runs asks it to write its checkpoint at the
next chunk boundary and stop, so no stepping since the last periodic checkpoint is lost
(up to ``checkpoint_every``, 5 minutes, before). The run is marked ``interrupted`` and
resumes bit for bit. A second Ctrl-C stops at once (the last checkpoint is kept).

Only the main thread can take signals, so the handlers are installed there only (a Dask
worker's task thread keeps the default behaviour)."""

from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

SIGNALS = (signal.SIGTERM, signal.SIGINT)


class StopRequested(KeyboardInterrupt):
    """Raised after the checkpoint that a stop signal asked for (a KeyboardInterrupt, so the
    run is marked ``interrupted`` wherever a Ctrl-C would be)."""

    def __init__(self, signum: int) -> None:
        super().__init__(f"stopped by {signal.Signals(signum).name} after writing a checkpoint")
        self.signum = signum


_requested: list[int] = []  # the signal that asked for a stop, inside the outermost region
_depth = [0]  # nested regions (a study runs phases): only the outermost installs and clears


def requested() -> int | None:
    """The signal that asked for a stop, or ``None``."""
    return _requested[0] if _requested else None


def check() -> None:
    """Raise :class:`StopRequested` if a stop was asked for (call it once the state is saved)."""
    if _requested:
        raise StopRequested(_requested[0])


def _ask(signum, frame) -> None:
    if signum == signal.SIGINT and _requested:
        raise KeyboardInterrupt  # a second Ctrl-C: now
    if not _requested:
        _requested.append(signum)
        name = signal.Signals(signum).name
        print(f"{name}: stopping after a checkpoint at the next chunk (Ctrl-C again to stop now)",
              file=sys.stderr, flush=True)  # fmt: skip


@contextmanager
def graceful():
    """Within, SIGTERM and SIGINT ask for a stop (:func:`requested`) instead of ending the
    process at once; the code inside checkpoints and calls :func:`check`."""
    outermost = _depth[0] == 0 and threading.current_thread() is threading.main_thread()
    previous = {s: signal.signal(s, _ask) for s in SIGNALS} if outermost else {}
    _depth[0] += 1
    try:
        yield
    finally:
        _depth[0] -= 1
        if outermost:
            for s, handler in previous.items():
                signal.signal(s, handler)
            _requested.clear()
