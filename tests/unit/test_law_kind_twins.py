"""The contact traversals come in two compilations per law kind (dem._jit.specialised): the
twin for the laws without damage must hold none of the Hertzian laws' code, which cost the
linear law 17 % per sphere-step when it was compiled into every traversal
(docs/benchmarks.md, "Cost of the contact law")."""

import os
import subprocess
import sys
import textwrap

import pytest

from sleeperstudy.dem import _jit

FLAG = True


def _flagged(x):
    return x + 1.0 if FLAG else x - 1.0


def test_specialised_freezes_the_replaced_global_and_leaves_the_original_alone():
    off = _jit.jit(_jit.specialised(_flagged, "_off", FLAG=False))
    on = _jit.jit(_flagged)
    assert off(1.0) == 0.0
    assert on(1.0) == 2.0
    assert off.py_func.__name__ == "_flagged_off"  # its own cache entry


def test_specialised_refuses_a_global_the_function_does_not_have():
    with pytest.raises(NameError, match="NOT_A_GLOBAL"):
        _jit.specialised(_flagged, "_x", NOT_A_GLOBAL=1)


PROBE = textwrap.dedent(
    """
    import numpy as np
    from sleeperstudy.dem.contact import pairs, pairs_batched, sphere_totals
    from sleeperstudy.verify.scenes import floor, spheres_scene

    s = spheres_scene([(0, 0, 0.0095), (0, 0, 0.0285)], 0.01, [(1e8, 0.3, 0.5, 2600), (1e9, 0.3, 0.5, 2600)],
                      walls=[floor()])
    law = s.laws[0]
    pair = (0, 2, s.bodies, s.spheres, s.pairs, s.mats, 1e-6, 0.0, 0, law)
    wall = (0, 2, s.bodies, s.spheres, s.pairs, s.walls, s.mats, 1e-6, 0.0, 0, law)
    for name, kernel, args in (("pair", pairs._pair_block, pair), ("pair_linear", pairs._pair_block_linear, pair),
                               ("pair_batched", pairs_batched.pair_block_batched, pair),
                               ("totals", sphere_totals.sphere_block, wall),
                               ("totals_linear", sphere_totals.sphere_block_linear, wall)):
        kernel(*args)
        ir = "".join(kernel.inspect_llvm(sig) for sig in kernel.signatures)
        print(name, "hertz" in ir)
    """
)


def test_the_linear_traversals_hold_no_hertzian_code(tmp_path):
    # a fresh numba cache, so the kernels are compiled here and their LLVM IR can be read
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "cache"), NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    found = dict(line.split() for line in out.stdout.splitlines())
    # control: the generic traversals do call the Hertzian law
    assert found == {"pair": "True", "pair_linear": "False", "pair_batched": "False", "totals": "True",
                     "totals_linear": "False"}  # fmt: skip
