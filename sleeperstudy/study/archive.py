"""``sleeperstudy archive``: a study's finished runs as a results archive, small enough to keep.

A run store holds what a run needs to resume and to feed the next phase (checkpoints, tens of
MB per run at thesis scale, and with ``frames = true`` about 70 MB of frames per load). The
report needs much less: each run's ``spec.json``, ``status.json``, ``summary.json`` and its
``result.h5`` with the frames cut to the sleeper's contacts (:mod:`sleeperstudy.io.thin`). An
archive holds exactly that, in the store's layout, with ``archive.json`` at its root, so that
``sleeperstudy report --store RUNS --store ARCHIVE`` can join runs finished on other machines
or in earlier sittings whose stores are gone. A run never writes into an archive
(:meth:`RunStore.require_writable`).
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Any

from ..io import schema as S
from ..io.thin import copy_thinned
from .store import ARCHIVE_FILE, SPEC_FILE, STATUS_FILE, SUMMARY_FILE, RunStore, _read_json, write_json_atomic

MB = 1e6


def _size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) if folder.is_dir() else 0


def archive_runs(graph: Any, store: RunStore, dest: Path | str) -> dict[str, Any]:
    """Copy every finished run of ``graph`` from ``store`` into the archive ``dest`` (created);
    a run already archived with the same spec is kept. The store's top-level JSON files (the
    convergence results the report sets beside the bed-to-bed error) are copied too.

    Returns the archive, one row per run of the graph (key, phase, action: ``archived``,
    ``kept`` or ``not finished``; MB in the store and in the archive) and the totals.
    """
    archive = RunStore(dest)
    if archive.root.resolve() == store.root.resolve():
        raise ValueError(f"archive: --to {str(archive.root)!r} is the run store itself -- name another folder")
    archive.root.mkdir(parents=True, exist_ok=True)
    marker = archive.root / ARCHIVE_FILE
    if not marker.exists():
        write_json_atomic(marker, {"kind": "sleeperstudy results archive", "schema_version": S.SCHEMA_VERSION,
                                   "created": time.time()})  # fmt: skip
    rows = []
    for node in graph.order():
        key = node.key
        row = {"run": key, "phase": node.phase, "store_mb": _size(store.run_dir(key)) / MB}
        if store.state(key) != "done":
            rows.append(row | {"action": "not finished", "archive_mb": 0.0})
            continue
        if archive.state(key) == "done" and archive.spec(key) == store.spec(key):
            rows.append(row | {"action": "kept", "archive_mb": _size(archive.run_dir(key)) / MB})
            continue
        _copy_run(store.run_dir(key), archive.run_dir(key))
        rows.append(row | {"action": "archived", "archive_mb": _size(archive.run_dir(key)) / MB})
    for extra in sorted(store.root.glob("*.json")):
        shutil.copyfile(extra, archive.root / extra.name)
    return dict(
        archive=str(archive.root),
        runs=rows,
        counts={a: sum(r["action"] == a for r in rows) for a in ("archived", "kept", "not finished")},
        store_mb=sum(r["store_mb"] for r in rows if r["action"] != "not finished"),
        archive_mb=sum(r["archive_mb"] for r in rows),
    )


def _copy_run(src: Path, dst: Path) -> None:
    """The run's spec, summary and thinned result, then (last) its status: an interrupted copy
    leaves a run the archive does not count as finished."""
    dst.mkdir(parents=True, exist_ok=True)
    (dst / STATUS_FILE).unlink(missing_ok=True)
    for name in (SPEC_FILE, SUMMARY_FILE):
        data = _read_json(src / name)
        if data is not None:
            write_json_atomic(dst / name, data, canonical=True)
    if (src / S.RESULT_FILE).exists():
        copy_thinned(src / S.RESULT_FILE, dst / S.RESULT_FILE)
    status = _read_json(src / STATUS_FILE) or {}
    write_json_atomic(dst / STATUS_FILE, status | {"archived_from": str(src.resolve())})
