"""Run-store side of ``sleeperstudy convergence``: the store keys of a level's runs, running
them under the store's protocol (``RunStore.run``; finished runs are skipped), and their wall
times, step counts, key outputs and critical step.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Callable
from typing import Any

from .. import protocols
from ..config.models import RunConfig
from ..config.phases import phase_spec
from ..errors import SleeperstudyError
from ..io.results import read_results
from ..report.convergence_metrics import key_outputs
from ..study.graph import ID_LENGTH, TRAJECTORY_REVISION, canonical_json, run_id
from ..study.store import RunStore
from .plan import SCOPES, ConvergenceError, Level


class RunBusyError(SleeperstudyError, RuntimeError):
    """A run of the store is being computed by another process."""


def short_hash(obj: Any) -> str:
    """A run-id-length hash of ``obj``'s canonical JSON (a variant load's key, a study's id)."""
    return hashlib.sha256(canonical_json(obj).encode("ascii")).hexdigest()[:ID_LENGTH]


def chain_keys(cfg: RunConfig) -> dict[str, str]:
    """Store keys of the ordinary bed -> placement -> load chain of ``cfg``."""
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


def _ensure(store: RunStore, key: str, spec: dict, run: Callable, log: Callable[[str], None]) -> dict:
    """``run(folder, progress)`` under the store's protocol (``RunStore.run``) unless ``key`` is done."""
    state = store.state(key)
    if state == "done":
        return store.summary(key) or {}
    if state == "running":
        raise RunBusyError(f"run {key} is running in another process; wait for it or stop it")
    log(f"{key}: running" + (" (resuming)" if state != "pending" else ""))
    return store.run(key, spec, run)


def ensure_level(level: Level, store, log=lambda s: None) -> dict[str, str]:
    """Run what ``level`` needs (skipping finished runs); its store keys."""
    keys = level_keys(level)
    cfg = level.config
    up = level.upstream or cfg
    specs = {
        ph: {
            "phase": ph,
            "run_id": keys[ph].split("-", 1)[1],
            "parent": keys.get(parent),
            "revision": TRAJECTORY_REVISION,
            "spec": phase_spec(c, ph),
        }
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


def wall_time(store, key: str) -> float:
    """The stored wall time of a finished run [s] (NaN when it has none)."""
    s = store.summary(key) or {}
    w = s.get("wall_time")
    return float(w) if w is not None else math.nan


def chain_walls(store, keys: dict[str, str]) -> dict[str, float]:
    return {ph: wall_time(store, keys[ph]) for ph in SCOPES}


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
    res = read_results(store.run_dir(keys["load"]))
    return key_outputs(res, store.summary(keys["bed"]))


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
