"""Run-store side of ``sleeperstudy convergence``: store keys of a level's runs, running them
under the store's protocol (skipping finished runs), their wall times and step counts, the
in-process kernel warm-up, and the convergence tables in the store (JSON + NetCDF).
"""

from __future__ import annotations

import hashlib
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config.models import RunConfig, preset
from ..config.phases import phase_spec
from ..errors import SleeperstudyError
from ..report.convergence_metrics import key_outputs, to_dataset

if TYPE_CHECKING:
    from .study import Level

SCOPES = ("load", "placement", "bed")


class ConvergenceError(SleeperstudyError, ValueError):
    """Bad convergence input; the message names the option, the value and what is allowed."""


# ------------------------------------------------------------------------------ run store


def short_hash(obj: Any) -> str:
    from ..study.graph import ID_LENGTH, canonical_json

    return hashlib.sha256(canonical_json(obj).encode("ascii")).hexdigest()[:ID_LENGTH]


def chain_keys(cfg: RunConfig) -> dict[str, str]:
    """Store keys of the ordinary bed -> placement -> load chain of ``cfg``."""
    from ..study.graph import run_id

    return {ph: f"{ph}-{run_id(cfg, ph)}" for ph in SCOPES[::-1]}


def level_keys(level: Level) -> dict[str, str]:
    """Store keys of a level's runs: its bed and placement are those of ``level.upstream``;
    a load that differs from that chain's own (a load knob's numerics) is stored under its own
    key, the hash of its load spec and the placed state it starts from."""
    keys = chain_keys(level.upstream or level.config)
    own = chain_keys(level.config)
    if own["placement"] == keys["placement"]:
        return own
    rid = short_hash({"phase": "load", "spec": phase_spec(level.config, "load"), "placed": keys["placement"]})
    return dict(keys, load=f"load-{rid}")


def _ensure(store, key: str, spec: dict, run: Callable[[Path], dict], log: Callable[[str], None]) -> dict:
    """Run ``run(folder)`` under the store's protocol unless ``key`` is done; its summary."""
    from ..study.store import ProgressWriter
    from ..study.worker import _jsonable

    state = store.state(key)
    if state == "done":
        return store.summary(key) or {}
    if state == "running":
        raise RuntimeError(f"run {key} is running in another process; wait for it or stop it")
    log(f"{key}: running" + (" (resuming)" if state != "pending" else ""))
    folder = store.begin(key, spec)
    writer = ProgressWriter(folder)
    try:
        summary = run(folder, writer)
    except KeyboardInterrupt:
        store.interrupt(key)
        raise
    except Exception as e:
        store.fail(key, " ".join(str(e).split()) or type(e).__name__)
        raise
    summary = _jsonable(summary)
    store.finish(key, summary)
    return summary


def ensure_level(level: Level, store, log=lambda s: None) -> dict[str, str]:
    """Run what ``level`` needs (skipping finished runs); its store keys."""
    from .. import protocols

    keys = level_keys(level)
    cfg = level.config
    up = level.upstream or cfg
    specs = {
        ph: {"phase": ph, "run_id": keys[ph].split("-", 1)[1], "parent": keys.get(parent), "spec": phase_spec(c, ph)}
        for ph, parent, c in (("bed", None, up), ("placement", "bed", up), ("load", "placement", cfg))
    }
    if keys["load"] != chain_keys(cfg)["load"]:
        specs["load"]["placed_from"] = keys["placement"]
    _ensure(store, keys["bed"], specs["bed"], lambda f, p: protocols.run_bed(up, f, progress=p), log)
    bed_dir = store.run_dir(keys["bed"])
    _ensure(store, keys["placement"], specs["placement"],
            lambda f, p: protocols.run_placement(up, f, bed_dir, progress=p), log)  # fmt: skip
    placed = store.run_dir(keys["placement"])
    _ensure(store, keys["load"], specs["load"], lambda f, p: protocols.run_load(cfg, f, placed, progress=p), log)
    return keys


# ------------------------------------------------------------------------------ the study


def _wall(store, key: str) -> float:
    s = store.summary(key) or {}
    w = s.get("wall_time")
    return float(w) if w is not None else math.nan


def chain_walls(store, keys: dict[str, str]) -> dict[str, float]:
    return {ph: _wall(store, keys[ph]) for ph in SCOPES}


def chain_steps(store, keys: dict[str, str]) -> dict[str, float]:
    """Time steps of each phase (a cost measure that contention does not change): the bed's
    count, the placement's stages, and the rest of the load's cumulative step count."""
    bed = store.summary(keys["bed"]) or {}
    pl = store.summary(keys["placement"]) or {}
    load = store.summary(keys["load"]) or {}
    n_bed = float(bed.get("steps", math.nan))
    n_pl = float(sum(st.get("steps", 0) for st in pl.get("stages", []))) if pl.get("stages") else math.nan
    return {"bed": n_bed, "placement": n_pl, "load": float(load.get("steps", math.nan)) - n_bed - n_pl,
            "spheres": float(bed.get("spheres", math.nan))}  # fmt: skip


def outputs_of(store, keys: dict[str, str]) -> dict:
    from ..io.results import read_results

    res = read_results(store.run_dir(keys["load"]))
    return key_outputs(res, store.summary(keys["bed"]))


def warm_tiny(threads: int | None = None) -> RunConfig:
    """A complete box test on a 1.0 x 0.3 m box with ~100 coarse clumps (seconds): the same
    kernels and argument types as every preset, so running it compiles them all."""
    d = preset("small").model_dump()
    d["numerics"]["threads"] = threads
    d["box"].update(length=1.0, width=0.3, wall_height=0.6)
    d["rainfall"].update(height=0.4, target_height=0.15, settle_max_time=0.2, vib_bursts=1, vib_burst_time=0.025,
                         vib_relax=0.01)  # fmt: skip
    d["compaction"].update(trim_height=0.15, cycles=1, plate_speed=0.3, relax_material=0.01, relax_before_trim=0.01,
                           relax_final=0.01)  # fmt: skip
    d["sleeper"].update(length=0.8, width=0.2, height=0.1, stations=9)
    d["placement"].update(railhead_offset=0.15, drop_time=0.02, ramp_time=0.01, hold_time=0.01)
    d["loading"].update(cycles=1, frequency=100.0, fmax=8e3, fmin=1e3)
    return RunConfig.model_validate(d)


def warm_up(threads: int | None = None) -> float:
    """Compile (or load from numba's cache) every kernel the runs need, in this process, so that
    no measured wall time includes compilation (a stale cache costs tens of seconds); with
    several threads the parallel variants too. Returns its wall time [s]."""
    import tempfile

    from .. import protocols
    from ..scene import engine

    cfg = warm_tiny(threads)
    nudged = cfg.model_copy(update={"numerics": cfg.numerics.model_copy(update={"dt_safety": 0.5})})
    t0 = time.time()
    old = engine.PARALLEL_MIN_SPHERES
    engine.PARALLEL_MIN_SPHERES = 0
    try:
        with tempfile.TemporaryDirectory() as tmp:
            bed, placed, load, load2 = (Path(tmp) / x for x in ("bed", "placed", "load", "load2"))
            protocols.run_bed(cfg, bed)
            protocols.run_placement(cfg, placed, bed)
            protocols.run_load(cfg, load, placed)
            protocols.run_load(nudged, load2, placed)  # a load knob's rebuild with new numerics
    finally:
        engine.PARALLEL_MIN_SPHERES = old
    return time.time() - t0


def critical_step(store, keys: dict[str, str]) -> float:
    """The critical time step of a placed state [s] (its placement summary's health)."""
    health = (store.summary(keys["placement"]) or {}).get("health") or {}
    dt = health.get("dt_critical")
    if not dt:
        raise ConvergenceError(
            f"--knob dt_fixed: placement {keys['placement']} records no critical time step; "
            "give the steps with --levels dt_fixed=V1,V2,..."
        )
    return float(dt)


def write_result(result: dict, store_root: Path | str) -> dict:
    """``<store>/convergence-<id>.json`` and ``.nc``; adds their paths to ``result``."""
    import json

    from ..study.store import write_json_atomic

    root = Path(store_root)
    root.mkdir(parents=True, exist_ok=True)
    stem = root / f"convergence-{result['id']}"
    result = _clean(result) | {"json": str(stem) + ".json", "netcdf": str(stem) + ".nc"}
    write_json_atomic(Path(result["json"]), json.loads(json.dumps(result, default=float)))
    from ..io.netcdf import write_netcdf

    write_netcdf(to_dataset(result), result["netcdf"])
    return result


def _clean(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj


def find_results(store_root: Path | str) -> list[dict]:
    """Every ``convergence-*.json`` in the store, newest first."""
    import json

    root = Path(store_root)
    files = sorted(root.glob("convergence-*.json"), key=lambda p: p.stat().st_mtime, reverse=True)
    out = []
    for f in files:
        try:
            out.append(json.loads(f.read_text(encoding="utf-8")))
        except (OSError, ValueError):
            continue
    return out


def study_upstream_walls(graph, store) -> dict[int, float]:
    """Per bed seed of a study: wall time of its bed plus the mean of its placements [s]."""
    out: dict[int, float] = {}
    for bed in graph.by_phase("bed"):
        places = [n for n in graph.by_phase("placement") if n.parent == bed.key]
        pw = [_wall(store, p.key) for p in places]
        out[int(bed.config.seed)] = _wall(store, bed.key) + (float(np.mean(pw)) if pw else 0.0)
    return out
