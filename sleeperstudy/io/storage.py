"""Writes that fail on a read-only or full disk become one line that names the file.

Every file of a run is written through a temporary file and a rename (checkpoints, JSON
markers) or appended in place (time series); a failed write removes its temporary file, so
the last good checkpoint is what stays and the run resumes from it once the disk is fixed.
"""

from __future__ import annotations

import errno as errno_codes
import os
import re
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import StorageError

ADVICE = {
    errno_codes.ENOSPC: "free space",
    errno_codes.EDQUOT: "free space (quota)",
    errno_codes.EROFS: "use a writable --store",
    errno_codes.EACCES: "use a writable --store",
    errno_codes.EPERM: "use a writable --store",
}


def _errno(err: OSError) -> int | None:
    if err.errno:
        return err.errno
    found = re.search(r"errno = (\d+)", str(err))  # h5py puts the C errno in its message
    return int(found.group(1)) if found else None


def describe(path: Path, err: OSError) -> str:
    """``store: cannot write <path> -- No space left on device; ... free space and run again``."""
    code = _errno(err)
    reason = os.strerror(code) if code else " ".join(str(err).split())
    advice = ADVICE.get(code, "fix the store")
    return (
        f"store: cannot write {path} -- {reason}; the last good checkpoint is kept ({advice} and run the same "
        "command again to resume)"
    )


@contextmanager
def writing(path: Path, tmp: Path | None = None) -> Iterator[None]:
    """Turn an ``OSError`` while writing ``path`` into :class:`StorageError` (one line),
    removing the temporary file ``tmp`` of an atomic write."""
    try:
        yield
    except StorageError:
        raise
    except OSError as err:
        if tmp is not None:
            try:
                Path(tmp).unlink(missing_ok=True)
            except OSError:
                pass
        raise StorageError(describe(Path(path), err)) from None
