"""Ballast bed preparation (docs/model.md sec. 7, phases 1-2): rainfall, settling, floor
vibration, material update, plate compaction with trimming, final relaxation."""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from ..config.models import RunConfig, seat_x
from ..dem.contact.law import damping_ratio_from_restitution
from ..dem.state import (
    P_DT,
    W_AMP,
    W_FREQ,
    W_T0,
    W_VEL,
    WALL_FIXED,
    WALL_FLOOR,
    WALL_PLATE,
    WALL_SINUSOID,
    WALL_VELOCITY,
)
from ..errors import ConfigError
from ..scene import engine
from ..scene.assemble import box_walls, clumps_from_template, make_walls
from ..scene.bed_stats import bed_statistics
from ..scene.contact_laws import law_table_for
from ..scene.edit import remove_bodies, set_material, spatial_sort
from ..scene.rainfall import rain_clumps
from .frames import stage_end_frames
from .job import Job, PhaseHooks, close_phase, open_phase, substeps
from .upstream import template_for

BALLAST, STEEL = 0, 1  # rows of the bed's material table


def clump_count(cfg: RunConfig) -> int:
    """N = ceil(overfill * solid_fraction * L * W * H_target / V_clump): enough clumps that
    the compacted bed overfills the target height before trimming."""
    tpl = template_for(cfg)
    v_clump = float((4.0 / 3.0 * np.pi * (tpl.radii * tpl.radii * tpl.radii)).sum())
    r = cfg.rainfall
    return math.ceil(r.overfill * r.solid_fraction * cfg.box.length * cfg.box.width * r.target_height / v_clump)


def above_trim(scene, height: float, by: str) -> np.ndarray:
    """(n_bodies,) bool: clumps to trim. ``centre``: the clump's centre above ``height``;
    ``top``: any of its spheres reaches above it (nothing of the bed stays above the line)."""
    if by == "centre":
        return scene.bodies.pos[:, 2] > height
    sp = scene.spheres
    out = np.zeros(scene.bodies.mass.shape[0], bool)
    np.logical_or.at(out, sp.body, sp.pos[:, 2] + sp.radius > height)
    return out


def in_void(scene, x_min: float, x_max: float, z_floor: float) -> np.ndarray:
    """(n_bodies,) bool: clumps with any part inside the void, the box region
    ``x_min < x < x_max`` (every y) above ``z_floor`` (a sphere counts by its bounding box)."""
    sp = scene.spheres
    x, z, r = sp.pos[:, 0], sp.pos[:, 2], sp.radius
    hit = (x + r > x_min) & (x - r < x_max) & (z + r > z_floor)
    out = np.zeros(scene.bodies.mass.shape[0], bool)
    np.logical_or.at(out, sp.body, hit)
    return out


def void_floor(cfg: RunConfig) -> float:
    """Height of the void's floor [m]: compaction.trim_height - void.depth, at least the floor."""
    return max(0.0, cfg.compaction.trim_height - cfg.compaction.void.depth)


def plate_walls(cfg: RunConfig) -> list[int]:
    """Wall indices of the compaction plate(s): WALL_PLATE, and with ``compaction.plate =
    rail_seats`` one wall per rail seat from WALL_PLATE on; they move together."""
    return list(range(WALL_PLATE, WALL_PLATE + len(plate_footprints(cfg))))


def plate_footprints(cfg: RunConfig) -> list[tuple[float, float]]:
    """(x centre, half length along x) [m] of each plate's footprint; across the box in y."""
    if cfg.compaction.plate == "full":
        return [(0.0, cfg.box.length / 2 + 0.05)]
    half = 0.5 * cfg.compaction.seat_width
    return [(x, half) for x in seat_x(cfg)]


def plate_area(cfg: RunConfig) -> float:
    """The area the plate stress refers to [m2]: the bed (L W), or the rail-seat plates'
    footprints (seat_width W each), so each rail seat is compacted to plate_stress."""
    if cfg.compaction.plate == "full":
        return cfg.box.length * cfg.box.width
    return len(seat_x(cfg)) * cfg.compaction.seat_width * cfg.box.width


def _top_under_plates(scene, cfg: RunConfig) -> float:
    """Highest sphere top the plates can reach [m]. A wall touches a sphere only while its
    centre projects into the wall's rectangle (dem.contact.sphere_totals), so the rail-seat
    plates see only the spheres whose centres lie in their x ranges."""
    sp = scene.spheres
    top = sp.pos[:, 2] + sp.radius
    if cfg.compaction.plate == "full":
        return float(top.max())
    x = sp.pos[:, 0]
    under = np.zeros(x.shape, bool)
    for xc, half in plate_footprints(cfg):
        under |= np.abs(x - xc) <= half
    return float(top[under].max()) if under.any() else 0.0


def bed_walls(cfg: RunConfig, n_spheres: int):
    """The box walls and the compaction plate(s), inactive until a round inserts them."""
    W = cfg.box.width
    wall_specs = box_walls(cfg.box.length, W, cfg.box.wall_height, mat=STEEL)
    assert len(wall_specs) == WALL_PLATE  # the plate follows the box walls (dem.state wall order)
    for xc, half in plate_footprints(cfg):
        wall_specs.append(dict(point=(xc, 0, cfg.box.wall_height), normal=(0, 0, -1), u=(1, 0, 0),
                               half=(half, W / 2 + 0.05), mat=STEEL, active=0))  # fmt: skip
    return make_walls(wall_specs, n_spheres)


def insert_plates(scene, cfg: RunConfig) -> float:
    """Activate the plate(s) ``plate_gap`` above the highest stone they can reach, moving down
    at plate_speed; returns that start height [m]."""
    c = cfg.compaction
    w = scene.walls
    z0 = _top_under_plates(scene, cfg) + c.plate_gap
    for p, (xc, _) in zip(plate_walls(cfg), plate_footprints(cfg)):
        w.p0[p] = (xc, 0.0, z0)
        w.par[p, W_VEL : W_VEL + 3] = (0.0, 0.0, -c.plate_speed)
        w.par[p, W_T0] = scene.time
        w.mode[p] = WALL_VELOCITY
        w.active[p] = 1
    return z0


def build_rainfall(cfg: RunConfig, rng: np.random.Generator) -> engine.Scene:
    tpl = template_for(cfg)
    L, W = cfg.box.length, cfg.box.width
    centres, quats = rain_clumps(tpl, clump_count(cfg), (-L / 2, -W / 2, 0.0), (L / 2, W / 2, cfg.rainfall.height), rng)
    bodies, spheres = clumps_from_template(tpl, centres, quats, mat=BALLAST)
    b = cfg.ballast
    s = cfg.box.material
    mats = np.array([[cfg.rainfall.E, b.nu, cfg.rainfall.mu, b.rho], [s.E, s.nu, s.mu, s.rho]])
    walls = bed_walls(cfg, spheres.radius.size)
    n = cfg.numerics
    params = engine.make_params(
        damping=n.damping, xi=damping_ratio_from_restitution(n.restitution), gravity=(0.0, 0.0, -cfg.gravity),
        skin=n.skin * float(tpl.radii.min()), max_overlap=n.max_overlap, v_limit=n.v_limit,
    )  # fmt: skip
    scene = engine.new_scene(bodies, spheres, walls, mats, params, safety=n.dt_safety, dt_fixed=n.dt_fixed)
    scene.laws = law_table_for(cfg, "bed")
    return scene


def _kinetic_per_clump(scene) -> float:
    d = engine.diagnose(scene)
    return d.kinetic / max(1, scene.bodies.mass.size)


def _plate_stress(scene, cfg) -> float:
    f = scene.walls.force
    plates = plate_walls(cfg)
    total = float(f[plates[0], 2])  # one plate: the same float as before the rail seats
    for w in plates[1:]:
        total += float(f[w, 2])
    return total / plate_area(cfg)


def _columns(cfg):
    def cols(s):
        return dict(plate_stress=_plate_stress(s, cfg), plate_z=float(s.walls.pos[WALL_PLATE, 2]),
                    floor_force=float(-s.walls.force[WALL_FLOOR, 2]))  # fmt: skip

    return cols


def _plate_controller(cfg: RunConfig):
    """The plate's between-chunk control: down until the stress limit, up to the start height,
    ``compaction.cycles`` times; free travel at free_speed while nothing is near the plate."""
    c = cfg.compaction

    def control(s, ctl):
        z = float(s.walls.pos[WALL_PLATE, 2])
        stress = _plate_stress(s, cfg)
        if ctl["down"] and stress >= c.plate_stress:
            ctl["peak"].append([s.time, z, stress])
            ctl["down"] = False
        elif not ctl["down"] and z >= ctl["z_start"]:
            ctl["cycle"] += 1
            if ctl["cycle"] >= c.cycles:
                return True
            ctl["down"] = True
        # free travel: nothing within free_margin and no force on the plate
        free = stress == 0.0 and z - _top_under_plates(s, cfg) > c.free_margin
        speed = (c.free_speed if free else c.plate_speed) * (-1.0 if ctl["down"] else 1.0)
        if speed != float(s.walls.par[WALL_PLATE, W_VEL + 2]):
            _move_plate(s, cfg, z, speed)
        return False

    return control


def _vibration_stage(cfg: RunConfig):
    """Floor bursts (whole periods of a sinusoid), each followed by a relaxation."""
    chunk = cfg.numerics.chunk_steps
    r = cfg.rainfall

    def vibration(job: Job, ctl):
        period = 1.0 / r.vib_frequency
        burst = max(1, round(r.vib_burst_time / period)) * period  # whole periods: the floor ends at z = 0
        w = job.scene.walls

        def start_burst():
            w.mode[WALL_FLOOR] = WALL_SINUSOID
            w.par[WALL_FLOOR, W_AMP : W_AMP + 3] = (0.0, 0.0, r.vib_amplitude)
            w.par[WALL_FLOOR, W_FREQ] = r.vib_frequency
            w.par[WALL_FLOOR, W_T0] = job.scene.time

        def run_burst():
            job.advance(ctl, duration=burst, chunk=min(chunk, 200), columns=_columns(cfg), sample_every=0.002)
            w.mode[WALL_FLOOR] = WALL_FIXED

        def relax():
            job.advance(ctl, duration=r.vib_relax, chunk=chunk, columns=_columns(cfg))

        steps = []
        for _ in range(r.vib_bursts):
            steps += [start_burst, run_burst, relax]
        substeps(ctl, steps)

    return vibration


def _compaction_stage(cfg: RunConfig):
    """One compaction round: the plate is inserted above the bed, cycled between the stress
    limit and its start height ``compaction.cycles`` times, then withdrawn."""
    chunk = cfg.numerics.chunk_steps
    c = cfg.compaction

    def compaction(job: Job, ctl):
        sc = job.scene
        w = sc.walls

        def insert():
            z0 = insert_plates(sc, cfg)
            ctl.update(z_start=z0, cycle=0, down=True, peak=[])

        def cycles():
            if c.cycles == 0:
                return
            # the plate moves at most ~0.02 mm between stress checks at plate_speed and a
            # quarter of free_margin at free_speed, so it never reaches a stone at free_speed.
            # The controller acts where chunks end, so the length is control state: a resume
            # keeps the round's own, not one from the time step it resumes at
            dt = sc.params[P_DT]
            step_chunk = ctl.setdefault(
                "step_chunk",
                max(10, min(chunk, int(2e-5 / (c.plate_speed * dt)), int(c.free_margin / (4 * c.free_speed * dt)))),
            )

            control = _plate_controller(cfg)

            job.advance(
                ctl, duration=1e9, chunk=step_chunk, on_chunk=control, columns=_columns(cfg), sample_every=0.005
            )

        def withdraw():
            for p in plate_walls(cfg):
                w.active[p] = 0
                w.mode[p] = WALL_FIXED

        substeps(ctl, [insert, cycles, withdraw])

    return compaction


def stages_for(cfg: RunConfig):
    chunk = cfg.numerics.chunk_steps
    r = cfg.rainfall
    c = cfg.compaction

    def rainfall(job: Job, ctl):
        rng = np.random.default_rng(cfg.seed)
        job.scene = build_rainfall(cfg, rng)
        job.rng_state = rng.bit_generator.state
        job.record(**_columns(cfg)(job.scene))

    def settle(job: Job, ctl):
        ctl["warmup"] = ctl.get("warmup", 0.05)

        def settled(s):
            return s.time > ctl["warmup"] and _kinetic_per_clump(s) < r.settle_ke_per_clump

        job.advance(ctl, duration=r.settle_max_time, until=settled, chunk=chunk, columns=_columns(cfg))
        ctl["settled_ke_per_clump"] = _kinetic_per_clump(job.scene)

    vibration = _vibration_stage(cfg)

    def material(job: Job, ctl):
        def update():
            set_material(job.scene, BALLAST, E=cfg.ballast.E, mu=cfg.ballast.mu)

        def relax():
            job.advance(ctl, duration=c.relax_material, chunk=chunk, columns=_columns(cfg), after_edit=True)

        substeps(ctl, [update, relax])

    compaction = _compaction_stage(cfg)

    def relax_then(duration):
        def stage(job: Job, ctl):
            job.advance(ctl, duration=duration, chunk=chunk, columns=_columns(cfg))

        return stage

    def trim(job: Job, ctl):
        sc = job.scene
        removed = remove_bodies(sc, above_trim(sc, c.trim_height, c.trim_by))
        job.extra.setdefault("trim", {})
        job.extra["trim"][f"removed_{job.stage}"] = np.array([removed])

    def dig(job: Job, ctl):
        sc = job.scene
        removed = remove_bodies(sc, in_void(sc, c.void.x_min, c.void.x_max, void_floor(cfg)))
        job.extra.setdefault("void", {})
        job.extra["void"][f"removed_{job.stage}"] = np.array([removed])

    stages = [("rainfall", rainfall), ("settle", settle), ("vibration", vibration), ("material", material)]
    for k in range(c.rounds):
        stages.append((f"compaction-{k + 1}", compaction))
        if k < c.rounds - 1 or c.trim_last:
            stages += [(f"relax-{k + 1}", relax_then(c.relax_before_trim)), (f"trim-{k + 1}", trim)]
    stages.append(("final-relax", relax_then(c.relax_final)))
    if c.void is not None:
        # dig, let the stones at its edges settle, then remove those that rolled in: the
        # void is empty when the bed is handed to the placement (docs/hanging.md)
        stages += [("void-dig", dig), ("void-relax", relax_then(c.void.relax)), ("void-tidy", dig)]
    return stages


def planned_times(cfg: RunConfig) -> dict[str, float]:
    """Simulated time per bed stage for the ETA [s], an upper estimate where a stage ends on a
    condition: settling at its longest; the first compaction round as one stroke of the start
    gap plus a stone's size down and back at plate_speed, a later round (on a bed already
    compacted and cut) half that, and with free travel (free_speed above plate_speed) only the
    last free_margin of every other stroke at plate_speed. Measured rounds took 0.27-0.64 of
    that (tests/unit/test_bed_eta.py); every cycle planned as a full stroke, as without free
    travel, put a thesis bed's ETA at 7-19 times its rounds."""
    r, c = cfg.rainfall, cfg.compaction
    depth = c.plate_gap + 2 * max(cfg.clump.radii) * cfg.clump.scale
    stroke = 2 * depth / c.plate_speed
    free = c.free_speed > c.plate_speed
    margins = c.cycles * 2 * c.free_margin / c.plate_speed
    planned = {"settle": r.settle_max_time, "vibration": r.vib_bursts * (r.vib_burst_time + r.vib_relax),
               "material": c.relax_material, "final-relax": c.relax_final}  # fmt: skip
    for k in range(c.rounds):
        planned[f"compaction-{k + 1}"] = (stroke / (1 if k == 0 else 2) + margins) if free else c.cycles * stroke
        planned[f"relax-{k + 1}"] = c.relax_before_trim
    if c.void is not None:
        planned["void-relax"] = c.void.relax
    return planned


def _move_plate(scene, cfg, z, velocity):
    w = scene.walls
    for p in plate_walls(cfg):  # the rail-seat plates move as one
        w.p0[p, 2] = z
        w.par[p, W_VEL : W_VEL + 3] = (0.0, 0.0, velocity)
        w.par[p, W_T0] = scene.time


def validate_for_bed(cfg: RunConfig) -> None:
    """Checks that need derived quantities, before any computation."""
    tpl = template_for(cfg)
    if 2 * tpl.extent >= cfg.rainfall.target_height:
        raise ConfigError(
            f"clump.scale: stones of size {2 * tpl.extent:.3g} m do not fit a bed of "
            f"rainfall.target_height {cfg.rainfall.target_height} m"
        )
    if cfg.compaction.trim_height > cfg.rainfall.height:
        raise ConfigError(f"compaction.trim_height ({cfg.compaction.trim_height} m) exceeds rainfall.height")


def _void_fields(job: Job, cfg: RunConfig) -> dict:
    """The void's record in the bed summary (nothing without a void): the clumps dug out, its
    floor, and the clumps with any part inside it after preparation (0: the void is empty)."""
    v = cfg.compaction.void
    if v is None:
        return {}
    z = void_floor(cfg)
    left = int(in_void(job.scene, v.x_min, v.x_max, z).sum())
    removed = int(sum(int(r[0]) for r in job.extra.get("void", {}).values()))
    return dict(removed_by_void=removed, void_floor=z, void_clumps_left=left)


def prepare_bed(cfg: RunConfig, run_dir: Path, progress=None, checkpoint_every: float = 300.0) -> dict:
    """Run (or resume) the bed phase in ``run_dir``; returns the bed summary."""
    validate_for_bed(cfg)
    # renumber the clumps in cell order after every stage (memory order follows space), then
    # the stage's frame if asked for
    hooks = PhaseHooks(after_stage=stage_end_frames(cfg.frames, then=lambda j: spatial_sort(j.scene)))
    job, resumed = open_phase(cfg, run_dir, "bed", hooks, progress, checkpoint_every)
    t0 = time.time()
    stages = stages_for(cfg)
    job.run_stages(stages, planned_times(cfg))
    tpl = template_for(cfg)
    major = 2 * float(tpl.radii[0] + tpl.radii[1])
    stats = bed_statistics(job.scene, cfg.box.length, cfg.box.width, major)
    fields = dict(
        clumps_rained=clump_count(cfg),
        removed_by_trimming=int(sum(int(v[0]) for v in job.extra.get("trim", {}).values())),
        **stats,
        **_void_fields(job, cfg),
        steps=int(job.scene.step[0]),
        resumed=resumed,
    )
    return close_phase(job, cfg, fields, job.stage_rows((n for n, _ in stages), sphere_rate=True), t0)
