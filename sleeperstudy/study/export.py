"""``sleeperstudy export-paraview``: a finished run's frames as XDMF + HDF5 for ParaView.

A run stored with ``frames = true`` gives one frame per sampling instant (io/frames.py); any
other finished run gives its final state (``checkpoint.h5``) as a single frame, the sleeper's
displacement then taken from the upstream run's checkpoint (the placed state of a load run).
"""

from __future__ import annotations

import time
from pathlib import Path

from ..errors import NotFoundError, ResultsError
from ..io import schema as S
from ..io.checkpoint import load_checkpoint
from ..io.frame_views import frame_views
from ..io.frames import cut_frame_indices, frame_indices, read_frame, read_frame_static
from ..io.timeseries import read_summary
from ..io.xdmf import write_series
from ..scene.frame import ballast_frame
from ..sleeper.frame import sleeper_frame, sleeper_static
from ..sleeper.persist import model_from_extra
from .store import STATUS_FILE, RunStore


def check_finished(run_dir: Path) -> None:
    """NotFoundError without the folder, ResultsError unless the run is done."""
    if not run_dir.is_dir():
        raise NotFoundError(f"export: {str(run_dir)!r} -- no such run folder")
    result = run_dir / S.RESULT_FILE
    if RunStore(run_dir.parent).is_archive():
        raise ResultsError(f"export: run {run_dir.name} is in a results archive (no checkpoint, frames cut to the "
                           "sleeper's contacts); export it from its run store")  # fmt: skip
    status = RunStore(run_dir.parent).status(run_dir.name)
    if (run_dir / STATUS_FILE).exists() and status["state"] != "done":
        raise ResultsError(f"export: run {run_dir.name} is {status['state']}, not done; finish it first")
    if not result.exists() or not read_summary(result) or not (run_dir / S.CHECKPOINT_FILE).exists():
        raise ResultsError(f"export: run {run_dir.name} is not finished (no phase summary or checkpoint)")


def select_frames(available: list[int], every: int = 1, frame: int | None = None) -> list[int]:
    """``available`` thinned to every ``every``-th, or only ``frame``."""
    if every < 1:
        raise ResultsError(f"export: --every {every} -- must be at least 1")
    if frame is None:
        return available[::every]
    if frame not in available:
        raise ResultsError(f"export: frame {frame} -- out of range; this run has frames 0..{len(available) - 1}")
    return [frame]


def _final_state(run_dir: Path) -> tuple[dict, dict, float, str]:
    """(frame, static, time, label) of the run's final state."""
    scene, meta = load_checkpoint(run_dir / S.CHECKPOINT_FILE)
    frame = ballast_frame(scene)
    static: dict = {}
    if "sleeper_mesh" in meta["extra"]:
        model = model_from_extra(meta["extra"])
        frame |= sleeper_frame(scene, model)
        static = sleeper_static(scene, model) | dict(node_pos_placed=_reference_nodes(run_dir, model))
    return frame, static, scene.time, f"final state ({meta['phase']})"


def _reference_nodes(run_dir: Path, model):
    """Sleeper nodes of the upstream run's final state (a load run's placed state) where its
    sleeper has the same nodes, else as inserted (a placement run)."""
    spec = RunStore(run_dir.parent).spec(run_dir.name) or {}
    upstream = run_dir.parent / str(spec.get("parent")) / S.CHECKPOINT_FILE
    if spec.get("parent") and upstream.exists():
        scene, meta = load_checkpoint(upstream)
        if "sleeper_mesh" in meta["extra"]:
            placed = model_from_extra(meta["extra"])
            if placed.node_body.shape == model.node_body.shape:
                return placed.node_positions(scene.bodies)
    return model.mesh.nodes.copy()


def export_paraview(run_dir: Path | str, out: Path | str | None = None, every: int = 1,
                    frame: int | None = None) -> dict:  # fmt: skip
    """Write ``<out>/<run>.h5`` and ``<out>/<run>_<view>.xdmf`` for the views of io/frame_views.py
    (default out: ``<run>/paraview``); returns the files, the frames written (number, time,
    label, spheres), the frames left out because their ballast was cut, the write time [s] and
    the size [MB]."""
    run_dir = Path(run_dir)
    check_finished(run_dir)
    result = run_dir / S.RESULT_FILE
    stored = frame_indices(result)
    cut = cut_frame_indices(result)
    whole = [k for k in stored if k not in cut]
    if cut and (frame in cut or not whole):
        asked = f"frame {frame}" if frame in cut else "every frame"
        raise ResultsError(f"export: run {run_dir.name}, {asked} -- the ballast of frames {cut[0]}..{cut[-1]} was cut "
                           f"when the run was carried to another machine unfinished; whole frames: "
                           f"{f'{whole[0]}..{whole[-1]}' if whole else 'none'}")  # fmt: skip
    chosen = select_frames(whole or [0], every, frame)
    out = Path(out) if out is not None else run_dir / "paraview"
    out.mkdir(parents=True, exist_ok=True)
    written: list[dict] = []

    def frames():
        static = read_frame_static(result)
        for n in chosen:
            if stored:
                arrays, t, label = read_frame(result, n)
            else:
                arrays, static, t, label = _final_state(run_dir)
            written.append(dict(frame=n, time=t, label=label, spheres=int(arrays["sphere_radius"].size)))
            yield t, label, frame_views(arrays, static)

    wall = time.perf_counter()
    files = write_series(out / f"{run_dir.name}.h5", frames())
    wall = time.perf_counter() - wall
    size = sum(p.stat().st_size for p in [out / f"{run_dir.name}.h5", *files.values()])
    return dict(h5=str(out / f"{run_dir.name}.h5"), xdmf={k: str(v) for k, v in files.items()}, frames=written,
                stored_frames=len(stored), cut_frames=cut, write_time=wall, megabytes=size / 1e6)  # fmt: skip
