"""Run a snippet that prints a hash in a fresh interpreter whose numpy and OpenBLAS take another
CPU's code path: the tests that prove a result does not depend on the CPU compare its output
with the default path's."""

import os
import subprocess
import sys

import pytest

# OpenBLAS held to its oldest x86-64 kernel; numpy to its baseline loops (no AVX2, FMA, AVX-512)
OTHER_CPU_PATHS = [{"OPENBLAS_CORETYPE": "Prescott"}, {"NPY_DISABLE_CPU_FEATURES": "X86_V3"}]


def printed_bits(code: str, extra: dict) -> str:
    env = {k: v for k, v in os.environ.items() if k not in ("OPENBLAS_CORETYPE", "NPY_DISABLE_CPU_FEATURES")}
    out = subprocess.run([sys.executable, "-c", code], env=env | extra, capture_output=True, text=True)
    if out.returncode and "NPY_DISABLE_CPU_FEATURES" in out.stderr:
        pytest.skip(f"this CPU has no numpy loop above the baseline to disable: {out.stderr.strip()[-200:]}")
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()
