"""The batched linear pair block (dem.contact.pairs_batched) gives bit for bit what the one-pass
block gives, and its law loop compiles to SIMD code."""

import copy
from pathlib import Path

import numpy as np
import pytest
from llvmlite import binding
from scenes import spheres_scene
from simd_probe import vector_markers

from sleeperstudy.dem._jit import BLOCK, COST_MODEL
from sleeperstudy.dem.contact import pairs, pairs_batched
from sleeperstudy.dem.contact.law import LINEAR
from sleeperstudy.dem.state import FAMILY_PAIR, P_DT, P_XI
from sleeperstudy.scene import engine

MATS = [(1e8, 0.3, 0.4, 2500.0), (5e8, 0.2, 0.6, 3000.0), (3e10, 0.25, 0.45, 2700.0)]


def dense_cloud(n, seed):
    """n spheres of three materials packed so that about half the listed pairs touch, moving
    and spinning, every listed pair holding a shear spring: touching pairs rotate, slide and
    stick, untouched ones open and release their spring."""
    rng = np.random.default_rng(seed)
    side = (n * 4.0 / 3.0 * np.pi * 0.011**3 / 0.62) ** (1 / 3)
    pos = rng.uniform(0, side, (n, 3))
    radius = rng.uniform(0.008, 0.014, n)
    scene = spheres_scene(pos, radius, MATS, mat=rng.integers(0, 3, n), xi=0.2, skin=0.006)
    scene.bodies.vel[:] = rng.normal(0, 0.3, (n, 3))
    scene.bodies.omega[:] = rng.normal(0, 20, (n, 3))
    engine.rebuild(scene)
    m = int(scene.pairs.start[-1])
    scene.pairs.fs[:m] = rng.normal(0, 50.0, (m, 3))
    scene.pairs.overlap[:m] = 1e-4
    return scene


def run_blocks(block, scene):
    p = scene.params
    law = scene.laws[FAMILY_PAIR]
    ns = scene.spheres.radius.size
    return [
        block(lo, min(ns, lo + BLOCK), scene.bodies, scene.spheres, scene.pairs, scene.mats, p[P_DT], p[P_XI],
              LINEAR, law)
        for lo in range(0, ns, BLOCK)
    ]  # fmt: skip


def test_batched_linear_block_is_bit_identical_to_the_one_pass_block():
    scene = dense_cloud(700, seed=4)
    m = int(scene.pairs.start[-1])
    one_pass, batched = copy.deepcopy(scene), copy.deepcopy(scene)
    ref = run_blocks(pairs._pair_block_linear, one_pass)
    new = run_blocks(pairs_batched.pair_block_batched, batched)
    touching = int((one_pass.pairs.overlap[:m] > 0).sum())
    # the case is not trivial: batches fill up, pairs open with a spring, springs slide
    assert touching > 2 * pairs_batched.CHUNK * len(ref)
    assert m - touching > 100
    assert all(r[1] > 0 and r[2] > 0 for r in ref)
    assert new == ref  # (largest overlap ratio, slip, viscous, plastic work) per block, exactly
    for name in ("fs", "force", "point", "overlap"):
        np.testing.assert_array_equal(getattr(batched.pairs, name), getattr(one_pass.pairs, name), err_msg=name)


def test_batched_law_loop_compiles_to_simd_code(tmp_path):
    flags = Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").exists() else ""
    # LLVM vectorises this loop under the cost models of AVX-512 CPUs and of Intel Skylake, which
    # dem._jit.COST_MODEL gives AMD Zen 3; Haswell's and Zen 3's own keep it scalar (docs/dem.md)
    if " avx512f" not in flags and binding.get_host_cpu_name() not in COST_MODEL:
        pytest.skip("the batched pair law vectorises on AVX-512 CPUs and where dem._jit.COST_MODEL applies")
    # LLVM leaves the loop scalar when it calls out or needs too many alias checks (the module
    # docstring)
    setup = (
        "import numpy as np\nfrom sleeperstudy.dem.contact import pairs_batched as pb\n"
        "C = pb.CHUNK\nk = np.zeros(C, np.int64)\nv = np.ones((4, 3))\n"
        "pb._law_pass(0, C, k, k, k, v, np.ones(4), k, k, v, v, v, v, np.ones(4), np.ones((2, 6)), "
        "np.empty(pb.N_OUT * C), 1e-6, 0.1)"
    )
    assert vector_markers(setup, "pb._law_pass", tmp_path / "cache") == ["True", "True"]
