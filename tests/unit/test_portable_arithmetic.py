"""scene.portable, arithmetic with the same bits on every CPU: the Jacobi eigensolver agrees with
LAPACK to rounding, and an inertia tensor's eigenpairs, written-out products and the C library's
sin and cos are bit-identical whichever OpenBLAS kernel and numpy SIMD loops a process is given
(``np.linalg.eigh`` and ``@`` on the thesis clump's tensor are not: its offsets differed between
OpenBLAS's Haswell and Sandybridge kernels on one machine)."""

import numpy as np
import pytest
from cpu_paths import OTHER_CPU_PATHS, printed_bits

from sleeperstudy.scene import portable

PORTABLE_BITS = """
import hashlib, numpy as np
from sleeperstudy.scene import portable
d = np.array([[-0.0153, -0.0019, 0.0], [0.0200, -0.0093, 0.0], [0.0107, 0.0196, 0.0]])
tensor = sum(np.eye(3) * (dk * dk).sum() - np.outer(dk, dk) for dk in d)
values, axes = portable.eigh3(tensor)
u = np.linspace(0.0, 1.0, 1001)
data = [values, axes, portable.matmul(d, axes), portable.sin(6.3 * u), portable.cos(6.3 * u)]
print(hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in data)).hexdigest())
"""


def test_jacobi_eigenpairs_match_lapack_to_rounding():
    rng = np.random.default_rng(7)
    for _ in range(300):
        m = rng.normal(size=(3, 3))
        m = m + m.T
        values, vectors = portable.eigh3(m)
        scale = np.abs(values).max()
        np.testing.assert_allclose(values, np.linalg.eigvalsh(m), rtol=0, atol=1e-13 * scale)
        np.testing.assert_allclose(vectors.T @ m @ vectors, np.diag(values), rtol=0, atol=1e-13 * scale)
        assert abs(np.linalg.det(vectors) - 1.0) < 1e-13


def test_a_diagonal_tensor_keeps_its_axes():
    values, vectors = portable.eigh3(np.diag([3.0, 1.0, 2.0]))
    np.testing.assert_array_equal(values, [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(np.abs(vectors), np.eye(3)[:, [1, 2, 0]])


def test_written_out_products_equal_the_blas_ones_to_rounding():
    rng = np.random.default_rng(3)
    a, b = rng.normal(size=(5, 3)), rng.normal(size=(3, 4))
    np.testing.assert_allclose(portable.matmul(a, b), a @ b, rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(portable.dot_rows(a, a), (a * a).sum(axis=1), rtol=1e-15)


@pytest.mark.parametrize("env", OTHER_CPU_PATHS)
def test_the_same_bits_under_another_blas_kernel_or_numpy_loop(env):
    assert printed_bits(PORTABLE_BITS, env) == printed_bits(PORTABLE_BITS, {})
