import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))

# Each test process compiles the kernels it meets into the shared numba cache and holds a few
# hundred MB; past four processes a cold cache is compiled that many times over for little gain.
MAX_TEST_PROCESSES = 4


def pytest_xdist_auto_num_workers(config):
    """`-n auto` (pyproject.toml): one test process per usable core, at most MAX_TEST_PROCESSES."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)
    return max(1, min(cores, MAX_TEST_PROCESSES))
