"""The kernels' results do not depend on the machine code numba makes for them: a drop of 40
thesis clumps, 400 steps (pair law, walls, clump integration, rebuilds), gives the same bits
compiled for the baseline x86-64 (SSE2, no FMA, 2-wide vectors at most) as compiled for this
CPU (its own instruction set and cost model; on AMD Zen 3 the batched pair law then runs as
AVX2 vectors, dem._jit.COST_MODEL). That holds because the kernels use no fastmath: no
reassociation and no fused multiply-adds, and a vector lane rounds as the scalar code does.
Measured on an AMD EPYC (Zen 3), 17 Dec 2026: the same hash both ways. Slow: each variant
compiles its kernels into an empty cache (about a minute)."""

import os
import subprocess
import sys

import pytest

DROP_BITS = """
import hashlib, numpy as np
from sleeperstudy.scene import engine
from sleeperstudy.tools.demo import drop_scene
s = drop_scene(40, seed=1)
engine.run(s, steps=400)
b = s.bodies
arrays = [b.pos, b.vel, b.quat, b.angmom, s.pairs.fs, s.pairs.force, s.params]
print(hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)).hexdigest())
"""


def _bits(cache, **env) -> str:
    run_env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CPU_NAME", "NUMBA_CPU_FEATURES")}
    run_env.update(env, NUMBA_CACHE_DIR=str(cache))
    out = subprocess.run([sys.executable, "-c", DROP_BITS], env=run_env, capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-2000:]
    return out.stdout.strip()


@pytest.mark.slow
def test_the_kernels_give_the_same_bits_compiled_for_the_baseline_x86_64_and_for_this_cpu(tmp_path):
    assert _bits(tmp_path / "generic", NUMBA_CPU_NAME="generic") == _bits(tmp_path / "host")
