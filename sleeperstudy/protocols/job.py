"""Resumable protocols: a list of stages run in order with checkpoints in between.

A stage is ``fn(job, ctl) -> None`` acting on ``job.scene``; ``ctl`` is a JSON-able dict
of the stage's controller state (e.g. the plate direction and cycle count). The job saves
``resume.h5`` after every stage and every ``checkpoint_every`` wall seconds inside long
stages (at a chunk boundary, with ``ctl``), and at the next chunk boundary when SIGTERM or
Ctrl-C asks it to stop (protocols.stop), so an interrupted run resumes where it was;
chunk boundaries are absolute step multiples, so a resumed run is bit-identical.

Every phase opens with :func:`open_phase` (threads, the job, resume or a fresh result file)
and closes with :func:`close_phase` (the summary with the keys every phase has, the phase
checkpoint, the summary in ``result.h5``); a phase module holds its stages and its own
summary fields only.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config.models import RunConfig
from ..config.phases import phase_spec
from ..dem._jit import set_threads, threading_info
from ..dem.state import DT_CRITICAL, DT_FIXED, DT_LIMITING_BODY, DT_SAFETY, P_DT
from ..io import schema as S
from ..io.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from ..io.timeseries import append_rows, truncate_after, write_summary
from ..scene import energy, engine
from . import stop as graceful_stop
from .progress import PhaseProgress

RESUME_FILE = S.RESUME_FILE


def same_phase_config(saved_json: str, config_json: str, phase: str) -> bool:
    """Whether a checkpoint's configuration gives the same ``phase`` as this one: the fields
    the phase depends on (config.phases.phase_spec), with fields added to the models since the
    checkpoint was written taking their defaults."""
    try:
        if json.loads(saved_json) == json.loads(config_json):
            return True
        a, b = (RunConfig.model_validate_json(j) for j in (saved_json, config_json))
    except ValueError:  # json.JSONDecodeError and pydantic.ValidationError are ValueErrors
        return False
    return phase_spec(a, phase) == phase_spec(b, phase)


@dataclass(frozen=True)
class PhaseHooks:
    """What a phase adds to the plain ballast job (each ``None``: the ballast default).

    runner: ``runner(scene, duration, chunk, on_chunk)`` instead of ``engine.run``;
    extra_fn: ``() -> {group: {name: array}}`` saved with every checkpoint (e.g. the sleeper);
    energy_fn: ``(scene) -> snapshot`` instead of ``scene.energy.snapshot``;
    after_stage: ``(job) -> None`` after each stage, before its checkpoint;
    fresh_energy_fn: ``(scene) -> snapshot`` instead of ``scene.energy.snapshot_fresh`` (the
    start of an interval after a material edit, ``Job.advance(after_edit=True)``).
    """

    runner: Callable | None = None
    extra_fn: Callable[[], dict] | None = None
    energy_fn: Callable | None = None
    after_stage: Callable | None = None
    fresh_energy_fn: Callable | None = None


class Job:
    """One phase run in ``run_dir``: its scene, where it is in its stages, and the per-stage
    accounting (wall time, steps, simulated time, energy, peak overlap) its summary reports."""

    def __init__(self, run_dir: Path, phase: str, config_json: str, hooks: PhaseHooks | None = None, progress=None,
                 checkpoint_every: float = 300.0):  # fmt: skip
        self.run_dir = Path(run_dir)
        self.run_dir.mkdir(parents=True, exist_ok=True)
        self.phase = phase
        self.config_json = config_json
        self.hooks = hooks if hooks is not None else PhaseHooks()
        self.progress = progress
        self.reporter: PhaseProgress | None = None  # set by run_stages for a sink with update(record)
        self.checkpoint_every = checkpoint_every
        self.scene: engine.Scene | None = None
        self.stage = 0
        self.stage_name = ""
        self.ctl: dict = {}
        self.rng_state = None
        self.extra: dict = {}  # {group: {name: array}} saved with every checkpoint
        self.stage_wall: dict[str, float] = {}
        # CPU time of the process per stage (all its threads; a paused or waiting process
        # accrues none): the compute cost, where the wall time also counts the machine's other
        # work. Stages begun by a version that did not count it are in stage_cpu_unknown.
        self.stage_cpu: dict[str, float] = {}
        self.stage_cpu_unknown: set[str] = set()
        self.stage_steps: dict[str, int] = {}
        self.stage_sphere_steps: dict[str, float] = {}  # spheres x steps (trimming changes the count)
        self.stage_sim: dict[str, float] = {}
        # per stage: accumulated energy changes (scene.energy) and the largest overlap ratio
        self.stage_energy: dict[str, dict] = {}
        self.stage_peak_overlap: dict[str, float] = {}
        self._last_save = time.time()
        self.result = self.run_dir / S.RESULT_FILE

    def energy_snapshot(self, scene) -> dict:
        """Energies now (scene.energy.snapshot; the sleeper phases add the sleeper)."""
        fn = self.hooks.energy_fn
        return energy.snapshot(scene) if fn is None else fn(scene)

    def extras(self) -> dict:
        """The extra groups a checkpoint of this job holds: ``extra`` plus the hooks' groups."""
        return self.extra | (self.hooks.extra_fn() if self.hooks.extra_fn else {})

    def pop_extra(self, prefix: str) -> dict:
        """Remove the extra groups whose names start with ``prefix`` (a subsystem that saves
        itself through the hooks) and return them."""
        out = {k: v for k, v in self.extra.items() if k.startswith(prefix)}
        self.extra = {k: v for k, v in self.extra.items() if not k.startswith(prefix)}
        return out

    # -- checkpoints -------------------------------------------------------------------------
    def save(self, stage: int, ctl: dict, path: Path | None = None) -> None:
        info = dict(stage=stage, ctl=ctl, wall=self.stage_wall, steps=self.stage_steps, sim=self.stage_sim,
                    cpu=self.stage_cpu, cpu_unknown=sorted(self.stage_cpu_unknown),
                    sphere_steps=self.stage_sphere_steps,
                    energy=self.stage_energy, peak_overlap=self.stage_peak_overlap)  # fmt: skip
        save_checkpoint(
            path or self.run_dir / RESUME_FILE, self.scene, self.config_json, self.phase, json.dumps(info),
            rng_state=self.rng_state, extra=self.extras(),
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
            raise CheckpointError(
                f"resume: {path} was written for another configuration; delete it or use a new run folder"
            )
        info = json.loads(meta["stage"])
        self.scene = scene
        self.stage = int(info["stage"])
        self.ctl = info["ctl"]
        self.stage_wall = info.get("wall", {})
        self.stage_cpu = info.get("cpu", {})
        # and the stages finished by a version that did not count CPU time
        unknown = {n for n in self.stage_wall if n not in self.stage_cpu}
        self.stage_cpu_unknown = set(info.get("cpu_unknown", [])) | unknown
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
                after_edit: bool = False, series: bool = True):  # fmt: skip
        """Run the current stage for ``duration`` [s] (from ctl['t_end'] once set, so a resume
        keeps the same end) or until ``until(scene)`` is true; records series rows every
        ``sample_every`` [s] of simulated time (none with ``series=False``: the middle cycles
        of a long load); checkpoints mid-stage. ``after_edit``: the
        contact law changed since the last step, so the energy balance starts from the
        contacts evaluated anew (energy.snapshot_fresh)."""
        sc = self.scene
        if "t_end" not in ctl:
            ctl["t_end"] = sc.time + duration if duration is not None else np.inf
            ctl["t_start"] = sc.time
            ctl["next_sample"] = sc.time
            fresh = self.hooks.fresh_energy_fn or energy.snapshot_fresh
            ctl["e_start"] = fresh(sc) if after_edit else self.energy_snapshot(sc)
            sc.peak_overlap[0] = 0.0
        elif "e_start" not in ctl:  # a checkpoint from before the energy ledger: balance from here
            ctl["e_start"] = self.energy_snapshot(sc)
        # wall time and steps of this interval in processes before a resume (saved with each
        # mid-stage checkpoint), so an interrupted stage still counts all of its work
        wall_before = ctl.get("wall_before", 0.0)
        steps_before = ctl.get("steps_before", 0)
        if "wall_before" in ctl and "cpu_before" not in ctl:
            self.stage_cpu_unknown.add(self.stage_name)  # begun by a version that did not count it
        cpu_before = ctl.get("cpu_before", 0.0)
        wall0 = time.time()
        cpu0 = time.process_time()
        steps0 = int(sc.step[0])
        t_span = (ctl["t_end"] - ctl["t_start"]) if np.isfinite(ctl["t_end"]) else max(sc.time - ctl["t_start"], 1e-9)

        def hook(s):
            if series and s.time + 1e-12 >= ctl["next_sample"]:
                self.record(**(columns(s) if columns else {}))
                ctl["next_sample"] = s.time + sample_every
            if self.reporter is not None:
                self.reporter.tick(s, self.ctl)
            elif self.progress is not None:
                self.progress(
                    self.stage_name, s.time - ctl["t_start"], t_span, int(s.step[0]) - steps0, time.time() - wall0
                )
            stop = bool(on_chunk(s, ctl)) if on_chunk is not None else False
            if until is not None and until(s):
                stop = True
            # a stop signal (protocols.stop) saves here too, then stops; a stage that ends at this
            # chunk is saved at its end instead (run_stages)
            if not stop and (time.time() - self._last_save > self.checkpoint_every or graceful_stop.requested()):
                ctl["wall_before"] = wall_before + time.time() - wall0
                ctl["cpu_before"] = cpu_before + time.process_time() - cpu0
                ctl["steps_before"] = steps_before + int(s.step[0]) - steps0
                self.save(self.stage, ctl)
                graceful_stop.check()
            return stop

        remaining = ctl["t_end"] - sc.time if np.isfinite(ctl["t_end"]) else None
        if remaining is None or remaining > 0.5 * sc.params[P_DT]:
            if self.hooks.runner is None:
                engine.run(sc, duration=remaining, chunk=chunk, on_chunk=hook)
            else:
                self.hooks.runner(sc, remaining, chunk, hook)
        name = self.stage_name
        steps = steps_before + int(sc.step[0]) - steps0
        self.stage_wall[name] = self.stage_wall.get(name, 0.0) + wall_before + time.time() - wall0
        self.stage_cpu[name] = self.stage_cpu.get(name, 0.0) + cpu_before + time.process_time() - cpu0
        self.stage_steps[name] = self.stage_steps.get(name, 0) + steps
        ns = sc.spheres.radius.shape[0]
        self.stage_sphere_steps[name] = self.stage_sphere_steps.get(name, 0.0) + float(ns) * steps
        self.stage_sim[name] = self.stage_sim.get(name, 0.0) + sc.time - ctl["t_start"]  # every substep
        energy.accumulate(self.stage_energy.setdefault(name, {}), ctl["e_start"], self.energy_snapshot(sc))
        self.stage_peak_overlap[name] = max(self.stage_peak_overlap.get(name, 0.0), float(sc.peak_overlap[0]))
        for k in ("t_end", "t_start", "next_sample", "e_start", "wall_before", "cpu_before", "steps_before"):
            ctl.pop(k, None)

    def stage_rows(self, names: Iterable[str], sphere_rate: bool = False) -> list[dict]:
        """Wall time, steps and simulated time of each named stage (for a phase summary);
        ``sphere_rate``: also sphere-steps per wall second (stages run before the accounting
        of sphere-steps count the spheres there are now)."""
        ns = int(self.scene.spheres.radius.size) if sphere_rate else 0
        rows = []
        for n in names:
            row = dict(name=n, wall_time=self.stage_wall.get(n, 0.0), cpu_time=self.stage_cpu_time(n),
                       steps=self.stage_steps.get(n, 0), simulated_time=self.stage_sim.get(n, 0.0))  # fmt: skip
            if sphere_rate:
                wall = self.stage_wall.get(n)
                sphere_steps = self.stage_sphere_steps.get(n, self.stage_steps.get(n, 0) * ns)
                row["sphere_steps_per_s"] = sphere_steps / self.stage_wall[n] if wall else 0.0
            rows.append(row)
        return rows

    def stage_cpu_time(self, name: str) -> float | None:
        """CPU time of stage ``name`` [s], None where part of it was run by a version that did
        not count it."""
        if name in self.stage_cpu_unknown:
            return None
        return self.stage_cpu.get(name, 0.0)

    def cpu_time(self) -> float | None:
        """CPU time of the phase so far [s] (None when a stage's is unknown)."""
        times = [self.stage_cpu_time(n) for n in self.stage_wall]
        return None if any(t is None for t in times) else float(sum(times))

    def health(self) -> dict:
        """Numerical health of the phase so far: time step and the body limiting it, energy
        balance per stage and overall, largest overlap ratio, numba's threading layer and thread count."""
        sc = self.scene
        stages = {n: energy.balance(d) for n, d in self.stage_energy.items()}
        return dict(
            dt=float(sc.params[P_DT]),
            dt_critical=float(sc.dt_info[DT_CRITICAL]),
            dt_safety=float(sc.dt_info[DT_SAFETY]),
            dt_fixed=float(sc.dt_info[DT_FIXED]),
            dt_limiting_body=int(sc.dt_info[DT_LIMITING_BODY]),
            peak_overlap_ratio=max(self.stage_peak_overlap.values(), default=0.0),
            energy=energy.balance(energy.combine(self.stage_energy.values())),
            energy_error_worst_stage=max((abs(b["relative_error"]) for b in stages.values()), default=0.0),
            energy_stages=stages,
            **threading_info(),
        )

    def run_stages(self, stages, planned: dict[str, float] | None = None) -> None:
        """Run ``stages`` [(name, fn)] from self.stage on, checkpointing after each.
        ``planned``: simulated time per stage [s] for the ETA of the run (protocols.progress)."""
        if self.progress is not None and hasattr(self.progress, "update"):
            self.reporter = PhaseProgress(self.phase, [n for n, _ in stages], planned or {}, self.progress)
        with graceful_stop.graceful():
            self._run_stages(stages)
        if self.progress is not None and hasattr(self.progress, "done"):
            self.progress.done(f"{self.phase}: done")

    def _run_stages(self, stages) -> None:
        for k in range(self.stage, len(stages)):
            name, fn = stages[k]
            self.stage = k
            self.stage_name = name
            ctl = self.ctl if self.ctl.get("_stage") == k else {"_stage": k}
            self.ctl = ctl
            if self.reporter is not None:
                self.reporter.stage_started(k, self.scene, ctl)
            fn(self, ctl)
            if self.hooks.after_stage is not None and self.scene is not None:
                self.hooks.after_stage(self)
            self.stage = k + 1
            self.ctl = {}
            if self.scene is not None:
                self.save(k + 1, {})
            if k + 1 < len(stages):  # after the last stage the phase closes instead
                graceful_stop.check()


def substeps(ctl: dict, steps) -> None:
    """Run the callables ``steps`` in order, remembering in ctl['sub'] how far it got."""
    for i in range(ctl.get("sub", 0), len(steps)):
        steps[i]()
        ctl["sub"] = i + 1


def open_phase(cfg: RunConfig, run_dir: Path, phase: str, hooks: PhaseHooks | None = None, progress=None,
               checkpoint_every: float = 300.0) -> tuple[Job, bool]:  # fmt: skip
    """The opening every phase shares: threads, the job, and either a resume from its last
    checkpoint (True) or a fresh start without the result file of an earlier attempt (False)."""
    set_threads(cfg.numerics.threads)
    job = Job(Path(run_dir), phase, cfg.model_dump_json(), hooks=hooks, progress=progress,
              checkpoint_every=checkpoint_every)  # fmt: skip
    resumed = job.try_resume()
    if not resumed and job.result.exists():
        job.result.unlink()
    return job, resumed


def close_phase(job: Job, cfg: RunConfig, fields: dict, stage_rows: list[dict], wall_start: float,
                health: dict | None = None) -> dict:  # fmt: skip
    """The closing every phase shares: the summary (``phase``, ``seed``, ``preset``, then the
    phase's own ``fields``, then ``simulated_time``, ``wall_time``, ``cpu_time`` (None when part
    of the phase ran on a version that did not count it), ``wall_time_this_call``
    (since ``wall_start``), ``stages`` and ``health``: the job's health plus ``health``), the
    phase checkpoint the next phase starts from, and the summary in ``result.h5`` (the study
    store keeps the returned dict as its ``summary.json``). Returns the summary."""
    summary = dict(phase=job.phase, seed=cfg.seed, preset=cfg.preset) | fields
    summary |= dict(
        simulated_time=job.scene.time,
        wall_time=sum(job.stage_wall.values()),
        cpu_time=job.cpu_time(),
        wall_time_this_call=time.time() - wall_start,
        stages=stage_rows,
        health=job.health() | (health or {}),
    )
    save_checkpoint(job.run_dir / S.CHECKPOINT_FILE, job.scene, job.config_json, job.phase, "done",
                    rng_state=job.rng_state, extra=job.extras())  # fmt: skip
    write_summary(job.result, summary)
    return summary
