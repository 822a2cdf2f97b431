"""Whether a kernel compiles to SIMD code: its LLVM IR read in a fresh interpreter with a
fresh numba cache (a kernel loaded from the cache has no IR to read)."""

import os
import subprocess
import sys


def vector_markers(setup: str, kernel: str, cache_dir) -> list[str]:
    """Run ``setup`` (which calls ``kernel`` once, so that it is compiled), then report
    whether its IR holds vectors of doubles and a vectorised square root: ["True", "True"]
    for a loop LLVM vectorised. Every target numba supports has at least 2-wide doubles."""
    code = f"{setup}\nir = {kernel}.inspect_llvm({kernel}.signatures[0])\nprint('x double>' in ir, 'sqrt.v' in ir)\n"
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir), NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.split()
