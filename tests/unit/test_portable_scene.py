"""A run's starting state has the same bits on every x86-64 CPU: the small preset's rained bed
(clump template, positions, orientations, masses, inertia, time step) and the thesis sleeper
added to it (links, stiffnesses, external stiffness) hash to one value whichever OpenBLAS kernel
and numpy SIMD loops the process is given, and to the value measured on the machine that wrote
this test. Before scene.portable the template alone differed between two OpenBLAS kernels on
one machine, and the small bed 1 had 1360 clumps on an Intel AVX-512 machine and 1374 on an AMD
AVX2 one (docs/dem.md, "Parallelism and determinism")."""

import platform

import pytest
from cpu_paths import OTHER_CPU_PATHS, printed_bits

SCENE_BITS = """
import hashlib, numpy as np
from sleeperstudy.config.models import preset
from sleeperstudy.protocols.bed import build_rainfall, template_for
from sleeperstudy.protocols.upstream import sleeper_mesh
from sleeperstudy.sleeper.model import add_sleeper
cfg = preset("small")
scene = build_rainfall(cfg, np.random.default_rng(cfg.seed))
model = add_sleeper(scene, sleeper_mesh(cfg), offset=(0.0, 0.0, 0.6))
tpl = template_for(preset("thesis"))
arrays = [tpl.offsets, tpl.inertia, np.float64(tpl.mass), scene.params, scene.laws, model.node_kext]
arrays += [getattr(scene.bodies, f) for f in ("pos", "quat", "mass", "inertia")]
arrays += [getattr(scene.spheres, f) for f in ("pos", "radius")]
arrays += [a for a in model.links if isinstance(a, np.ndarray) and a.dtype.kind == "f"]
print(hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)).hexdigest())
"""

# measured on an AMD EPYC (AVX2, FMA), Linux, glibc, 17 Dec 2026 (before scene.portable: f8454a87...
# with the default kernels there, 11cb6a66... with OpenBLAS held to Prescott)
MEASURED = "8ef0fca526c94d40be9a5a7907f58e134cb39828e26eb60f17d5dcce63dcfc02"


@pytest.mark.parametrize("env", OTHER_CPU_PATHS)
def test_the_starting_state_has_the_same_bits_under_another_blas_kernel_or_numpy_loop(env):
    assert printed_bits(SCENE_BITS, env) == printed_bits(SCENE_BITS, {})


@pytest.mark.skipif(
    platform.machine() != "x86_64" or platform.system() != "Linux" or platform.libc_ver()[0] != "glibc",
    reason="the measured bits are those of x86-64 Linux with glibc's libm",
)
def test_the_starting_state_has_the_bits_measured_on_another_machine():
    assert printed_bits(SCENE_BITS, {}) == MEASURED
