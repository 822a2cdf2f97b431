"""Sleeper placement (PHYSICS.md sec. 7, phase 3): the sleeper centred just above the bed,
dropped under gravity with every node's y translation blocked, relaxed, then both railhead
forces ramped linearly to F_min and held. The placed state is shared by every loading."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from ..config.models import RunConfig
from ..dem._jit import set_threads
from ..dem.links import load_signal  # noqa: F401  (documents the signal record)
from ..io import schema as S
from ..io.checkpoint import CheckpointError, load_checkpoint, save_checkpoint
from ..io.timeseries import write_summary
from ..scene.edit import spatial_sort
from ..scene.energy import snapshot
from ..sleeper.mesh import prism_mesh
from ..sleeper.model import add_sleeper, railhead_loads, run_coupled, set_signal
from ..sleeper.persist import model_from_extra, model_to_extra
from .job import Job, substeps

RAMP, CONSTANT, CYCLIC = 1.0, 0.0, 2.0


def load_upstream(path: Path, phase: str):
    path = Path(path) / S.CHECKPOINT_FILE
    if not path.exists():
        raise CheckpointError(f"{phase}: missing upstream checkpoint {path}; run the upstream phase first")
    return load_checkpoint(path)


def railhead_x(cfg: RunConfig) -> tuple[float, float]:
    half = 0.5 * cfg.sleeper.length
    return -half + cfg.placement.railhead_offset, half - cfg.placement.railhead_offset


def sleeper_mesh(cfg: RunConfig):
    s = cfg.sleeper
    return prism_mesh(s.length, s.width, s.height, s.stations, s.node_radius)


def place_over_bed(scene, cfg: RunConfig):
    """Offset that puts the sleeper (centred in x, y) with its bottom surface ``gap`` above
    the highest sphere top under its footprint."""
    s = cfg.sleeper
    sp = scene.spheres
    under = (np.abs(sp.pos[:, 0]) < 0.5 * s.length + s.node_radius) & (
        np.abs(sp.pos[:, 1]) < 0.5 * s.width + s.node_radius
    )
    top = float((sp.pos[under, 2] + sp.radius[under]).max()) if under.any() else 0.0
    # prism_mesh is centred on the origin: its bottom node centres are at -height/2
    z_centre = top + cfg.placement.gap + s.node_radius + 0.5 * s.height
    return (0.0, 0.0, z_centre), top


def coupled_runner(model):
    def runner(scene, duration, chunk, hook):
        run_coupled(scene, model, duration=duration, chunk=chunk, on_chunk=lambda s, m: hook(s))

    return runner


def attach(job: Job, model) -> None:
    job.runner = coupled_runner(model)
    job.extra_fn = lambda: model_to_extra(model)
    job.energy_fn = lambda scene: snapshot(scene, model)
    job.model = model


def place_sleeper(cfg: RunConfig, run_dir: Path, bed_dir: Path, progress=None, checkpoint_every: float = 300.0) -> dict:
    set_threads(cfg.numerics.threads)
    run_dir = Path(run_dir)
    config_json = cfg.model_dump_json()
    job = Job(run_dir, "placement", config_json, progress=progress, checkpoint_every=checkpoint_every)
    if job.try_resume():
        attach(job, model_from_extra(job.extra))
        job.extra = {k: v for k, v in job.extra.items() if not k.startswith("sleeper_")}
    else:
        result = run_dir / S.RESULT_FILE
        if result.exists():
            result.unlink()
    t0 = time.time()
    s = cfg.sleeper
    pl = cfg.placement
    x_left, x_right = railhead_x(cfg)
    chunk = cfg.numerics.chunk_steps

    def columns(sc):
        m = job.model
        return dict(sleeper_contacts=m.contact_count, sleeper_z=float(sc.bodies.pos[m.node_body, 2].mean()))

    def insert(job: Job, ctl):
        scene, _ = load_upstream(bed_dir, "placement")
        spatial_sort(scene)  # before the nodes are appended (they own no spheres)
        offset, top = place_over_bed(scene, cfg)
        model = add_sleeper(
            scene, sleeper_mesh(cfg), rho=s.internal.rho, E=s.internal.E, nu=s.internal.nu,
            E_ext=s.external.E, nu_ext=s.external.nu, mu_ext=s.external.mu, contact_radius=s.contact_radius,
            offset=offset,
        )  # fmt: skip
        factors = (cfg.loading.left_factor, cfg.loading.right_factor)
        railhead_loads(model, x_left, x_right, [CONSTANT, 0.0], factors, shares=pl.railhead_shares)
        job.scene = scene
        job.ctl_bed_top = top
        attach(job, model)
        job.extra["placement"] = {"bed_top": np.array([top]), "start_time": np.array([scene.time])}

    def drop(job: Job, ctl):
        job.advance(ctl, duration=pl.drop_time, chunk=chunk, columns=columns)

    def ramp(job: Job, ctl):
        def start():
            t = job.scene.time
            set_signal(job.model, [RAMP, 0.0, cfg.loading.fmin, t, t + pl.ramp_time])

        substeps(ctl, [start, lambda: job.advance(ctl, duration=pl.ramp_time, chunk=chunk, columns=columns)])

    def hold(job: Job, ctl):
        def start():
            set_signal(job.model, [CONSTANT, cfg.loading.fmin])

        substeps(ctl, [start, lambda: job.advance(ctl, duration=pl.hold_time, chunk=chunk, columns=columns)])

    stages = [("insert-sleeper", insert), ("drop", drop), ("ramp", ramp), ("hold", hold)]
    job.run_stages(stages)
    model = job.model
    from ..sleeper.measure import sleeper_sample

    sample = sleeper_sample(job.scene, model, cfg)
    summary = dict(
        phase="placement",
        seed=cfg.seed,
        preset=cfg.preset,
        fmin=cfg.loading.fmin,
        sleeper_mass=float(job.scene.bodies.mass[model.node_body].sum()),
        contacts_at_fmin=sample["contacts"],
        force_balance_offset=sample["force_balance_offset"],
        settlement_mean=None,
        health=job.health() | dict(force_balance_error=sample["force_balance_offset"]),
        simulated_time=job.scene.time,
        wall_time=sum(job.stage_wall.values()),
        wall_time_this_call=time.time() - t0,
        stages=job.stage_rows(n for n, _ in stages),
    )
    save_checkpoint(run_dir / S.CHECKPOINT_FILE, job.scene, config_json, "placement", "done",
                    extra=job.extra | model_to_extra(model))  # fmt: skip
    write_summary(run_dir / S.RESULT_FILE, summary)
    (run_dir / "placement_summary.json").write_text(json.dumps(summary, indent=2))
    return summary
