"""The numba cache folder is keyed on every kernel source under dem/, subpackages included:
an edit anywhere below dem/ must select a fresh cache (numba itself only checks the
timestamp of a kernel's own file, and would load stale machine code for a changed callee)."""

import shutil
from pathlib import Path

import numba
import pytest

from sleeperstudy.dem import _jit

DEM = Path(_jit.__file__).resolve().parent


def test_the_cache_key_changes_when_a_kernel_in_a_subpackage_changes(tmp_path):
    copy = tmp_path / "dem"
    shutil.copytree(DEM, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = _jit.source_digest(copy)
    law = copy / "contact" / "law.py"
    law.write_text(law.read_text() + "\n# edited\n")
    assert _jit.source_digest(copy) != before


def test_the_cache_key_changes_when_a_kernel_file_is_renamed(tmp_path):
    copy = tmp_path / "dem"
    shutil.copytree(DEM, copy, ignore=shutil.ignore_patterns("__pycache__"))
    before = _jit.source_digest(copy)
    (copy / "walls.py").rename(copy / "contact" / "walls.py")
    assert _jit.source_digest(copy) != before


def test_the_running_cache_folder_is_named_by_the_digest_of_this_dem_tree():
    if Path(numba.config.CACHE_DIR).parent.name != "numba":
        pytest.skip("NUMBA_CACHE_DIR is set by the user: the key is not ours")
    assert Path(numba.config.CACHE_DIR).name == _jit.source_digest(DEM)


def test_the_cache_folder_and_cost_model_survive_numba_rereading_its_environment(monkeypatch):
    """numba re-reads its config whenever a NUMBA_ variable changes (a study's pool worker sets
    NUMBA_NUM_THREADS); a folder set only in numba.config would then fall back to __pycache__,
    whose entries numba checks by the kernel file's own timestamp alone."""
    if Path(numba.config.CACHE_DIR).parent.name != "numba":
        pytest.skip("NUMBA_CACHE_DIR is set by the user: the key is not ours")
    before = (numba.config.CACHE_DIR, numba.config.CPU_NAME, numba.config.CPU_FEATURES)
    monkeypatch.setenv("NUMBA_DEBUG_CACHE", "0")  # a change of the environment (its default value)
    numba.core.config.reload_config()
    assert (numba.config.CACHE_DIR, numba.config.CPU_NAME, numba.config.CPU_FEATURES) == before
