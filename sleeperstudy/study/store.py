"""The run store: one folder per run, ``<store>/<phase>-<id>/``.

A run folder holds

- ``spec.json``: written first (phase, id, parent key, phase spec);
- whatever the phase function writes (``checkpoint.h5``, ``result.h5``, ...);
- ``progress.json``: the running phase's latest progress (also a heartbeat);
- ``summary.json``: the phase function's summary, written when it returns;
- ``status.json``: the state marker, rewritten atomically (temporary file + rename) at
  every transition; ``done`` is written last, after every result file is in place.

States: ``pending`` (no folder or no status), ``running`` (a live process holds it),
``interrupted`` (its process died, or its heartbeat went stale), ``done``, ``failed``.

:meth:`RunStore.run` writes a run only under its writer lock (``writer.lock``,
:mod:`sleeperstudy.study.lock`): a second writer is refused with the holder's host, pid and
start time, or waits; after waiting it finds the run done and writes nothing.

A results archive (``sleeperstudy archive``, :mod:`sleeperstudy.study.archive`) has the same
layout without checkpoints and with ``archive.json`` at its root: it is read like a store
(:class:`StoreView` reads several as one) and never written by a run.
"""

from __future__ import annotations

import json
import math
import os
import socket
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..errors import NotFoundError, ResultsError, SleeperstudyError, StorageError
from ..io.storage import writing
from .graph import canonical_json
from .lock import RunBusy, RunLock

STATES = ("pending", "running", "interrupted", "done", "failed")
STATUS_FILE = "status.json"
SPEC_FILE = "spec.json"
SUMMARY_FILE = "summary.json"
PROGRESS_FILE = "progress.json"
ARCHIVE_FILE = "archive.json"  # at the root of a results archive
# a run on another host whose heartbeat is older than this is taken as interrupted [s]
STALE_AFTER = 600.0


def write_json_atomic(path: Path, data: Any, canonical: bool = False) -> None:
    """Write ``data`` as JSON to ``path`` through a temporary file and ``os.replace``."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    text = canonical_json(data) if canonical else json.dumps(data, indent=2, sort_keys=True, allow_nan=True)
    with writing(path, tmp):
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(text + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None


def jsonable(obj: Any) -> Any:
    """Convert numpy scalars/arrays and paths in a summary to plain JSON values."""
    if isinstance(obj, Mapping):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [jsonable(v) for v in obj]
    if isinstance(obj, Path):
        return str(obj)
    if hasattr(obj, "tolist"):
        return jsonable(obj.tolist())
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def one_line(err: BaseException) -> str:
    """An exception as the one line a ``failed`` status records."""
    text = " ".join(str(err).split()) or type(err).__name__
    plain = isinstance(err, RuntimeError | ValueError | SleeperstudyError)
    return text if plain else f"{type(err).__name__}: {text}"


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


class RunStore:
    """Run folders under ``root`` (default ``./runs``)."""

    def __init__(self, root: Path | str = "runs") -> None:
        self.root = Path(root)

    def run_dir(self, key: str) -> Path:
        """Folder of the run ``<phase>-<id>``."""
        return self.root / key

    def status(self, key: str) -> dict:
        """The status record of a run, with ``state`` resolved (see module docstring)."""
        folder = self.run_dir(key)
        record = _read_json(folder / STATUS_FILE)
        if record is None:
            state = "interrupted" if (folder / SPEC_FILE).exists() and any(folder.glob("*.h5")) else "pending"
            return {"state": state}
        if record.get("state") == "running":
            beat = _read_json(folder / PROGRESS_FILE) or {}
            last = max(float(record.get("time", 0)), float(beat.get("time", 0)))
            if record.get("host") == socket.gethostname():
                alive = _pid_alive(int(record.get("pid", -1))) and record.get("pid") != os.getpid()
            else:
                alive = time.time() - last < STALE_AFTER
            if not alive:
                record = dict(record, state="interrupted")
        return record

    def state(self, key: str) -> str:
        """One of :data:`STATES`."""
        return self.status(key)["state"]

    def begin(self, key: str, spec: dict) -> Path:
        """Create the folder, write ``spec.json`` (first) and mark the run ``running``."""
        self.require_writable()
        folder = self.run_dir(key)
        folder.mkdir(parents=True, exist_ok=True)
        old = _read_json(folder / SPEC_FILE)
        if old is not None and old != json.loads(canonical_json(spec)):
            raise RuntimeError(f"run {key}: spec.json in {folder} differs from this run's spec (hash collision?)")
        if old is None:
            write_json_atomic(folder / SPEC_FILE, spec, canonical=True)
        previous = _read_json(folder / STATUS_FILE) or {}
        self._mark(key, "running", attempts=int(previous.get("attempts", 0)) + 1)
        return folder

    def run(
        self,
        key: str,
        spec: dict,
        fn: Callable[[Path, ProgressWriter], dict | None],
        if_busy: str = "skip",
        on_wait: Callable[[RunBusy], None] | None = None,
    ) -> dict:
        """Run ``fn(folder, progress)`` under the store's protocol; its summary (JSON values).

        Takes the run's writer lock (``if_busy``: ``skip`` raises :class:`RunBusy` while
        another process writes the run, ``wait`` waits for it, calling ``on_wait`` once);
        a run found done under the lock is not run again (its summary is returned). Then
        :meth:`begin`, and ``fn`` with a :class:`ProgressWriter` on the run folder; a clean
        stop (Ctrl-C, ``SystemExit``) marks the run ``interrupted`` and an exception ``failed``
        with a one-line reason (both re-raised); otherwise :meth:`finish` with the summary.
        """
        self.require_writable()
        with RunLock(self.run_dir(key), key).acquire(if_busy, on_wait=on_wait):
            if self.state(key) == "done":  # finished by the writer this one waited for
                return self.summary(key) or {}
            folder = self.begin(key, spec)
            try:
                summary = fn(folder, ProgressWriter(folder))
            except (KeyboardInterrupt, SystemExit):
                self._mark_if_possible(key, "interrupted")
                raise
            except StorageError as err:  # resumable once the disk is fixed; the marker may not be writable
                self._mark_if_possible(key, "interrupted", error=one_line(err))
                raise
            except Exception as err:
                self._mark_if_possible(key, "failed", error=one_line(err))
                raise
            summary = jsonable(summary or {})
            self.finish(key, summary)
            return summary

    def finish(self, key: str, summary: dict) -> None:
        """Write ``summary.json``, then (last) the ``done`` status."""
        folder = self.run_dir(key)
        write_json_atomic(folder / SUMMARY_FILE, summary, canonical=True)
        (folder / PROGRESS_FILE).unlink(missing_ok=True)
        self._mark(key, "done")

    def fail(self, key: str, error: str) -> None:
        """Mark the run ``failed`` with a one-line reason."""
        self._mark(key, "failed", error=error)

    def interrupt(self, key: str) -> None:
        """Mark the run ``interrupted`` (a clean stop, e.g. Ctrl-C); it resumes on the next run."""
        self._mark(key, "interrupted")

    def summary(self, key: str) -> dict | None:
        """The phase summary of a finished run (``None`` if absent)."""
        return _read_json(self.run_dir(key) / SUMMARY_FILE)

    def spec(self, key: str) -> dict | None:
        """``spec.json`` of a run (``None`` if absent)."""
        return _read_json(self.run_dir(key) / SPEC_FILE)

    def progress(self, key: str) -> dict | None:
        """Latest progress record of a running run."""
        return _read_json(self.run_dir(key) / PROGRESS_FILE)

    def require_runs(self) -> None:
        """Raise one line for a store that does not exist (:class:`NotFoundError`: a wrong
        ``--store``?) or holds no run yet (:class:`ResultsError`: nothing was run there)."""
        if not self.root.is_dir():
            raise NotFoundError(f"store: {str(self.root)!r} does not exist -- check --store (no run was written there)")
        if not self.keys():
            raise ResultsError(
                f"store: {str(self.root)!r} holds no runs yet -- run `sleeperstudy run` with --store {self.root} first"
            )

    def is_archive(self) -> bool:
        """Whether the root is a results archive (``archive.json``: no checkpoints to run from)."""
        return (self.root / ARCHIVE_FILE).exists()

    def require_writable(self) -> None:
        """One line (:class:`ResultsError`) for a results archive given as a run store."""
        if self.is_archive():
            raise ResultsError(
                f"store: {str(self.root)!r} is a results archive (read only) -- run into a run store; give the "
                "archive to `sleeperstudy report --store` beside it, or `sleeperstudy restore --from` it into the store"
            )

    def keys(self) -> list[str]:
        """Every run folder in the store."""
        if not self.root.is_dir():
            return []
        return sorted(p.name for p in self.root.iterdir() if (p / SPEC_FILE).exists())

    def _mark_if_possible(self, key: str, state: str, **extra: Any) -> None:
        """Record a failure unless the store itself refuses (its own error is the one to report)."""
        try:
            self._mark(key, state, **extra)
        except StorageError:
            pass

    def _mark(self, key: str, state: str, **extra: Any) -> None:
        folder = self.run_dir(key)
        previous = _read_json(folder / STATUS_FILE) or {}
        record = {
            "state": state,
            "time": time.time(),
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "attempts": previous.get("attempts", 0),
            "started": previous.get("started") if state != "running" else time.time(),
        }
        record.update(extra)
        write_json_atomic(folder / STATUS_FILE, record)


class StoreView:
    """Several run stores (or results archives) read as one, for the report: a run is read from
    the first store that holds it finished, else from the first store."""

    def __init__(self, roots: list[Path | str]) -> None:
        if not roots:
            raise ValueError("StoreView needs at least one store")
        self.stores = [RunStore(r) for r in roots]
        self.root = self.stores[0].root

    def _holder(self, key: str) -> RunStore:
        for store in self.stores:
            if store.state(key) == "done":
                return store
        return self.stores[0]

    def run_dir(self, key: str) -> Path:
        return self._holder(key).run_dir(key)

    def status(self, key: str) -> dict:
        return self._holder(key).status(key)

    def state(self, key: str) -> str:
        return self._holder(key).state(key)

    def summary(self, key: str) -> dict | None:
        return self._holder(key).summary(key)

    def spec(self, key: str) -> dict | None:
        return self._holder(key).spec(key)

    def keys(self) -> list[str]:
        return sorted({k for store in self.stores for k in store.keys()})

    def require_runs(self) -> None:
        """Every store must exist (a mistyped one is named); at least one must hold runs."""
        for store in self.stores:
            if not store.root.is_dir():
                store.require_runs()
        if not self.keys():
            self.stores[0].require_runs()


class ProgressWriter:
    """Progress callback handed to a phase function; writes ``progress.json`` at most every ``every`` s.

    Accepts the common call shapes: ``(fraction)``, ``(done, total)``, ``(message)``,
    ``(fraction, message)`` and keyword ``fraction=``/``message=``/``done=``/``total=``.
    """

    def __init__(self, folder: Path, every: float = 1.0) -> None:
        self.path = Path(folder) / PROGRESS_FILE
        self.every = every
        self._last = 0.0

    def __call__(self, *args: Any, **kwargs: Any) -> None:
        numbers = [a for a in args if isinstance(a, int | float) and not isinstance(a, bool)]
        texts = [str(a) for a in args if isinstance(a, str)]
        fraction = kwargs.get("fraction")
        done, total = kwargs.get("done"), kwargs.get("total")
        if fraction is None and done is not None and total:
            fraction = float(done) / float(total)
        if fraction is None and len(numbers) >= 2 and numbers[1]:
            fraction = float(numbers[0]) / float(numbers[1])
        elif fraction is None and len(numbers) == 1:
            fraction = float(numbers[0])
        message = kwargs.get("message") or (texts[0] if texts else "")
        now = time.time()
        if now - self._last < self.every and (fraction is None or fraction < 1.0):
            return
        self._last = now
        self._write({"fraction": fraction, "message": message, "time": now})

    def update(self, record: Mapping[str, Any]) -> None:
        """A phase's progress record (sleeperstudy.protocols.progress): written at every
        stage start and at most every ``every`` s in between, so ``status`` shows stage and ETA."""
        now = time.time()
        if record.get("event") != "stage" and now - self._last < self.every:
            return
        self._last = now
        self._write(dict(record, fraction=record.get("run_fraction"), message=record.get("stage", ""), time=now))

    def _write(self, data: dict) -> None:
        try:
            write_json_atomic(self.path, jsonable(data))
        except OSError:
            pass  # the heartbeat is best effort; a full disk is reported by the phase's own writes
