"""The one place that sets numba's jit flags (DESIGN.md: no inline flags elsewhere).

``cache=True`` keeps compiled kernels on disk between processes.
``error_model="numpy"`` drops Python's zero-division checks from hot loops.
No fastmath: the instability checks rely on NaN and Inf behaving as IEEE says, and
bit-identical restarts rely on a fixed operation order.
"""

import numba

_FLAGS = {"cache": True, "error_model": "numpy", "nogil": True}

prange = numba.prange


def jit(fn):
    """Serial kernel."""
    return numba.njit(**_FLAGS)(fn)


def pjit(fn):
    """Parallel kernel: its ``prange`` loops are owner-computes (no shared writes)."""
    return numba.njit(parallel=True, **_FLAGS)(fn)


def set_threads(n: int | None) -> int:
    """Set the numba thread count (``None`` keeps NUMBA_NUM_THREADS); returns it."""
    if n is not None:
        numba.set_num_threads(max(1, min(int(n), numba.config.NUMBA_NUM_THREADS)))
    return numba.get_num_threads()
