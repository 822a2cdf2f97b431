"""The threading layer is chosen deliberately (OpenMP with short spinning first) and a user's
choice wins; both show in threading_info (bench --json, each run's health)."""

import json
import os
import subprocess
import sys

import pytest

_CODE = (
    "import json; from sleeperstudy.tools.demo import drop_scene; from sleeperstudy.dem.integrate import place_spheres;"
    "from sleeperstudy.dem._jit import threading_info; s = drop_scene(20); place_spheres.parallel(s.bodies, s.spheres);"
    "print(json.dumps(threading_info()))"
)


def _info(**env) -> dict:
    clean = {k: v for k, v in os.environ.items() if not k.startswith(("NUMBA_THREADING", "OMP_", "GOMP_"))}
    out = subprocess.run([sys.executable, "-c", _CODE], env=clean | env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def _omp_available() -> bool:
    try:
        import numba.np.ufunc.omppool  # noqa: F401
    except ImportError:
        return False
    return True


@pytest.mark.skipif(not _omp_available(), reason="numba's OpenMP layer is not available here")
def test_default_is_openmp_with_short_spinning():
    info = _info()
    assert info["threading_layer"] == "omp"
    assert (info["omp_wait_policy"], info["gomp_spincount"]) == ("ACTIVE", "10000")


def test_a_users_layer_and_wait_policy_win():
    info = _info(NUMBA_THREADING_LAYER="workqueue", OMP_WAIT_POLICY="PASSIVE")
    assert info["threading_layer"] == "workqueue"
    assert (info["omp_wait_policy"], info["gomp_spincount"]) == ("PASSIVE", "")
