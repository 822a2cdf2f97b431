"""``sleeperstudy archive``: a study's finished runs as a results archive, small enough to keep.

A run store holds what a run needs to resume and to feed the next phase (checkpoints, tens of
MB per run at thesis scale, and with ``frames = true`` about 70 MB of frames per load). The
report needs much less: each run's ``spec.json``, ``status.json``, ``summary.json`` and its
``result.h5`` with the frames cut to the sleeper's contacts (:mod:`sleeperstudy.io.thin`). An
archive holds exactly that, in the store's layout, with ``archive.json`` at its root, so that
``sleeperstudy report --store RUNS --store ARCHIVE`` can join runs finished on other machines
or in earlier sittings whose stores are gone. A run never writes into an archive
(:meth:`RunStore.require_writable`).

With ``checkpoints`` an archive also keeps the final state (``checkpoint.h5``, about 7 MB for a
thesis bed) of each finished run that another run of the study starts from, so that
:func:`restore_runs` can put the runs back into a store on another machine and the study goes
on from them: a placement from a restored bed, the loads of a restored placement, bit for bit
as if the bed had been prepared there.
"""

from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Any

import h5py

from ..io import schema as S
from ..io.checkpoint import load_checkpoint, save_checkpoint
from ..io.thin import copy_thinned
from .lock import LOCK_FILE
from .store import (
    ARCHIVE_FILE,
    PROGRESS_FILE,
    SPEC_FILE,
    STATUS_FILE,
    SUMMARY_FILE,
    RunStore,
    _read_json,
    write_json_atomic,
)

MB = 1e6
ARCHIVE_ACTIONS = ("archived", "kept", "differs", "carried unfinished", "not finished")
# what a run's summary may hold differently from one making of the same run to the next
RUN_TIMING = ("wall_time", "wall_time_this_call", "cpu_time", "resumed", "health", "stages")
RESTORE_ACTIONS = ("restored", "restored unfinished", "kept", "running", "not archived", "no checkpoint")


def _size(folder: Path) -> int:
    return sum(p.stat().st_size for p in folder.rglob("*") if p.is_file()) if folder.is_dir() else 0


def archive_runs(graph: Any, store: RunStore, dest: Path | str, checkpoints: bool = False) -> dict[str, Any]:
    """Copy every finished run of ``graph`` from ``store`` into the archive ``dest`` (created);
    a run already archived with the same spec is kept (with ``checkpoints``, given its
    checkpoint if it lacks one and a run of the graph starts from it). The store's top-level
    JSON files (the convergence results the report sets beside the bed-to-bed error) are
    copied too.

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
    # the final states a later run of the study starts from (beds, placements); a load's is
    # needed by none (7.5 MB each at thesis scale), so ``checkpoints`` leaves it out
    started_from = {node.parent for node in graph.order() if node.parent is not None}
    for node in graph.order():
        key = node.key
        state_needed = checkpoints and key in started_from
        row = {"run": key, "phase": node.phase, "store_mb": _size(store.run_dir(key)) / MB}
        state = store.state(key)
        unfinished = state == "interrupted" and any(store.run_dir(key).glob("*.h5"))
        if unfinished and checkpoints and archive.state(key) != "done":  # never over a finished one
            _carry_unfinished(store.run_dir(key), archive.run_dir(key))
            rows.append(row | {"action": "carried unfinished", "archive_mb": _size(archive.run_dir(key)) / MB})
            continue
        if state != "done":
            rows.append(row | {"action": "not finished", "archive_mb": 0.0})
            continue
        if archive.state(key) == "done" and archive.spec(key) == store.spec(key):
            if not _same_result(archive.summary(key), store.summary(key)):
                # the same run made elsewhere with other bits: neither replaced nor given this
                # store's state, which would not be the state of the archived results
                rows.append(row | {"action": "differs", "archive_mb": _size(archive.run_dir(key)) / MB})
                continue
            if state_needed:
                _copy_checkpoint(store.run_dir(key), archive.run_dir(key))
            rows.append(row | {"action": "kept", "archive_mb": _size(archive.run_dir(key)) / MB})
            continue
        _copy_run(store.run_dir(key), archive.run_dir(key), state_needed)
        rows.append(row | {"action": "archived", "archive_mb": _size(archive.run_dir(key)) / MB})
    for extra in sorted(store.root.glob("*.json")):
        shutil.copyfile(extra, archive.root / extra.name)
    return dict(
        archive=str(archive.root),
        runs=rows,
        counts={a: sum(r["action"] == a for r in rows) for a in ARCHIVE_ACTIONS},
        store_mb=sum(r["store_mb"] for r in rows if r["action"] != "not finished"),
        archive_mb=sum(r["archive_mb"] for r in rows),
    )


def _same_result(a: dict | None, b: dict | None) -> bool:
    """Whether two summaries of one run id report the same run (timing aside): every other
    figure equal, the step count included."""
    if a is None or b is None:
        return a is b
    strip = lambda d: {k: v for k, v in d.items() if k not in RUN_TIMING}  # noqa: E731
    return strip(a) == strip(b)


def _copy_run(src: Path, dst: Path, checkpoint: bool) -> None:
    """The run's spec, summary and thinned result (and its checkpoint), then (last) its
    status: an interrupted copy leaves a run the archive does not count as finished. Whatever
    the archive held of the run before goes first."""
    if dst.exists():  # an unfinished carry of the run, or an older spec: replaced whole
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    for name in (SPEC_FILE, SUMMARY_FILE):
        data = _read_json(src / name)
        if data is not None:
            write_json_atomic(dst / name, data, canonical=True)
    if (src / S.RESULT_FILE).exists():
        copy_thinned(src / S.RESULT_FILE, dst / S.RESULT_FILE)
    if checkpoint:
        _copy_checkpoint(src, dst)
    status = _read_json(src / STATUS_FILE) or {}
    write_json_atomic(dst / STATUS_FILE, status | {"archived_from": str(src.resolve())})


def _copy_checkpoint(src: Path, dst: Path) -> None:
    """``checkpoint.h5`` from ``src`` to ``dst`` (atomically; none there, nothing copied). A
    checkpoint (or resume file) of the layout before trimming (every pair row, uncompressed, ~37 MB for a
    thesis bed) is written anew in the current one: the same arrays, about a fifth the size."""
    source, target = src / S.CHECKPOINT_FILE, dst / S.CHECKPOINT_FILE
    if source.exists() and not target.exists():
        dst.mkdir(parents=True, exist_ok=True)
        _copy_state(source, target)


def _copy_state(source: Path, target: Path) -> None:
    if _untrimmed(source):
        scene, meta = load_checkpoint(source)
        save_checkpoint(target, scene, meta["config_json"], meta["phase"], meta["stage"], meta["rng_state"],
                        meta["extra"])  # fmt: skip
        return
    tmp = target.with_name(target.name + ".tmp")
    shutil.copyfile(source, tmp)
    tmp.replace(target)


def _carry_unfinished(src: Path, dst: Path) -> None:
    """An interrupted run (spec, result file, the checkpoints it resumes from: every file the
    phase wrote), then its status, so that a restore lets it resume where it stopped on
    another machine; it replaces what an earlier carry of the run left. Its result file has
    its frames cut as an archived run's (a thesis-scale load carries about 1 MB instead of up to
    70): nothing the run writes later reads an earlier frame, and the report reads only their
    sleeper part."""
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    for path in sorted(src.iterdir()):
        if not path.is_file() or path.name in (STATUS_FILE, PROGRESS_FILE, LOCK_FILE):
            continue
        if path.name == S.RESULT_FILE:
            copy_thinned(path, dst / path.name)
        elif path.suffix == ".h5":
            _copy_state(path, dst / path.name)
        else:
            shutil.copyfile(path, dst / path.name)
    status = _read_json(src / STATUS_FILE) or {}
    write_json_atomic(dst / STATUS_FILE, status | {"state": "interrupted", "archived_from": str(src.resolve())})


def _untrimmed(path: Path) -> bool:
    """A checkpoint of the layout before trimming (other HDF5 files are copied as they are)."""
    with h5py.File(path, "r") as f:
        return f.attrs.get(S.KIND_ATTR) == "checkpoint" and S.CAPACITY_ATTR not in f[S.PAIRS].attrs


def restore_runs(graph: Any, archive: RunStore, store: RunStore) -> dict[str, Any]:
    """Put the finished runs of ``graph`` that ``archive`` holds into ``store``, so that a
    ``run`` there skips them and starts their dependents from them.

    A run is restored when the archive holds it finished and either its checkpoint is
    archived or no run of the graph will need it (every run that depends on it is finished
    in the store or restored too): a bed without its checkpoint and with a placement still
    to run would leave that placement without a start. A run the store already holds finished
    is kept; one being written there is left alone; an interrupted or failed one is replaced.

    An interrupted run the archive carries (``archive --checkpoints`` of an interrupted store)
    is restored where the store has none of it, and resumes there where it stopped.

    Returns one row per run (key, phase, action: one of RESTORE_ACTIONS) and the counts.
    """
    if not archive.is_archive():
        raise ValueError(f"restore: --from {str(archive.root)!r} is not a results archive (no {ARCHIVE_FILE})")
    store.require_writable()
    nodes = graph.order()
    usable: dict[str, bool] = {}
    for node in reversed(nodes):  # dependents before the runs they depend on
        key = node.key
        if store.state(key) == "done":
            usable[key] = True
        elif archive.state(key) != "done":
            usable[key] = False
        else:
            needed = [k for k in graph.dependents(key) if not usable[k]]
            usable[key] = (archive.run_dir(key) / S.CHECKPOINT_FILE).exists() or not needed
    rows = []
    for node in nodes:
        key = node.key
        state = store.state(key)
        if state == "done":
            action = "kept"
        elif state == "running":
            action = "running"
        elif archive.state(key) == "interrupted" and state == "pending":
            _restore_run(archive.run_dir(key), store.run_dir(key))
            action = "restored unfinished"
        elif archive.state(key) != "done":
            action = "not archived" if state == "pending" else "kept"
        elif not usable[key]:
            action = "no checkpoint"
        else:
            _restore_run(archive.run_dir(key), store.run_dir(key))
            action = "restored"
        rows.append({"run": key, "phase": node.phase, "action": action})
    return dict(archive=str(archive.root), store=str(store.root), runs=rows,
                counts={a: sum(r["action"] == a for r in rows) for a in RESTORE_ACTIONS})  # fmt: skip


def _restore_run(src: Path, dst: Path) -> None:
    """Every file of the archived run (status last, marked restored), over whatever an
    unfinished run left in ``dst``."""
    if dst.exists():
        shutil.rmtree(dst)
    dst.mkdir(parents=True)
    for path in sorted(src.iterdir()):
        if path.is_file() and path.name != STATUS_FILE:
            shutil.copyfile(path, dst / path.name)
    status = _read_json(src / STATUS_FILE) or {}
    write_json_atomic(dst / STATUS_FILE, status | {"restored_from": str(src.resolve())})
