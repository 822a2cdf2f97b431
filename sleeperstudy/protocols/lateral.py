"""The single-sleeper push test (docs/lateral.md; PHYSICS sec. 10, "Lateral resistance"): from a
placed sleeper, crib and shoulder ballast is rained around it up to its top (the bed's soft
rainfall material, settled, then switched to the ballast's), the railhead force goes from
F_min to ``lateral.vertical_load``, and the sleeper's nodes (all of them, or those of its -x
end face: ``lateral.drive``) are driven along +x at ``lateral.speed`` for ``lateral.travel``
while the push force, the displacement and the resistance of base, crib and shoulder contacts
are recorded (``/samples``)."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..config.models import RunConfig
from ..dem.state import DRIVEN, P_DT, P_E_LOADS, constant_signal, ramp_signal
from ..errors import ConfigError
from ..io import schema as S
from ..io.results import read_results
from ..io.timeseries import append_rows, truncate_rows
from ..scene.assemble import clumps_from_template
from ..scene.edit import remove_bodies, set_material
from ..scene.rainfall import PackingError, rain_clumps
from ..sleeper.crib import above_footprint, append_clumps, crib_regions
from ..sleeper.measure import PUSH_CLASSES, end_face_nodes, push_sample
from ..sleeper.model import rebuild_coupled, set_signal
from ..sleeper.persist import model_from_extra
from .job import Job, close_phase, open_phase, substeps
from .upstream import SleeperSlot, load_upstream, template_for

BLOCK_X = 1  # bodies.blocked bit of the x translation
SAMPLES_PER_TRAVEL = 200  # push records over the travel


def sleeper_box(scene, model) -> tuple[float, float, float, float]:
    """(half length, half width, bottom z, top z) of the sleeper's surface now [m] (nodes plus radius)."""
    p = scene.bodies.pos[model.node_body]
    r = model.mesh.radius
    half = 0.5 * (p.max(axis=0) - p.min(axis=0)) + r
    return float(half[0]), float(half[1]), float(p[:, 2].min() - r), float(p[:, 2].max() + r)


def _top_in(scene, lo, hi, pad: float) -> float:
    """Highest sphere top whose centre lies over the cuboid's footprint (grown by ``pad``) [m]."""
    sp = scene.spheres
    x, y = sp.pos[:, 0], sp.pos[:, 1]
    over = (x > lo[0] - pad) & (x < hi[0] + pad) & (y > lo[1] - pad) & (y < hi[1] + pad)
    return float((sp.pos[over, 2] + sp.radius[over]).max()) if over.any() else 0.0


def rain_crib(scene, model, cfg: RunConfig, rng: np.random.Generator) -> dict:
    """Rain the crib and shoulder clumps (material row appended with the rainfall's E and mu)
    and add them to the scene. Each region gets ``crib_overfill * solid_fraction`` of its volume
    between the bed top in it and the fill level, in a cuboid from just above that bed top, tall
    enough that random placement reaches at most 25 % solid. Returns what was done."""
    lat, r, b = cfg.lateral, cfg.rainfall, cfg.ballast
    tpl = template_for(cfg)
    v_clump = float((4.0 / 3.0 * np.pi * (tpl.radii * tpl.radii * tpl.radii)).sum())
    r_max = float(tpl.radii.max())
    hl, hw, _, z_top = sleeper_box(scene, model)
    z_fill = z_top - lat.crib_below_top
    row = scene.mats.shape[0]
    scene.mats = np.vstack([scene.mats, [r.E, b.nu, r.mu, b.rho]])
    centres, quats, per_region = [], [], {}
    for name, lo, hi in crib_regions(cfg.box.length, cfg.box.width, hl, hw, lat.crib_gap, 0.0, 1.0):
        z_lo = _top_in(scene, lo, hi, 2 * r_max) + 0.5 * r_max
        area = (hi[0] - lo[0]) * (hi[1] - lo[1])
        n = math.ceil(lat.crib_overfill * r.solid_fraction * area * max(z_fill - z_lo, 0.0) / v_clump)
        if n == 0 or min(hi[0] - lo[0], hi[1] - lo[1]) < 2.2 * tpl.extent:  # too narrow for a stone
            per_region[name] = 0
            continue
        # 25 % solid where the walls allow it (rain_clumps refuses beyond 30 %)
        height = max(z_fill - z_lo, n * v_clump / (0.25 * area)) + 2 * tpl.extent
        z_hi = min(z_lo + height, cfg.box.wall_height)
        try:
            c, q = rain_clumps(tpl, n, (lo[0], lo[1], z_lo), (hi[0], hi[1], z_hi), rng)
        except PackingError as err:
            raise ConfigError(f"lateral.crib: {err} (the {name} region up to box.wall_height "
                              f"{cfg.box.wall_height} m); lower lateral.crib_overfill") from None  # fmt: skip
        centres.append(c)
        quats.append(q)
        per_region[name] = n
    if not centres:
        return dict(row=row, rained=0, z_fill=z_fill, regions=per_region)
    bodies, spheres = clumps_from_template(tpl, np.vstack(centres), np.vstack(quats), mat=row)
    rained = append_clumps(scene, model, bodies, spheres)
    return dict(row=row, rained=rained, z_fill=z_fill, regions=per_region)


def trim_crib(scene, model, first_body: int, below_top: float, by: str) -> tuple[int, float]:
    """Remove the rained clumps (bodies from ``first_body`` on) above the fill level, ``below_top``
    [m] under the sleeper's top face as it is now (the sleeper may have settled while the crib
    did), by centre or any sphere's top as ``compaction.trim_by``, or resting on the top face; the
    sleeper's per-sphere contact history follows the spheres. Returns (count removed, fill level)."""
    b, sp = scene.bodies, scene.spheres
    z_fill = sleeper_box(scene, model)[3] - below_top
    nb = b.mass.shape[0]
    rained = np.arange(nb) >= first_body
    if by == "centre":
        high = b.pos[:, 2] > z_fill
    else:
        high = np.zeros(nb, bool)
        np.logical_or.at(high, sp.body, sp.pos[:, 2] + sp.radius > z_fill)
    hl, hw, _, z_top = sleeper_box(scene, model)
    remove = rained & (high | above_footprint(scene, hl, hw, z_top - model.mesh.radius))
    if not remove.any():
        return 0, z_fill
    keep_s = ~remove[sp.body]
    sc = model.contacts
    model.contacts = sc = sc._replace(**{f: np.ascontiguousarray(getattr(sc, f)[keep_s])
                                         for f in ("hist", "hnormal", "hactive", "hdamage", "hoverlap")})  # fmt: skip
    sc.n_cand[0] = 0  # the candidates named old sphere indices: found anew
    # the last evaluation's contacts (what the energy ledger reads) of the spheres that stay, renumbered
    n = int(sc.n_eval[0])
    rows = np.flatnonzero(keep_s[sc.c_sphere[:n]])
    for f in ("c_nodes", "c_w", "c_force", "c_torque", "c_point", "c_normal", "c_overlap", "c_kn", "c_key", "c_sphere"):
        a = getattr(sc, f)
        a[: rows.size] = a[rows]
    sc.c_sphere[: rows.size] = (np.cumsum(keep_s) - 1)[sc.c_sphere[: rows.size]]
    sc.n_eval[0] = rows.size
    removed = remove_bodies(scene, remove)
    rebuild_coupled(scene, model)
    return removed, z_fill


def push_test(cfg: RunConfig, run_dir: Path, placed_dir: Path, progress=None, checkpoint_every: float = 300.0) -> dict:
    """Run (or resume) the lateral phase in ``run_dir`` from the placed state in ``placed_dir``.

    Long because the stage list of the push test is written out in order, as its docstring reads.
    """
    lat = cfg.lateral
    if lat is None:
        raise ConfigError("lateral: the push test needs a [lateral] block (lateral = None: off)")
    slot = SleeperSlot()
    job, resumed = open_phase(cfg, run_dir, "lateral", slot.hooks(), progress, checkpoint_every)
    stage_names = ["start", "crib-rainfall", "crib-settle", "crib-material", "crib-trim", "crib-relax",
                   "vertical-load", "push"]  # fmt: skip
    push_index = stage_names.index("push")
    if resumed:
        slot.resume(job)
        done = job.ctl.get("rows", 0) if job.stage == push_index else (0 if job.stage < push_index else None)
        if done is not None:
            truncate_rows(job.result, S.SAMPLES, done)
    t0_wall = time.time()
    chunk = cfg.numerics.chunk_steps
    info = job.extra.setdefault("lateral", {})

    def columns(sc):
        m = slot.model
        return dict(sleeper_contacts=m.contact_count, sleeper_z=float(sc.bodies.pos[m.node_body, 2].mean()))

    def start(job: Job, ctl):
        scene, meta = load_upstream(placed_dir, "lateral")
        job.scene = scene
        slot.model = model_from_extra(meta["extra"])
        info["t0"] = np.array([scene.time])
        info["bodies_placed"] = np.array([scene.bodies.mass.shape[0]])
        info["rained"] = np.array([0])
        info["removed"] = np.array([0])

    def crib_rainfall(job: Job, ctl):
        if not lat.crib:
            return
        rng = np.random.default_rng([cfg.seed, 18])  # its own stream: the bed's is untouched
        out = rain_crib(job.scene, slot.model, cfg, rng)
        info["row"] = np.array([out["row"]])
        info["rained"] = np.array([out["rained"]])
        info["z_fill"] = np.array([out["z_fill"]])

    def crib_settle(job: Job, ctl):
        if not lat.crib or int(info["rained"][0]) == 0:
            return
        n_new = int(info["rained"][0])
        ctl["warmup"] = ctl.get("warmup", job.scene.time + 0.05)

        def settled(s):
            b = s.bodies
            first = int(info["bodies_placed"][0])
            ke = 0.5 * float((b.mass[first:] * (b.vel[first:] ** 2).sum(axis=1)).sum())
            return s.time > ctl["warmup"] and ke / n_new < cfg.rainfall.settle_ke_per_clump

        job.advance(ctl, duration=lat.fill_settle_time, until=settled, chunk=chunk, columns=columns)

    def crib_material(job: Job, ctl):
        if not lat.crib or int(info["rained"][0]) == 0:
            return
        b = cfg.ballast

        def update():
            set_material(job.scene, int(info["row"][0]), E=b.E, mu=b.mu)

        def relax():
            job.advance(ctl, duration=lat.fill_relax, chunk=chunk, columns=columns, after_edit=True)

        substeps(ctl, [update, relax])

    def crib_trim(job: Job, ctl):
        if not lat.crib or int(info["rained"][0]) == 0:
            return
        n, z_fill = trim_crib(job.scene, slot.model, int(info["bodies_placed"][0]), lat.crib_below_top,
                              cfg.compaction.trim_by)  # fmt: skip
        info["removed"] = np.array([n])
        info["z_fill"] = np.array([z_fill])

    def crib_relax(job: Job, ctl):
        if lat.crib and int(info["rained"][0]) > 0:
            job.advance(ctl, duration=lat.fill_relax, chunk=chunk, columns=columns)

    def vertical_load(job: Job, ctl):
        def ramp():
            t = job.scene.time
            set_signal(slot.model, ramp_signal(cfg.loading.fmin, lat.vertical_load, t, t + lat.load_ramp_time))

        def hold():
            set_signal(slot.model, constant_signal(lat.vertical_load))

        def run(duration):
            return lambda: job.advance(ctl, duration=duration, chunk=chunk, columns=columns)

        substeps(ctl, [ramp, run(lat.load_ramp_time), hold, run(lat.hold_time)])

    def push(job: Job, ctl):
        sc, m = job.scene, slot.model
        driven = np.arange(m.node_body.size) if lat.drive == "sleeper" else end_face_nodes(m, -1)
        nb = m.node_body[driven]
        if "x0" not in ctl:  # the drive is part of the state: a resume finds it set
            sc.bodies.blocked[nb] |= BLOCK_X | DRIVEN
            sc.bodies.vel[nb, 0] = lat.speed
            ctl.update(x0=float(sc.bodies.pos[nb, 0].mean()), t_push=sc.time, rows=0, next_row=sc.time,
                       last_force=0.0, last_time=sc.time)  # fmt: skip
        every = lat.travel / lat.speed / SAMPLES_PER_TRAVEL
        # rows and the drive's work are taken where chunks end: a resume keeps the push's length
        chunk_push = ctl.setdefault("chunk_push", max(10, min(chunk, int(every / sc.params[P_DT]))))

        def record(s, ctl):
            smp = push_sample(s, slot.model, driven, ctl["x0"])
            # the drive's work (trapezoid over the chunk) joins the ledger's load work
            driven_by = lat.speed * (s.time - ctl["last_time"])
            s.params[P_E_LOADS] += 0.5 * (smp["push_force"] + ctl["last_force"]) * driven_by
            ctl["last_force"], ctl["last_time"] = smp["push_force"], s.time
            if s.time + 1e-12 >= ctl["next_row"]:
                append_rows(job.result, S.SAMPLES, {"push_time": s.time - ctl["t_push"], **smp})
                ctl["rows"] += 1
                ctl["next_row"] = s.time + every
            return False

        job.advance(ctl, duration=lat.travel / lat.speed, chunk=chunk_push, columns=columns, on_chunk=record)

    fns = [start, crib_rainfall, crib_settle, crib_material, crib_trim, crib_relax, vertical_load, push]
    stages = list(zip(stage_names, fns))
    planned = {"crib-settle": lat.fill_settle_time if lat.crib else 0.0, "crib-material": lat.fill_relax,
               "crib-relax": lat.fill_relax, "vertical-load": lat.load_ramp_time + lat.hold_time,
               "push": lat.travel / lat.speed}  # fmt: skip
    job.run_stages(stages, planned)
    res = read_results(job.run_dir, phase="lateral", with_summary=False)
    fields = push_fields(res, cfg) | dict(
        crib=lat.crib,
        crib_clumps=int(info["rained"][0]) - int(info["removed"][0]),
        crib_rained=int(info["rained"][0]),
        crib_removed=int(info["removed"][0]),
        crib_level=float(info["z_fill"][0]) if "z_fill" in info else None,
        vertical_load=lat.vertical_load,
        speed=lat.speed,
        travel=lat.travel,
        steps=int(job.scene.step[0]),
    )
    rows = job.stage_rows(n for n, _ in stages)
    return close_phase(job, cfg, fields, rows, t0_wall, health=dict(force_balance_error=fields["force_balance_offset"]))


def push_fields(res: dict, cfg: RunConfig) -> dict:
    """Summary numbers of a push curve: the resistance at ``lateral.resistance_at`` (the mean push
    force of the records within 10 % of that displacement, else interpolated), the peak and
    final force, the shares of base, crib and shoulder contacts there, and the force balance
    (mean push force against the mean contact resistance over the second half of the travel)."""
    lat = cfg.lateral
    d, f = res["push_displacement"], res["push_force"]
    if d.size == 0:
        return dict(resistance_at=None, force_balance_offset=None)
    near = np.abs(d - lat.resistance_at) <= 0.1 * lat.resistance_at
    at = near if near.any() else np.abs(d - lat.resistance_at) == np.abs(d - lat.resistance_at).min()
    total = float(res["resistance"][at].mean())
    shares = {f"share_{k}": float(res[f"resistance_{k}"][at].mean()) / total if total else None for k in PUSH_CLASSES}
    late = d >= 0.5 * d.max()
    push_late = float(f[late].mean())
    return dict(
        resistance_at_displacement=lat.resistance_at,
        resistance_at=float(f[at].mean()),
        push_force_peak=float(f.max()),
        push_force_end=float(f[-1]),
        push_displacement_end=float(d[-1]),
        **shares,
        force_balance_offset=(push_late - float(res["resistance"][late].mean())) / push_late if push_late else None,
        sleeper_lift=float(res["sleeper_z"][-1] - res["sleeper_z"][0]),
    )
