"""Run store: spec first, status last and atomic, states resolved from live/dead processes."""

from __future__ import annotations

import json
import subprocess
import sys

from sleeperstudy.study.store import ProgressWriter, RunStore, write_json_atomic


def test_lifecycle_pending_running_done(tmp_path):
    store = RunStore(tmp_path)
    assert store.state("bed-abc") == "pending"
    folder = store.begin("bed-abc", {"phase": "bed", "spec": {"seed": 1}})
    assert json.loads((folder / "spec.json").read_text()) == {"phase": "bed", "spec": {"seed": 1}}
    record = json.loads((folder / "status.json").read_text())
    assert record["state"] == "running" and record["attempts"] == 1
    # this process wrote "running" itself and is not running the phase any more: interrupted
    assert store.state("bed-abc") == "interrupted"
    store.finish("bed-abc", {"mass": 1.0})
    assert store.state("bed-abc") == "done"
    assert store.summary("bed-abc") == {"mass": 1.0}
    assert not (folder / "progress.json").exists()
    assert store.keys() == ["bed-abc"]
    assert not list(folder.glob(".*tmp")), "temporary files left behind"


def test_running_in_a_live_process_and_interrupted_when_it_dies(tmp_path):
    code = (
        "import sys, time; from sleeperstudy.study.store import RunStore;"
        f"RunStore({str(tmp_path)!r}).begin('load-x', {{'phase': 'load'}}); print('ok', flush=True); time.sleep(30)"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == "ok"
        assert RunStore(tmp_path).state("load-x") == "running"
    finally:
        proc.kill()
        proc.wait()
    assert RunStore(tmp_path).state("load-x") == "interrupted"


def test_a_changed_spec_in_an_existing_folder_is_refused(tmp_path):
    store = RunStore(tmp_path)
    store.begin("bed-1", {"a": 1})
    try:
        store.begin("bed-1", {"a": 2})
    except RuntimeError as err:
        assert "differs" in str(err)
    else:  # pragma: no cover
        raise AssertionError("spec mismatch not detected")


def test_failed_keeps_the_reason_and_counts_attempts(tmp_path):
    store = RunStore(tmp_path)
    store.begin("bed-1", {})
    store.fail("bed-1", "InstabilityError: overlap")
    store.begin("bed-1", {})
    store.fail("bed-1", "again")
    status = store.status("bed-1")
    assert status["state"] == "failed" and status["error"] == "again" and status["attempts"] == 2


def test_atomic_write_replaces_and_progress_shapes(tmp_path):
    path = tmp_path / "x.json"
    write_json_atomic(path, {"a": 1})
    write_json_atomic(path, {"a": 2})
    assert json.loads(path.read_text()) == {"a": 2}
    progress = ProgressWriter(tmp_path, every=0.0)
    for call, expected in [((0.25,), 0.25), ((3, 4), 0.75), ((), None)]:
        progress(*call)
        assert json.loads((tmp_path / "progress.json").read_text())["fraction"] == expected
    progress(fraction=0.5, message="rainfall")
    record = json.loads((tmp_path / "progress.json").read_text())
    assert record["fraction"] == 0.5 and record["message"] == "rainfall"
