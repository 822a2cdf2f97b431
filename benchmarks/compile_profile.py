"""Where a command's numba compiling goes: self and inclusive compile time per kernel.

    python benchmarks/compile_profile.py prepare-bed --preset small --seed 1 --store /tmp/s

runs one ``sleeperstudy`` command in this process with a cold numba cache (a fresh
NUMBA_CACHE_DIR unless one is set) and prints the compile events numba reports, largest
self time first. Self time excludes the callees compiled inside a kernel's compilation.
"""

import collections
import os
import sys
import tempfile
import time

os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="numba_cold_"))

from numba.core import event  # noqa: E402  (after the cache directory is chosen)


def _kernel_name(ev) -> str:
    fn = ev.data["dispatcher"].py_func
    return f"{fn.__module__.removeprefix('sleeperstudy.')}.{fn.__qualname__}"


def compile_times(buffer):
    """(self seconds, inclusive seconds, compilations) per kernel from numba's compile events."""
    own, incl, count = collections.Counter(), collections.Counter(), collections.Counter()
    stack = []  # [name, start, seconds spent compiling callees]
    for stamp, ev in buffer:
        if ev.is_start:
            stack.append([_kernel_name(ev), stamp, 0.0])
            continue
        name, begun, inner = stack.pop()
        spent = stamp - begun
        own[name] += spent - inner
        incl[name] += spent
        count[name] += 1
        if stack:
            stack[-1][2] += spent
    return own, incl, count


def main(argv: list[str], top: int = 40) -> None:
    from sleeperstudy.cli.app import app

    began = time.perf_counter()
    with event.install_recorder("numba:compile") as rec:
        try:
            app(argv, standalone_mode=False)
        except SystemExit:
            pass
    wall = time.perf_counter() - began
    own, incl, count = compile_times(rec.buffer)
    print(
        f"wall {wall:.1f} s, compiling {sum(own.values()):.1f} s over {len(own)} kernels, "
        f"{sum(count.values())} compilations"
    )
    for name, seconds in own.most_common(top):
        print(f"{seconds:7.2f} s self {incl[name]:7.2f} s incl  x{count[name]}  {name}")


if __name__ == "__main__":
    main(sys.argv[1:])
