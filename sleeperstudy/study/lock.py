"""One writer per run folder: an exclusive ``flock`` on ``<run>/writer.lock`` naming its holder.

The kernel drops a ``flock`` when its process dies (kill -9 included), so a lock left by a
killed process can never block: the next writer gets the lock at once, finds the dead
holder's record still in the file and takes over (``RunLock.took_over`` names it). The
lock file is never deleted (deleting it would let a late opener lock an orphaned inode);
a free lock is an empty file. ``flock`` conflicts between two open files of one process
too, so two threads of one Dask worker cannot both write a run either.

File systems without ``flock`` (some parallel file systems) fall back to the record alone:
a record whose holder is alive (same host: its pid exists; another host: the record is
younger than :data:`FOREIGN_STALE_AFTER`) refuses; that fallback is not race-free.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from ..errors import SleeperstudyError
from ..io.storage import writing

LOCK_FILE = "writer.lock"
BUSY_POLICIES = ("skip", "wait")
# without flock: a holder on another host whose record is older than this is taken as dead [s]
FOREIGN_STALE_AFTER = 600.0


@dataclass(frozen=True)
class Holder:
    """Who holds (or last held) a run's lock."""

    host: str
    pid: int
    since: float

    def describe(self) -> str:
        """``host h, pid 123, since 2026-01-02 10:11:12``."""
        stamp = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(self.since))
        return f"host {self.host}, pid {self.pid}, since {stamp}"

    def alive(self) -> bool:
        """Whether the holder may still run (only decidable for a process on this host)."""
        if self.host != socket.gethostname():
            return time.time() - self.since < FOREIGN_STALE_AFTER
        try:
            os.kill(self.pid, 0)
        except ProcessLookupError:
            return False
        except PermissionError:
            return True
        return True


class RunBusy(SleeperstudyError, RuntimeError):
    """Another process writes this run; it is not started twice."""

    def __init__(self, key: str, holder: Holder | None) -> None:
        who = holder.describe() if holder else "a process that is still writing its record"
        self.what = f"run {key} is being written by {who}"
        super().__init__(f"{self.what}; not started twice (--if-busy wait waits for it)")
        self.key = key
        self.holder = holder


def _read_holder(fd: int) -> Holder | None:
    os.lseek(fd, 0, os.SEEK_SET)
    raw = b""
    while chunk := os.read(fd, 4096):
        raw += chunk
    try:
        data = json.loads(raw.decode("utf-8"))
        return Holder(str(data["host"]), int(data["pid"]), float(data["since"]))
    except (ValueError, KeyError, TypeError):
        return None  # free (empty) or a record being written


def _write_holder(fd: int, holder: Holder | None) -> None:
    text = b"" if holder is None else json.dumps(holder.__dict__).encode("utf-8")
    os.ftruncate(fd, 0)
    os.lseek(fd, 0, os.SEEK_SET)
    os.write(fd, text)
    os.fsync(fd)


class RunLock:
    """The writer lock of one run folder (a context manager once acquired).

    Parameters
    ----------
    folder : Path
        The run folder (created if missing).
    key : str
        The run's key, for messages.
    """

    def __init__(self, folder: Path, key: str) -> None:
        self.folder = Path(folder)
        self.key = key
        self.path = self.folder / LOCK_FILE
        self.took_over: Holder | None = None  # the dead holder whose lock this one replaced
        self._fd: int | None = None

    def acquire(self, if_busy: str = "skip", poll: float = 1.0, on_wait: Callable[[RunBusy], None] | None = None):
        """Take the lock; when another process holds it, raise :class:`RunBusy` (``skip``)
        or poll every ``poll`` s until it is free (``wait``; ``on_wait(busy)`` is called once)."""
        if if_busy not in BUSY_POLICIES:
            raise ValueError(f"if_busy: {if_busy!r}; allowed: {', '.join(BUSY_POLICIES)}")
        with writing(self.path):
            self.folder.mkdir(parents=True, exist_ok=True)
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        told = False
        try:
            while True:
                busy = self._try(fd)
                if busy is None:
                    break
                if if_busy == "skip":
                    raise busy
                if on_wait is not None and not told:
                    on_wait(busy)
                    told = True
                time.sleep(poll)
            previous = _read_holder(fd)
            self.took_over = previous  # a record left in a free lock: its writer died holding it
            with writing(self.path):
                _write_holder(fd, Holder(socket.gethostname(), os.getpid(), time.time()))
        except BaseException:
            os.close(fd)
            raise
        self._fd = fd
        return self

    def _try(self, fd: int) -> RunBusy | None:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return None
        except BlockingIOError:
            return RunBusy(self.key, _read_holder(fd))
        except OSError as err:
            if err.errno not in (errno.ENOLCK, errno.EOPNOTSUPP, errno.ENOSYS, errno.EINVAL):
                raise
        holder = _read_holder(fd)  # no flock here: the record is the lock
        return RunBusy(self.key, holder) if holder is not None and holder.alive() else None

    def release(self) -> None:
        """Empty the record, then drop the lock (a free lock is an empty file)."""
        if self._fd is None:
            return
        try:
            _write_holder(self._fd, None)
        except OSError:
            pass  # a full or read-only disk: the kernel still drops the flock below
        finally:
            os.close(self._fd)
            self._fd = None

    def __enter__(self) -> RunLock:
        return self

    def __exit__(self, *exc) -> None:
        self.release()
