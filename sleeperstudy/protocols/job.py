"""Resumable protocols: a list of stages run in order with checkpoints in between.

A stage is ``fn(job, ctl) -> None`` acting on ``job.scene``; ``ctl`` is a JSON-able dict
of the stage's controller state (e.g. the plate direction and cycle count). The job saves
``resume.h5`` after every stage and every ``checkpoint_every`` wall seconds inside long
stages (at a chunk boundary, with ``ctl``), so an interrupted run resumes where it was;
chunk boundaries are absolute step multiples, so a resumed run is bit-identical.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..io import schema as S
from ..io.checkpoint import load_checkpoint, save_checkpoint
from ..io.timeseries import append_rows, truncate_after
from ..scene import energy, engine

RESUME_FILE = "resume.h5"


def same_phase_config(saved_json: str, config_json: str, phase: str) -> bool:
    """Whether a checkpoint's configuration gives the same ``phase`` as this one: the fields
    the phase depends on (pipeline.phase_spec), with fields added to the models since the
    checkpoint was written taking their defaults."""
    from ..config.models import RunConfig
    from ..config.phases import phase_spec

    try:
        if json.loads(saved_json) == json.loads(config_json):
            return True
        a, b = (RunConfig.model_validate_json(j) for j in (saved_json, config_json))
    except ValueError:  # json.JSONDecodeError and pydantic.ValidationError are ValueErrors
        return False
    return phase_spec(a, phase) == phase_spec(b, phase)


class Job:
    def __init__(self, run_dir: Path, phase: str, config_json: str, progress=None, checkpoint_every: float = 300.0):
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.phase = phase
        self.config_json = config_json
        self.progress = progress
        self.checkpoint_every = checkpoint_every
        self.scene: engine.Scene | None = None
        self.stage = 0
        self.stage_name = ""
        self.ctl: dict = {}
        self.rng_state = None
        self.extra: dict = {}  # {group: {name: array}} saved with every checkpoint
        self.extra_fn = None  # callable -> more extra groups (e.g. the sleeper model), at save time
        self.runner = None  # runner(scene, duration, chunk, on_chunk); default engine.run
        self.after_stage = None  # callable(job) run after each stage, before its checkpoint
        self.stage_wall: dict[str, float] = {}
        self.stage_steps: dict[str, int] = {}
        self.stage_sphere_steps: dict[str, float] = {}  # spheres x steps (trimming changes the count)
        self.stage_sim: dict[str, float] = {}
        # per stage: accumulated energy changes (scene.energy) and the largest overlap ratio
        self.energy_fn = energy.snapshot  # (scene) -> snapshot; the sleeper phases add the sleeper
        self.stage_energy: dict[str, dict] = {}
        self.stage_peak_overlap: dict[str, float] = {}
        self._last_save = time.time()
        self.result = self.run_dir / S.RESULT_FILE

    # -- checkpoints -------------------------------------------------------------------------
    def save(self, stage: int, ctl: dict, path: Path | None = None) -> None:
        info = dict(stage=stage, ctl=ctl, wall=self.stage_wall, steps=self.stage_steps, sim=self.stage_sim,
                    sphere_steps=self.stage_sphere_steps,
                    energy=self.stage_energy, peak_overlap=self.stage_peak_overlap)  # fmt: skip
        save_checkpoint(
            path or self.run_dir / RESUME_FILE, self.scene, self.config_json, self.phase, json.dumps(info),
            rng_state=self.rng_state, extra=self.extra | (self.extra_fn() if self.extra_fn else {}),
        )  # fmt: skip
        self._last_save = time.time()

    def try_resume(self) -> bool:
        path = self.run_dir / RESUME_FILE
        if not path.exists():
            return False
        scene, meta = load_checkpoint(path)
        if meta["phase"] != self.phase:
            return False
        if not same_phase_config(meta["config_json"], self.config_json, self.phase):
            raise RuntimeError(
                f"resume: {path} was written for another configuration; delete it or use a new run folder"
            )
        info = json.loads(meta["stage"])
        self.scene = scene
        self.stage = int(info["stage"])
        self.ctl = info["ctl"]
        self.stage_wall = info.get("wall", {})
        self.stage_steps = info.get("steps", {})
        self.stage_sphere_steps = info.get("sphere_steps", {})
        self.stage_sim = info.get("sim", {})
        self.stage_energy = info.get("energy", {})
        self.stage_peak_overlap = info.get("peak_overlap", {})
        self.rng_state = meta["rng_state"]
        self.extra = meta["extra"]
        truncate_after(self.result, S.SERIES, "time", scene.time)
        return True

    # -- running -----------------------------------------------------------------------------
    def record(self, **extra_columns) -> None:
        d = engine.diagnose(self.scene)
        row = dict(
            time=d.time, kinetic_energy=d.kinetic, contacts=d.contacts_sphere, wall_contacts=d.contacts_wall,
            dt=d.dt, stage=self.stage,
        )  # fmt: skip
        row.update(extra_columns)
        append_rows(self.result, S.SERIES, row)

    def advance(self, ctl: dict, duration=None, until=None, chunk=2000, sample_every=0.01, on_chunk=None, columns=None,
                after_edit: bool = False):  # fmt: skip
        """Run the current stage for ``duration`` [s] (from ctl['t_end'] once set, so a resume
        keeps the same end) or until ``until(scene)`` is true; records series rows every
        ``sample_every`` [s] of simulated time; checkpoints mid-stage. ``after_edit``: the
        contact law changed since the last step, so the energy balance starts from the
        contacts evaluated anew (energy.snapshot_fresh)."""
        sc = self.scene
        if "t_end" not in ctl:
            ctl["t_end"] = sc.time + duration if duration is not None else np.inf
            ctl["t_start"] = sc.time
            ctl["next_sample"] = sc.time
            ctl["e_start"] = energy.snapshot_fresh(sc) if after_edit else self.energy_fn(sc)
            sc.peak_overlap[0] = 0.0
        elif "e_start" not in ctl:  # a checkpoint from before the energy ledger: balance from here
            ctl["e_start"] = self.energy_fn(sc)
        # wall time and steps of this interval in processes before a resume (saved with each
        # mid-stage checkpoint), so an interrupted stage still counts all of its work
        wall_before = ctl.get("wall_before", 0.0)
        steps_before = ctl.get("steps_before", 0)
        wall0 = time.time()
        steps0 = int(sc.step[0])
        t_span = (ctl["t_end"] - ctl["t_start"]) if np.isfinite(ctl["t_end"]) else max(sc.time - ctl["t_start"], 1e-9)

        def hook(s):
            if s.time + 1e-12 >= ctl["next_sample"]:
                self.record(**(columns(s) if columns else {}))
                ctl["next_sample"] = s.time + sample_every
            if self.progress is not None:
                self.progress(
                    self.stage_name, s.time - ctl["t_start"], t_span, int(s.step[0]) - steps0, time.time() - wall0
                )
            stop = bool(on_chunk(s, ctl)) if on_chunk is not None else False
            if until is not None and until(s):
                stop = True
            if not stop and time.time() - self._last_save > self.checkpoint_every:
                ctl["wall_before"] = wall_before + time.time() - wall0
                ctl["steps_before"] = steps_before + int(s.step[0]) - steps0
                self.save(self.stage, ctl)
            return stop

        remaining = ctl["t_end"] - sc.time if np.isfinite(ctl["t_end"]) else None
        if remaining is None or remaining > 0.5 * sc.params[0]:
            if self.runner is None:
                engine.run(sc, duration=remaining, chunk=chunk, on_chunk=hook)
            else:
                self.runner(sc, remaining, chunk, hook)
        name = self.stage_name
        steps = steps_before + int(sc.step[0]) - steps0
        self.stage_wall[name] = self.stage_wall.get(name, 0.0) + wall_before + time.time() - wall0
        self.stage_steps[name] = self.stage_steps.get(name, 0) + steps
        ns = sc.spheres.radius.shape[0]
        self.stage_sphere_steps[name] = self.stage_sphere_steps.get(name, 0.0) + float(ns) * steps
        self.stage_sim[name] = self.stage_sim.get(name, 0.0) + sc.time - ctl["t_start"]  # every substep
        energy.accumulate(self.stage_energy.setdefault(name, {}), ctl["e_start"], self.energy_fn(sc))
        self.stage_peak_overlap[name] = max(self.stage_peak_overlap.get(name, 0.0), float(sc.peak_overlap[0]))
        for k in ("t_end", "t_start", "next_sample", "e_start", "wall_before", "steps_before"):
            ctl.pop(k, None)

    def stage_rows(self, names) -> list[dict]:
        """Wall time, steps and simulated time of each named stage (for a phase summary)."""
        return [dict(name=n, wall_time=self.stage_wall.get(n, 0.0), steps=self.stage_steps.get(n, 0),
                     simulated_time=self.stage_sim.get(n, 0.0)) for n in names]  # fmt: skip

    def health(self) -> dict:
        """Numerical health of the phase so far: time step and the body limiting it, energy
        balance per stage and overall, largest overlap ratio."""
        sc = self.scene
        stages = {n: energy.balance(d) for n, d in self.stage_energy.items()}
        return dict(
            dt=float(sc.params[0]),
            dt_critical=float(sc.dt_info[2]),
            dt_safety=float(sc.dt_info[0]),
            dt_fixed=float(sc.dt_info[1]),
            dt_limiting_body=int(sc.dt_info[3]),
            peak_overlap_ratio=max(self.stage_peak_overlap.values(), default=0.0),
            energy=energy.balance(energy.combine(self.stage_energy.values())),
            energy_error_worst_stage=max((abs(b["relative_error"]) for b in stages.values()), default=0.0),
            energy_stages=stages,
        )

    def run_stages(self, stages) -> None:
        """Run ``stages`` [(name, fn)] from self.stage on, checkpointing after each."""
        for k in range(self.stage, len(stages)):
            name, fn = stages[k]
            self.stage = k
            self.stage_name = name
            ctl = self.ctl if self.ctl.get("_stage") == k else {"_stage": k}
            self.ctl = ctl
            fn(self, ctl)
            if self.after_stage is not None and self.scene is not None:
                self.after_stage(self)
            self.stage = k + 1
            self.ctl = {}
            if self.scene is not None:
                self.save(k + 1, {})
        if self.progress is not None and hasattr(self.progress, "done"):
            self.progress.done(f"{self.phase}: done")


def substeps(ctl: dict, steps) -> None:
    """Run the callables ``steps`` in order, remembering in ctl['sub'] how far it got."""
    for i in range(ctl.get("sub", 0), len(steps)):
        steps[i]()
        ctl["sub"] = i + 1
